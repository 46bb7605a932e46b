// Safetensors reader: round trip, and one test per kind of defect (each must throw roft::Error
// whose message names the file and the problem; nothing may crash).
#include <doctest/doctest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "../test_support.hpp"
#include "roft/io/safetensors.hpp"

using namespace roft;
using io::SafetensorsFile;

namespace {
std::vector<unsigned char> make_file(const std::string& header, std::size_t data_bytes) {
  std::vector<unsigned char> b(8 + header.size() + data_bytes, 0);
  const uint64_t n = header.size();
  std::memcpy(b.data(), &n, 8);
  std::memcpy(b.data() + 8, header.data(), header.size());
  return b;
}
/// Parses and returns the error message ("" if it parsed).
std::string parse_error(std::vector<unsigned char> bytes) {
  try {
    SafetensorsFile::parse(std::move(bytes), "bad.safetensors");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}
bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }
}  // namespace

TEST_SUITE("io") {
  TEST_CASE("safetensors: write then read round trip, with metadata") {
    std::vector<io::TensorToWrite> ts = {{"a", {2, 3}, {1, 2, 3, 4, 5, 6}}, {"b.c", {1}, {-7.5f}}, {"empty", {0, 4}, {}}};
    const auto bytes = io::serialize_safetensors(ts, {{"k", "v"}});
    const auto f = SafetensorsFile::parse(bytes, "mem");
    REQUIRE(f.tensors().size() == 3);
    CHECK(f.at("a").shape == std::vector<int64_t>{2, 3});
    CHECK(f.at("a").to_floats("t") == std::vector<float>{1, 2, 3, 4, 5, 6});
    CHECK(f.at("b.c").to_floats("t") == std::vector<float>{-7.5f});
    CHECK(f.at("empty").numel() == 0);
    CHECK(f.metadata().at("k") == "v");
    CHECK_FALSE(f.contains("zzz"));
  }

  TEST_CASE("safetensors: reads the committed RAFT-small weights") {
    const auto f = SafetensorsFile::read(test::weights_dir() + "/raft-small.safetensors");
    CHECK(f.tensors().size() == 106);
    int64_t n = 0;
    for (const auto& t : f.tensors()) n += t.numel();
    CHECK(n == 990162);
    CHECK(f.metadata().at("architecture") == "raft-small");
    CHECK(f.at("fnet.conv1.weight").shape == std::vector<int64_t>{32, 3, 7, 7});
  }

  TEST_CASE("safetensors: missing file") {
    CHECK_THROWS_WITH_AS(SafetensorsFile::read("/nonexistent/w.safetensors"),
                         doctest::Contains("/nonexistent/w.safetensors: cannot open"), Error);
  }

  TEST_CASE("safetensors: truncated file (shorter than the length prefix)") {
    const std::string e = parse_error({1, 2, 3});
    CHECK(has(e, "bad.safetensors: truncated file"));
  }

  TEST_CASE("safetensors: header length past the end of the file") {
    auto b = make_file("{}", 0);
    const uint64_t n = 1000;
    std::memcpy(b.data(), &n, 8);
    CHECK(has(parse_error(b), "header length 1000 runs past the end"));
  }

  TEST_CASE("safetensors: bad JSON") {
    CHECK(has(parse_error(make_file("{\"a\": [1, 2", 0)), "header is not valid JSON"));
    CHECK(has(parse_error(make_file("[1, 2, 3]", 0)), "must be an object"));
    // Found by fuzzing (tests/fuzz/regressions/safetensors): a number beyond double's range makes
    // nlohmann throw out_of_range, not parse_error; it escaped the reader.
    CHECK(has(parse_error(make_file(R"({"a": {"dtype": "F32", "shape": [1], "data_offsets": [0, 3e777]}})", 4)),
              "header is not valid JSON: [json.exception.out_of_range.406] number overflow parsing '3e777'"));
  }

  TEST_CASE("safetensors: malformed entries") {
    CHECK(has(parse_error(make_file(R"({"a": 3})", 0)), "tensor 'a': entry must be an object"));
    CHECK(has(parse_error(make_file(R"({"a": {"shape": [1], "data_offsets": [0, 4]}})", 4)), "missing string field 'dtype'"));
    CHECK(has(parse_error(make_file(R"({"a": {"dtype": "F32", "data_offsets": [0, 4]}})", 4)), "missing array field 'shape'"));
    CHECK(has(parse_error(make_file(R"({"a": {"dtype": "F32", "shape": [1]}})", 4)), "'data_offsets' must be"));
    CHECK(has(parse_error(make_file(R"({"a": {"dtype": "F32", "shape": [-1], "data_offsets": [0, 4]}})", 4)),
              "shape entries must be non-negative integers"));
    CHECK(has(parse_error(make_file(R"({"a": {"dtype": "F32", "shape": [1.5], "data_offsets": [0, 4]}})", 4)),
              "shape entries must be non-negative integers"));
    CHECK(has(parse_error(make_file(R"({"a": {"dtype": "F32", "shape": [1], "data_offsets": [0, -4]}})", 4)),
              "data_offsets must be non-negative"));
    CHECK(has(parse_error(make_file(R"({"__metadata__": {"k": 1}})", 0)), "'__metadata__.k' must be a string"));
  }

  TEST_CASE("safetensors: a byte count that wraps around 2^64") {
    // 2^61 F64 elements are 2^64 bytes: wrapped to 0, they matched an empty span [0, 0].
    CHECK(has(parse_error(make_file(R"({"a": {"dtype": "F64", "shape": [2305843009213693952], "data_offsets": [0, 0]}})", 0)),
              "tensor 'a': shape overflows"));
    CHECK(has(parse_error(make_file(R"({"a": {"dtype": "F32", "shape": [2147483648, 1073741824], "data_offsets": [0, 0]}})", 0)),
              "tensor 'a': shape overflows"));
  }

  TEST_CASE("safetensors: unknown dtype") {
    CHECK(has(parse_error(make_file(R"({"a": {"dtype": "F33", "shape": [1], "data_offsets": [0, 4]}})", 4)),
              "tensor 'a': unknown dtype 'F33'"));
  }

  TEST_CASE("safetensors: offsets out of range, inverted, or not matching the shape") {
    CHECK(has(parse_error(make_file(R"({"a": {"dtype": "F32", "shape": [2], "data_offsets": [0, 8]}})", 4)),
              "out of range (data buffer is 4 bytes)"));
    CHECK(has(parse_error(make_file(R"({"a": {"dtype": "F32", "shape": [0], "data_offsets": [4, 0]}})", 4)),
              "has begin after end"));
    CHECK(has(parse_error(make_file(R"({"a": {"dtype": "F32", "shape": [2], "data_offsets": [0, 4]}})", 4)),
              "span 4 bytes, expected 8 for F32 of shape [2]"));
  }

  TEST_CASE("safetensors: overlapping tensors, gaps and trailing bytes") {
    CHECK(has(parse_error(make_file(
                  R"({"a": {"dtype": "F32", "shape": [2], "data_offsets": [0, 8]}, "b": {"dtype": "F32", "shape": [2], "data_offsets": [4, 12]}})",
                  12)),
              "overlap tensor 'a'"));
    CHECK(has(parse_error(make_file(R"({"a": {"dtype": "F32", "shape": [1], "data_offsets": [4, 8]}})", 8)),
              "gap in the data buffer before tensor 'a'"));
    CHECK(has(parse_error(make_file(R"({"a": {"dtype": "F32", "shape": [1], "data_offsets": [0, 4]}})", 8)),
              "4 trailing bytes"));
  }

  TEST_CASE("safetensors: wrong dtype when floats are asked for") {
    const auto f = SafetensorsFile::parse(make_file(R"({"a": {"dtype": "F16", "shape": [2], "data_offsets": [0, 4]}})", 4), "x");
    CHECK_THROWS_WITH_AS(f.at("a").to_floats("x"), doctest::Contains("tensor 'a' has dtype F16, expected F32"), Error);
    CHECK_THROWS_WITH_AS(f.at("b"), doctest::Contains("x: missing tensor 'b'"), Error);
  }

  TEST_CASE("safetensors: every truncation of a real file is rejected, never a crash") {
    const auto bytes = io::serialize_safetensors({{"w", {3, 2}, {1, 2, 3, 4, 5, 6}}, {"b", {3}, {7, 8, 9}}});
    for (std::size_t n = 0; n < bytes.size(); ++n) {
      CAPTURE(n);
      CHECK_FALSE(parse_error(std::vector<unsigned char>(bytes.begin(), bytes.begin() + n)).empty());
    }
    CHECK(parse_error(bytes).empty());
  }
}
