// Model loading checked against the architecture: each defect gets an error naming the file and
// the first offending tensor.
#include <doctest/doctest.h>

#include <filesystem>

#include "../test_support.hpp"
#include "roft/raft/model.hpp"

using namespace roft;

namespace {
/// The committed RAFT-small weights as writable tensors, to be damaged one way at a time.
std::vector<io::TensorToWrite> small_tensors(std::map<std::string, std::string>& meta) {
  const auto f = io::SafetensorsFile::read(test::weights_dir() + "/raft-small.safetensors");
  meta = f.metadata();
  std::vector<io::TensorToWrite> out;
  for (const auto& t : f.tensors()) out.push_back({t.name, t.shape, t.to_floats(f.origin())});
  return out;
}
std::string load_error(const std::vector<io::TensorToWrite>& ts, const std::map<std::string, std::string>& meta) {
  try {
    raft::RaftSmall m(io::SafetensorsFile::parse(io::serialize_safetensors(ts, meta), "damaged.safetensors"));
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_SUITE("raft_small") {
  TEST_CASE("architecture parameter lists: names, shapes and counts of the checkpoints") {
    const auto small = raft::RaftSmall::parameters();
    CHECK(small.entries.size() == 106);
    CHECK(small.count() == 990162);  // princeton-vl raft-small.pth
    const auto large = raft::RaftLarge::parameters();
    // torchvision's raft_large: 5,260,416 values in its state dict without num_batches_tracked
    // (conv and batch-norm parameters, batch-norm running statistics).
    CHECK(large.count() == 5260416);
    CHECK(large.entries.front().name == "fnet.conv1.weight");
  }

  TEST_CASE("loader: the intact file loads, metadata or not") {
    std::map<std::string, std::string> meta;
    auto ts = small_tensors(meta);
    CHECK(load_error(ts, meta).empty());
    CHECK(load_error(ts, {}).empty());
  }

  TEST_CASE("loader: missing tensor") {
    std::map<std::string, std::string> meta;
    auto ts = small_tensors(meta);
    std::erase_if(ts, [](const io::TensorToWrite& t) { return t.name == "fnet.layer1.0.conv3.weight"; });
    REQUIRE(ts.size() == 105);
    const std::string e = load_error(ts, meta);
    CHECK(e.find("damaged.safetensors: missing tensor 'fnet.layer1.0.conv3.weight'") != std::string::npos);
  }

  TEST_CASE("loader: wrong shape") {
    std::map<std::string, std::string> meta;
    auto ts = small_tensors(meta);
    for (auto& t : ts)
      if (t.name == "update_block.gru.convq.weight") t.shape = {96, 242, 9, 1};
    const std::string e = load_error(ts, meta);
    CHECK(e.find("tensor 'update_block.gru.convq.weight' has shape [96, 242, 9, 1], expected [96, 242, 3, 3]") !=
          std::string::npos);
  }

  TEST_CASE("loader: unknown extra tensor") {
    std::map<std::string, std::string> meta;
    auto ts = small_tensors(meta);
    ts.push_back({"update_block.mask.0.weight", {1}, {0.0f}});
    const std::string e = load_error(ts, meta);
    CHECK(e.find("unknown tensor 'update_block.mask.0.weight' [1] (not part of raft-small)") != std::string::npos);
  }

  TEST_CASE("loader: wrong dtype") {
    // An F16 tensor in place of an F32 one (hand-built header: the writer only writes F32).
    const std::string h = R"({"fnet.conv1.weight": {"dtype": "F16", "shape": [32, 3, 7, 7], "data_offsets": [0, 9408]}})";
    std::vector<unsigned char> b(8 + h.size() + 9408, 0);
    const uint64_t n = h.size();
    std::memcpy(b.data(), &n, 8);
    std::memcpy(b.data() + 8, h.data(), h.size());
    CHECK_THROWS_WITH_AS(raft::RaftSmall(io::SafetensorsFile::parse(b, "f16.safetensors")),
                         doctest::Contains("tensor 'fnet.conv1.weight' has dtype F16, expected F32"), Error);
  }

  TEST_CASE("loader: another architecture's weights") {
    std::map<std::string, std::string> meta;
    auto ts = small_tensors(meta);
    CHECK(load_error(ts, {{"architecture", "raft-large"}}).find("holds raft-large weights, the model is raft-small") !=
          std::string::npos);
    // Without metadata, the first shape mismatch names the problem.
    CHECK_THROWS_WITH_AS(raft::RaftLarge(io::SafetensorsFile::parse(io::serialize_safetensors(ts), "small.safetensors")),
                         doctest::Contains("tensor 'fnet.conv1.weight' has shape [32, 3, 7, 7], expected [64, 3, 7, 7]"),
                         Error);
  }
}
