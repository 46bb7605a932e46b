// bench_frontend — the photometric refinement's cost beside the KLT baseline, in one run.
//
//   build/bench/bench_frontend [--benchmark_filter=...]
//
// Two consecutive real EuRoC V1_01 frames (tests/data/euroc/V1_01_mini), up to 150 GFTT corners 30 px apart
// (VINS-Mono's settings; 88 on this frame). BM_KltTrack150: OpenCV's pyramidal KLT (VINS-Mono's 21x21, 3 levels) on the pair.
// BM_RefinedFlowOverhead150: what flow::RefinedFlow adds per frame around any base flow — the next
// frame's intensity/gradient images plus the refinement of 150 points from KLT's estimates offset by
// 0.7 px, (0.5, -0.5) (a base that errs as RAFT-small at scale 0.5 does). BM_RefineImage: the image preparation
// alone. BM_AnchoredFlowOverhead150: the same for flow::AnchoredFlow with drop_untrusted (roft_vio's
// default): a track's second frame, its step refinement plus the alignment of its first patch
// (translation, or warped: AnchorParams::warp).
// BM_KdTreeRejector150 / BM_FundamentalRansac150 / BM_BothRejectors150: the rejectors on the KLT
// correspondences (normalized points at EuRoC's cam0 focal length). Single-threaded (the refinement
// has no parallel loop).
#include <benchmark/benchmark.h>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <filesystem>
#include <span>
#include <vector>

#include "roft/flow/anchored_refinement.hpp"
#include "roft/flow/klt_flow.hpp"
#include "roft/flow/photometric_refinement.hpp"
#include "roft/frontend/detector.hpp"
#include "roft/frontend/fundamental_ransac_rejector.hpp"
#include "roft/frontend/kdtree_motion_rejector.hpp"

