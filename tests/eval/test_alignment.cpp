// Umeyama alignment (SE3, Sim3, scale only, first n poses) and origin alignment: a trajectory
// moved by a known transform is recovered exactly; degenerate inputs are errors.
#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <random>
#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/eval/alignment.hpp"
#include "roft/eval/ate.hpp"

using namespace roft::eval;
using roft::StampedPose;

namespace {
std::vector<StampedPose> curve(int n, unsigned seed = 5) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::vector<StampedPose> out;
  for (int i = 0; i < n; ++i) {
    const double s = 0.1 * i;
    StampedPose p;
    p.t_ns = i * 50'000'000LL;
    p.p_w_b = Eigen::Vector3d(3 * std::sin(s), 2 * std::cos(0.7 * s), 0.5 * s) + 0.05 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    p.q_w_b = Eigen::Quaterniond(Eigen::AngleAxisd(s, Eigen::Vector3d(0.2, 0.1, 1).normalized()));
    out.push_back(p);
  }
  return out;
}
Sim3 some_transform(double scale) {
  Sim3 T;
  T.R = Eigen::AngleAxisd(2.1, Eigen::Vector3d(0.3, -0.8, 0.5).normalized()).toRotationMatrix();
  T.t = Eigen::Vector3d(4, -2, 7);
  T.s = scale;
  return T;
}
std::vector<StampedPose> moved(const std::vector<StampedPose>& v, const Sim3& T) {
  std::vector<StampedPose> out;
  for (const auto& p : v) out.push_back(T.apply(p));
  return out;
}
}  // namespace

