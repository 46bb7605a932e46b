// bench_frontend — the photometric refinement's cost beside the KLT baseline, in one run.
//
//   build/bench/bench_frontend [--benchmark_filter=...]
//
// Two consecutive real EuRoC V1_01 frames (tests/data/euroc/V1_01_mini), up to 150 GFTT corners 30 px apart
// (VINS-Mono's settings; 88 on this frame). BM_KltTrack150: OpenCV's pyramidal KLT (VINS-Mono's 21x21, 3 levels) on the pair.
// BM_RefinedFlowOverhead150: what flow::RefinedFlow adds per frame around any base flow — the next
// frame's intensity/gradient images plus the refinement of 150 points from KLT's estimates offset by
// 0.7 px, (0.5, -0.5) (a base that errs as RAFT-small at scale 0.5 does). BM_RefineImage: the image preparation
// alone. Single-threaded (the refinement has no parallel loop).
#include <benchmark/benchmark.h>

#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <vector>

#include "roft/flow/klt_flow.hpp"
#include "roft/flow/photometric_refinement.hpp"
#include "roft/frontend/detector.hpp"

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

}  // namespace

BENCHMARK_MAIN();
