// Middlebury .flo reading/writing, on the Urban ground truth, and its bad inputs; flow colouring.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>

#include "../test_support.hpp"
#include "roft/io/flo.hpp"
#include "roft/io/flow_color.hpp"

using namespace roft;

namespace {
std::string tmp(const std::string& name) { return (std::filesystem::temp_directory_path() / name).string(); }
void write_bytes(const std::string& path, const std::string& bytes) { std::ofstream(path, std::ios::binary) << bytes; }
}  // namespace

TEST_SUITE("io") {
  TEST_CASE("flo: the Urban ground truth reads, and writes back byte for byte") {
    const std::string src = test::data_dir() + "/flow/middlebury_urban/flow10.flo";
    const Tensor gt = io::read_flo(src);
    CHECK(gt.channels() == 2);
    CHECK(gt.width() == 640);
    CHECK(gt.height() == 480);
    // Known values: the field is finite and moves a few pixels at most.
    double max_r = 0;
    for (std::ptrdiff_t i = 0; i < gt.plane(); ++i)
      if (io::flow_known(gt.channel(0)[i], gt.channel(1)[i]))
        max_r = std::max<double>(max_r, std::hypot(gt.channel(0)[i], gt.channel(1)[i]));
    CHECK(max_r > 1.0);
    CHECK(max_r < 50.0);
    const std::string out = tmp("roft_test_urban.flo");
    io::write_flo(out, gt);
    std::ifstream a(src, std::ios::binary), b(out, std::ios::binary);
    const std::string sa((std::istreambuf_iterator<char>(a)), {}), sb((std::istreambuf_iterator<char>(b)), {});
    CHECK(sa == sb);
  }

  TEST_CASE("flo: bad files") {
    CHECK_THROWS_WITH_AS(io::read_flo("/nonexistent.flo"), doctest::Contains("/nonexistent.flo: cannot open"), Error);
    const std::string p = tmp("roft_test_bad.flo");
    write_bytes(p, "PIEH");
    CHECK_THROWS_WITH_AS(io::read_flo(p), doctest::Contains("truncated .flo header"), Error);
    write_bytes(p, std::string("abcd\x02\0\0\0\x02\0\0\0", 12));
    CHECK_THROWS_WITH_AS(io::read_flo(p), doctest::Contains("bad .flo magic"), Error);
    write_bytes(p, std::string("PIEH\xff\xff\xff\xff\x02\0\0\0", 12));
    CHECK_THROWS_WITH_AS(io::read_flo(p), doctest::Contains("implausible .flo size"), Error);
    write_bytes(p, std::string("PIEH\x02\0\0\0\x02\0\0\0", 12) + std::string(8, '\0'));
    CHECK_THROWS_WITH_AS(io::read_flo(p), doctest::Contains("truncated .flo data (8 of 32 bytes for 2x2)"), Error);
    // Found by fuzzing (tests/fuzz/regressions/flo): a header claiming 35843 x 16418 in a 20-byte file
    // is refused before 4.7 GB are allocated for it.
    write_bytes(p, std::string("PIEH\x03\x8c\0\0\x22\x40\0\0", 12) + std::string(8, '\0'));
    CHECK_THROWS_WITH_AS(io::read_flo(p), doctest::Contains("truncated .flo data (8 of 4707762992 bytes for 35843x16418)"), Error);
    write_bytes(p, std::string("PIEH\x01\0\0\0\x01\0\0\0", 12) + std::string(9, '\0'));
    CHECK_THROWS_WITH_AS(io::read_flo(p), doctest::Contains("trailing bytes"), Error);
    CHECK_THROWS_WITH_AS(io::write_flo(p, Tensor(3, 2, 2)), doctest::Contains("expected [2, H, W]"), Error);
  }

  TEST_CASE("flow colour: zero is white, unknown black, right red, left blue-cyan, down yellow-green") {
    Tensor f(2, 1, 6);
    f(0, 0, 1) = 10.0f;                   // right
    f(0, 0, 2) = -10.0f;                  // left
    f(1, 0, 3) = 10.0f;                   // down
    f(0, 0, 4) = 2e9f;                    // unknown
    f(0, 0, 5) = std::nanf("");           // unknown
    const cv::Mat c = io::flow_to_color(f);  // max radius 10
    auto rgb = [&](int x) { const cv::Vec3b p = c.at<cv::Vec3b>(0, x); return std::array<int, 3>{p[2], p[1], p[0]}; };
    CHECK(rgb(0) == std::array<int, 3>{255, 255, 255});
    CHECK(rgb(4) == std::array<int, 3>{0, 0, 0});
    CHECK(rgb(5) == std::array<int, 3>{0, 0, 0});
    CHECK(rgb(1)[0] == 255);
    CHECK(rgb(1)[1] < 40);
    CHECK(rgb(2)[0] < 40);
    CHECK(rgb(2)[2] > 200);
    CHECK(rgb(3)[2] < 40);   // down: between yellow and green, no blue
    CHECK(rgb(3)[1] > 200);
  }
}
