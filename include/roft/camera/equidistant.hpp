// roft/camera/equidistant.hpp — pinhole camera with equidistant (Kannala-Brandt) distortion.
//
// The model of OpenCV's cv::fisheye (without skew), Kalibr's "equidistant", camodocal's
// KANNALA_BRANDT (its k2..k5 are k1..k4 here) and Basalt's KB4. Parameters, in this order:
//   params = [fx, fy, cx, cy, k1, k2, k3, k4]   (fx, fy, cx, cy in pixels; k dimensionless)
//
// Projection of p_c = (X, Y, Z), Z > 0:
//   r = sqrt(X² + Y²),  θ = atan2(r, Z)            (angle from the optical axis, radians)
//   θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸)
//   u = fx θ_d X / r + cx,  v = fy θ_d Y / r + cy
// On the optical axis (r² < ε Z², ε the epsilon of the real type) θ_d / r is replaced by its
// limit 1 / Z: u = fx X / Z + cx (the error is O(fx (r/Z)³) px, below 1e-20 px in double).
//
// Valid domain: Z > 0 (θ < π/2, as in OpenCV and Kalibr, whose calibrations never see θ >= π/2)
// and θ < θ_max, the first θ at which θ_d stops increasing (dθ_d/dθ = 1 + 3 k1 θ² + 5 k2 θ⁴ +
// 7 k3 θ⁶ + 9 k4 θ⁸ = 0), π/2 if it never does before.
//
// Unprojection solves θ (1 + k1 θ² + ...) = θ_d for θ by Newton's method (start θ = θ_d, step
// halving to stay in [0, θ_max)) until |residual| < unproject_tolerance() (1e-12 rad for double,
// 100 float epsilons for float) or kMaxIterations steps, then one more Newton step (the error
// drops to the rounding level); false if it does not converge. The point is then (x, y, 1) = tan(θ) / θ_d (m_x, m_y, 1), m = ((u - cx) / fx, (v - cy) / fy).
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "roft/camera/camera.hpp"

namespace roft::camera {

template <class Scalar_ = double>
class Equidistant {
 public:
  using Scalar = Scalar_;
  static constexpr int num_params = 8;
  static constexpr CameraModelKind kind = CameraModelKind::Equidistant;
  static constexpr const char* name = "equidistant";
  static constexpr int kMaxIterations = 20;  ///< Newton steps of unproject

  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Mat23 = Eigen::Matrix<Scalar, 2, 3>;
  using VecP = Eigen::Matrix<Scalar, num_params, 1>;
  using Mat2P = Eigen::Matrix<Scalar, 2, num_params>;
  template <class T>
  using Rebind = Equidistant<T>;

  /// Convergence threshold of unproject on θ_d (radians).
  static constexpr double unproject_tolerance() {
    return std::max(1e-12, 100.0 * static_cast<double>(std::numeric_limits<real_t<Scalar>>::epsilon()));
  }

  /// An image of `width` x `height` pixels; params = [fx, fy, cx, cy, k1, k2, k3, k4].
  /// Precondition (checked by the calibration readers): fx, fy > 0, everything finite.
  Equidistant(int width, int height, const VecP& params) : width_(width), height_(height), params_(params) {
    theta_max_ = monotonic_theta_limit(value_of(params_[4]), value_of(params_[5]), value_of(params_[6]),
                                       value_of(params_[7]));
  }
  Equidistant(int width, int height, Scalar fx, Scalar fy, Scalar cx, Scalar cy, Scalar k1, Scalar k2, Scalar k3,
              Scalar k4)
      : Equidistant(width, height, make_params(fx, fy, cx, cy, k1, k2, k3, k4)) {}

  int width() const { return width_; }
  int height() const { return height_; }
  const VecP& params() const { return params_; }
  const Scalar& fx() const { return params_[0]; }
  const Scalar& fy() const { return params_[1]; }
  const Scalar& cx() const { return params_[2]; }
  const Scalar& cy() const { return params_[3]; }
  /// The end of the valid domain: angles from the optical axis θ < theta_max() (radians, <= π/2).
  double theta_max() const { return theta_max_; }

  /// The same camera on scalar T (e.g. ceres::Jet<double, N> for automatic differentiation).
  template <class T>
  Equidistant<T> cast() const {
    return Equidistant<T>(width_, height_, params_.template cast<T>());
  }

