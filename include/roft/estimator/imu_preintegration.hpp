// roft/estimator/imu_preintegration.hpp — IMU preintegration between two frames (VINS-Mono's
// IntegrationBase): midpoint integration, the 15x15 Jacobian and covariance, first-order bias
// correction, repropagation, and the 15-dim residual of the IMU factor.
//
// Frames and units: B_k is the body (= IMU) frame at sample k, B_i the body at the first sample of
// the interval (frame i), W the world. Measurements are in the IMU frame: acc [m/s²] specific force
// (gravity included), gyr [rad/s]; biases ba [m/s²], bg [rad/s]; dt [s].
//
// The preintegrated quantities (the motion of B relative to B_i, gravity left out) are
//   δp = ∫∫ R_bi_b (acc - ba) dt²,   δv = ∫ R_bi_b (acc - ba) dt,   δq = q_bi_b(T),   q̇ = ½ q ⊗ (gyr - bg)
// integrated with the midpoint rule, VINS-Mono's midPointIntegration, from sample k (acc0, gyr0) to
// sample k+1 (acc1, gyr1), Δt apart, at the linearization biases (ba, bg):
//   ω     = ½ (gyr0 + gyr1) - bg
//   δq'   = δq ⊗ Exp(ω Δt)                      (VINS-Mono: δq ⊗ [1, ωΔt/2], normalized; equal to O(Δt³))
//   a     = ½ (R(δq) (acc0 - ba) + R(δq') (acc1 - ba))
//   δp'   = δp + δv Δt + ½ a Δt²,   δv' = δv + a Δt
//
// Error state (15, this order everywhere: O_P, O_R, O_V, O_BA, O_BG):
//   x = [δp (3, m), δθ (3, rad), δv (3, m/s), δba (3, m/s²), δbg (3, rad/s)]
// with the rotation perturbed on the right, δq_true = δq ⊗ Exp(δθ). One step is x' = F x + V n with
// n = [n_a0, n_g0, n_a1, n_g1, n_ba, n_bg] (18) and, writing R0 = R(δq), R1 = R(δq'),
// a0 = acc0 - ba, a1 = acc1 - ba, R_inc = R(Exp(ωΔt)), J_r = J_r(ωΔt) (the right Jacobian):
//   F_pθ  = -¼Δt² (R0 [a0]× + R1 [a1]× R_incᵀ)   F_pv = Δt I   F_pba = -¼Δt² (R0 + R1)
//   F_pbg = ¼Δt³ R1 [a1]× J_r
//   F_θθ  = R_incᵀ                                 F_θbg = -Δt J_r
//   F_vθ  = -½Δt (R0 [a0]× + R1 [a1]× R_incᵀ)     F_vba = -½Δt (R0 + R1)   F_vbg = ½Δt² R1 [a1]× J_r
//   (identity on the diagonal)
//   V_p,a0 = ¼Δt² R0   V_p,a1 = ¼Δt² R1   V_p,g0 = V_p,g1 = -⅛Δt³ R1 [a1]× J_r
//   V_θ,g0 = V_θ,g1 = ½Δt J_r
//   V_v,a0 = ½Δt R0    V_v,a1 = ½Δt R1    V_v,g0 = V_v,g1 = -¼Δt² R1 [a1]× J_r
//   V_ba,nba = Δt I    V_bg,nbg = Δt I
// F and V are the exact derivatives of the discrete step above; VINS-Mono's are their first-order
// expansions in Δt (I - [ω]×Δt for R_incᵀ, I for J_r); the difference is O((|ω|Δt)²) per step.
// Propagation: J' = F J (J_0 = I), P' = F P Fᵀ + V Q Vᵀ (P_0 = 0), Q from ImuNoise (imu_noise.hpp).
//
// Bias correction (first order, the blocks of J w.r.t. the linearization biases):
//   δp(ba, bg) ≈ δp + J_p,ba Δba + J_p,bg Δbg,   δv likewise,   δq(bg) ≈ δq ⊗ Exp(J_θ,bg Δbg)
// with Δb = b - b_lin. When the estimate moves far from b_lin (VINS-Mono's commented-out thresholds:
// |Δba| > 0.1 m/s², |Δbg| > 0.01 rad/s; bias_moved_far), call repropagate(ba, bg).
//
// Residual (15, evaluate), states i and j at the interval's first and last sample, T = sum_dt():
//   r_p  = R_w_biᵀ (p_w_bj - p_w_bi - v_w_i T - ½ g_w T²) - δp(ba_i, bg_i)
//   r_θ  = 2 vec(δq(bg_i)⁻¹ ⊗ q_w_bi⁻¹ ⊗ q_w_bj)        (sign chosen so that the scalar part is >= 0)
//   r_v  = R_w_biᵀ (v_w_j - v_w_i - g_w T) - δv(ba_i, bg_i)
//   r_ba = ba_j - ba_i,   r_bg = bg_j - bg_i
// g_w is the gravity vector in W (0, 0, -g_norm) for a z-up world; VINS-Mono writes G = -g_w.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/estimator/imu_noise.hpp"
#include "roft/estimator/pose_manifold.hpp"

