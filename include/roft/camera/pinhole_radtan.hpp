// roft/camera/pinhole_radtan.hpp — pinhole camera with radial-tangential distortion.
//
// The model of OpenCV's cv::projectPoints with four coefficients (k1, k2, p1, p2), EuRoC's
// "radial-tangential", Kalibr's "radtan" and camodocal's PINHOLE. Parameters, in this order:
//   params = [fx, fy, cx, cy, k1, k2, p1, p2]   (fx, fy, cx, cy in pixels; k, p dimensionless)
//
// Projection of p_c = (X, Y, Z), Z > 0:
//   x = X / Z,  y = Y / Z,  r² = x² + y²
//   x_d = x (1 + k1 r² + k2 r⁴) + 2 p1 x y + p2 (r² + 2 x²)
//   y_d = y (1 + k1 r² + k2 r⁴) + p1 (r² + 2 y²) + 2 p2 x y
//   u = fx x_d + cx,  v = fy y_d + cy
//
// Valid domain: Z > 0 and r² <= r²_max, where r²_max is the first r² > 0 at which the radial
// part r (1 + k1 r² + k2 r⁴) stops increasing (d/dr = 1 + 3 k1 r² + 5 k2 r⁴ = 0), infinite if it
// never does. Beyond it the projection folds back on itself and cannot be inverted.
//
// Unprojection solves distort(x) = x_d by Newton's method on the normalized plane (the 2x2
// Jacobian of the distortion is square), starting at x = x_d, with step halving to stay inside
// the valid domain, until |distort(x) - x_d|_inf < unproject_tolerance() (1e-12 for double,
// 100 float epsilons for float) or kMaxIterations steps; false if it does not converge. Once
// below the tolerance one more Newton step is taken (quadratic convergence: the remaining error
// is then at the rounding level, about 1e-16 in double).
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>

#include "roft/camera/camera.hpp"

namespace roft::camera {

template <class Scalar_ = double>
class PinholeRadtan {
 public:
  using Scalar = Scalar_;
  static constexpr int num_params = 8;
  static constexpr CameraModelKind kind = CameraModelKind::PinholeRadtan;
  static constexpr const char* name = "pinhole-radtan";
  static constexpr int kMaxIterations = 20;  ///< Newton steps of undistort / unproject

  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Mat22 = Eigen::Matrix<Scalar, 2, 2>;
  using Mat23 = Eigen::Matrix<Scalar, 2, 3>;
  using VecP = Eigen::Matrix<Scalar, num_params, 1>;
  using Mat2P = Eigen::Matrix<Scalar, 2, num_params>;
  template <class T>
  using Rebind = PinholeRadtan<T>;

  /// Convergence threshold of undistort on the normalized plane (dimensionless).
  static constexpr double unproject_tolerance() {
    return std::max(1e-12, 100.0 * static_cast<double>(std::numeric_limits<real_t<Scalar>>::epsilon()));
  }

  /// An image of `width` x `height` pixels; params = [fx, fy, cx, cy, k1, k2, p1, p2].
  /// Precondition (checked by the calibration readers): fx, fy > 0, everything finite.
  PinholeRadtan(int width, int height, const VecP& params) : width_(width), height_(height), params_(params) {
    r2_max_ = monotonic_r2_limit(value_of(params_[4]), value_of(params_[5]));
  }
  PinholeRadtan(int width, int height, Scalar fx, Scalar fy, Scalar cx, Scalar cy, Scalar k1, Scalar k2,
                Scalar p1, Scalar p2)
      : PinholeRadtan(width, height, make_params(fx, fy, cx, cy, k1, k2, p1, p2)) {}

  int width() const { return width_; }
  int height() const { return height_; }
  const VecP& params() const { return params_; }
  const Scalar& fx() const { return params_[0]; }
  const Scalar& fy() const { return params_[1]; }
  const Scalar& cx() const { return params_[2]; }
  const Scalar& cy() const { return params_[3]; }
  /// The end of the valid domain on the normalized plane: r² = x² + y² <= r2_max() (may be inf).
  double r2_max() const { return r2_max_; }

