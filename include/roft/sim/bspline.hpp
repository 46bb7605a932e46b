// roft/sim/bspline.hpp — a uniform cumulative B-spline on SE(3), split as a B-spline of positions
// in R³ and a cumulative B-spline of orientations on SO(3), with exact derivatives.
//
// Order k (degree k - 1; k = 4 cubic, k = 6 quintic), knot spacing Δt [s], spline time τ [s] from
// τ = 0. Segment i covers τ ∈ [i Δt, (i + 1) Δt) and uses control points i .. i + k - 1; with
// u = τ/Δt - i ∈ [0, 1) and U = [1, u, u², ..., u^(k-1)]ᵀ:
//   basis           B(u) = Mᵀ U,   M[n][j] = C(k-1, n)/(k-1)! Σ_{s=j}^{k-1} (-1)^(s-j) C(k, s-j) (k-s-1)^(k-1-n)
//   cumulative      λ_j(u) = Σ_{s>=j} B_s(u)   (λ_0 = 1)
//   position        p(τ) = Σ_j B_j(u) c_{i+j},  v = Σ B_j'(u) c / Δt,  a = Σ B_j''(u) c / Δt²
//   orientation     R_w_b(τ) = R_i Π_{j=1}^{k-1} A_j,   A_j = Exp(λ_j(u) d_j),   d_j = Log(R_{i+j-1}ᵀ R_{i+j})
//   body rate       ω_0 = 0,  ω_j = A_jᵀ ω_{j-1} + λ̇_j d_j                      (Ṙ = R [ω_b]×)
//   body ang. acc.  α_0 = 0,  α_j = A_jᵀ α_{j-1} + λ̈_j d_j + (A_jᵀ ω_{j-1}) × (λ̇_j d_j)
// (Sommer et al., "Efficient derivative computation for cumulative B-splines on Lie groups",
// CVPR 2020), with λ̇ = λ'/Δt, λ̈ = λ''/Δt². The spline is C^(k-2): a cubic's acceleration and
// angular rate are continuous, a quintic's jerk too. N control points give N - k + 1 segments.
// The control point c_m weighs most at τ = (m - (k - 2)/2) Δt (k even).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/so3.hpp"

namespace roft::sim {

/// The value and the first two derivatives (w.r.t. u) of the k basis functions at u, and of
/// their cumulative sums. Orders 2..8.
class UniformBasis {
 public:
  static constexpr int kMaxOrder = 8;

  explicit UniformBasis(int order = 4) : k_(order) {
    require(order >= 2 && order <= kMaxOrder,
            "UniformBasis: order " + std::to_string(order) + ", expected 2..8 (4 = cubic, 6 = quintic)");
    double fact = 1;
    for (int i = 2; i < k_; ++i) fact *= i;
    for (int n = 0; n < k_; ++n)
      for (int j = 0; j < k_; ++j) {
        double s = 0;
        for (int l = j; l < k_; ++l)
          s += ((l - j) % 2 ? -1.0 : 1.0) * binom(k_, l - j) * std::pow(double(k_ - l - 1), double(k_ - 1 - n));
        M_[n][j] = binom(k_ - 1, n) / fact * s;
      }
  }

  int order() const { return k_; }
  /// M[n][j]: coefficient of u^n in B_j.
  double M(int n, int j) const { return M_[n][j]; }

  /// B_j(u), B_j'(u), B_j''(u) for j < order() (d/du; divide by Δt, Δt² for time derivatives).
  void eval(double u, double* B, double* dB, double* ddB) const {
    double U[kMaxOrder], dU[kMaxOrder], ddU[kMaxOrder];
    for (int n = 0; n < k_; ++n) {
      U[n] = std::pow(u, n);
      dU[n] = n >= 1 ? n * std::pow(u, n - 1) : 0.0;
      ddU[n] = n >= 2 ? n * (n - 1) * std::pow(u, n - 2) : 0.0;
    }
    for (int j = 0; j < k_; ++j) {
      double b = 0, db = 0, ddb = 0;
      for (int n = 0; n < k_; ++n) b += M_[n][j] * U[n], db += M_[n][j] * dU[n], ddb += M_[n][j] * ddU[n];
      if (B) B[j] = b;
      if (dB) dB[j] = db;
      if (ddB) ddB[j] = ddb;
    }
  }

  /// The cumulative λ_j = Σ_{s>=j} B_s and its derivatives (λ_0 = 1, λ_0' = λ_0'' = 0).
  void eval_cumulative(double u, double* L, double* dL, double* ddL) const {
    double B[kMaxOrder], dB[kMaxOrder], ddB[kMaxOrder];
    eval(u, B, dB, ddB);
    double s = 0, ds = 0, dds = 0;
    for (int j = k_ - 1; j >= 0; --j) {
      s += B[j], ds += dB[j], dds += ddB[j];
      L[j] = s, dL[j] = ds, ddL[j] = dds;
    }
  }

