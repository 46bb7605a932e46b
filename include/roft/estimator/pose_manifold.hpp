// roft/estimator/pose_manifold.hpp — the pose manifold of the estimator (a ceres::Manifold) and the
// SO(3) maps it is built from.
//
// A pose block is 7 doubles, Eigen's storage:
//   x = [p_w_b (3, m), q_w_b (x, y, z, w)]      q unit, Hamilton, body to world (x_W = q * x_B)
// Its tangent is 6 doubles, δ = [δp (3, m, world frame), δθ (3, rad, body frame)]:
//   Plus(x, δ)  = [p + δp,  q ⊗ Exp(δθ)]                (right perturbation of the rotation)
//   Minus(y, x) = [p_y - p_x,  Log(q_x⁻¹ ⊗ q_y)]          (|Log| <= π: the shortest rotation)
// with Exp(θ) = [sin(|θ|/2) θ/|θ|, cos(|θ|/2)] (xyzw) the unit quaternion of the rotation vector θ and
// Log its inverse. Minus(Plus(x, δ), x) = δ for |δθ| < π, Plus(x, Minus(y, x)) = y (as a rotation:
// q and -q are the same rotation, Plus returns the representative with the sign of q ⊗ Exp).
//
// Jacobians (row-major, storage order xyzw), with L(q) the 4x4 matrix of left multiplication,
// (q ⊗ r).coeffs() = L(q) r.coeffs():
//   PlusJacobian(x)  = d Plus(x, δ)/dδ at δ = 0  = blockdiag(I_3, Q(q)),   Q(q) = ½ L(q)[:, 0..2]
//                      = ½ [[w I + [v]×], [-vᵀ]]   (q = (v, w); a 4x3 matrix, Qᵀ Q = ¼ I_3)
//   MinusJacobian(x) = d Minus(y, x)/dy at y = x = blockdiag(I_3, 4 Q(q)ᵀ) = blockdiag(I_3, 2 [L(q⁻¹)]_{0..2, :})
//                      = blockdiag(I_3, 2 [w I - [v]×, -v])
// MinusJacobian · PlusJacobian = I_6 and, Q having orthogonal columns, MinusJacobian is the
// pseudo-inverse of PlusJacobian.
//
// How the factors use it (roft's factors, unlike VINS-Mono's): Ceres multiplies a cost function's
// ambient Jacobian (rows x 7) by PlusJacobian to get the tangent Jacobian it optimizes with. roft's
// factors derive the tangent Jacobian J_t (rows x 6, w.r.t. δ above) analytically and hand Ceres
//   J_ambient = J_t · MinusJacobian(x)          (ambient_jacobian() below)
// so that J_ambient · PlusJacobian = J_t · I_6 = J_t exactly: the true PlusJacobian is used and the
// product is the correct tangent Jacobian. J_ambient is not the derivative of the residual with
// respect to unconstrained quaternion coordinates (it has no component along q, the direction off
// the unit sphere); nothing in Ceres needs that derivative. VINS-Mono instead pads J_t with a zero
// column and declares an identity PlusJacobian, which only works with its own local parameterization.
#pragma once

#include <ceres/manifold.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>

#include "roft/core/so3.hpp"

namespace roft::estimator {

// SO(3) helpers (skew, exp, log, Jacobians, L(q), R(q)): roft/core/so3.hpp.

/// The pose manifold [p (3), q (xyzw, 4)] with tangent [δp (world), δθ (body)]; see the header's top.
class PoseManifold final : public ceres::Manifold {
 public:
  static constexpr int kAmbientSize = 7;
  static constexpr int kTangentSize = 6;
  using PlusJacobianMatrix = Eigen::Matrix<double, 7, 6, Eigen::RowMajor>;
  using MinusJacobianMatrix = Eigen::Matrix<double, 6, 7, Eigen::RowMajor>;

  int AmbientSize() const override { return kAmbientSize; }
  int TangentSize() const override { return kTangentSize; }

  /// [p + δp, q ⊗ Exp(δθ)], the quaternion renormalized (a no-op beyond rounding for unit q).
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    const Eigen::Map<const Eigen::Vector3d> p(x), dp(delta), dtheta(delta + 3);
    const Eigen::Map<const Eigen::Quaterniond> q(x + 3);
    Eigen::Map<Eigen::Vector3d> p_out(x_plus_delta);
    Eigen::Map<Eigen::Quaterniond> q_out(x_plus_delta + 3);
    p_out = p + dp;
    q_out = (q * so3::exp(dtheta)).normalized();
    return true;
  }

