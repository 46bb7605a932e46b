// Warm start by forward interpolation, and VideoFlow (encoder reuse, downscaling, sparse output).
#include <doctest/doctest.h>

#include <algorithm>
#include <random>

#include "../test_support.hpp"
#include <opencv2/imgproc.hpp>

#include "roft/io/image.hpp"
#include "roft/raft/forward_interpolate.hpp"
#include "roft/raft/video.hpp"

using namespace roft;
using namespace roft::raft;

namespace {
const std::string kEuroc = std::string(ROFT_TEST_DATA_DIR) + "/flow/euroc_v2_pair/";
RaftSmall& model() {
  static RaftSmall m(test::weights_dir() + "/raft-small.safetensors");
  return m;
}
std::vector<Eigen::Vector2f> grid_points(int W, int H, int n) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> ux(5, W - 6), uy(5, H - 6);
  std::vector<Eigen::Vector2f> p(n);
  for (auto& q : p) q = {ux(rng), uy(rng)};
  return p;
}
/// The EuRoC pair, 150 query points and Raft::compute's flow at them (computed once).
struct EurocPair {
  Tensor a = io::read_image(kEuroc + "LK1.png", true), b = io::read_image(kEuroc + "LK2.png", true);
  std::vector<Eigen::Vector2f> pts = grid_points(a.width(), a.height(), 150), ref = std::vector<Eigen::Vector2f>(150);
  EurocPair() { sample_flow(model().compute(a, b, 12), pts, ref); }
};
const EurocPair& euroc_pair() {
  static const EurocPair p;
  return p;
}
}  // namespace

TEST_SUITE("raft_video") {
  TEST_CASE("forward interpolation equals brute-force nearest landed point") {
    Tensor f(2, 12, 17);
    std::mt19937 rng(1);
    std::normal_distribution<float> n(0.0f, 2.5f);
    for (std::size_t i = 0; i < f.size(); ++i) f.data()[i] = n(rng);
    const Tensor out = forward_interpolate(f);
    for (int y = 0; y < 12; ++y)
      for (int x = 0; x < 17; ++x) {
        double best = 1e30;
        float u = 0, v = 0;
        for (int sy = 0; sy < 12; ++sy)
          for (int sx = 0; sx < 17; ++sx) {
            const double x1 = sx + f(0, sy, sx), y1 = sy + f(1, sy, sx);
            if (!(x1 > 0 && x1 < 17 && y1 > 0 && y1 < 12)) continue;
            const double d = (x1 - x) * (x1 - x) + (y1 - y) * (y1 - y);
            if (d < best) best = d, u = f(0, sy, sx), v = f(1, sy, sx);
          }
        REQUIRE(out(0, y, x) == u);
        REQUIRE(out(1, y, x) == v);
      }
    // A flow that sends everything out of the image carries nothing: zeros.
    Tensor away(2, 4, 4);
    away.array() = 100.0f;
    CHECK(forward_interpolate(away).array().abs().maxCoeff() == 0.0f);
  }

  TEST_CASE("VideoFlow at full settings, cold: the same flow as Raft::compute at the points") {
    const auto& [a, b, pts, ref] = euroc_pair();
    std::vector<Eigen::Vector2f> got(pts.size());
    VideoFlow<RaftSmall> video(model(), {1.0f, 12, false});
    video.reset(a);
    video.track(b, pts, got);
    double e = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) e = std::max(e, double((got[i] - ref[i]).cwiseAbs().maxCoeff()));
    CHECK(e <= 1e-5);
  }

  TEST_CASE("VideoFlow downscaled by 2 stays within a pixel of the full-resolution flow") {
    const auto& [a, b, pts, ref] = euroc_pair();
    std::vector<Eigen::Vector2f> got(pts.size());
    VideoFlow<RaftSmall> video(model(), {0.5f, 12, true});
    video.reset(a);
    video.track(b, pts, got);
    std::vector<double> err;
    for (std::size_t i = 0; i < pts.size(); ++i) err.push_back((got[i] - ref[i]).norm());
    std::sort(err.begin(), err.end());
    std::printf("  VideoFlow scale 0.5 vs full: median %.3f px, 90%% %.3f px\n", err[err.size() / 2], err[err.size() * 9 / 10]);
    CHECK(err[err.size() / 2] < 1.0);
    // The second pair starts warm: going back to the first frame gives the reverse motion.
    std::vector<Eigen::Vector2f> moved(pts.size()), back(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) moved[i] = pts[i] + got[i];
    video.track(a, moved, back);
    std::vector<double> fb;
    for (std::size_t i = 0; i < pts.size(); ++i) fb.push_back((got[i] + back[i]).norm());
    std::sort(fb.begin(), fb.end());
    std::printf("  forward-backward error after a warm start: median %.3f px\n", fb[fb.size() / 2]);
    CHECK(fb[fb.size() / 2] < 1.0);
  }

  TEST_CASE("VideoFlow: bad use is an error") {
    CHECK_THROWS_WITH_AS(VideoFlow<RaftSmall>(model(), {1.5f, 12, true}), doctest::Contains("scale must be in (0, 1]"), Error);
    VideoFlow<RaftSmall> v(model(), {});
    std::vector<Eigen::Vector2f> p(1), o(1);
    CHECK_THROWS_WITH_AS(v.track(Tensor(1, 128, 128), p, o), doctest::Contains("before reset"), Error);
    v.reset(Tensor(1, 128, 128));
    CHECK_THROWS_WITH_AS(v.track(Tensor(1, 128, 136), p, o), doctest::Contains("frame is 136x128, the sequence is 128x128"), Error);
  }
}