  /// Pixel of a camera-frame point (metres). J_p = d uv / d p_c (2x3),
  /// J_params = d uv / d params (2x8, columns fx fy cx cy k1 k2 k3 k4).
  /// False (nothing written) if Z <= 0 or θ >= theta_max().
  bool project(const Vec3& p_c, Vec2& uv, Mat23* J_p = nullptr, Mat2P* J_params = nullptr) const {
    using std::atan2;
    using std::sqrt;
    const Scalar& X = p_c[0];
    const Scalar& Y = p_c[1];
    const Scalar& Z = p_c[2];
    const Scalar& k1 = params_[4];
    const Scalar& k2 = params_[5];
    const Scalar& k3 = params_[6];
    const Scalar& k4 = params_[7];
    if (!(value_of(Z) > 0)) return false;
    const Scalar r2 = X * X + Y * Y;
    const double eps = static_cast<double>(std::numeric_limits<real_t<Scalar>>::epsilon());
    if (!std::isfinite(value_of(r2))) return false;
    if (value_of(r2) < eps * value_of(Z) * value_of(Z)) {  // on the optical axis: θ_d / r -> 1 / Z
      const Scalar iz = Scalar(1) / Z;
      const Scalar mx = X * iz, my = Y * iz;
      uv[0] = fx() * mx + cx();
      uv[1] = fy() * my + cy();
      if (J_p) *J_p << fx() * iz, Scalar(0), -fx() * mx * iz, Scalar(0), fy() * iz, -fy() * my * iz;
      if (J_params) {
        const Scalar t2 = r2 * iz * iz;  // θ² to first order
        fill_param_jacobian(*J_params, mx, my, t2);
      }
      return true;
    }
    const Scalar r = sqrt(r2);
    const Scalar theta = atan2(r, Z);
    if (!(value_of(theta) < theta_max_)) return false;
    const Scalar t2 = theta * theta;
    const Scalar poly = Scalar(1) + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4)));
    const Scalar theta_d = theta * poly;
    const Scalar ir = Scalar(1) / r;
    const Scalar s = theta_d * ir;
    const Scalar mx = s * X, my = s * Y;
    uv[0] = fx() * mx + cx();
    uv[1] = fy() * my + cy();
    if (J_p) {
      // dθ_d/dθ, and θ's gradient: dθ/dX = Z X / (r (r² + Z²)), dθ/dZ = -r / (r² + Z²).
      const Scalar D = Scalar(1) + t2 * (Scalar(3) * k1 + t2 * (Scalar(5) * k2 + t2 * (Scalar(7) * k3 + t2 * Scalar(9) * k4)));
      const Scalar q = Scalar(1) / (r2 + Z * Z);
      const Scalar cX = X * ir, cY = Y * ir;  // cos and sin of the azimuth
      const Scalar dth_dX = Z * q * cX, dth_dY = Z * q * cY, dth_dZ = -r * q;
      // m = θ_d (cX, cY): dm_x/dX = D dθ/dX cX + θ_d dcX/dX, dcX/dX = Y²/r³, dcX/dY = -XY/r³.
      const Scalar ir3 = s * ir * ir;  // θ_d / r³
      (*J_p)(0, 0) = fx() * (D * dth_dX * cX + ir3 * Y * Y);
      (*J_p)(0, 1) = fx() * (D * dth_dY * cX - ir3 * X * Y);
      (*J_p)(0, 2) = fx() * (D * dth_dZ * cX);
      (*J_p)(1, 0) = fy() * (D * dth_dX * cY - ir3 * X * Y);
      (*J_p)(1, 1) = fy() * (D * dth_dY * cY + ir3 * X * X);
      (*J_p)(1, 2) = fy() * (D * dth_dZ * cY);
    }
    if (J_params) fill_param_jacobian(*J_params, theta * X * ir, theta * Y * ir, t2, mx, my);
    return true;
  }

  /// The point (x, y, 1) on the normalized plane that projects to uv; false if Newton's method
  /// does not converge or θ falls outside [0, theta_max()).
  bool unproject(const Vec2& uv, Vec3& xyz1) const {
    using std::sqrt;
    using std::tan;
    const Scalar mx = (uv[0] - cx()) / fx();
    const Scalar my = (uv[1] - cy()) / fy();
    const Scalar td2 = mx * mx + my * my;
    const double eps = static_cast<double>(std::numeric_limits<real_t<Scalar>>::epsilon());
    if (!std::isfinite(value_of(td2))) return false;
    if (value_of(td2) < eps) {  // on the optical axis: θ = θ_d and tan(θ) / θ_d -> 1
      xyz1 << mx, my, Scalar(1);
      return true;
    }
    const Scalar theta_d = sqrt(td2);
    Scalar theta;
    if (!solve_theta(theta_d, theta)) return false;
    const Scalar scale = tan(theta) / theta_d;
    xyz1 << mx * scale, my * scale, Scalar(1);
    return true;
  }

  /// θ with θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸) = θ_d, by Newton's method (see the file comment).
  bool solve_theta(const Scalar& theta_d, Scalar& theta_out) const {
    const double tol = unproject_tolerance();
    Scalar theta = theta_d;
    if (!(value_of(theta) < theta_max_)) theta = Scalar(0.5 * theta_max_);
    for (int it = 0;; ++it) {
      Scalar f, D;
      distortion_and_slope(theta, f, D);
      const Scalar e = f - theta_d;
      const bool converged = std::abs(value_of(e)) < tol;
      if ((!converged && it == kMaxIterations) || !(value_of(D) > 0)) return false;
      Scalar step = e / D;
      if (converged) {  // one last Newton step: the error goes from ~tol to ~tol², i.e. to rounding
        const Scalar t_new = theta - step;
        theta_out = value_of(t_new) >= 0 && value_of(t_new) < theta_max_ ? t_new : theta;
        return true;
      }
      bool ok = false;
      for (int halve = 0; halve < 40 && !ok; ++halve) {
        const Scalar t_new = theta - step;
        if (value_of(t_new) >= 0 && value_of(t_new) < theta_max_) {
          theta = t_new;
          ok = true;
        } else {
          step *= Scalar(0.5);
        }
      }
      if (!ok) return false;
    }
  }

  /// See in_image_bounds: border <= u <= width - 1 - border, the same for v.
  bool in_image(const Vec2& uv, Scalar border = Scalar(0)) const {
    return in_image_bounds<Scalar>(uv, width_, height_, border);
  }

  /// First θ in (0, π/2) where 1 + 3 k1 θ² + 5 k2 θ⁴ + 7 k3 θ⁶ + 9 k4 θ⁸ = 0, else π/2 (radians).
  /// A scan in steps of π/4000 brackets the first sign change, bisection refines it to 1e-15 rad.
  static double monotonic_theta_limit(double k1, double k2, double k3, double k4) {
    const auto slope = [&](double t) {
      const double t2 = t * t;
      return 1.0 + t2 * (3.0 * k1 + t2 * (5.0 * k2 + t2 * (7.0 * k3 + t2 * 9.0 * k4)));
    };
    constexpr double half_pi = std::numbers::pi / 2.0;
    constexpr int steps = 2000;
    double lo = 0.0;
    for (int i = 1; i <= steps; ++i) {
      double hi = half_pi * i / steps;
      if (slope(hi) <= 0.0) {
        while (hi - lo > 1e-15) {
          const double mid = 0.5 * (lo + hi);
          (slope(mid) > 0.0 ? lo : hi) = mid;
        }
        return lo;
      }
      lo = hi;
    }
    return half_pi;
  }

 private:
  static VecP make_params(Scalar fx, Scalar fy, Scalar cx, Scalar cy, Scalar k1, Scalar k2, Scalar k3, Scalar k4) {
    VecP p;
    p << fx, fy, cx, cy, k1, k2, k3, k4;
    return p;
  }

  /// θ_d(θ) and dθ_d/dθ.
  void distortion_and_slope(const Scalar& theta, Scalar& theta_d, Scalar& slope) const {
    const Scalar& k1 = params_[4];
    const Scalar& k2 = params_[5];
    const Scalar& k3 = params_[6];
    const Scalar& k4 = params_[7];
    const Scalar t2 = theta * theta;
    theta_d = theta * (Scalar(1) + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4))));
    slope = Scalar(1) + t2 * (Scalar(3) * k1 + t2 * (Scalar(5) * k2 + t2 * (Scalar(7) * k3 + t2 * Scalar(9) * k4)));
  }

  /// d uv / d params given a = θ X / r, b = θ Y / r (so du/dk_i = fx a θ^(2i)), t2 = θ², and
  /// m = θ_d (X, Y) / r (du/dfx = m_x).
  void fill_param_jacobian(Mat2P& J, const Scalar& a, const Scalar& b, const Scalar& t2, const Scalar& mx,
                           const Scalar& my) const {
    J.setZero();
    J(0, 0) = mx;
    J(1, 1) = my;
    J(0, 2) = Scalar(1);
    J(1, 3) = Scalar(1);
    Scalar tp = t2;  // θ^(2i)
    for (int i = 0; i < 4; ++i) {
      J(0, 4 + i) = fx() * a * tp;
      J(1, 4 + i) = fy() * b * tp;
      tp = tp * t2;
    }
  }
  /// Near the optical axis: a = θ X / r -> X / Z = m_x.
  void fill_param_jacobian(Mat2P& J, const Scalar& mx, const Scalar& my, const Scalar& t2) const {
    fill_param_jacobian(J, mx, my, t2, mx, my);
  }

  int width_ = 0, height_ = 0;
  VecP params_;
  double theta_max_ = std::numbers::pi / 2.0;
};

static_assert(CameraModel<Equidistant<double>>);
static_assert(CameraModel<Equidistant<float>>);

}  // namespace roft::camera
