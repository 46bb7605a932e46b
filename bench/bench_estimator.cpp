// Google Benchmark: the estimator's building blocks (one thread; Ceres evaluates factors serially
// per residual block).
//
//   build/bench/bench_estimator [--benchmark_filter=...]
//
// ImuPreintegration/push_back: one 200 Hz sample (midpoint step, 15x15 Jacobian and covariance).
// ImuFactor/Evaluate: residual and the four Jacobians (what Ceres asks for each iteration).
// ProjectionTdFactor/Evaluate: residual and the five Jacobians.
// A VINS-Mono window (10 frames, 150 features seen in 6 frames each) evaluates per Gauss-Newton
// iteration about 10 IMU factors and 750 projection factors: 10 x ImuFactor + 750 x ProjectionTd
// is the factor part of one iteration (the linear solve comes on top).
// SlidingWindow/AddFrame: the full per-frame update of SlidingWindow<10> once initialized (IMU
// preintegration, feature bookkeeping, triangulation, the Ceres solve, marginalization, sliding) on a
// synthetic sequence (tests/estimator/window_sim.hpp: the analytic trajectory over 3000 points, at most
// 150 features per frame at >= 30 px, 1 px noise, EuRoC IMU noise); the argument is keyframe_parallax
// (0: every frame a keyframe, the oldest frame marginalized each time; 10: VINS-Mono's setting; on this
// fast synthetic motion nearly every frame passes 10 px as well), the second Eigen's thread count (1: one
// thread, as Ceres here; 0: Eigen's default, OpenMP over all cores, since the build uses -fopenmp: its
// dense products in the marginalization then spin-wait on a busy machine; measured on 2 loaded cores
// marginalization 45 ms with OpenMP vs 9.4 ms with one thread).
// Counters: solve_ms and marginalization_ms (SolveStats, means over the solves), features (inverse
// depths in the solve), iterations (Ceres), residual_blocks. Iterations, not wall time, bound the
// solve (max_num_iterations 8, VINS-Mono's; max_solver_time 10 s): the unconstrained cost, compared
// with VINS-Mono's 40 ms budget.
#include "roft/estimator/sliding_window.hpp"

#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>
#include <optional>
#include <random>
#include <stdexcept>

#include "../tests/estimator/window_sim.hpp"
#include "roft/estimator/imu_factor.hpp"
#include "roft/estimator/imu_preintegration.hpp"
#include "roft/estimator/projection_factor.hpp"

using namespace roft;
using namespace roft::estimator;

namespace {

ImuPreintegration make_preintegration(int samples) {
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0, 1);
  ImuPreintegration p(Eigen::Vector3d(0.1, 0.2, 9.8), Eigen::Vector3d(0.01, -0.02, 0.03), Eigen::Vector3d::Zero(),
                      Eigen::Vector3d::Zero(), ImuNoise::euroc_vins_mono());
  for (int k = 0; k < samples; ++k)
    p.push_back(0.005, Eigen::Vector3d(0.1 + 0.1 * n(rng), 0.2, 9.8), Eigen::Vector3d(0.01, -0.02, 0.03 + 0.01 * n(rng)));
  return p;
}

void BM_ImuPreintegrationPushBack(benchmark::State& state) {
  // One frame interval at 20 Hz: a fresh preintegration and 10 samples at 200 Hz; time per sample
  // = time per iteration / 10 (items_per_second counts samples).
  const Eigen::Vector3d acc(0.1, 0.2, 9.8), gyr(0.01, -0.02, 0.03);
  for (auto _ : state) {
    ImuPreintegration p(acc, gyr, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise::euroc_vins_mono());
    for (int k = 0; k < 10; ++k) p.push_back(0.005, acc, gyr);
    benchmark::DoNotOptimize(p.covariance().data());
  }
  state.SetItemsProcessed(10 * state.iterations());
}
BENCHMARK(BM_ImuPreintegrationPushBack);

void BM_ImuFactorEvaluate(benchmark::State& state) {
  const ImuPreintegration pre = make_preintegration(20);
  const ImuFactor f(pre);
  double pose_i[7] = {0, 0, 0, 0, 0, 0, 1}, sb_i[9] = {0.1, 0, 0, 0, 0, 0, 0, 0, 0};
  double pose_j[7] = {0.01, 0, 0, 0, 0, 0.01, 1}, sb_j[9] = {0.1, 0, 0, 0, 0, 0, 0, 0, 0};
  Eigen::Map<Eigen::Quaterniond>(pose_j + 3).normalize();
  const double* params[4] = {pose_i, sb_i, pose_j, sb_j};
  double r[15], j0[15 * 7], j1[15 * 9], j2[15 * 7], j3[15 * 9];
  double* jac[4] = {j0, j1, j2, j3};
  for (auto _ : state) {
    f.Evaluate(params, r, jac);
    benchmark::DoNotOptimize(j3[0]);
  }
}
BENCHMARK(BM_ImuFactorEvaluate);

