// Epipolar geometry against ground-truth geometry: exact projections satisfy it, a known offset
// gives the known Sampson distance.
#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <random>

#include "roft/eval/epipolar.hpp"

using namespace roft::eval;

TEST_SUITE("eval") {
TEST_CASE("projections of a rigid scene have zero Sampson distance; offsets give theirs") {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1);
  const Eigen::Matrix3d K0 = pinhole_matrix(458.654, 457.296, 367.215, 248.375);
  const Eigen::Matrix3d K1 = pinhole_matrix(457.587, 456.134, 379.999, 255.238);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(0.1 * g(rng), Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized())
                                  .toRotationMatrix();
    const Eigen::Vector3d t(g(rng), g(rng), g(rng));
    const Eigen::Matrix3d F = fundamental(essential(R, t), K0, K1);
    for (int i = 0; i < 50; ++i) {
      const Eigen::Vector3d p0(g(rng), g(rng), 4 + std::abs(g(rng)));
      const Eigen::Vector3d p1 = R * p0 + t;
      if (p1.z() <= 0.1) continue;
      const Eigen::Vector2d u0 = (K0 * p0).hnormalized(), u1 = (K1 * p1).hnormalized();
      CHECK(sampson_distance(F, u0, u1) < 1e-9);
    }
  }
  // Rectified stereo: baseline along x, identical K: epipolar lines are rows. A vertical
  // disagreement d has Sampson distance d / sqrt(2) (each point moves d/2).
  const Eigen::Matrix3d K = pinhole_matrix(400, 400, 320, 240);
  const Eigen::Matrix3d F = fundamental(essential(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.11, 0, 0)), K, K);
  for (double d : {0.1, 1.0, 3.0})
    CHECK(sampson_distance(F, {100, 200}, {80, 200 + d}) == doctest::Approx(d / std::sqrt(2.0)).epsilon(1e-9));
  CHECK(sampson_distance(F, {100, 200}, {10, 200}) == doctest::Approx(0.0));  // along the line: invisible
  CHECK(std::isnan(sampson_distance(Eigen::Matrix3d::Zero(), {1, 2}, {3, 4})));   // no geometry: no score
}
}