 private:
  static double binom(int n, int r) {
    if (r < 0 || r > n) return 0;
    double c = 1;
    for (int i = 1; i <= r; ++i) c = c * (n - r + i) / i;
    return c;
  }
  int k_;
  std::array<std::array<double, kMaxOrder>, kMaxOrder> M_{};
};

/// A pose and its time derivatives. Frames: W world (z up, gravity (0, 0, -g)), B body (= IMU).
struct PoseDerivatives {
  Eigen::Isometry3d T_w_b = Eigen::Isometry3d::Identity();  ///< body pose in W: p_w = T_w_b p_b [m]
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();            ///< velocity of B's origin in W [m/s]
  Eigen::Vector3d a_w = Eigen::Vector3d::Zero();            ///< acceleration in W [m/s²]
  Eigen::Vector3d w_b = Eigen::Vector3d::Zero();            ///< angular velocity in B [rad/s]
  Eigen::Vector3d dw_b = Eigen::Vector3d::Zero();           ///< angular acceleration in B [rad/s²]
};

/// The SE(3) spline of the header's top: positions c_m [m] and orientations R_m (body to W).
class SE3Spline {
 public:
  SE3Spline() = default;
  /// Control points (same count N >= order), knot spacing dt [s] > 0.
  SE3Spline(int order, double dt, std::vector<Eigen::Vector3d> positions, std::vector<Eigen::Matrix3d> rotations)
      : basis_(order), dt_(dt), pos_(std::move(positions)), rot_(std::move(rotations)) {
    require(dt > 0 && std::isfinite(dt), "SE3Spline: knot spacing " + std::to_string(dt) + " s, expected > 0");
    require(pos_.size() == rot_.size() && pos_.size() >= static_cast<std::size_t>(order),
            "SE3Spline: " + std::to_string(pos_.size()) + " positions and " + std::to_string(rot_.size()) +
                " rotations, expected the same count >= the order " + std::to_string(order));
    update_deltas();
  }

  int order() const { return basis_.order(); }
  double dt() const { return dt_; }
  int num_segments() const { return static_cast<int>(pos_.size()) - order() + 1; }
  /// The end of the spline's time [s]; it starts at τ = 0.
  double duration() const { return num_segments() * dt_; }
  const std::vector<Eigen::Vector3d>& positions() const { return pos_; }
  const std::vector<Eigen::Matrix3d>& rotations() const { return rot_; }
  const UniformBasis& basis() const { return basis_; }

  /// Replaces control rotations (same count); recomputes the deltas d_m.
  void set_rotations(std::vector<Eigen::Matrix3d> r) {
    require(r.size() == rot_.size(), "SE3Spline::set_rotations: count changed");
    rot_ = std::move(r);
    update_deltas();
  }
  void set_positions(std::vector<Eigen::Vector3d> p) {
    require(p.size() == pos_.size(), "SE3Spline::set_positions: count changed");
    pos_ = std::move(p);
  }

  /// Segment index and u of time tau [s], clamped to the spline's range.
  void locate(double tau, int& i, double& u) const {
    const double s = tau / dt_;
    i = static_cast<int>(std::floor(s));
    i = std::clamp(i, 0, num_segments() - 1);
    u = s - i;
  }

  /// Pose and derivatives at tau [s] in [0, duration()] (extrapolates the end segments outside).
  PoseDerivatives eval(double tau) const {
    const int k = order();
    int i;
    double u;
    locate(tau, i, u);
    double B[UniformBasis::kMaxOrder], dB[UniformBasis::kMaxOrder], ddB[UniformBasis::kMaxOrder];
    basis_.eval(u, B, dB, ddB);
    PoseDerivatives out;
    Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = p, a = p;
    for (int j = 0; j < k; ++j) {
      p += B[j] * pos_[i + j];
      v += dB[j] * pos_[i + j];
      a += ddB[j] * pos_[i + j];
    }
    out.v_w = v / dt_;
    out.a_w = a / (dt_ * dt_);
    double L[UniformBasis::kMaxOrder], dL[UniformBasis::kMaxOrder], ddL[UniformBasis::kMaxOrder];
    basis_.eval_cumulative(u, L, dL, ddL);
    Eigen::Matrix3d R = rot_[i];
    Eigen::Vector3d w = Eigen::Vector3d::Zero(), al = w;
    for (int j = 1; j < k; ++j) {
      const Eigen::Vector3d& d = delta_[i + j];
      const Eigen::Matrix3d A = so3::exp(L[j] * d).toRotationMatrix();
      const Eigen::Vector3d wd = (dL[j] / dt_) * d;
      const Eigen::Vector3d Aw = A.transpose() * w;
      al = A.transpose() * al + (ddL[j] / (dt_ * dt_)) * d + Aw.cross(wd);
      w = Aw + wd;
      R = R * A;
    }
    out.T_w_b.linear() = R;
    out.T_w_b.translation() = p;
    out.w_b = w;
    out.dw_b = al;
    return out;
  }

 private:
  void update_deltas() {
    delta_.assign(rot_.size(), Eigen::Vector3d::Zero());
    for (std::size_t m = 1; m < rot_.size(); ++m)
      delta_[m] = so3::log(Eigen::Quaterniond(rot_[m - 1].transpose() * rot_[m]));
  }

  UniformBasis basis_{4};
  double dt_ = 0.1;
  std::vector<Eigen::Vector3d> pos_;
  std::vector<Eigen::Matrix3d> rot_;
  std::vector<Eigen::Vector3d> delta_;  ///< d_m = Log(R_{m-1}ᵀ R_m), d_0 = 0
};

}  // namespace roft::sim