TEST_SUITE("eval_metrics") {
TEST_CASE("alignment: SE3 recovers a rigid motion, Sim3 a similarity; the ATE then vanishes") {
  const auto gt = curve(120);
  // est = T^-1 gt, i.e. gt = T est
  const Sim3 T = some_transform(1.0);
  Sim3 T_inv{T.R.transpose(), -(T.R.transpose() * T.t), 1.0};
  const auto est = moved(gt, T_inv);
  const Alignment a = align(gt, est, {.mode = AlignMode::se3});
  CHECK((a.transform.R - T.R).norm() < 1e-10);
  CHECK((a.transform.t - T.t).norm() < 1e-9);
  CHECK(a.transform.s == 1.0);
  CHECK(ate(gt, a.est).stats.max < 1e-9);
  // orientations are moved too
  CHECK(a.est[7].q_w_b.angularDistance(gt[7].q_w_b) < 1e-9);

  const Sim3 S = some_transform(0.37);
  const Sim3 S_inv{S.R.transpose(), -(S.R.transpose() * S.t) / S.s, 1.0 / S.s};
  const auto est_s = moved(gt, S_inv);
  CHECK((S.compose(S_inv).matrix() - Eigen::Matrix4d::Identity()).norm() < 1e-12);
  const Alignment b = align(gt, est_s, {.mode = AlignMode::sim3});
  CHECK(b.transform.s == doctest::Approx(0.37).epsilon(1e-12));
  CHECK(ate(gt, b.est).stats.max < 1e-9);
  // SE3 on a scaled trajectory leaves an error; Sim3 does not.
  CHECK(ate(gt, align(gt, est_s, {.mode = AlignMode::se3}).est).stats.rmse > 0.5);
}

TEST_CASE("alignment: Umeyama is the least-squares optimum (perturbing it only increases the error)") {
  const auto gt = curve(80, 9);
  std::mt19937 rng(2);
  std::normal_distribution<double> g(0, 0.1);
  auto est = moved(gt, some_transform(1.6));
  for (auto& p : est) p.p_w_b += Eigen::Vector3d(g(rng), g(rng), g(rng));
  for (AlignMode mode : {AlignMode::se3, AlignMode::sim3}) {
    const Alignment a = align(gt, est, {.mode = mode});
    const double best = ate(gt, a.est).stats.sse;
    for (int k = 0; k < 6; ++k) {
      Sim3 P = a.transform;
      Eigen::Vector3d w = Eigen::Vector3d::Zero();
      w[k % 3] = 1e-3;
      if (k < 3) P.R = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * P.R;
      else P.t += w;
      if (mode == AlignMode::sim3 && k == 5) P.s *= 1.001;
      double sse = 0;
      for (std::size_t i = 0; i < gt.size(); ++i) sse += (P * est[i].p_w_b - gt[i].p_w_b).squaredNorm();
      CHECK(sse > best);
    }
    CHECK(a.transform.R.determinant() == doctest::Approx(1.0));
  }
}

TEST_CASE("alignment: a mirrored trajectory still gets a proper rotation (det +1)") {
  auto gt = curve(50);
  auto est = gt;
  for (auto& p : est) p.p_w_b.z() = -p.p_w_b.z();
  const Alignment a = align(gt, est, {.mode = AlignMode::se3});
  CHECK(a.transform.R.determinant() == doctest::Approx(1.0).epsilon(1e-12));
}

TEST_CASE("alignment: scale only, first n poses, none") {
  const auto gt = curve(60);
  // est = 0.5 * gt about the origin: scale-only recovers 2.
  auto est = gt;
  for (auto& p : est) p.p_w_b *= 0.5;
  const Alignment s = align(gt, est, {.mode = AlignMode::scale});
  CHECK(s.transform.s == doctest::Approx(2.0).epsilon(1e-12));
  CHECK(s.transform.R.isIdentity(0));
  CHECK(s.transform.t.isZero(0));
  CHECK(ate(gt, s.est).stats.max < 1e-12);
  // The first 20 poses are an exact rigid motion of the ground truth, the rest are off by 1 m.
  const Sim3 T = some_transform(1.0);
  const Sim3 T_inv{T.R.transpose(), -(T.R.transpose() * T.t), 1.0};
  auto est2 = moved(gt, T_inv);
  for (std::size_t i = 20; i < est2.size(); ++i) est2[i].p_w_b.x() += 1.0;
  const Alignment n = align(gt, est2, {.mode = AlignMode::se3, .n_to_align = 20});
  CHECK((n.transform.R - T.R).norm() < 1e-10);
  CHECK(ate(gt, n.est).errors[5] < 1e-9);
  CHECK(ate(gt, n.est).errors[30] == doctest::Approx(1.0));
  CHECK_THROWS_AS(align(gt, est2, {.mode = AlignMode::se3, .n_to_align = 61}), roft::Error);
  const Alignment none = align(gt, est2, {.mode = AlignMode::none});
  CHECK(none.est[3].p_w_b == est2[3].p_w_b);
}

TEST_CASE("alignment: origin alignment puts the first estimated pose on the first reference pose") {
  const auto gt = curve(30);
  const auto est = moved(gt, some_transform(1.0));
  const Alignment a = align(gt, est, {.mode = AlignMode::none, .origin = true});
  CHECK((a.est[0].p_w_b - gt[0].p_w_b).norm() < 1e-12);
  CHECK(a.est[0].q_w_b.angularDistance(gt[0].q_w_b) < 1e-9);
  CHECK(ate(gt, a.est).stats.max < 1e-9);  // a rigid copy: all of it lands
  // after an SE3 fit, origin alignment still ends on the first pose (evo's order: -a, then origin)
  auto noisy = est;
  noisy[0].p_w_b += Eigen::Vector3d(0.3, 0, 0);
  const Alignment b = align(gt, noisy, {.mode = AlignMode::se3, .origin = true});
  CHECK((b.est[0].p_w_b - gt[0].p_w_b).norm() < 1e-12);
  for (std::size_t i = 0; i < noisy.size(); ++i) CHECK((b.transform * noisy[i].p_w_b - b.est[i].p_w_b).norm() < 1e-9);
}

TEST_CASE("alignment: too few or collinear poses are errors that say so") {
  const auto gt = curve(10);
  auto line = gt;
  for (std::size_t i = 0; i < line.size(); ++i) line[i].p_w_b = Eigen::Vector3d(static_cast<double>(i), 2.0 * static_cast<double>(i), 0);
  try {
    align(gt, line, {.mode = AlignMode::se3});
    FAIL("expected an error");
  } catch (const roft::Error& e) {
    CHECK(std::string(e.what()).find("degenerate") != std::string::npos);
  }
  const std::vector<StampedPose> two(gt.begin(), gt.begin() + 2);
  try {
    align(two, two, {.mode = AlignMode::sim3});
    FAIL("expected an error");
  } catch (const roft::Error& e) {
    CHECK(std::string(e.what()).find("2 matched poses, expected at least 3") != std::string::npos);
  }
  CHECK_NOTHROW(align(two, two, {.mode = AlignMode::none}));
  CHECK_THROWS_AS(align(gt, two), roft::Error);
}
}
