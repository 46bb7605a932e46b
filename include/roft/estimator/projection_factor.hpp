// roft/estimator/projection_factor.hpp — VINS-Mono's reprojection factors on the normalized plane.
//
// A feature first seen in camera i (its anchor) at the undistorted normalized point pts_i = (x, y, 1)
// with inverse depth λ (1/z in camera i, 1/m) is seen again in camera j at pts_j. Parameter blocks
// (Eigen quaternions: x, y, z, w in storage, Hamilton):
//   pose_i, pose_j  [p_w_b (3, m), q_w_b (4)]   body (IMU) in world at frames i and j
//   ex              [p_b_c (3, m), q_b_c (4)]   the camera in the body frame (T_b_c)
//   inv_depth       [λ]                         1/m
//   td              [td]                        camera-to-IMU time offset, s (ProjectionTdFactor only)
//
// Residual (2, whitened; the normalized-plane error × sqrt_info, VINS-Mono: sqrt_info = 460/1.5):
//   p_i'  = pts_i - (td - td_i) v_i          the observation moved to the time of state i
//   p_j'  = pts_j - (td - td_j) v_j          (td_i, td_j: td when frames i, j were captured;
//                                             v: velocity on the normalized plane, 1/s)
//   P_ci  = p_i' / λ
//   P_bi  = R_b_c P_ci + p_b_c,   P_w = R_w_bi P_bi + p_w_bi
//   P_bj  = R_w_bj^T (P_w - p_w_bj),   P_cj = R_b_c^T (P_bj - p_b_c) = (X, Y, Z)
//   r     = sqrt_info * ((X / Z, Y / Z) - p_j'.head<2>())
// The sign of the time shift is VINS-Mono's: a frame stamped t is taken at IMU time t + td, the state
// of frame k lives at t_k + td_k, so the point is moved back by (td - td_k) along its velocity. ProjectionFactor
// is the same without the time shift (td = td_i = td_j), and without the td block.
//
// Jacobians. With reduce = sqrt_info * [[1/Z, 0, -X/Z²], [0, 1/Z, -Y/Z²]] (d r / d P_cj) and the
// tangent of a pose block δ = (δp, δθ), p <- p + δp, q <- q ⊗ Exp(δθ) (right perturbation):
//   d P_cj / d(δp_i, δθ_i)   = [R_cb R_bw_j,   -R_cb R_bw_j R_w_bi [P_bi]×]
//   d P_cj / d(δp_j, δθ_j)   = [-R_cb R_bw_j,   R_cb [P_bj]×]
//   d P_cj / d(δp_bc, δθ_bc) = [R_cb (R_bw_j R_w_bi - I),  -M [P_ci]× + [P_cj]×],  M = R_cb R_bw_j R_w_bi R_b_c
//   d P_cj / d λ             = -M p_i' / λ²
//   d r / d td               = reduce M (-v_i / λ) + sqrt_info (v_j, 0)
// (R_cb = R_b_c^T, R_bw_j = R_w_bj^T.)
//
// The ambient (7-column) Jacobian of a pose block that Ceres receives is J_tangent * Lift(q), where
// Lift is the 6x7 left inverse of the pose manifold's PlusJacobian at the current q:
//   PlusJacobian(q) = blockdiag(I_3, ½ L(q) [I_3; 0]),   Lift(q) = blockdiag(I_3, 2 [L(q⁻¹)]_{rows 0..2})
// with L(q) the 4x4 matrix of left quaternion multiplication (q ⊗ r = L(q) r, xyzw order). For unit q
// Lift(q) PlusJacobian(q) = I_6, hence J_ambient * PlusJacobian = J_tangent, whatever the PlusJacobian's
// higher-order terms: any manifold whose Plus is q ⊗ Exp(δθ) to first order (the pose manifold of this
// estimator) sees exactly the tangent Jacobians above. Unlike VINS-Mono's [J_tangent, 0] (which needs its
// "identity" local parameterization), these are correct with the true PlusJacobian.
#pragma once

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>

#include "roft/core/so3.hpp"
#include "roft/estimator/pose_manifold.hpp"

