// ProjectionTdFactor / ProjectionFactor: zero residual on exact synthetic geometry (random body poses,
// EuRoC cam0's T_BS, random points), analytic Jacobians against central differences in the tangent space
// (through the pose manifold's plus) and against ceres::AutoDiffCostFunction of ProjectionTdResidual, the
// td Jacobian, the ambient-Jacobian contract J_ambient · PlusJacobian = J_tangent, and a Ceres solve with
// the library's PoseManifold.
#include <doctest/doctest.h>

#include <ceres/autodiff_cost_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "../numerical_jacobian.hpp"
#include "roft/estimator/pose_manifold.hpp"
#include "roft/estimator/projection_factor.hpp"

using namespace roft;
using estimator::ProjectionFactor;
using estimator::ProjectionTdFactor;
using estimator::ProjectionTdResidual;

namespace {

using Vec7 = Eigen::Matrix<double, 7, 1>;

// The pose manifold of the estimator, written here independently of the library: p <- p + δp,
// q <- q ⊗ Exp(δθ), and its PlusJacobian at δ = 0.
Vec7 pose_plus(const Vec7& x, const Eigen::Matrix<double, 6, 1>& d) {
  Vec7 y;
  y.head<3>() = x.head<3>() + d.head<3>();
  const double a = d.tail<3>().norm();
  Eigen::Quaterniond dq = Eigen::Quaterniond::Identity();
  if (a > 0) dq = Eigen::Quaterniond(Eigen::AngleAxisd(a, d.tail<3>() / a));
  const Eigen::Quaterniond q = Eigen::Quaterniond(x[6], x[3], x[4], x[5]) * dq;
  y.tail<4>() = q.coeffs();
  return y;
}

Eigen::Matrix<double, 7, 6> pose_plus_jacobian(const Vec7& x) {
  // d/dδθ of q ⊗ (δθ/2, 1) at 0, xyzw: ½ [w I + [v]×; -vᵀ]
  const Eigen::Vector3d v = x.segment<3>(3);
  const double w = x[6];
  Eigen::Matrix3d V;
  V << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  Eigen::Matrix<double, 7, 6> P = Eigen::Matrix<double, 7, 6>::Zero();
  P.topLeftCorner<3, 3>().setIdentity();
  P.block<3, 3>(3, 3) = 0.5 * (w * Eigen::Matrix3d::Identity() + V);
  P.block<1, 3>(6, 3) = -0.5 * v.transpose();
  return P;
}

Eigen::Quaterniond random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1;
  return q;
}

Vec7 make_pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  Vec7 x;
  x << p, q.coeffs();
  return x;
}

// EuRoC MAV cam0 in the body (IMU) frame: T_BS of mav0/cam0/sensor.yaml (the rotation re-orthonormalized
// through the quaternion).
Vec7 euroc_T_b_c0() {
  Eigen::Matrix3d R;
  R << 0.0148655429818, -0.999880929698, 0.00414029679422, 0.999557249008, 0.0149672133247, 0.025715529948,
      -0.0257744366974, 0.00375618835797, 0.999660727178;
  return make_pose(Eigen::Vector3d(-0.0216401454975, -0.064676986768, 0.00981073058949),
                   Eigen::Quaterniond(R).normalized());
}

struct Scene {
  Vec7 pose_i, pose_j, ex;
  double inv_depth = 1, td = 0, td_i = 0, td_j = 0;
  Eigen::Vector3d pts_i, pts_j;  // observed (with the time shift folded in)
  Eigen::Vector2d vel_i, vel_j;
};