namespace roft::estimator {

class ImuPreintegration {
 public:
  static constexpr int O_P = 0, O_R = 3, O_V = 6, O_BA = 9, O_BG = 12;
  using Vector15 = Eigen::Matrix<double, 15, 1>;
  using Matrix15 = Eigen::Matrix<double, 15, 15>;

  /// One integration step's end sample: dt [s] since the previous sample, acc [m/s²], gyr [rad/s].
  struct Sample {
    double dt = 0;
    Eigen::Vector3d acc = Eigen::Vector3d::Zero(), gyr = Eigen::Vector3d::Zero();
  };

  /// Starts at the sample acc0 [m/s²], gyr0 [rad/s] (frame i's), linearized at the biases ba
  /// [m/s²], bg [rad/s]. Throws roft::Error for a non-finite input or an invalid ImuNoise.
  ImuPreintegration(const Eigen::Vector3d& acc0, const Eigen::Vector3d& gyr0, const Eigen::Vector3d& ba,
                    const Eigen::Vector3d& bg, const ImuNoise& noise)
      : acc_first_(acc0), gyr_first_(gyr0), noise_(noise) {
    noise_.validate();
    require(acc0.allFinite() && gyr0.allFinite(), "ImuPreintegration: the first sample (acc, gyr) is not finite");
    require(ba.allFinite() && bg.allFinite(), "ImuPreintegration: the linearization biases (ba, bg) are not finite");
    reset(ba, bg);
  }

  /// Integrates one more sample, dt [s] after the previous one. Throws roft::Error naming the sample
  /// (1 is the first after the constructor's) unless dt > 0 and everything is finite.
  void push_back(double dt, const Eigen::Vector3d& acc, const Eigen::Vector3d& gyr) {
    const std::size_t k = samples_.size() + 1;
    if (!(std::isfinite(dt) && dt > 0)) {
      std::ostringstream msg;
      msg << "ImuPreintegration::push_back: sample " << k << " (" << sum_dt_ << " s after the first) has dt = " << dt
          << " s, expected dt > 0 (strictly increasing timestamps)";
      throw Error(msg.str());
    }
    require(acc.allFinite() && gyr.allFinite(),
            "ImuPreintegration::push_back: sample " + std::to_string(k) + " has a non-finite acc or gyr");
    samples_.push_back({dt, acc, gyr});
    propagate(dt, acc, gyr);
  }

  /// Integrates every sample again from the first at new linearization biases (resets J and P).
  void repropagate(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) {
    require(ba.allFinite() && bg.allFinite(), "ImuPreintegration::repropagate: the biases (ba, bg) are not finite");
    reset(ba, bg);
    for (const Sample& s : samples_) propagate(s.dt, s.acc, s.gyr);
  }

  /// Whether first-order correction is no longer trusted: |ba - ba_lin| > ba_limit [m/s²] or
  /// |bg - bg_lin| > bg_limit [rad/s] (defaults: VINS-Mono's).
  bool bias_moved_far(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg, double ba_limit = 0.10,
                      double bg_limit = 0.01) const {
    return (ba - ba_).norm() > ba_limit || (bg - bg_).norm() > bg_limit;
  }

  /// δp, δv, δq corrected to first order for the biases (ba, bg); see the header's top.
  Eigen::Vector3d corrected_delta_p(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) const {
    return delta_p_ + J_.block<3, 3>(O_P, O_BA) * (ba - ba_) + J_.block<3, 3>(O_P, O_BG) * (bg - bg_);
  }
  Eigen::Vector3d corrected_delta_v(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) const {
    return delta_v_ + J_.block<3, 3>(O_V, O_BA) * (ba - ba_) + J_.block<3, 3>(O_V, O_BG) * (bg - bg_);
  }
  Eigen::Quaterniond corrected_delta_q(const Eigen::Vector3d& bg) const {
    return delta_q_ * so3::exp(J_.block<3, 3>(O_R, O_BG) * (bg - bg_));
  }

