// roft/estimator/imu_factor.hpp — VINS-Mono's IMU factor: the preintegration residual between two
// consecutive frames, whitened, with analytic Jacobians.
//
// Parameter blocks (Eigen storage; quaternions xyzw, Hamilton, unit — PoseManifold keeps them so):
//   0 pose_i         [p_w_bi (3, m), q_w_bi (4)]
//   1 speed_bias_i   [v_w_i (3, m/s), ba_i (3, m/s²), bg_i (3, rad/s)]
//   2 pose_j         [p_w_bj, q_w_bj]
//   3 speed_bias_j   [v_w_j, ba_j, bg_j]
// Residual (15): S r, with r the preintegration's residual (imu_preintegration.hpp, layout
// [r_p, r_θ, r_v, r_ba, r_bg]) and S = LLT(P⁻¹)ᵀ its square-root information (Sᵀ S = P⁻¹).
//
// Jacobians of r (then S ·), T = sum_dt, R_i = R(q_w_bi), pose tangents [δp (world), δθ (body)]
// (q ⊗ Exp(δθ), PoseManifold), Δb = b_i - b_lin, θ_c = J_θ,bg Δbg, δq_c = δq ⊗ Exp(θ_c),
// e = δq_c⁻¹ ⊗ q_w_bi⁻¹ ⊗ q_w_bj, s = sign(e.w) (r_θ = 2 s vec(e)), L(·)/R(·) the 4x4 left/right
// quaternion-product matrices (xyzw, so3::left_matrix/right_matrix), [M]_33 the top-left 3x3 block:
//   d r_p / d(δp_i, δθ_i)  = [-R_iᵀ,  [R_iᵀ (p_j - p_i - v_i T - ½ g_w T²)]×]
//   d r_θ / dδθ_i          = -s [L(δq_c⁻¹) R(q_w_bi⁻¹ ⊗ q_w_bj)]_33
//   d r_v / dδθ_i          = [R_iᵀ (v_j - v_i - g_w T)]×
//   d r_p / d(v_i, ba_i, bg_i) = [-R_iᵀ T, -J_p,ba, -J_p,bg]
//   d r_v / d(v_i, ba_i, bg_i) = [-R_iᵀ,   -J_v,ba, -J_v,bg]
//   d r_θ / d bg_i         = 2 s [R(δq⁻¹ ⊗ q_w_bi⁻¹ ⊗ q_w_bj)]_{0..2,:} C d Exp/dθ(θ_c) J_θ,bg,  C = diag(-1,-1,-1,1)
//                            (VINS-Mono: the same to first order in θ_c, -[L(q_j⁻¹ q_i δq_c)]_33 J_θ,bg)
//   d r_ba / d ba_i = -I,  d r_bg / d bg_i = -I
//   d r_p / dδp_j = R_iᵀ,  d r_θ / dδθ_j = s [L(e)]_33,  d r_v / d v_j = R_iᵀ,  d r_ba/d ba_j = d r_bg/d bg_j = I
// The pose blocks' Jacobians go to Ceres in ambient form J_t · PoseManifold::MinusJacobian (7 columns;
// see pose_manifold.hpp: Ceres' J_ambient · PlusJacobian is then exactly the tangent Jacobian above).
// The speed-bias blocks are Euclidean.
//
// The factor keeps a copy of the preintegration made at construction (the estimator builds a new
// factor after push_back or repropagate, as VINS-Mono builds its problem afresh for each solve).
#pragma once

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "roft/estimator/imu_preintegration.hpp"
#include "roft/estimator/pose_manifold.hpp"

namespace roft::estimator {

class ImuFactor final : public ceres::SizedCostFunction<15, 7, 9, 7, 9> {
 public:
  using Vector15 = ImuPreintegration::Vector15;
  using Matrix15 = ImuPreintegration::Matrix15;

  /// g_w: the world gravity vector [m/s²]. Throws roft::Error if the preintegration's covariance is
  /// not positive definite (fewer than two samples).
  ImuFactor(const ImuPreintegration& preintegration, const Eigen::Vector3d& g_w)
      : pre_(preintegration), g_w_(g_w), sqrt_info_(preintegration.sqrt_information()) {}

  /// With g_w = (0, 0, -g_norm) from the preintegration's ImuNoise.
  explicit ImuFactor(const ImuPreintegration& preintegration)
      : ImuFactor(preintegration, preintegration.noise().gravity_w()) {}

  const ImuPreintegration& preintegration() const { return pre_; }
  const Eigen::Vector3d& gravity_w() const { return g_w_; }
  const Matrix15& sqrt_information() const { return sqrt_info_; }