  bool PlusJacobian(const double* x, double* jacobian) const override {
    Eigen::Map<PlusJacobianMatrix> J(jacobian);
    J = plus_jacobian(x);
    return true;
  }

  /// tangent_matrix = ambient_matrix * PlusJacobian(x), without forming the 7x6 matrix's zeros.
  bool RightMultiplyByPlusJacobian(const double* x, const int num_rows, const double* ambient_matrix,
                                   double* tangent_matrix) const override {
    // Ceres calls this with num_rows 0 and null matrices (a parameter block without residual rows):
    // nothing to do, and the column blocks of a null map would offset a null pointer (UBSan).
    if (num_rows == 0) return true;
    using Ambient = Eigen::Matrix<double, Eigen::Dynamic, 7, Eigen::RowMajor>;
    using Tangent = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;
    const Eigen::Map<const Ambient> A(ambient_matrix, num_rows, 7);
    Eigen::Map<Tangent> T(tangent_matrix, num_rows, 6);
    const Eigen::Map<const Eigen::Quaterniond> q(x + 3);
    T.leftCols<3>() = A.leftCols<3>();
    T.rightCols<3>() = A.rightCols<4>() * quaternion_plus_jacobian(q);
    return true;
  }

  /// [p_y - p_x, Log(q_x⁻¹ ⊗ q_y)].
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    const Eigen::Map<const Eigen::Vector3d> p_y(y), p_x(x);
    const Eigen::Map<const Eigen::Quaterniond> q_y(y + 3), q_x(x + 3);
    Eigen::Map<Eigen::Vector3d> dp(y_minus_x), dtheta(y_minus_x + 3);
    dp = p_y - p_x;
    dtheta = so3::log(q_x.conjugate() * q_y);
    return true;
  }

  bool MinusJacobian(const double* x, double* jacobian) const override {
    Eigen::Map<MinusJacobianMatrix> J(jacobian);
    J = minus_jacobian(x);
    return true;
  }

  /// Q(q) = ½ L(q)[:, 0..2]: d (q ⊗ Exp(δθ)).coeffs() / dδθ at δθ = 0 (4x3, rows xyzw).
  static Eigen::Matrix<double, 4, 3> quaternion_plus_jacobian(const Eigen::Quaterniond& q) {
    return 0.5 * so3::left_matrix(q).leftCols<3>();
  }

  /// 4 Q(q)ᵀ = 2 [L(q⁻¹)]_{0..2, :}: d Log(q⁻¹ ⊗ r)/d r.coeffs() at r = q (3x4, columns xyzw).
  static Eigen::Matrix<double, 3, 4> quaternion_minus_jacobian(const Eigen::Quaterniond& q) {
    return 4.0 * quaternion_plus_jacobian(q).transpose();
  }

  static PlusJacobianMatrix plus_jacobian(const double* x) {
    PlusJacobianMatrix J = PlusJacobianMatrix::Zero();
    J.topLeftCorner<3, 3>().setIdentity();
    J.bottomRightCorner<4, 3>() = quaternion_plus_jacobian(Eigen::Map<const Eigen::Quaterniond>(x + 3));
    return J;
  }

  static MinusJacobianMatrix minus_jacobian(const double* x) {
    MinusJacobianMatrix J = MinusJacobianMatrix::Zero();
    J.topLeftCorner<3, 3>().setIdentity();
    J.bottomRightCorner<3, 4>() = quaternion_minus_jacobian(Eigen::Map<const Eigen::Quaterniond>(x + 3));
    return J;
  }

  /// Writes the row-major (rows x 7) ambient Jacobian J_t · MinusJacobian(x) of a residual whose
  /// tangent Jacobian w.r.t. this pose block is J_t (rows x 6, columns [δp, δθ]). Ceres then forms
  /// J_ambient · PlusJacobian(x) = J_t.
  template <int Rows>
  static void ambient_jacobian(const Eigen::Matrix<double, Rows, 6>& J_tangent, const Eigen::Quaterniond& q,
                               double* out) {
    Eigen::Map<Eigen::Matrix<double, Rows, 7, Eigen::RowMajor>> J(out);
    J.template leftCols<3>() = J_tangent.template leftCols<3>();
    J.template rightCols<4>() = J_tangent.template rightCols<3>() * quaternion_minus_jacobian(q);
  }
};

}  // namespace roft::estimator