  /// The 15-dim residual (unweighted) between states i and j; layout and formulas at the header's
  /// top. Quaternions unit; g_w the world gravity vector [m/s²].
  Vector15 evaluate(const Eigen::Vector3d& p_w_bi, const Eigen::Quaterniond& q_w_bi, const Eigen::Vector3d& v_w_i,
                    const Eigen::Vector3d& ba_i, const Eigen::Vector3d& bg_i, const Eigen::Vector3d& p_w_bj,
                    const Eigen::Quaterniond& q_w_bj, const Eigen::Vector3d& v_w_j, const Eigen::Vector3d& ba_j,
                    const Eigen::Vector3d& bg_j, const Eigen::Vector3d& g_w) const {
    const double T = sum_dt_;
    const Eigen::Matrix3d R_bi_w = q_w_bi.toRotationMatrix().transpose();
    Vector15 r;
    r.segment<3>(O_P) = R_bi_w * (p_w_bj - p_w_bi - v_w_i * T - 0.5 * g_w * T * T) - corrected_delta_p(ba_i, bg_i);
    r.segment<3>(O_R) = rotation_residual(q_w_bi, bg_i, q_w_bj);
    r.segment<3>(O_V) = R_bi_w * (v_w_j - v_w_i - g_w * T) - corrected_delta_v(ba_i, bg_i);
    r.segment<3>(O_BA) = ba_j - ba_i;
    r.segment<3>(O_BG) = bg_j - bg_i;
    return r;
  }

  /// r_θ = 2 vec(e), e = δq(bg_i)⁻¹ ⊗ q_w_bi⁻¹ ⊗ q_w_bj with e's sign making e.w() >= 0.
  Eigen::Vector3d rotation_residual(const Eigen::Quaterniond& q_w_bi, const Eigen::Vector3d& bg_i,
                                    const Eigen::Quaterniond& q_w_bj) const {
    const Eigen::Quaterniond e = corrected_delta_q(bg_i).conjugate() * (q_w_bi.conjugate() * q_w_bj);
    return (e.w() < 0 ? -2.0 : 2.0) * e.vec();
  }

  /// S with Sᵀ S = P⁻¹: the upper Cholesky factor of the information P⁻¹ (VINS-Mono's
  /// LLT(P⁻¹).matrixL()ᵀ). Throws roft::Error if P is not positive definite (no sample yet, or a
  /// single one: δp and δv are then almost perfectly correlated).
  Matrix15 sqrt_information() const {
    const Eigen::LLT<Matrix15> llt_p(P_);
    if (llt_p.info() == Eigen::Success) {
      Matrix15 info = llt_p.solve(Matrix15::Identity());
      info = 0.5 * (info + info.transpose());
      const Eigen::LLT<Matrix15> llt_info(info);
      if (llt_info.info() == Eigen::Success) return llt_info.matrixU();
    }
    std::ostringstream msg;
    msg << "ImuPreintegration: the covariance over " << samples_.size() << " steps (" << sum_dt_
        << " s) is not positive definite, expected at least 2 steps of dt > 0 and noise values > 0";
    throw Error(msg.str());
  }

  const Eigen::Vector3d& delta_p() const { return delta_p_; }      ///< [m], in B_i
  const Eigen::Quaterniond& delta_q() const { return delta_q_; }   ///< q_bi_bj
  const Eigen::Vector3d& delta_v() const { return delta_v_; }      ///< [m/s], in B_i
  const Matrix15& jacobian() const { return J_; }                  ///< d x_j / d x_i, x = error state
  const Matrix15& covariance() const { return P_; }                ///< of the error state
  double sum_dt() const { return sum_dt_; }                        ///< T [s]
  const Eigen::Vector3d& linearized_ba() const { return ba_; }     ///< [m/s²]
  const Eigen::Vector3d& linearized_bg() const { return bg_; }     ///< [rad/s]
  const Eigen::Vector3d& first_acc() const { return acc_first_; }  ///< the constructor's sample
  const Eigen::Vector3d& first_gyr() const { return gyr_first_; }
  const std::vector<Sample>& samples() const { return samples_; }  ///< every push_back, in order
  const ImuNoise& noise() const { return noise_; }

 private:
  void reset(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) {
    ba_ = ba;
    bg_ = bg;
    acc0_ = acc_first_;
    gyr0_ = gyr_first_;
    sum_dt_ = 0;
    delta_p_.setZero();
    delta_v_.setZero();
    delta_q_.setIdentity();
    J_.setIdentity();
    P_.setZero();
  }