namespace roft::estimator {

/// VINS-Mono's weight of a normalized-plane residual: a virtual focal length of 460 px over 1.5 px of
/// assumed noise.
inline constexpr double kProjectionSqrtInfo = 460.0 / 1.5;

namespace projection_detail {

/// Writes the row-major 2x7 ambient Jacobian [J_p, J_θ M(q)] of a pose block, M(q) the quaternion part of
/// PoseManifold's MinusJacobian (2 [L(q⁻¹)] rows 0..2), so that J_ambient · PlusJacobian = [J_p, J_θ].
inline void write_pose_jacobian(double* out, const Eigen::Matrix<double, 2, 3>& J_p,
                                const Eigen::Matrix<double, 2, 3>& J_theta, const Eigen::Quaterniond& q) {
  Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J(out);
  J.leftCols<3>() = J_p;
  J.rightCols<4>() = J_theta * PoseManifold::quaternion_minus_jacobian(q);
}

/// The projection and its Jacobians; `td` null for the factor without time offset (then shift = 0).
inline bool evaluate(const Eigen::Vector3d& pts_i, const Eigen::Vector3d& pts_j, const Eigen::Vector3d& vel_i,
                     const Eigen::Vector3d& vel_j, double td_i, double td_j, double sqrt_info,
                     double const* const* parameters, const double* td, double* residuals, double** jacobians) {
  const Eigen::Map<const Eigen::Vector3d> p_i(parameters[0]), p_j(parameters[1]), p_bc(parameters[2]);
  const Eigen::Map<const Eigen::Quaterniond> q_i(parameters[0] + 3), q_j(parameters[1] + 3), q_bc(parameters[2] + 3);
  const double lambda = parameters[3][0];

  const Eigen::Vector3d pi = td ? Eigen::Vector3d(pts_i - (*td - td_i) * vel_i) : pts_i;
  const Eigen::Vector3d pj = td ? Eigen::Vector3d(pts_j - (*td - td_j) * vel_j) : pts_j;
  const Eigen::Matrix3d R_i = q_i.toRotationMatrix(), R_j = q_j.toRotationMatrix(), R_bc = q_bc.toRotationMatrix();

  const Eigen::Vector3d P_ci = pi / lambda;
  const Eigen::Vector3d P_bi = R_bc * P_ci + p_bc;
  const Eigen::Vector3d P_w = R_i * P_bi + p_i;
  const Eigen::Vector3d P_bj = R_j.transpose() * (P_w - p_j);
  const Eigen::Vector3d P_cj = R_bc.transpose() * (P_bj - p_bc);
  const double Z = P_cj.z();

  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = sqrt_info * (P_cj.head<2>() / Z - pj.head<2>());
  if (!r.allFinite()) return false;
  if (!jacobians) return true;

  Eigen::Matrix<double, 2, 3> reduce;
  reduce << 1.0 / Z, 0, -P_cj.x() / (Z * Z), 0, 1.0 / Z, -P_cj.y() / (Z * Z);
  reduce *= sqrt_info;
  const Eigen::Matrix3d R_cb_bwj = R_bc.transpose() * R_j.transpose();
  const Eigen::Matrix3d M = R_cb_bwj * R_i * R_bc;  // d P_cj / d P_ci

  if (jacobians[0]) {
    write_pose_jacobian(jacobians[0], reduce * R_cb_bwj, reduce * (-R_cb_bwj * R_i * so3::skew(P_bi)), q_i);
  }
  if (jacobians[1]) {
    write_pose_jacobian(jacobians[1], -reduce * R_cb_bwj, reduce * (R_bc.transpose() * so3::skew(P_bj)), q_j);
  }
  if (jacobians[2]) {
    write_pose_jacobian(jacobians[2], reduce * (R_cb_bwj * R_i - R_bc.transpose()),
                        reduce * (-M * so3::skew(P_ci) + so3::skew(P_cj)), q_bc);
  }
  if (jacobians[3]) {
    Eigen::Map<Eigen::Vector2d> J_lambda(jacobians[3]);
    J_lambda = reduce * (M * pi) * (-1.0 / (lambda * lambda));
  }
  if (td && jacobians[4]) {
    Eigen::Map<Eigen::Vector2d> J_td(jacobians[4]);
    J_td = reduce * (M * vel_i) * (-1.0 / lambda) + sqrt_info * vel_j.head<2>();
  }
  return true;
}

}  // namespace projection_detail

/// Reprojection of an inverse-depth feature from camera i into camera j with the camera-IMU time offset
/// (VINS-Mono's ProjectionTdFactor without its rolling-shutter term). Blocks: pose_i (7), pose_j (7),
/// T_b_c (7), inverse depth (1), td (1).
class ProjectionTdFactor : public ceres::SizedCostFunction<2, 7, 7, 7, 1, 1> {
 public:
  /// pts_i, pts_j: normalized points (x, y, 1) in cameras i and j; velocity_i, velocity_j: their
  /// velocities on the normalized plane (1/s); td_i, td_j: td when frames i and j were added (s).
  ProjectionTdFactor(const Eigen::Vector3d& pts_i, const Eigen::Vector3d& pts_j, const Eigen::Vector2d& velocity_i,
                     const Eigen::Vector2d& velocity_j, double td_i, double td_j,
                     double sqrt_info = kProjectionSqrtInfo)
      : pts_i_(pts_i), pts_j_(pts_j), vel_i_(velocity_i.x(), velocity_i.y(), 0.0),
        vel_j_(velocity_j.x(), velocity_j.y(), 0.0), td_i_(td_i), td_j_(td_j), sqrt_info_(sqrt_info) {}

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    return projection_detail::evaluate(pts_i_, pts_j_, vel_i_, vel_j_, td_i_, td_j_, sqrt_info_, parameters,
                                       parameters[4], residuals, jacobians);
  }

