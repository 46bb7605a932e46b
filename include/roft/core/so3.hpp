// roft/core/so3.hpp — rotations: unit quaternions (Eigen, Hamilton, storage x, y, z, w) and
// rotation vectors [rad]. Used by the estimator's manifold and factors and by eval's geometry.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>

namespace roft {

namespace so3 {

/// [v]×: skew(v) * u = v × u.
template <class T>
Eigen::Matrix<T, 3, 3> skew(const Eigen::Matrix<T, 3, 1>& v) {
  Eigen::Matrix<T, 3, 3> S;
  S << T(0), -v.z(), v.y(), v.z(), T(0), -v.x(), -v.y(), v.x(), T(0);
  return S;
}

/// Exp(θ): the unit quaternion rotating by |θ| rad about θ/|θ|. Exact for all θ (series near 0).
inline Eigen::Quaterniond exp(const Eigen::Vector3d& theta) {
  const double phi2 = theta.squaredNorm(), phi = std::sqrt(phi2);
  // sin(φ/2)/φ: its Taylor series below 1e-4 rad (the error term φ⁴/3840 is below 1e-19 there).
  const double s = phi < 1e-4 ? 0.5 - phi2 / 48.0 : std::sin(0.5 * phi) / phi;
  Eigen::Quaterniond q;
  q.w() = std::cos(0.5 * phi);
  q.vec() = s * theta;
  return q;
}

/// Log(q): the rotation vector [rad] of q, |Log(q)| <= π (q and -q give the same vector). q need not
/// be unit: Log(c q) = Log(q) for c > 0.
inline Eigen::Vector3d log(const Eigen::Quaterniond& q) {
  const double sign = q.w() < 0 ? -1.0 : 1.0;
  const Eigen::Vector3d v = sign * q.vec();
  const double w = sign * q.w(), n = v.norm();
  // 2 atan2(n, w) / n; for n << w its series 2/w (1 - (n/w)²/3) (error (n/w)⁴/5 < 2e-17 below 1e-4).
  if (n < 1e-4 * w) {
    const double r2 = (n / w) * (n / w);
    return (2.0 / w) * (1.0 - r2 / 3.0) * v;
  }
  return (2.0 * std::atan2(n, w) / n) * v;
}

/// The right Jacobian of SO(3): Exp(θ + δ) ≈ Exp(θ) Exp(J_r(θ) δ).
///   J_r(θ) = I - (1 - cos φ)/φ² [θ]× + (φ - sin φ)/φ³ [θ]×²,   φ = |θ|
inline Eigen::Matrix3d right_jacobian(const Eigen::Vector3d& theta) {
  const double phi2 = theta.squaredNorm(), phi = std::sqrt(phi2);
  double a, b;  // (1 - cos φ)/φ², (φ - sin φ)/φ³; series below 1e-2 rad (truncation φ⁶/40320 < 3e-17)
  if (phi < 1e-2) {
    a = 0.5 - phi2 / 24.0 + phi2 * phi2 / 720.0;
    b = 1.0 / 6.0 - phi2 / 120.0 + phi2 * phi2 / 5040.0;
  } else {
    a = (1.0 - std::cos(phi)) / phi2;
    b = (phi - std::sin(phi)) / (phi2 * phi);
  }
  const Eigen::Matrix3d S = skew(theta);
  return Eigen::Matrix3d::Identity() - a * S + b * S * S;
}

/// d Exp(θ).coeffs() / dθ: 4x3, rows in storage order (x, y, z, w).
///   d v/dθ = f I + (f'/φ) θ θᵀ,  d w/dθ = -½ f θᵀ,   f(φ) = sin(φ/2)/φ
inline Eigen::Matrix<double, 4, 3> exp_jacobian(const Eigen::Vector3d& theta) {
  const double phi2 = theta.squaredNorm(), phi = std::sqrt(phi2);
  double f, fp_over_phi;  // series below 1e-2 rad (truncation < 1e-13 relative)
  if (phi < 1e-2) {
    f = 0.5 - phi2 / 48.0 + phi2 * phi2 / 3840.0;
    fp_over_phi = -1.0 / 24.0 + phi2 / 960.0;
  } else {
    f = std::sin(0.5 * phi) / phi;
    fp_over_phi = (0.5 * std::cos(0.5 * phi) * phi - std::sin(0.5 * phi)) / (phi2 * phi);
  }
  Eigen::Matrix<double, 4, 3> J;
  J.topRows<3>() = f * Eigen::Matrix3d::Identity() + fp_over_phi * theta * theta.transpose();
  J.row(3) = -0.5 * f * theta.transpose();
  return J;
}

/// L(q): (q ⊗ r).coeffs() = L(q) r.coeffs(), storage order (x, y, z, w).
inline Eigen::Matrix4d left_matrix(const Eigen::Quaterniond& q) {
  Eigen::Matrix4d L;
  L.topLeftCorner<3, 3>() = q.w() * Eigen::Matrix3d::Identity() + skew(Eigen::Vector3d(q.vec()));
  L.topRightCorner<3, 1>() = q.vec();
  L.bottomLeftCorner<1, 3>() = -q.vec().transpose();
  L(3, 3) = q.w();
  return L;
}

/// R(q): (r ⊗ q).coeffs() = R(q) r.coeffs(), storage order (x, y, z, w).
inline Eigen::Matrix4d right_matrix(const Eigen::Quaterniond& q) {
  Eigen::Matrix4d R;
  R.topLeftCorner<3, 3>() = q.w() * Eigen::Matrix3d::Identity() - skew(Eigen::Vector3d(q.vec()));
  R.topRightCorner<3, 1>() = q.vec();
  R.bottomLeftCorner<1, 3>() = -q.vec().transpose();
  R(3, 3) = q.w();
  return R;
}

/// Log of the rotation of quaternion r = (v, w) (xyzw storage), sign chosen so that w >= 0, and its 3x4
/// derivative with respect to r's components (through the sign choice).
inline Eigen::Vector3d log_with_jacobian(const Eigen::Vector4d& r_in, Eigen::Matrix<double, 3, 4>* J) {
  const double s = r_in[3] < 0 ? -1.0 : 1.0;
  const Eigen::Vector3d v = s * r_in.head<3>();
  const double w = s * r_in[3];
  const double n2 = v.squaredNorm(), n = std::sqrt(n2);
  double g, dg_over_n;  // Log = g v;  ∂g/∂n / n
  if (n < 1e-4) {
    const double w2 = w * w;
    g = 2.0 / w * (1.0 - n2 / (3.0 * w2) + n2 * n2 / (5.0 * w2 * w2));
    dg_over_n = 2.0 / w * (-2.0 / (3.0 * w2) + 4.0 * n2 / (5.0 * w2 * w2));
  } else {
    const double a = std::atan2(n, w);
    g = 2.0 * a / n;
    dg_over_n = 2.0 * (w / ((n2 + w * w) * n2) - a / (n2 * n));
  }
  if (J) {
    J->leftCols<3>() = s * (g * Eigen::Matrix3d::Identity() + dg_over_n * v * v.transpose());
    J->col(3) = s * (-2.0 / (n2 + w * w)) * v;
  }
  return g * v;
}

}  // namespace so3

}  // namespace roft
