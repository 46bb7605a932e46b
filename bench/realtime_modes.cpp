// realtime_modes — what each real-time setting of VideoFlow costs in accuracy and gains in time.
//
//   build/bench/realtime_modes        (threads: OMP_NUM_THREADS; the numbers in docs/performance.md
//                                      are from OMP_NUM_THREADS=2)
//
// For each setting (scale, iterations, warm start): end-point error on Middlebury Urban (one cold
// pair, every pixel through the sparse evaluator), the median forward-backward error on the real
// EuRoC pair at 150 grid points (flow a->b at p, then b->a at p + flow: |fwd + bwd|), and the time
// of one VideoFlow::track step (one new 752x480 frame encoded, flow to it, 150 points out),
// median over a 20-frame sequence alternating the two EuRoC images after 3 warm-up frames.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "roft/io/flo.hpp"
#include "roft/io/flow_color.hpp"
#include "roft/io/image.hpp"
#include "roft/raft.hpp"

using namespace roft;
using namespace roft::raft;

namespace {
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
}  // namespace

int main() {
  RaftSmall model(ROFT_WEIGHTS_DIR "/raft-small.safetensors");
  const std::string urban = ROFT_DATA_DIR "/flow/middlebury_urban/", euroc = ROFT_DATA_DIR "/flow/euroc_v2_pair/";
  const Tensor u1 = io::read_image(urban + "frame10.png"), u2 = io::read_image(urban + "frame11.png");
  const Tensor gt = io::read_flo(urban + "flow10.flo");
  const Tensor e1 = io::read_image(euroc + "LK1.png", true), e2 = io::read_image(euroc + "LK2.png", true);
  std::vector<Eigen::Vector2f> all;
  for (int y = 0; y < u1.height(); ++y)
    for (int x = 0; x < u1.width(); ++x) all.emplace_back(x, y);
  std::vector<Eigen::Vector2f> pts;
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 15; ++x) pts.emplace_back(25.0f + x * 50.0f, 24.0f + y * 48.0f);

  struct Setting {
    float scale;
    int iters;
    bool warm;
  };
  const Setting settings[] = {{1.0f, 12, false}, {1.0f, 12, true}, {1.0f, 6, true}, {0.5f, 12, true},
                              {0.5f, 6, true},   {0.5f, 4, true},  {0.5f, 3, true}, {0.5f, 2, true}};
  std::printf("RAFT-small via VideoFlow, %d threads\n\n", omp_get_max_threads());
  std::printf("| scale | iterations | warm start | Urban EPE (px) | EuRoC fwd-bwd median (px) | track step (ms) |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (const Setting& s : settings) {
    const VideoOptions o{s.scale, s.iters, s.warm};
    // Urban: one cold pair, all pixels.
    VideoFlow<RaftSmall> vu(model, o);
    vu.reset(u1);
    std::vector<Eigen::Vector2f> f(all.size());
    vu.track(u2, all, f);
    double epe = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < all.size(); ++i) {
      const int x = static_cast<int>(all[i].x()), y = static_cast<int>(all[i].y());
      if (!io::flow_known(gt(0, y, x), gt(1, y, x))) continue;
      epe += (f[i] - Eigen::Vector2f(gt(0, y, x), gt(1, y, x))).norm();
      ++n;
    }
    epe /= static_cast<double>(n);
    // EuRoC: forward then backward (the backward pair is warm-started when warm start is on).
    VideoFlow<RaftSmall> ve(model, o);
    ve.reset(e1);
    std::vector<Eigen::Vector2f> fwd(pts.size()), bwd(pts.size()), moved(pts.size());
    ve.track(e2, pts, fwd);
    for (std::size_t i = 0; i < pts.size(); ++i) moved[i] = pts[i] + fwd[i];
    ve.track(e1, moved, bwd);
    std::vector<double> fb;
    for (std::size_t i = 0; i < pts.size(); ++i) fb.push_back((fwd[i] + bwd[i]).norm());
    // Time per track step on an alternating sequence.
    VideoFlow<RaftSmall> vt(model, o);
    vt.reset(e1);
    std::vector<double> ms;
    for (int k = 0; k < 23; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      vt.track(k % 2 ? e1 : e2, pts, fwd);
      const double dt = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (k >= 3) ms.push_back(dt);
    }
    std::printf("| %.2f | %d | %s | %.3f | %.3f | %.1f |\n", s.scale, s.iters, s.warm ? "yes" : "no", epe, median(fb),
                median(ms));
    std::fflush(stdout);
  }
}