// A random state where a point seen in camera i at depth 1..10 m is in front of camera j, both within
// ±0.6 on the normalized plane; observations exact (residual zero) unless `noise` > 0 (normalized units).
Scene random_scene(std::mt19937& rng, double noise = 0.0) {
  std::uniform_real_distribution<double> u(-1, 1), depth(1, 10);
  std::normal_distribution<double> n(0, 1);
  const Vec7 ex = euroc_T_b_c0();
  const Eigen::Quaterniond q_bc(ex[6], ex[3], ex[4], ex[5]);
  const Eigen::Vector3d p_bc = ex.head<3>();
  for (;;) {
    Scene s;
    s.ex = ex;
    const Eigen::Quaterniond q_i = random_rotation(rng);
    const Eigen::Vector3d p_i(2 * u(rng), 2 * u(rng), 2 * u(rng));
    // Camera j near camera i: a rotation of up to ~0.5 rad and a translation of up to 0.5 m.
    const Eigen::Vector3d w(u(rng), u(rng), u(rng));
    const Eigen::Quaterniond q_j = (q_i * Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * w.norm(), w.normalized()))).normalized();
    const Eigen::Vector3d p_j = p_i + 0.3 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    s.pose_i = make_pose(p_i, q_i);
    s.pose_j = make_pose(p_j, q_j);
    const double z = depth(rng);
    const Eigen::Vector3d xi(0.6 * u(rng), 0.6 * u(rng), 1.0);
    const Eigen::Vector3d P_w = q_i * (q_bc * (z * xi) + p_bc) + p_i;
    const Eigen::Vector3d P_cj = q_bc.conjugate() * (q_j.conjugate() * (P_w - p_j) - p_bc);
    if (P_cj.z() < 0.5 || std::abs(P_cj.x() / P_cj.z()) > 0.6 || std::abs(P_cj.y() / P_cj.z()) > 0.6) continue;
    s.inv_depth = 1.0 / z;
    s.vel_i = Eigen::Vector2d(u(rng), u(rng)) * 0.5;
    s.vel_j = Eigen::Vector2d(u(rng), u(rng)) * 0.5;
    s.td = 0.02 * u(rng);
    s.td_i = 0.02 * u(rng);
    s.td_j = 0.02 * u(rng);
    // Observed points: the true ones moved forward by (td - td_k) v_k, the factor moves them back.
    s.pts_i = xi;
    s.pts_i.head<2>() += (s.td - s.td_i) * s.vel_i + noise * Eigen::Vector2d(n(rng), n(rng));
    s.pts_j = P_cj / P_cj.z();
    s.pts_j.head<2>() += (s.td - s.td_j) * s.vel_j + noise * Eigen::Vector2d(n(rng), n(rng));
    return s;
  }
}

ProjectionTdFactor td_factor(const Scene& s) {
  return ProjectionTdFactor(s.pts_i, s.pts_j, s.vel_i, s.vel_j, s.td_i, s.td_j);
}

ProjectionTdResidual td_functor(const Scene& s) {
  ProjectionTdResidual f;
  f.pts_i = s.pts_i;
  f.pts_j = s.pts_j;
  f.velocity_i = s.vel_i;
  f.velocity_j = s.vel_j;
  f.td_i = s.td_i;
  f.td_j = s.td_j;
  return f;
}

struct Eval {
  Eigen::Vector2d r;
  std::array<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>, 3> J_pose;
  Eigen::Vector2d J_lambda, J_td;
};

// Evaluates a cost function with blocks (pose_i, pose_j, ex, inv_depth[, td]).
Eval evaluate(const ceres::CostFunction& f, const Scene& s, bool with_td) {
  Eval e;
  const double* params[5] = {s.pose_i.data(), s.pose_j.data(), s.ex.data(), &s.inv_depth, &s.td};
  double* jac[5] = {e.J_pose[0].data(), e.J_pose[1].data(), e.J_pose[2].data(), e.J_lambda.data(), e.J_td.data()};
  REQUIRE(f.Evaluate(params, e.r.data(), jac));
  if (!with_td) e.J_td.setZero();
  return e;
}

Eigen::Vector2d residual_of(const ceres::CostFunction& f, const Scene& s) {
  const double* params[5] = {s.pose_i.data(), s.pose_j.data(), s.ex.data(), &s.inv_depth, &s.td};
  Eigen::Vector2d r;
  REQUIRE(f.Evaluate(params, r.data(), nullptr));
  return r;
}

// Central differences of the residual in the tangent space of pose block b (0, 1, 2).
Eigen::MatrixXd numerical_pose_jacobian(const ceres::CostFunction& f, const Scene& s, int b) {
  return test::numerical_jacobian(
      [&](const Eigen::VectorXd& d) {
        Scene t = s;
        Vec7* blocks[3] = {&t.pose_i, &t.pose_j, &t.ex};
        *blocks[b] = pose_plus(*blocks[b], Eigen::Matrix<double, 6, 1>(d));
        return Eigen::VectorXd(residual_of(f, t));
      },
      Eigen::VectorXd::Zero(6), 1e-6);
}

Eigen::MatrixXd numerical_scalar_jacobian(const ceres::CostFunction& f, const Scene& s, bool td) {
  return test::numerical_jacobian(
      [&](const Eigen::VectorXd& x) {
        Scene t = s;
        (td ? t.td : t.inv_depth) = x[0];
        return Eigen::VectorXd(residual_of(f, t));
      },
      Eigen::VectorXd::Constant(1, td ? s.td : s.inv_depth), 1e-7);
}

