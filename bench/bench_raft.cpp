// Google Benchmark: the CPU RAFT end to end and per stage, on the real EuRoC pair (752x480).
//
//   build/bench/bench_raft [--benchmark_filter=...]      (threads: OMP_NUM_THREADS, default all)
//
// Counters: GFLOP/s is reported for the GEMM-bound stages from their exact multiply-add count
// (2 FLOP per MAC); compare with the machine's FMA ceiling (about 395 GFLOP/s on 2 AVX-512 cores).
#include <benchmark/benchmark.h>
#include <omp.h>

#include <memory>
#include <random>
#include <string>

#include "roft/io/image.hpp"
#include "roft/raft.hpp"

using namespace roft;

namespace {
struct Pair {
  Tensor a, b;
};
const Pair& euroc() {
  static const Pair p{io::read_image(ROFT_DATA_DIR "/flow/euroc_v2_pair/LK1.png", true),
                      io::read_image(ROFT_DATA_DIR "/flow/euroc_v2_pair/LK2.png", true)};
  return p;
}
raft::RaftSmall& small() {
  static raft::RaftSmall m(ROFT_WEIGHTS_DIR "/raft-small.safetensors");
  return m;
}

/// The timed loop of the end-to-end benchmarks: `model` on the EuRoC pair, `iters` iterations.
template <class Model>
void time_end_to_end(benchmark::State& state, Model& model, int iters) {
  const Pair& p = euroc();
  model.compute(p.a, p.b, iters);  // size the buffers once
  for (auto _ : state) {
    auto r = model.compute(p.a, p.b, iters);
    benchmark::DoNotOptimize(r.flow.data());
  }
  state.counters["threads"] = omp_get_max_threads();
  state.SetLabel("480x752, " + std::to_string(iters) + " iterations");
}

void RaftSmallEuRoC(benchmark::State& state) { time_end_to_end(state, small(), static_cast<int>(state.range(0))); }
BENCHMARK(RaftSmallEuRoC)->Arg(12)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);

// RAFT-large with random weights (no pretrained RAFT-large here; timing does not depend on values),
// written once by weights_tools/make_reference.py large into build/tests/generated.
void RaftLargeEuRoC(benchmark::State& state) {
  static std::unique_ptr<raft::RaftLarge> model;
  if (!model) {
    try {
      model = std::make_unique<raft::RaftLarge>(ROFT_GENERATED_DIR "/raft_large_random_torchvision.safetensors");
    } catch (const Error& e) {
      state.SkipWithError((std::string(e.what()) + " (run ctest first: weights_tools.make_large_reference writes it)").c_str());
      return;
    }
  }
  time_end_to_end(state, *model, 12);
}
BENCHMARK(RaftLargeEuRoC)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);

void RaftSmallFeatureEncoder(benchmark::State& state) {
  auto& m = small();
  Tensor img, f;
  raft::RaftSmall::normalize(euroc().a, img);
  for (auto _ : state) m.encode_features(img, f);
}
BENCHMARK(RaftSmallFeatureEncoder)->Unit(benchmark::kMillisecond)->UseRealTime();

// Correlation strategies: build + one lookup (an iteration's worth) on random D=128 features at the
// 1/8 resolution of 480x752 (60x94) and 240x376 (30x47); radius from the first argument.
/// Two random D=128 feature maps of h x w, and a normal generator for further use.
struct RandomFeatures {
  std::mt19937 rng{3};
  std::normal_distribution<float> n{0.0f, 1.0f};
  Tensor f1, f2;
  RandomFeatures(int h, int w) : f1(128, h, w), f2(128, h, w) {
    for (std::size_t i = 0; i < f1.size(); ++i) f1.data()[i] = n(rng), f2.data()[i] = n(rng);
  }
};
template <class Corr>
void CorrBuild(benchmark::State& state) {
  const int r = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1)), w = static_cast<int>(state.range(2));
  RandomFeatures f(h, w);
  const Tensor &f1 = f.f1, &f2 = f.f2;
  Corr corr(4, r);
  for (auto _ : state) corr.build(f1, f2);
  state.counters["MB"] = static_cast<double>(corr.bytes()) / 1e6;
}
template <class Corr>
void CorrLookup(benchmark::State& state) {
  const int r = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1)), w = static_cast<int>(state.range(2));
  const int levels = static_cast<int>(state.range(3));
  RandomFeatures f(h, w);
  Tensor coords, out;
  Corr corr(levels, r);
  corr.build(f.f1, f.f2);
  raft::RaftSmall::coords_grid(h, w, coords);
  for (std::size_t i = 0; i < coords.size(); ++i) coords.data()[i] += 2.0f * f.n(f.rng);
  for (auto _ : state) corr.lookup(coords, out);
  state.counters["lookups/s"] = benchmark::Counter(static_cast<double>(h) * w, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["MB"] = static_cast<double>(corr.bytes()) / 1e6;
}
#define ROFT_CORR_ARGS ->Args({3, 60, 94, 4})->Args({4, 60, 94, 4})->Args({3, 30, 47, 4})->Args({4, 30, 47, 4})->UseRealTime()
BENCHMARK(CorrBuild<raft::AllPairsCorr>) ROFT_CORR_ARGS->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(CorrBuild<raft::OnDemandCorr>) ROFT_CORR_ARGS->Unit(benchmark::kMillisecond);
BENCHMARK(CorrLookup<raft::AllPairsCorr>) ROFT_CORR_ARGS->Unit(benchmark::kMillisecond);
BENCHMARK(CorrLookup<raft::OnDemandCorr>) ROFT_CORR_ARGS->Unit(benchmark::kMillisecond);
// Per pyramid level: lookups with 1, 2, 3 and 4 levels (each level's cost is the difference).
#define ROFT_LEVEL_ARGS(r, h, w) ->Args({r, h, w, 1})->Args({r, h, w, 2})->Args({r, h, w, 3})->Args({r, h, w, 4})
BENCHMARK(CorrLookup<raft::AllPairsCorr>)
    ->Name("CorrLookupLevels<AllPairs>") ROFT_LEVEL_ARGS(3, 60, 94) ROFT_LEVEL_ARGS(4, 60, 94) ROFT_LEVEL_ARGS(3, 30, 47)
        ROFT_LEVEL_ARGS(4, 30, 47)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(CorrLookup<raft::OnDemandCorr>)
    ->Name("CorrLookupLevels<OnDemand>") ROFT_LEVEL_ARGS(3, 60, 94) ROFT_LEVEL_ARGS(4, 60, 94) ROFT_LEVEL_ARGS(3, 30, 47)
        ROFT_LEVEL_ARGS(4, 30, 47)->Unit(benchmark::kMicrosecond)->UseRealTime();