namespace {

struct Pair {
  cv::Mat a, b;
  std::vector<Eigen::Vector2f> points, flow;
  std::vector<std::uint8_t> ok;
  Pair() {
    std::vector<std::filesystem::path> files;
    for (const auto& e : std::filesystem::directory_iterator(ROFT_DATA_DIR "/euroc/V1_01_mini/mav0/cam0/data"))
      files.push_back(e.path());
    std::sort(files.begin(), files.end());
    a = cv::imread(files.at(20).string(), cv::IMREAD_GRAYSCALE);
    b = cv::imread(files.at(21).string(), cv::IMREAD_GRAYSCALE);
    roft::frontend::GfttDetector det;
    det.detect(a, {}, 150, 30, points);
    flow.resize(points.size());
    ok.resize(points.size());
    roft::flow::KltFlow klt;
    klt.reset(a);
    klt.track(b, points, flow, ok);
  }
};

const Pair& pair() {
  static const Pair p;
  return p;
}

void BM_KltTrack150(benchmark::State& state) {
  const Pair& p = pair();
  std::vector<Eigen::Vector2f> flow(p.points.size());
  std::vector<std::uint8_t> ok(p.points.size());
  roft::flow::KltFlow klt;
  for (auto _ : state) {
    klt.reset(p.a);
    klt.track(p.b, p.points, flow, ok);
    benchmark::DoNotOptimize(flow.data());
  }
  state.counters["points"] = static_cast<double>(p.points.size());
}
BENCHMARK(BM_KltTrack150)->Unit(benchmark::kMillisecond);

void BM_RefineImage(benchmark::State& state) {
  const Pair& p = pair();
  for (auto _ : state) {
    roft::flow::RefineImage img(p.b);
    benchmark::DoNotOptimize(img.intensity.data);
  }
}
BENCHMARK(BM_RefineImage)->Unit(benchmark::kMillisecond);

/// The per-frame noise estimate of RefineParams::estimate_noise (one per new image).
void BM_EstimateNoise(benchmark::State& state) {
  const Pair& p = pair();
  double sigma = 0;
  for (auto _ : state) benchmark::DoNotOptimize(sigma = roft::flow::estimate_noise_dn(p.b));
  state.counters["noise_dn"] = sigma;
}
BENCHMARK(BM_EstimateNoise)->Unit(benchmark::kMillisecond);

/// FeatureTracker's hold test (TrackerParams::hold_contrast_dn): the noise estimate and the contrast
/// above it, once per frame.
void BM_HoldTest(benchmark::State& state) {
  const Pair& p = pair();
  double c = 0;
  for (auto _ : state) benchmark::DoNotOptimize(c = roft::flow::image_contrast_dn(p.b, roft::flow::estimate_noise_dn(p.b)));
  state.counters["contrast_dn"] = c;
}
BENCHMARK(BM_HoldTest)->Unit(benchmark::kMillisecond);

void BM_RefinedFlowOverhead150(benchmark::State& state) {
  const Pair& p = pair();
  const roft::flow::RefineImage prev(p.a);
  int refined = 0;
  for (auto _ : state) {
    const roft::flow::RefineImage next(p.b);
    refined = 0;
    for (std::size_t i = 0; i < p.points.size(); ++i) {
      const Eigen::Vector2d d0 = p.flow[i].cast<double>() + Eigen::Vector2d(0.5, -0.5);
      const auto r = roft::flow::refine_point(prev, next, p.points[i].cast<double>(), d0);
      refined += r.outcome == roft::flow::RefineOutcome::refined;
    }
    benchmark::DoNotOptimize(refined);
  }
  state.counters["points"] = static_cast<double>(p.points.size());
  state.counters["refined"] = refined;
}
BENCHMARK(BM_RefinedFlowOverhead150)->Unit(benchmark::kMillisecond);

/// A base flow that returns KLT's estimates offset by (0.5, -0.5) px for the pair's points, in order.
struct OffsetFlow {
  const Pair* p;
  void reset(const cv::Mat&) {}
  void track(const cv::Mat&, std::span<const Eigen::Vector2f> q, std::span<Eigen::Vector2f> out, std::span<std::uint8_t> ok) {
    for (std::size_t i = 0; i < q.size(); ++i) out[i] = p->flow[i] + Eigen::Vector2f(0.5f, -0.5f), ok[i] = p->ok[i];
  }
};

/// Args: (0 the absolute gates (estimate_noise off), 1 the noise-relative ones (the default);
///        the anchor's warp: 0 translation (the default), 1 similarity, 2 affine).
void BM_AnchoredFlowOverhead150(benchmark::State& state) {
  const Pair& p = pair();
  roft::flow::RefineParams rp;
  rp.drop_untrusted = true;
  rp.estimate_noise = state.range(0) == 1;
  roft::flow::AnchorParams ap;
  ap.warp = state.range(1) == 2   ? roft::flow::PatchWarp::affine
            : state.range(1) == 1 ? roft::flow::PatchWarp::similarity
                                  : roft::flow::PatchWarp::translation;
  std::vector<Eigen::Vector2f> flow(p.points.size()), q2(p.points.size());
  std::vector<std::uint8_t> ok(p.points.size());
  int anchored = 0;
  for (auto _ : state) {
    state.PauseTiming();
    roft::flow::AnchoredFlow<OffsetFlow> af(OffsetFlow{&p}, rp, ap);
    af.reset(p.a);
    af.track(p.b, p.points, flow, ok);  // the tracks start (anchored on frame a)
    for (std::size_t i = 0; i < q2.size(); ++i) q2[i] = p.points[i] + flow[i];
    state.ResumeTiming();
    af.track(p.b, q2, flow, ok);  // their second step: refined, then aligned against the anchor
    anchored = af.anchor_stats().anchored;
    benchmark::DoNotOptimize(flow.data());
  }
  state.counters["points"] = static_cast<double>(p.points.size());
  state.counters["anchored"] = anchored;
}
BENCHMARK(BM_AnchoredFlowOverhead150)
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Args({1, 2})
    ->ArgNames({"noise", "warp"})
    ->Unit(benchmark::kMillisecond);

struct Correspondences {
  std::vector<Eigen::Vector2f> prev_px, cur_px;
  std::vector<Eigen::Vector2d> prev_xy, cur_xy;
  explicit Correspondences(const Pair& p) {
    const double f = 458.654, cx = 367.215, cy = 248.375;  // EuRoC cam0 (distortion left out)
    for (std::size_t i = 0; i < p.points.size(); ++i) {
      if (!p.ok[i]) continue;
      prev_px.push_back(p.points[i]);
      cur_px.push_back(p.points[i] + p.flow[i]);
      prev_xy.push_back({(prev_px.back().x() - cx) / f, (prev_px.back().y() - cy) / f});
      cur_xy.push_back({(cur_px.back().x() - cx) / f, (cur_px.back().y() - cy) / f});
    }
  }
  roft::frontend::MotionPairs pairs() const { return {prev_px, cur_px, prev_xy, cur_xy}; }
};

template <class Rejector>
void rejector_bench(benchmark::State& state, Rejector rejector) {
  const Correspondences c(pair());
  std::vector<std::uint8_t> inlier(c.prev_px.size());
  for (auto _ : state) {
    std::fill(inlier.begin(), inlier.end(), 1);
    rejector.reject(c.pairs(), inlier);
    benchmark::DoNotOptimize(inlier.data());
  }
  state.counters["points"] = static_cast<double>(inlier.size());
  state.counters["kept"] = static_cast<double>(std::count(inlier.begin(), inlier.end(), 1));
}
void BM_KdTreeRejector150(benchmark::State& s) { rejector_bench(s, roft::frontend::KdTreeMotionRejector{}); }
void BM_FundamentalRansac150(benchmark::State& s) { rejector_bench(s, roft::frontend::FundamentalRansacRejector{}); }
void BM_BothRejectors150(benchmark::State& s) {
  rejector_bench(s, roft::frontend::Both<roft::frontend::KdTreeMotionRejector, roft::frontend::FundamentalRansacRejector>{});
}
BENCHMARK(BM_KdTreeRejector150)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FundamentalRansac150)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BothRejectors150)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
