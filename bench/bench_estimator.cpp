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
#include <benchmark/benchmark.h>

#include <random>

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

}  // namespace

BENCHMARK_MAIN();
