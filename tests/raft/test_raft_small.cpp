// RAFT-small, pretrained (weights/raft-small.safetensors), against torchvision's RAFT with the
// same weights (references committed in tests/data/raft, made by weights_tools/make_reference.py).
#include <doctest/doctest.h>

#include <cmath>

#include "raft_battery.hpp"
#include "roft/io/flo.hpp"
#include "roft/io/image.hpp"

using namespace roft;

namespace {
raft::RaftSmall& model() {
  static raft::RaftSmall m(test::weights_dir() + "/raft-small.safetensors");
  return m;
}
io::SafetensorsFile ref(const std::string& name) { return io::SafetensorsFile::read(test::data_dir() + "/raft/" + name); }

/// Mean end-point error over pixels with known ground truth.
double epe(const Tensor& flow, const Tensor& gt) {
  double sum = 0;
  std::size_t n = 0;
  for (std::ptrdiff_t i = 0; i < gt.plane(); ++i) {
    const float gu = gt.channel(0)[i], gv = gt.channel(1)[i];
    if (std::abs(gu) > 1e9f || std::abs(gv) > 1e9f) continue;
    sum += std::hypot(double(flow.channel(0)[i]) - gu, double(flow.channel(1)[i]) - gv);
    ++n;
  }
  return sum / static_cast<double>(n);
}
}  // namespace

TEST_SUITE("raft_small") {
  TEST_CASE("stages match PyTorch to 1e-4 relative") { test::check_stages(model(), ref("small_stages.safetensors")); }

  TEST_CASE("Middlebury Urban end to end: flow and end-point error match PyTorch") {
    const std::string dir = test::data_dir() + "/flow/middlebury_urban/";
    const auto r = ref("small_urban.safetensors");
    const Tensor flow = test::check_end_to_end(model(), io::read_image(dir + "frame10.png"),
                                               io::read_image(dir + "frame11.png"), r, "Urban 640x480");
    const double ours = epe(flow, io::read_flo(dir + "flow10.flo"));
    const double torch = std::stod(r.metadata().at("epe"));
    std::printf("  EPE on Urban: roft %.5f px, PyTorch %.5f px\n", ours, torch);
    CHECK(std::abs(ours - torch) <= 1e-3);
    CHECK(torch == doctest::Approx(0.734).epsilon(0.001));  // the checkpoint's known quality
  }

  TEST_CASE("real EuRoC pair (grayscale) end to end") {
    const std::string dir = test::data_dir() + "/flow/euroc_v2_pair/";
    const Tensor a = io::read_image(dir + "LK1.png", true), b = io::read_image(dir + "LK2.png", true);
    CHECK(a.channels() == 1);
    test::check_end_to_end(model(), a, b, ref("small_euroc.safetensors"), "EuRoC V2 752x480");
  }

  TEST_CASE("odd size (padding) and warm start") { test::check_pad_and_warm_start(model(), ref("small_warm.safetensors")); }
}