  double sqrt_info() const { return sqrt_info_; }

 private:
  Eigen::Vector3d pts_i_, pts_j_, vel_i_, vel_j_;
  double td_i_, td_j_, sqrt_info_;
};

/// The same reprojection without time offset (VINS-Mono's ProjectionFactor). Blocks: pose_i (7),
/// pose_j (7), T_b_c (7), inverse depth (1).
class ProjectionFactor : public ceres::SizedCostFunction<2, 7, 7, 7, 1> {
 public:
  ProjectionFactor(const Eigen::Vector3d& pts_i, const Eigen::Vector3d& pts_j, double sqrt_info = kProjectionSqrtInfo)
      : pts_i_(pts_i), pts_j_(pts_j), sqrt_info_(sqrt_info) {}

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
    return projection_detail::evaluate(pts_i_, pts_j_, zero, zero, 0.0, 0.0, sqrt_info_, parameters, nullptr,
                                       residuals, jacobians);
  }

  double sqrt_info() const { return sqrt_info_; }

 private:
  Eigen::Vector3d pts_i_, pts_j_;
  double sqrt_info_;
};

/// The residual of ProjectionTdFactor as a templated functor, for ceres::AutoDiffCostFunction<
/// ProjectionTdResidual, 2, 7, 7, 7, 1, 1> (tests, prototypes). Its ambient Jacobian is the derivative
/// of a rotation-matrix formula valid for unit quaternions, so it agrees with ProjectionTdFactor after
/// multiplication by the PlusJacobian (in the tangent space), not column by column.
struct ProjectionTdResidual {
  Eigen::Vector3d pts_i, pts_j;
  Eigen::Vector2d velocity_i, velocity_j;
  double td_i = 0, td_j = 0, sqrt_info = kProjectionSqrtInfo;

  template <class T>
  bool operator()(const T* pose_i, const T* pose_j, const T* ex, const T* inv_depth, const T* td, T* residual) const {
    using V3 = Eigen::Matrix<T, 3, 1>;
    const Eigen::Map<const V3> p_i(pose_i), p_j(pose_j), p_bc(ex);
    const Eigen::Map<const Eigen::Quaternion<T>> q_i(pose_i + 3), q_j(pose_j + 3), q_bc(ex + 3);
    V3 pi = pts_i.cast<T>(), pj = pts_j.cast<T>();
    const T dti = td[0] - T(td_i), dtj = td[0] - T(td_j);
    pi.x() -= dti * T(velocity_i.x());
    pi.y() -= dti * T(velocity_i.y());
    pj.x() -= dtj * T(velocity_j.x());
    pj.y() -= dtj * T(velocity_j.y());
    const V3 P_ci = pi / inv_depth[0];
    const V3 P_w = q_i * (q_bc * P_ci + p_bc) + p_i;
    const V3 P_cj = q_bc.conjugate() * (q_j.conjugate() * (P_w - p_j) - p_bc);
    residual[0] = T(sqrt_info) * (P_cj.x() / P_cj.z() - pj.x());
    residual[1] = T(sqrt_info) * (P_cj.y() / P_cj.z() - pj.y());
    return true;
  }
};

}  // namespace roft::estimator