void RaftSmallOnDemandEuRoC(benchmark::State& state) {
  static raft::RaftSmallOnDemand m(ROFT_WEIGHTS_DIR "/raft-small.safetensors");
  time_end_to_end(state, m, 12);
}
BENCHMARK(RaftSmallOnDemandEuRoC)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);

void RaftSmallUpdateStep(benchmark::State& state) {
  auto& m = small();
  Tensor net(96, 60, 94), inp(64, 60, 94), corr(196, 60, 94), flow(2, 60, 94), delta;
  for (auto _ : state) m.update_block().step(net, inp, corr, flow, delta, nullptr);
  // MACs per pixel: convc1 196*96, convf1 2*64*49, convf2 64*32*9, conv 128*80*9, GRU 3*242*96*9,
  // flow head 96*128*9 + 128*2*9.
  const double macs = 196.0 * 96 + 2.0 * 64 * 49 + 64.0 * 32 * 9 + 128.0 * 80 * 9 + 3.0 * 242 * 96 * 9 +
                      96.0 * 128 * 9 + 128.0 * 2 * 9;
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * macs * 60 * 94 * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(RaftSmallUpdateStep)->Unit(benchmark::kMillisecond)->UseRealTime();
// Dense upsampling + bilinear sampling of 150 points vs the sparse query of the same points,
// for both upsamplers (bilinear: RAFT-small; convex: RAFT-large, with a random mask).
raft::FlowResult low_res_result(bool convex) {
  raft::FlowResult r;
  r.height = 480;
  r.width = 752;
  r.flow_low = Tensor(2, 60, 94);
  std::mt19937 rng(1);
  std::normal_distribution<float> n(0.0f, 1.0f);
  for (std::size_t i = 0; i < r.flow_low.size(); ++i) r.flow_low.data()[i] = 2.0f * n(rng);
  if (convex) {
    r.up_mask = Tensor(576, 60, 94);
    for (std::size_t i = 0; i < r.up_mask.size(); ++i) r.up_mask.data()[i] = n(rng);
  }
  return r;
}
std::vector<Eigen::Vector2f> query_points(int count) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> ux(0, 751), uy(0, 479);
  std::vector<Eigen::Vector2f> p(count);
  for (auto& q : p) q = {ux(rng), uy(rng)};
  return p;
}
void DenseUpsampleThenSample(benchmark::State& state) {
  const bool convex = state.range(0) != 0;
  const raft::FlowResult r = low_res_result(convex);
  const auto pts = query_points(150);
  std::vector<Eigen::Vector2f> out(pts.size());
  Tensor dense;
  for (auto _ : state) {
    if (convex)
      raft::upsample_convex8(r.flow_low, r.up_mask, dense);
    else
      raft::upsample_bilinear8(r.flow_low, dense);
    raft::bilinear_sample(dense, pts, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetLabel(convex ? "convex (large)" : "bilinear (small)");
}
BENCHMARK(DenseUpsampleThenSample)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->UseRealTime();
void SparseQuery150(benchmark::State& state) {
  const bool convex = state.range(0) != 0;
  const raft::FlowResult r = low_res_result(convex);
  const auto pts = query_points(150);
  std::vector<Eigen::Vector2f> out(pts.size());
  for (auto _ : state) {
    raft::sample_flow(r, pts, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetLabel(convex ? "convex (large)" : "bilinear (small)");
}
BENCHMARK(SparseQuery150)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->UseRealTime();
// Every convolution shape of RAFT-small's and RAFT-large's update blocks (at 480x752's 1/8
// resolution, 60x94) and encoders (for a 480x752 image), random weights.
// Args: in, out, kh, kw, stride, input height, input width. GFLOP/s is 2 * MACs / time.
void ConvShape(benchmark::State& state) {
  const int in = static_cast<int>(state.range(0)), out = static_cast<int>(state.range(1));
  const int kh = static_cast<int>(state.range(2)), kw = static_cast<int>(state.range(3));
  const int stride = static_cast<int>(state.range(4)), h = static_cast<int>(state.range(5)), w = static_cast<int>(state.range(6));
  raft::Conv2d conv(raft::ConvSpec::same(in, out, kh, kw, stride));
  std::mt19937 rng(4);
  std::normal_distribution<float> n(0.0f, 0.1f);
  for (Eigen::Index i = 0; i < conv.weight().size(); ++i) conv.weight().data()[i] = n(rng);
  Tensor x(in, h, w), y;
  for (std::size_t i = 0; i < x.size(); ++i) x.data()[i] = n(rng);
  raft::Scratch scratch;
  conv.forward(x, y, scratch);
  for (auto _ : state) conv.forward(x, y, scratch);
  const double macs = static_cast<double>(out) * in * kh * kw * y.plane();
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * macs * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["ceiling%"] = benchmark::Counter(2.0 * macs * 1e-9 / 395.0 * 100.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(ConvShape)
    ->ArgNames({"in", "out", "kh", "kw", "s", "h", "w"})
    // RAFT-small update block
    ->Args({196, 96, 1, 1, 1, 60, 94})->Args({2, 64, 7, 7, 1, 60, 94})->Args({64, 32, 3, 3, 1, 60, 94})
    ->Args({128, 80, 3, 3, 1, 60, 94})->Args({242, 192, 3, 3, 1, 60, 94})->Args({242, 96, 3, 3, 1, 60, 94})
    ->Args({96, 128, 3, 3, 1, 60, 94})->Args({128, 2, 3, 3, 1, 60, 94})
    // RAFT-large update block
    ->Args({324, 256, 1, 1, 1, 60, 94})->Args({256, 192, 3, 3, 1, 60, 94})->Args({2, 128, 7, 7, 1, 60, 94})
    ->Args({128, 64, 3, 3, 1, 60, 94})->Args({256, 126, 3, 3, 1, 60, 94})->Args({384, 256, 1, 5, 1, 60, 94})
    ->Args({384, 128, 1, 5, 1, 60, 94})->Args({384, 256, 5, 1, 1, 60, 94})->Args({128, 256, 3, 3, 1, 60, 94})
    ->Args({256, 2, 3, 3, 1, 60, 94})->Args({256, 576, 1, 1, 1, 60, 94})
    // encoder stems (7x7 / 2 on the 480x752 image)
    ->Args({3, 32, 7, 7, 2, 480, 752})->Args({3, 64, 7, 7, 2, 480, 752})
    // SmallEncoder (bottleneck blocks): layer1 at 240x376, layer2 to 120x188, layer3 to 60x94, head
    ->Args({32, 8, 1, 1, 1, 240, 376})->Args({8, 8, 3, 3, 1, 240, 376})->Args({8, 32, 1, 1, 1, 240, 376})
    ->Args({32, 16, 1, 1, 1, 240, 376})->Args({16, 16, 3, 3, 2, 240, 376})->Args({16, 64, 1, 1, 1, 120, 188})
    ->Args({32, 64, 1, 1, 2, 240, 376})->Args({64, 16, 1, 1, 1, 120, 188})->Args({16, 16, 3, 3, 1, 120, 188})
    ->Args({64, 24, 1, 1, 1, 120, 188})->Args({24, 24, 3, 3, 2, 120, 188})->Args({24, 96, 1, 1, 1, 60, 94})
    ->Args({64, 96, 1, 1, 2, 120, 188})->Args({96, 24, 1, 1, 1, 60, 94})->Args({24, 24, 3, 3, 1, 60, 94})
    ->Args({96, 128, 1, 1, 1, 60, 94})->Args({96, 160, 1, 1, 1, 60, 94})
    // BasicEncoder (residual blocks)
    ->Args({64, 64, 3, 3, 1, 240, 376})->Args({64, 96, 3, 3, 2, 240, 376})->Args({96, 96, 3, 3, 1, 120, 188})
    ->Args({64, 96, 1, 1, 2, 240, 376})->Args({96, 128, 3, 3, 2, 120, 188})->Args({128, 128, 3, 3, 1, 60, 94})
    ->Args({96, 128, 1, 1, 2, 120, 188})->Args({128, 256, 1, 1, 1, 60, 94})
    ->Unit(benchmark::kMillisecond)->UseRealTime();
}  // namespace

BENCHMARK_MAIN();