TEST_SUITE("raft_video") {
  TEST_CASE("downscaled tracking reads the flow at pixel centres (OpenCV's resize convention)") {
    // Independent path: RAFT dense at half resolution, resized back with cv::resize (INTER_LINEAR
    // maps x_src = (x + 0.5) / 2 - 0.5) and doubled, read at integer pixels. VideoFlow::track must
    // agree; the naive mapping x / 2 (a quarter working pixel off) must not, which shows the test
    // can tell them apart on a real pair with flow edges.
    const Tensor a = io::read_image(kEuroc + "LK1.png", true), b = io::read_image(kEuroc + "LK2.png", true);
    const int W = a.width(), H = a.height(), w = W / 2, h = H / 2;
    const FlowResult half = model().compute(io::resize_area(a, h, w), io::resize_area(b, h, w), 4);
    cv::Mat fx(h, w, CV_32F, const_cast<float*>(half.flow.channel(0))), fy(h, w, CV_32F, const_cast<float*>(half.flow.channel(1)));
    cv::Mat Fx, Fy;
    cv::resize(fx, Fx, cv::Size(W, H), 0, 0, cv::INTER_LINEAR);
    cv::resize(fy, Fy, cv::Size(W, H), 0, 0, cv::INTER_LINEAR);
    std::vector<Eigen::Vector2f> pts, naive;
    for (int y = 8; y < H - 8; y += 7)
      for (int x = 8; x < W - 8; x += 7) pts.emplace_back(x, y), naive.emplace_back(x * 0.5f, y * 0.5f);
    VideoOptions o;
    o.scale = 0.5f;
    o.iters = 4;
    o.warm_start = false;
    VideoFlow<RaftSmall> video(model(), o);
    video.reset(a);
    std::vector<Eigen::Vector2f> got(pts.size()), naive_flow(pts.size());
    video.track(b, pts, got);
    sample_flow(video.last(), naive, naive_flow);
    double max_d = 0, max_naive = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const int x = static_cast<int>(pts[i].x()), y = static_cast<int>(pts[i].y());
      const Eigen::Vector2f ref(2 * Fx.at<float>(y, x), 2 * Fy.at<float>(y, x));
      max_d = std::max<double>(max_d, (got[i] - ref).norm());
      max_naive = std::max<double>(max_naive, (2 * naive_flow[i] - ref).norm());
    }
    MESSAGE("scale 0.5 vs dense half resolution + cv::resize: max " << max_d << " px (naive x/2 mapping: " << max_naive
                                                                    << " px) over " << pts.size() << " pixels");
    CHECK(max_d < 1e-3);
    CHECK(max_naive > 1e-2);
  }
}
