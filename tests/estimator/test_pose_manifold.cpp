// PoseManifold: the invariants of Ceres' manifold_test_utils.h (EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD
// is gtest/gmock based, so they are written out here), Plus/Minus against Ceres' own
// EigenQuaternionManifold, the SO(3) helpers against finite differences, and a Ceres solve.
//
// Tolerances and why:
//   * x ⊕ 0 = x, x ⊖ x = 0, (x ⊕ δ) ⊖ x = δ, x ⊕ (y ⊖ x) = y: 1e-12 relative (closed-form Exp/Log,
//     a few ulps each; Log is well conditioned up to |δθ| = 3 rad, the largest angle drawn).
//   * Plus/MinusJacobian vs central differences (step 1e-6): 1e-8 relative (truncation h² ≈ 1e-12,
//     rounding ε/h ≈ 1e-10).
//   * Minus · Plus Jacobians = I, RightMultiplyByPlusJacobian = A · PlusJacobian: 1e-14 (exact).
//   * Against Ceres' EigenQuaternionManifold (q ⊗ Exp(θ) = Exp_ceres(R(q) θ / 2) ⊗ q): 1e-14.
#include <ceres/autodiff_cost_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <doctest/doctest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "../numerical_jacobian.hpp"
#include "imu_synthetic.hpp"
#include "roft/estimator/pose_manifold.hpp"

using namespace roft;
using estimator::PoseManifold;
namespace so3 = roft::so3;
using Vector7 = Eigen::Matrix<double, 7, 1>;
using Vector6 = Eigen::Matrix<double, 6, 1>;

namespace {

Vector7 random_pose(std::mt19937& rng) {
  Vector7 x;
  x.head<3>() = test::imu::random_vector(rng, 5.0);
  x.tail<4>() = test::imu::random_quaternion(rng).coeffs();
  return x;
}

/// A tangent vector whose rotation part has norm `angle` [rad].
Vector6 random_delta(std::mt19937& rng, double angle) {
  Vector6 d;
  d.head<3>() = test::imu::random_vector(rng, 2.0);
  d.tail<3>() = angle * test::imu::random_vector(rng, 1.0).normalized();
  return d;
}

Vector7 plus(const PoseManifold& m, const Vector7& x, const Vector6& d) {
  Vector7 y;
  REQUIRE(m.Plus(x.data(), d.data(), y.data()));
  return y;
}

Vector6 minus(const PoseManifold& m, const Vector7& y, const Vector7& x) {
  Vector6 d;
  REQUIRE(m.Minus(y.data(), x.data(), d.data()));
  return d;
}

/// |a - b| / max(1, |b|) with the quaternion parts compared up to sign (q and -q: one rotation).
double pose_difference(const Vector7& a, const Vector7& b) {
  const double dq = std::min((a.tail<4>() - b.tail<4>()).norm(), (a.tail<4>() + b.tail<4>()).norm());
  return std::max((a.head<3>() - b.head<3>()).norm() / std::max(1.0, b.head<3>().norm()), dq);
}

/// A residual on the ambient pose for the Ceres test: [p - p*, 2 vec(q*⁻¹ ⊗ q)].
struct PoseError {
  Eigen::Vector3d p_target;
  Eigen::Quaterniond q_target;
  template <class T>
  bool operator()(const T* x, T* r) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p(x);
    const Eigen::Map<const Eigen::Quaternion<T>> q(x + 3);
    const Eigen::Quaternion<T> e = q_target.cast<T>().conjugate() * q;
    for (int k = 0; k < 3; ++k) r[k] = p[k] - T(p_target[k]);
    for (int k = 0; k < 3; ++k) r[3 + k] = T(2.0) * e.vec()[k];
    return true;
  }
};

}  // namespace