  /// The unweighted residual and its tangent Jacobians (pose blocks 15x6 [δp, δθ], speed-bias
  /// blocks 15x9); any Jacobian pointer may be null. Evaluate() whitens these and maps the pose
  /// blocks to ambient form.
  void evaluate_tangent(const double* const* parameters, Vector15& r, Eigen::Matrix<double, 15, 6>* J_pose_i,
                        Eigen::Matrix<double, 15, 9>* J_sb_i, Eigen::Matrix<double, 15, 6>* J_pose_j,
                        Eigen::Matrix<double, 15, 9>* J_sb_j) const {
    using Eigen::Map;
    using Eigen::Matrix3d;
    using Eigen::Vector3d;
    constexpr int P = ImuPreintegration::O_P, R = ImuPreintegration::O_R, V = ImuPreintegration::O_V,
                  BA = ImuPreintegration::O_BA, BG = ImuPreintegration::O_BG;
    const Map<const Vector3d> p_i(parameters[0]), v_i(parameters[1]), ba_i(parameters[1] + 3), bg_i(parameters[1] + 6);
    const Map<const Vector3d> p_j(parameters[2]), v_j(parameters[3]), ba_j(parameters[3] + 3), bg_j(parameters[3] + 6);
    const Map<const Eigen::Quaterniond> q_i(parameters[0] + 3), q_j(parameters[2] + 3);
    r = pre_.evaluate(p_i, q_i, v_i, ba_i, bg_i, p_j, q_j, v_j, ba_j, bg_j, g_w_);
    if (!J_pose_i && !J_sb_i && !J_pose_j && !J_sb_j) return;

    const ImuPreintegration::Matrix15& J = pre_.jacobian();
    const double T = pre_.sum_dt();
    const Matrix3d R_i_T = q_i.toRotationMatrix().transpose();
    const Vector3d theta_c = J.block<3, 3>(R, BG) * (bg_i - pre_.linearized_bg());
    const Eigen::Quaterniond dq_c = pre_.delta_q() * so3::exp(theta_c);
    const Eigen::Quaterniond q_ij = q_i.conjugate() * q_j;
    const Eigen::Quaterniond e = dq_c.conjugate() * q_ij;
    const double s = e.w() < 0 ? -1.0 : 1.0;

    if (J_pose_i) {
      auto& Jp = *J_pose_i;
      Jp.setZero();
      Jp.block<3, 3>(P, 0) = -R_i_T;
      Jp.block<3, 3>(P, 3) = so3::skew(Vector3d(R_i_T * (p_j - p_i - v_i * T - 0.5 * g_w_ * T * T)));
      Jp.block<3, 3>(R, 3) =
          -s * (so3::left_matrix(dq_c.conjugate()) * so3::right_matrix(q_ij)).topLeftCorner<3, 3>();
      Jp.block<3, 3>(V, 3) = so3::skew(Vector3d(R_i_T * (v_j - v_i - g_w_ * T)));
    }
    if (J_sb_i) {
      auto& Js = *J_sb_i;
      Js.setZero();
      Js.block<3, 3>(P, 0) = -R_i_T * T;
      Js.block<3, 3>(P, 3) = -J.block<3, 3>(P, BA);
      Js.block<3, 3>(P, 6) = -J.block<3, 3>(P, BG);
      const Eigen::Quaterniond B = pre_.delta_q().conjugate() * q_ij;
      const Eigen::Vector4d conj(-1.0, -1.0, -1.0, 1.0);
      Js.block<3, 3>(R, 6) = 2.0 * s * so3::right_matrix(B).topRows<3>() * conj.asDiagonal() *
                             so3::exp_jacobian(theta_c) * J.block<3, 3>(R, BG);
      Js.block<3, 3>(V, 0) = -R_i_T;
      Js.block<3, 3>(V, 3) = -J.block<3, 3>(V, BA);
      Js.block<3, 3>(V, 6) = -J.block<3, 3>(V, BG);
      Js.block<3, 3>(BA, 3) = -Matrix3d::Identity();
      Js.block<3, 3>(BG, 6) = -Matrix3d::Identity();
    }
    if (J_pose_j) {
      auto& Jp = *J_pose_j;
      Jp.setZero();
      Jp.block<3, 3>(P, 0) = R_i_T;
      Jp.block<3, 3>(R, 3) = s * so3::left_matrix(e).topLeftCorner<3, 3>();
    }
    if (J_sb_j) {
      auto& Js = *J_sb_j;
      Js.setZero();
      Js.block<3, 3>(V, 0) = R_i_T;
      Js.block<3, 3>(BA, 3) = Matrix3d::Identity();
      Js.block<3, 3>(BG, 6) = Matrix3d::Identity();
    }
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    Vector15 r;
    Eigen::Matrix<double, 15, 6> J_pose_i, J_pose_j;
    Eigen::Matrix<double, 15, 9> J_sb_i, J_sb_j;
    const bool want = jacobians != nullptr;
    evaluate_tangent(parameters, r, want && jacobians[0] ? &J_pose_i : nullptr,
                     want && jacobians[1] ? &J_sb_i : nullptr, want && jacobians[2] ? &J_pose_j : nullptr,
                     want && jacobians[3] ? &J_sb_j : nullptr);
    Eigen::Map<Vector15> res(residuals);
    res = sqrt_info_ * r;
    if (!want) return true;
    using SpeedBiasJacobian = Eigen::Matrix<double, 15, 9, Eigen::RowMajor>;
    if (jacobians[0]) {
      const Eigen::Matrix<double, 15, 6> W = sqrt_info_ * J_pose_i;
      PoseManifold::ambient_jacobian<15>(W, Eigen::Map<const Eigen::Quaterniond>(parameters[0] + 3), jacobians[0]);
    }
    if (jacobians[1]) {
      Eigen::Map<SpeedBiasJacobian> J(jacobians[1]);
      J = sqrt_info_ * J_sb_i;
    }
    if (jacobians[2]) {
      const Eigen::Matrix<double, 15, 6> W = sqrt_info_ * J_pose_j;
      PoseManifold::ambient_jacobian<15>(W, Eigen::Map<const Eigen::Quaterniond>(parameters[2] + 3), jacobians[2]);
    }
    if (jacobians[3]) {
      Eigen::Map<SpeedBiasJacobian> J(jacobians[3]);
      J = sqrt_info_ * J_sb_j;
    }
    return true;
  }

 private:
  ImuPreintegration pre_;
  Eigen::Vector3d g_w_;
  Matrix15 sqrt_info_;
};

}  // namespace roft::estimator