void BM_ProjectionTdFactorEvaluate(benchmark::State& state) {
  const ProjectionTdFactor f(Eigen::Vector3d(0.1, -0.05, 1), Eigen::Vector3d(0.12, -0.04, 1), Eigen::Vector2d(0.01, 0),
                             Eigen::Vector2d(0.01, 0.002), 0.0, 0.0);
  double pose_i[7] = {0, 0, 0, 0, 0, 0, 1}, pose_j[7] = {0.05, 0, 0, 0, 0.01, 0, 1};
  Eigen::Map<Eigen::Quaterniond>(pose_j + 3).normalize();
  double ex[7] = {0, 0, 0, 0, 0, 0, 1}, inv_depth = 0.2, td = 0.0;
  const double* params[5] = {pose_i, pose_j, ex, &inv_depth, &td};
  double r[2], j0[14], j1[14], j2[14], j3[2], j4[2];
  double* jac[5] = {j0, j1, j2, j3, j4};
  for (auto _ : state) {
    f.Evaluate(params, r, jac);
    benchmark::DoNotOptimize(j4[0]);
  }
}
BENCHMARK(BM_ProjectionTdFactorEvaluate);

namespace win = roft::test::window;

const win::Sim& window_bench_sim() {
  static const win::Sim sim = [] {
    win::SimOptions o;
    o.duration = 20.0;
    o.pixel_noise = 1.0;
    o.imu_noise = true;
    o.seed = 5;
    o.max_features = 150;
    o.min_distance_px = 30;
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1, 1);
    std::vector<Eigen::Vector3d> pts;  // window_sim's slab above the trajectory, 10x denser
    for (int i = 0; i < 3000; ++i) pts.emplace_back(4.0 * u(rng), 4.0 * u(rng), 3.75 + 1.25 * u(rng));
    const roft::test::imu::Trajectory traj;
    const Eigen::Vector3d g_w(0, 0, -9.81007);
    return win::make_sim(o, win::analytic_motion(traj), std::move(pts),
                         [traj, g_w](double t) { return traj.imu(t, g_w); });
  }();
  return sim;
}

/// A SlidingWindow<10> fed frame by frame from window_bench_sim().
struct WindowRunner {
  const win::Sim& sim = window_bench_sim();
  EstimatorParams params;
  std::unique_ptr<SlidingWindow<10>> est;
  std::size_t frame = 0, next_imu = 0;

  WindowRunner(double keyframe_parallax, int eigen_threads) {
    params.eigen_threads = eigen_threads;  // EstimatorParams' default 1; 0: Eigen's OpenMP default
    params.T_b_c = sim.T_b_c;
    params.noise = ImuNoise::euroc_vins_mono();
    params.g_norm = 9.81007;
    params.max_solver_time = 10.0;
    params.keyframe_parallax = keyframe_parallax;
    restart();
  }
  /// From the first frame again, up to the first state (the initialization).
  void restart() {
    est = std::make_unique<SlidingWindow<10>>(params);
    frame = next_imu = 0;
    while (!est->initialized() && frame < sim.frames.size()) step();
    if (!est->initialized()) throw std::runtime_error("bench: the window did not initialize");
  }
  std::optional<State> step() {
    const auto& fr = sim.frames[frame++];
    while (next_imu < sim.imu.size() && (next_imu == 0 || sim.imu[next_imu - 1].t_ns < fr.timestamp_ns))
      est->add_imu(sim.imu[next_imu++]);
    return est->add_frame(fr);
  }
};

void BM_SlidingWindowAddFrame(benchmark::State& state) {
  WindowRunner r(static_cast<double>(state.range(0)), static_cast<int>(state.range(1)));
  double solve = 0, marg = 0, features = 0, iterations = 0, blocks = 0, marg_old = 0;
  int n = 0;
  for (auto _ : state) {
    if (r.frame >= r.sim.frames.size()) r.restart();  // not timed (manual time)
    const auto t0 = std::chrono::steady_clock::now();
    const std::optional<State> st = r.step();
    const auto t1 = std::chrono::steady_clock::now();
    state.SetIterationTime(std::chrono::duration<double>(t1 - t0).count());
    if (st) {
      const SolveStats& s = r.est->last_solve();
      solve += s.solve_ms;
      marg += s.marginalization_ms;
      features += s.features;
      iterations += s.iterations;
      blocks += s.residual_blocks;
      marg_old += s.prior_dim > 0;
      ++n;
    }
  }
  if (n > 0) {
    state.counters["solve_ms"] = solve / n;
    state.counters["marginalization_ms"] = marg / n;
    state.counters["features"] = features / n;
    state.counters["iterations"] = iterations / n;
    state.counters["residual_blocks"] = blocks / n;
    state.counters["prior_formed"] = marg_old / n;  // fraction of solves that marginalized (formed a prior)
  }
  state.counters["states"] = n;
}
BENCHMARK(BM_SlidingWindowAddFrame)
    ->ArgNames({"parallax", "eigen_threads"})
    ->Args({0, 1})
    ->Args({10, 1})
    ->Args({0, 0})
    ->Args({10, 0})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