TEST_SUITE("estimator") {
  TEST_CASE("pose manifold: Ceres' manifold invariants at random points, small to large steps") {
    const PoseManifold m;
    CHECK(m.AmbientSize() == 7);
    CHECK(m.TangentSize() == 6);
    std::mt19937 rng(7);
    double worst_round = 0, worst_plus_j = 0, worst_minus_j = 0, worst_exact = 0;
    for (int trial = 0; trial < 200; ++trial) {
      const Vector7 x = random_pose(rng), y = random_pose(rng);
      const double angle = std::vector<double>{0.0, 1e-9, 1e-5, 0.01, 0.3, 1.5, 3.0}[trial % 7];
      const Vector6 delta = random_delta(rng, angle);
      const Vector6 zero = Vector6::Zero();
      // XPlusZeroIsXAt, XMinusXIsZeroAt
      worst_round = std::max(worst_round, pose_difference(plus(m, x, zero), x));
      worst_round = std::max(worst_round, minus(m, x, x).norm());
      // MinusPlusIsIdentityAt (delta and zero), PlusMinusIsIdentityAt (x and y)
      worst_round = std::max(worst_round, (minus(m, plus(m, x, delta), x) - delta).norm() / std::max(1.0, delta.norm()));
      worst_round = std::max(worst_round, minus(m, plus(m, x, zero), x).norm());
      worst_round = std::max(worst_round, pose_difference(plus(m, x, minus(m, x, x)), x));
      worst_round = std::max(worst_round, pose_difference(plus(m, x, minus(m, y, x)), y));
      // HasCorrectPlusJacobianAt: d Plus(x, δ)/dδ at 0
      Eigen::Matrix<double, 7, 6, Eigen::RowMajor> Jp;
      REQUIRE(m.PlusJacobian(x.data(), Jp.data()));
      const Eigen::MatrixXd Jp_num = test::numerical_jacobian(
          [&](const Eigen::VectorXd& d) -> Eigen::VectorXd { return plus(m, x, Vector6(d)); }, Eigen::VectorXd(zero));
      worst_plus_j = std::max(worst_plus_j, test::relative_difference(Jp, Jp_num));
      // HasCorrectMinusJacobianAt: d Minus(y, x)/dy at y = x, y moved in all 7 ambient directions
      Eigen::Matrix<double, 6, 7, Eigen::RowMajor> Jm;
      REQUIRE(m.MinusJacobian(x.data(), Jm.data()));
      const Eigen::MatrixXd Jm_num = test::numerical_jacobian(
          [&](const Eigen::VectorXd& yy) -> Eigen::VectorXd { return minus(m, Vector7(yy), x); }, Eigen::VectorXd(x));
      worst_minus_j = std::max(worst_minus_j, test::relative_difference(Jm, Jm_num));
      // MinusPlusJacobianIsIdentityAt
      worst_exact = std::max(worst_exact, (Jm * Jp - Eigen::Matrix<double, 6, 6>::Identity()).cwiseAbs().maxCoeff());
      // HasCorrectRightMultiplyByPlusJacobianAt, 0 to 3 rows
      for (int rows = 0; rows <= 3; ++rows) {
        const Eigen::Matrix<double, Eigen::Dynamic, 7, Eigen::RowMajor> A =
            Eigen::Matrix<double, Eigen::Dynamic, 7, Eigen::RowMajor>::Random(rows, 7);
        Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor> T(rows, 6);
        REQUIRE(m.RightMultiplyByPlusJacobian(x.data(), rows, A.data(), T.data()));
        if (rows > 0) worst_exact = std::max(worst_exact, (T - A * Jp).cwiseAbs().maxCoeff());
      }
      // As Ceres calls it for a block without residual rows: null matrices (found by UBSan, the
      // sanitized suite's estimator.imu: a null pointer offset by the column blocks).
      REQUIRE(m.RightMultiplyByPlusJacobian(x.data(), 0, nullptr, nullptr));
    }
    std::printf("  pose manifold: round trips %.2g, PlusJacobian %.2g, MinusJacobian %.2g (relative), exact identities %.2g\n",
                worst_round, worst_plus_j, worst_minus_j, worst_exact);
    CHECK(worst_round <= 1e-12);
    CHECK(worst_plus_j <= 1e-8);
    CHECK(worst_minus_j <= 1e-8);
    CHECK(worst_exact <= 1e-14);
  }

  TEST_CASE("pose manifold: Plus and Minus equal Ceres' EigenQuaternionManifold (left, half-angle) after re-expressing δθ") {
    // Ceres: Plus(q, δ) = [sin|δ| δ/|δ|, cos|δ|] ⊗ q, a rotation by 2|δ| in the world frame, and
    // Minus(y, x) = to_delta(y ⊗ x⁻¹). Ours: q ⊗ Exp(θ) = Exp(R(q) θ) ⊗ q, so δ_ceres = R(q) θ / 2.
    const PoseManifold m;
    const ceres::EigenQuaternionManifold cq;
    std::mt19937 rng(11);
    double worst = 0;
    for (int trial = 0; trial < 100; ++trial) {
      const Vector7 x = random_pose(rng);
      const Vector6 delta = random_delta(rng, 0.02 + 0.03 * trial);  // up to 3 rad
      // y within π of x: both Minus return the shortest rotation (Ceres' to_delta does not fold
      // half-angles beyond π/2, so for y farther away the two differ by a full turn).
      const Vector7 y = plus(m, x, random_delta(rng, 3.1 - 0.03 * trial));
      const Eigen::Map<const Eigen::Quaterniond> q(x.data() + 3);
      const Eigen::Vector3d d_ceres = 0.5 * (q * delta.tail<3>());
      Eigen::Vector4d q_ceres;
      REQUIRE(cq.Plus(x.data() + 3, d_ceres.data(), q_ceres.data()));
      const Vector7 ours = plus(m, x, delta);
      worst = std::max(worst, std::min((ours.tail<4>() - q_ceres).norm(), (ours.tail<4>() + q_ceres).norm()));
      Eigen::Vector3d m_ceres;
      REQUIRE(cq.Minus(y.data() + 3, x.data() + 3, m_ceres.data()));
      const Eigen::Vector3d theta = minus(m, y, x).tail<3>();
      worst = std::max(worst, (0.5 * (q * theta) - m_ceres).norm());
    }
    std::printf("  pose manifold vs ceres::EigenQuaternionManifold: max %.2g\n", worst);
    CHECK(worst <= 1e-14);
  }

  TEST_CASE("so3 helpers: Exp/Log round trip, right Jacobian and d Exp/dθ vs central differences") {
    std::mt19937 rng(3);
    double worst_round = 0, worst_jr = 0, worst_jexp = 0;
    for (double angle : {0.0, 1e-12, 1e-6, 1e-4, 5e-3, 0.02, 0.5, 2.0, 3.1}) {
      for (int trial = 0; trial < 10; ++trial) {
        const Eigen::Vector3d theta = angle * test::imu::random_vector(rng, 1.0).normalized();
        const Eigen::Quaterniond q = so3::exp(theta);
        worst_round = std::max({worst_round, std::abs(q.norm() - 1.0), (so3::log(q) - theta).norm()});
        worst_round = std::max(worst_round, (so3::log(Eigen::Quaterniond(-q.coeffs())) - theta).norm());  // sign
        worst_round = std::max(worst_round, (Eigen::AngleAxisd(q).toRotationMatrix() -
                                             (angle > 0 ? Eigen::AngleAxisd(angle, theta.normalized())
                                                        : Eigen::AngleAxisd(0, Eigen::Vector3d::UnitX()))
                                                 .toRotationMatrix())
                                                .cwiseAbs()
                                                .maxCoeff());
        // J_r: Log(Exp(θ)⁻¹ Exp(θ + δ)) = J_r(θ) δ + O(δ²)
        const Eigen::MatrixXd Jr_num = test::numerical_jacobian(
            [&](const Eigen::VectorXd& d) -> Eigen::VectorXd {
              return so3::log(q.conjugate() * so3::exp(theta + Eigen::Vector3d(d)));
            },
            Eigen::VectorXd(Eigen::Vector3d::Zero()));
        worst_jr = std::max(worst_jr, test::relative_difference(so3::right_jacobian(theta), Jr_num));
        const Eigen::MatrixXd Je_num = test::numerical_jacobian(
            [&](const Eigen::VectorXd& t) -> Eigen::VectorXd { return so3::exp(Eigen::Vector3d(t)).coeffs(); },
            Eigen::VectorXd(theta));
        worst_jexp = std::max(worst_jexp, test::relative_difference(so3::exp_jacobian(theta), Je_num));
      }
    }
    std::printf("  so3: Exp/Log %.2g, J_r %.2g, dExp %.2g (relative)\n", worst_round, worst_jr, worst_jexp);
    CHECK(worst_round <= 1e-13);
    CHECK(worst_jr <= 1e-8);
    CHECK(worst_jexp <= 1e-8);
    // The product matrices: (p ⊗ q).coeffs() = L(p) q.coeffs() = R(q) p.coeffs().
    const Eigen::Quaterniond p = test::imu::random_quaternion(rng), q = test::imu::random_quaternion(rng);
    CHECK((so3::left_matrix(p) * q.coeffs() - (p * q).coeffs()).norm() <= 1e-15);
    CHECK((so3::right_matrix(q) * p.coeffs() - (p * q).coeffs()).norm() <= 1e-15);
  }

  TEST_CASE("pose manifold: Plus keeps unit quaternions over many compositions") {
    const PoseManifold m;
    std::mt19937 rng(5);
    Vector7 x = random_pose(rng);
    for (int k = 0; k < 100000; ++k) x = plus(m, x, random_delta(rng, 0.7));
    std::printf("  after 1e5 Plus: |q| - 1 = %.2g\n", x.tail<4>().norm() - 1.0);
    CHECK(std::abs(x.tail<4>().norm() - 1.0) <= 1e-15);
  }

  TEST_CASE("pose manifold in a Ceres problem: an autodiff pose error converges from 2.8 rad away") {
    std::mt19937 rng(9);
    const Vector7 target = random_pose(rng);
    Vector6 start_delta;
    start_delta << 3.0, -2.0, 1.0, 0, 0, 0;
    start_delta.tail<3>() = 2.8 * test::imu::random_vector(rng, 1.0).normalized();
    const PoseManifold m;
    Vector7 x = plus(m, target, start_delta);
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    PoseManifold manifold;
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<PoseError, 6, 7>(new PoseError{target.head<3>(), Eigen::Map<const Eigen::Quaterniond>(target.data() + 3)}),
        nullptr, x.data());
    problem.SetManifold(x.data(), &manifold);
    ceres::Solver::Options so;
    so.max_num_iterations = 50;
    so.function_tolerance = 1e-16;
    so.gradient_tolerance = 1e-16;
    so.parameter_tolerance = 1e-16;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    const double err = minus(m, x, target).norm();
    std::printf("  ceres with PoseManifold: %d iterations, |x ⊖ target| = %.2g, |q| - 1 = %.2g\n",
                static_cast<int>(summary.iterations.size()), err, x.tail<4>().norm() - 1.0);
    CHECK(summary.IsSolutionUsable());
    CHECK(err <= 1e-10);
    CHECK(std::abs(x.tail<4>().norm() - 1.0) <= 1e-15);
  }
}