  /// The same camera on scalar T (e.g. ceres::Jet<double, N> for automatic differentiation).
  template <class T>
  PinholeRadtan<T> cast() const {
    return PinholeRadtan<T>(width_, height_, params_.template cast<T>());
  }

  /// Distortion on the normalized plane: x_d = distort(x), J = d x_d / d x (2x2).
  /// False (nothing written) outside the valid domain r² <= r2_max().
  bool distort(const Vec2& xn, Vec2& xd, Mat22* J = nullptr) const {
    const Scalar& x = xn[0];
    const Scalar& y = xn[1];
    const Scalar& k1 = params_[4];
    const Scalar& k2 = params_[5];
    const Scalar& p1 = params_[6];
    const Scalar& p2 = params_[7];
    const Scalar r2 = x * x + y * y;
    const double r2v = value_of(r2);
    if (!std::isfinite(r2v) || !(r2v <= r2_max_)) return false;
    const Scalar radial = Scalar(1) + r2 * (k1 + k2 * r2);
    const Scalar two_xy = Scalar(2) * x * y;
    xd[0] = x * radial + p1 * two_xy + p2 * (r2 + Scalar(2) * x * x);
    xd[1] = y * radial + p1 * (r2 + Scalar(2) * y * y) + p2 * two_xy;
    if (J) {
      const Scalar dr = Scalar(2) * (k1 + Scalar(2) * k2 * r2);  // d radial / d(r²) times 2
      (*J)(0, 0) = radial + x * x * dr + Scalar(2) * p1 * y + Scalar(6) * p2 * x;
      (*J)(0, 1) = x * y * dr + Scalar(2) * p1 * x + Scalar(2) * p2 * y;
      (*J)(1, 0) = x * y * dr + Scalar(2) * p1 * x + Scalar(2) * p2 * y;
      (*J)(1, 1) = radial + y * y * dr + Scalar(6) * p1 * y + Scalar(2) * p2 * x;
    }
    return true;
  }

  /// Inverse of distort by Newton's method (see the file comment); false if it does not converge.
  bool undistort(const Vec2& xd, Vec2& xn) const {
    const double tol = unproject_tolerance();
    Vec2 x = xd;
    Vec2 f;
    Mat22 J;
    if (!distort(x, f, &J)) {  // x_d itself outside the domain: start from the origin
      x.setZero();
      distort(x, f, &J);
    }
    for (int it = 0;; ++it) {
      const Vec2 e = f - xd;
      const bool converged = std::max(std::abs(value_of(e[0])), std::abs(value_of(e[1]))) < tol;
      if (!converged && it == kMaxIterations) return false;
      const Scalar det = J(0, 0) * J(1, 1) - J(0, 1) * J(1, 0);
      if (!(std::abs(value_of(det)) > 1e-300)) return false;
      Vec2 step((J(1, 1) * e[0] - J(0, 1) * e[1]) / det, (J(0, 0) * e[1] - J(1, 0) * e[0]) / det);
      if (converged) {  // one last Newton step: the error goes from ~tol to ~tol², i.e. to rounding
        Vec2 f_new;
        const Vec2 x_new = x - step;
        xn = distort(x_new, f_new) ? x_new : x;
        return true;
      }
      bool ok = false;
      for (int halve = 0; halve < 40 && !ok; ++halve) {  // halve the step until inside the domain
        const Vec2 x_new = x - step;
        if (distort(x_new, f, &J)) {
          x = x_new;
          ok = true;
        } else {
          step *= Scalar(0.5);
        }
      }
      if (!ok) return false;
    }
  }