const Vec7& pose_block(const Scene& s, int b) { return b == 0 ? s.pose_i : b == 1 ? s.pose_j : s.ex; }

}  // namespace

TEST_SUITE("estimator") {
  TEST_CASE("projection factors: zero residual on exact geometry (EuRoC cam0 extrinsic)") {
    std::mt19937 rng(7);
    double worst = 0;
    for (int trial = 0; trial < 200; ++trial) {
      const Scene s = random_scene(rng);
      const ProjectionTdFactor f = td_factor(s);
      worst = std::max(worst, residual_of(f, s).cwiseAbs().maxCoeff());
      ceres::AutoDiffCostFunction<ProjectionTdResidual, 2, 7, 7, 7, 1, 1> ad(new ProjectionTdResidual(td_functor(s)));
      worst = std::max(worst, residual_of(ad, s).cwiseAbs().maxCoeff());
      // Without time offset: the same geometry with td = td_i = td_j (no shift).
      Scene s0 = s;
      s0.td = s0.td_i = s0.td_j = 0;
      s0.pts_i.head<2>() -= (s.td - s.td_i) * s.vel_i;
      s0.pts_j.head<2>() -= (s.td - s.td_j) * s.vel_j;
      const ProjectionFactor g(s0.pts_i, s0.pts_j);
      worst = std::max(worst, residual_of(g, s0).cwiseAbs().maxCoeff());
    }
    std::printf("  projection factors, exact geometry: max |r| %.3g (whitened, sqrt_info %.1f) over 200 states\n", worst,
                estimator::kProjectionSqrtInfo);
    CHECK(worst <= 1e-9);  // 1e-9 whitened = 3e-12 on the normalized plane: rounding of the chain of transforms
  }

  TEST_CASE("projection factors: analytic Jacobians vs central differences in the tangent space") {
    std::mt19937 rng(11);
    double worst_pose = 0, worst_lambda = 0, worst_td = 0, worst_plain = 0, worst_lift = 0;
    for (int trial = 0; trial < 50; ++trial) {
      const Scene s = random_scene(rng, 0.01);  // off the solution: the residual is not zero
      const ProjectionTdFactor f = td_factor(s);
      const Eval e = evaluate(f, s, true);
      for (int b = 0; b < 3; ++b) {
        const Eigen::Matrix<double, 7, 6> P = pose_plus_jacobian(pose_block(s, b));
        const Eigen::MatrixXd J_tangent = e.J_pose[static_cast<std::size_t>(b)] * P;
        worst_pose = std::max(worst_pose, test::relative_difference(J_tangent, numerical_pose_jacobian(f, s, b)));
      }
      worst_lambda = std::max(worst_lambda, test::relative_difference(e.J_lambda, numerical_scalar_jacobian(f, s, false)));
      worst_td = std::max(worst_td, test::relative_difference(e.J_td, numerical_scalar_jacobian(f, s, true)));

      const ProjectionFactor g(s.pts_i, s.pts_j);
      const Eval eg = evaluate(g, s, false);
      for (int b = 0; b < 3; ++b) {
        const Eigen::MatrixXd J_tangent = eg.J_pose[static_cast<std::size_t>(b)] * pose_plus_jacobian(pose_block(s, b));
        worst_plain = std::max(worst_plain, test::relative_difference(J_tangent, numerical_pose_jacobian(g, s, b)));
      }
      worst_plain = std::max(worst_plain, test::relative_difference(eg.J_lambda, numerical_scalar_jacobian(g, s, false)));

      // The lift is a left inverse of the PlusJacobian: the quaternion columns carry no component along q
      // (J_ambient q = 0 for the rotation part), so J_ambient is the minimum-norm ambient Jacobian.
      for (int b = 0; b < 3; ++b) {
        const Eigen::Vector4d q = pose_block(s, b).tail<4>();
        worst_lift = std::max(worst_lift, (e.J_pose[static_cast<std::size_t>(b)].rightCols<4>() * q).cwiseAbs().maxCoeff() /
                                              e.J_pose[static_cast<std::size_t>(b)].cwiseAbs().maxCoeff());
      }
    }
    std::printf("  ProjectionTdFactor vs central differences: poses %.3g, inverse depth %.3g, td %.3g; "
                "ProjectionFactor %.3g; |J_q q| / |J| %.3g\n",
                worst_pose, worst_lambda, worst_td, worst_plain, worst_lift);
    CHECK(worst_pose <= 1e-6);
    CHECK(worst_lambda <= 1e-6);
    CHECK(worst_td <= 1e-6);
    CHECK(worst_plain <= 1e-6);
    CHECK(worst_lift <= 1e-12);
  }

  TEST_CASE("projection factors: analytic Jacobians vs ceres::AutoDiffCostFunction of ProjectionTdResidual") {
    std::mt19937 rng(13);
    double worst_r = 0, worst_pose = 0, worst_scalar = 0;
    for (int trial = 0; trial < 100; ++trial) {
      const Scene s = random_scene(rng, 0.02);
      const ProjectionTdFactor f = td_factor(s);
      ceres::AutoDiffCostFunction<ProjectionTdResidual, 2, 7, 7, 7, 1, 1> ad(new ProjectionTdResidual(td_functor(s)));
      const Eval a = evaluate(f, s, true), b = evaluate(ad, s, true);
      worst_r = std::max(worst_r, test::relative_difference(a.r, b.r));
      for (std::size_t k = 0; k < 3; ++k) {
        const Eigen::Matrix<double, 7, 6> P = pose_plus_jacobian(pose_block(s, static_cast<int>(k)));
        worst_pose = std::max(worst_pose, test::relative_difference(a.J_pose[k] * P, b.J_pose[k] * P));
      }
      worst_scalar = std::max({worst_scalar, test::relative_difference(a.J_lambda, b.J_lambda),
                               test::relative_difference(a.J_td, b.J_td)});
    }
    std::printf("  ProjectionTdFactor vs autodiff: residual %.3g, pose Jacobians (tangent) %.3g, "
                "inverse depth / td %.3g\n",
                worst_r, worst_pose, worst_scalar);
    CHECK(worst_r <= 1e-12);
    CHECK(worst_pose <= 1e-10);  // both exact: rounding only
    CHECK(worst_scalar <= 1e-10);
  }

  TEST_CASE("projection factors: the td Jacobian at large feature velocities and offsets") {
    std::mt19937 rng(17);
    double worst = 0, worst_zero = 0;
    for (int trial = 0; trial < 50; ++trial) {
      Scene s = random_scene(rng, 0.005);
      s.vel_i *= 10;  // up to 5 /s on the normalized plane: fast rotation
      s.vel_j *= -8;
      s.td = 0.05;
      const ProjectionTdFactor f = td_factor(s);
      const Eval e = evaluate(f, s, true);
      worst = std::max(worst, test::relative_difference(e.J_td, numerical_scalar_jacobian(f, s, true)));
      // Zero velocity: td does not enter.
      Scene z = s;
      z.vel_i.setZero();
      z.vel_j.setZero();
      const Eval ez = evaluate(td_factor(z), z, true);
      worst_zero = std::max(worst_zero, ez.J_td.cwiseAbs().maxCoeff());
    }
    std::printf("  td Jacobian vs central differences (velocities up to 5 /s): %.3g\n", worst);
    CHECK(worst <= 1e-6);
    CHECK(worst_zero == 0.0);
  }

  TEST_CASE("projection factors: ProjectionFactor equals ProjectionTdFactor without time shift; bad states") {
    std::mt19937 rng(19);
    double worst = 0;
    for (int trial = 0; trial < 20; ++trial) {
      Scene s = random_scene(rng, 0.01);
      s.td = s.td_i = s.td_j = 0.013;
      const Eval a = evaluate(td_factor(s), s, true);
      const Eval b = evaluate(ProjectionFactor(s.pts_i, s.pts_j), s, false);
      worst = std::max(worst, (a.r - b.r).cwiseAbs().maxCoeff());
      for (std::size_t k = 0; k < 3; ++k) worst = std::max(worst, (a.J_pose[k] - b.J_pose[k]).cwiseAbs().maxCoeff());
      worst = std::max(worst, (a.J_lambda - b.J_lambda).cwiseAbs().maxCoeff());
    }
    CHECK(worst == 0.0);
    // Zero inverse depth (a point at infinity) is not evaluable: Evaluate says so instead of returning NaN.
    Scene s = random_scene(rng);
    s.inv_depth = 0;
    Eigen::Vector2d r;
    const double* params[5] = {s.pose_i.data(), s.pose_j.data(), s.ex.data(), &s.inv_depth, &s.td};
    CHECK_FALSE(td_factor(s).Evaluate(params, r.data(), nullptr));
    CHECK(td_factor(s).sqrt_info() == doctest::Approx(460.0 / 1.5));
  }

  TEST_CASE("projection factors with roft::estimator::PoseManifold: Ceres recovers a perturbed pose") {
    // Pose j, extrinsic and td unknown (td from feature velocities); pose i and the depths known.
    std::mt19937 rng(43);
    const Scene base = random_scene(rng);
    std::uniform_real_distribution<double> u(-1, 1), depth(2, 8);
    const Eigen::Quaterniond q_i(base.pose_i[6], base.pose_i[3], base.pose_i[4], base.pose_i[5]);
    const Eigen::Quaterniond q_j(base.pose_j[6], base.pose_j[3], base.pose_j[4], base.pose_j[5]);
    const Eigen::Quaterniond q_bc(base.ex[6], base.ex[3], base.ex[4], base.ex[5]);
    const double td_true = 0.012;
    Vec7 pose_i = base.pose_i, pose_j = base.pose_j, ex = base.ex;
    double td = 0.0;
    std::vector<double> inv_depth;
    std::vector<std::unique_ptr<ProjectionTdFactor>> keep;
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    estimator::PoseManifold manifold;
    inv_depth.reserve(100);
    while (inv_depth.size() < 100) {
      const double z = depth(rng);
      const Eigen::Vector3d xi(0.5 * u(rng), 0.5 * u(rng), 1.0);
      const Eigen::Vector3d P_w = q_i * (q_bc * (z * xi) + base.ex.head<3>()) + base.pose_i.head<3>();
      const Eigen::Vector3d P_cj = q_bc.conjugate() * (q_j.conjugate() * (P_w - base.pose_j.head<3>()) - base.ex.head<3>());
      if (P_cj.z() < 0.5) continue;
      const Eigen::Vector2d vi(u(rng), u(rng)), vj(u(rng), u(rng));
      Eigen::Vector3d pi = xi, pj = P_cj / P_cj.z();
      pi.head<2>() += td_true * vi;  // captured with td_true, the states at td_i = td_j = 0
      pj.head<2>() += td_true * vj;
      inv_depth.push_back(1.0 / z);
      keep.push_back(std::make_unique<ProjectionTdFactor>(pi, pj, vi, vj, 0.0, 0.0));
      problem.AddResidualBlock(keep.back().get(), nullptr, pose_i.data(), pose_j.data(), ex.data(), &inv_depth.back(), &td);
      problem.SetParameterBlockConstant(&inv_depth.back());
    }
    for (double* b : {pose_i.data(), pose_j.data(), ex.data()}) problem.SetManifold(b, &manifold);
    problem.SetParameterBlockConstant(pose_i.data());
    problem.SetParameterBlockConstant(ex.data());
    Eigen::Matrix<double, 6, 1> d;
    d << 0.05, -0.03, 0.04, 0.03, -0.02, 0.04;
    manifold.Plus(base.pose_j.data(), d.data(), pose_j.data());
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.function_tolerance = so.gradient_tolerance = so.parameter_tolerance = 1e-16;
    so.max_num_iterations = 50;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    Eigen::Matrix<double, 6, 1> err;
    manifold.Minus(pose_j.data(), base.pose_j.data(), err.data());
    std::printf("  Ceres with PoseManifold: pose error %.3g, td error %.3g s after %d iterations\n",
                err.cwiseAbs().maxCoeff(), std::abs(td - td_true), static_cast<int>(summary.iterations.size()));
    CHECK(summary.IsSolutionUsable());
    CHECK(err.cwiseAbs().maxCoeff() <= 1e-9);
    CHECK(std::abs(td - td_true) <= 1e-9);
    CHECK(std::abs(Eigen::Map<const Eigen::Quaterniond>(pose_j.data() + 3).norm() - 1.0) <= 1e-12);
    // The ambient Jacobian is J_tangent times the manifold's MinusJacobian (its left inverse).
    const Eval e = evaluate(td_factor(base), base, true);
    const auto P = estimator::PoseManifold::plus_jacobian(base.pose_j.data());
    const auto M = estimator::PoseManifold::minus_jacobian(base.pose_j.data());
    CHECK((e.J_pose[1] - e.J_pose[1] * P * M).cwiseAbs().maxCoeff() <= 1e-12 * e.J_pose[1].cwiseAbs().maxCoeff());
  }
}