  void propagate(double dt, const Eigen::Vector3d& acc1, const Eigen::Vector3d& gyr1) {
    using Eigen::Matrix3d;
    const Eigen::Vector3d w = 0.5 * (gyr0_ + gyr1) - bg_, wdt = w * dt;
    const Eigen::Quaterniond q_inc = so3::exp(wdt);
    const Eigen::Quaterniond q1 = (delta_q_ * q_inc).normalized();
    const Matrix3d R0 = delta_q_.toRotationMatrix(), R1 = q1.toRotationMatrix();
    const Matrix3d R_inc_T = q_inc.toRotationMatrix().transpose(), Jr = so3::right_jacobian(wdt);
    const Eigen::Vector3d a0 = acc0_ - ba_, a1 = acc1 - ba_;
    const Eigen::Vector3d a = 0.5 * (R0 * a0 + R1 * a1);

    const Matrix3d R0_a0x = R0 * so3::skew(a0), R1_a1x = R1 * so3::skew(a1);
    const Matrix3d d_theta = R0_a0x + R1_a1x * R_inc_T;  // -d(2a)/dδθ
    const Matrix3d R1_a1x_Jr = R1_a1x * Jr;
    const double dt2 = dt * dt, dt3 = dt2 * dt;
    Matrix15 F = Matrix15::Identity();
    F.block<3, 3>(O_P, O_R) = -0.25 * dt2 * d_theta;
    F.block<3, 3>(O_P, O_V) = dt * Matrix3d::Identity();
    F.block<3, 3>(O_P, O_BA) = -0.25 * dt2 * (R0 + R1);
    F.block<3, 3>(O_P, O_BG) = 0.25 * dt3 * R1_a1x_Jr;
    F.block<3, 3>(O_R, O_R) = R_inc_T;
    F.block<3, 3>(O_R, O_BG) = -dt * Jr;
    F.block<3, 3>(O_V, O_R) = -0.5 * dt * d_theta;
    F.block<3, 3>(O_V, O_BA) = -0.5 * dt * (R0 + R1);
    F.block<3, 3>(O_V, O_BG) = 0.5 * dt2 * R1_a1x_Jr;

    Eigen::Matrix<double, 15, 18> V = Eigen::Matrix<double, 15, 18>::Zero();
    V.block<3, 3>(O_P, 0) = 0.25 * dt2 * R0;
    V.block<3, 3>(O_P, 3) = -0.125 * dt3 * R1_a1x_Jr;
    V.block<3, 3>(O_P, 6) = 0.25 * dt2 * R1;
    V.block<3, 3>(O_P, 9) = V.block<3, 3>(O_P, 3);
    V.block<3, 3>(O_R, 3) = 0.5 * dt * Jr;
    V.block<3, 3>(O_R, 9) = 0.5 * dt * Jr;
    V.block<3, 3>(O_V, 0) = 0.5 * dt * R0;
    V.block<3, 3>(O_V, 3) = -0.25 * dt2 * R1_a1x_Jr;
    V.block<3, 3>(O_V, 6) = 0.5 * dt * R1;
    V.block<3, 3>(O_V, 9) = V.block<3, 3>(O_V, 3);
    V.block<3, 3>(O_BA, 12) = dt * Matrix3d::Identity();
    V.block<3, 3>(O_BG, 15) = dt * Matrix3d::Identity();

    const Eigen::Matrix<double, 18, 1> q = noise_.step_covariance_diagonal(dt);
    J_ = F * J_;
    P_ = F * P_ * F.transpose() + V * q.asDiagonal() * V.transpose();
    P_ = 0.5 * (P_ + P_.transpose());

    delta_p_ += delta_v_ * dt + 0.5 * a * dt2;
    delta_v_ += a * dt;
    delta_q_ = q1;
    sum_dt_ += dt;
    acc0_ = acc1;
    gyr0_ = gyr1;
  }

  Eigen::Vector3d acc_first_, gyr_first_;  // the constructor's sample (repropagation starts there)
  Eigen::Vector3d acc0_, gyr0_;            // the last sample integrated
  Eigen::Vector3d ba_, bg_;                // linearization biases
  ImuNoise noise_;
  double sum_dt_ = 0;
  Eigen::Vector3d delta_p_, delta_v_;
  Eigen::Quaterniond delta_q_;
  Matrix15 J_, P_;
  std::vector<Sample> samples_;
};

}  // namespace roft::estimator