  /// Pixel of a camera-frame point (metres). J_p = d uv / d p_c (2x3),
  /// J_params = d uv / d params (2x8, columns fx fy cx cy k1 k2 p1 p2).
  /// False (nothing written) if Z <= 0 or x = X/Z, y = Y/Z is outside the valid domain.
  bool project(const Vec3& p_c, Vec2& uv, Mat23* J_p = nullptr, Mat2P* J_params = nullptr) const {
    const Scalar& Z = p_c[2];
    if (!(value_of(Z) > 0)) return false;
    const Scalar iz = Scalar(1) / Z;
    const Vec2 xn(p_c[0] * iz, p_c[1] * iz);
    Vec2 xd;
    Mat22 Jd;
    if (!distort(xn, xd, J_p ? &Jd : nullptr)) return false;
    uv[0] = fx() * xd[0] + cx();
    uv[1] = fy() * xd[1] + cy();
    if (J_p) {
      Mat23 Jn;
      Jn << iz, Scalar(0), -xn[0] * iz, Scalar(0), iz, -xn[1] * iz;
      const Mat23 Jdn = Jd * Jn;
      J_p->row(0) = fx() * Jdn.row(0);
      J_p->row(1) = fy() * Jdn.row(1);
    }
    if (J_params) {
      const Scalar& x = xn[0];
      const Scalar& y = xn[1];
      const Scalar r2 = x * x + y * y;
      const Scalar two_xy = Scalar(2) * x * y;
      J_params->setZero();
      (*J_params)(0, 0) = xd[0];
      (*J_params)(1, 1) = xd[1];
      (*J_params)(0, 2) = Scalar(1);
      (*J_params)(1, 3) = Scalar(1);
      (*J_params)(0, 4) = fx() * x * r2;
      (*J_params)(1, 4) = fy() * y * r2;
      (*J_params)(0, 5) = fx() * x * r2 * r2;
      (*J_params)(1, 5) = fy() * y * r2 * r2;
      (*J_params)(0, 6) = fx() * two_xy;
      (*J_params)(1, 6) = fy() * (r2 + Scalar(2) * y * y);
      (*J_params)(0, 7) = fx() * (r2 + Scalar(2) * x * x);
      (*J_params)(1, 7) = fy() * two_xy;
    }
    return true;
  }

  /// The point (x, y, 1) on the normalized plane that projects to uv; false if undistortion
  /// does not converge inside the valid domain.
  bool unproject(const Vec2& uv, Vec3& xyz1) const {
    const Vec2 xd((uv[0] - cx()) / fx(), (uv[1] - cy()) / fy());
    Vec2 xn;
    if (!undistort(xd, xn)) return false;
    xyz1 << xn[0], xn[1], Scalar(1);
    return true;
  }

  /// See in_image_bounds: border <= u <= width - 1 - border, the same for v.
  bool in_image(const Vec2& uv, Scalar border = Scalar(0)) const {
    return in_image_bounds<Scalar>(uv, width_, height_, border);
  }

  /// First r² > 0 where 1 + 3 k1 r² + 5 k2 r⁴ = 0 (the radial distortion stops increasing), or inf.
  static double monotonic_r2_limit(double k1, double k2) {
    const double inf = std::numeric_limits<double>::infinity();
    if (k2 == 0.0) return k1 < 0.0 ? -1.0 / (3.0 * k1) : inf;
    const double a = 5.0 * k2, b = 3.0 * k1, c = 1.0;
    const double disc = b * b - 4.0 * a * c;
    if (disc < 0.0) return inf;
    const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));  // stable quadratic roots
    double best = inf;
    for (double s : {q / a, q != 0.0 ? c / q : inf})
      if (s > 0.0 && s < best) best = s;
    return best;
  }

 private:
  static VecP make_params(Scalar fx, Scalar fy, Scalar cx, Scalar cy, Scalar k1, Scalar k2, Scalar p1, Scalar p2) {
    VecP p;
    p << fx, fy, cx, cy, k1, k2, p1, p2;
    return p;
  }

  int width_ = 0, height_ = 0;
  VecP params_;
  double r2_max_ = std::numeric_limits<double>::infinity();
};

static_assert(CameraModel<PinholeRadtan<double>>);
static_assert(CameraModel<PinholeRadtan<float>>);

}  // namespace roft::camera
