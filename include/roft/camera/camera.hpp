// roft/camera/camera.hpp — what a camera model is (the CameraModel concept) and helpers shared
// by the models.
//
// Conventions of every model in roft::camera:
//   * p_c = (X, Y, Z): a point in the camera frame, metres; x right, y down, z forward (optical axis).
//   * uv = (u, v): pixels, OpenCV convention: the centre of the top-left pixel is (0, 0).
//   * the normalized plane is z = 1: (x, y, 1) = (X / Z, Y / Z, 1) for an undistorted pinhole.
//   * project(p_c, uv, J_p) returns false (and writes nothing) when p_c is behind the camera or
//     outside the model's valid domain (where the distortion stops being invertible);
//     J_p = d uv / d p_c is 2x3, row-major in (u, v) x (X, Y, Z).
//   * unproject(uv, xyz1) inverts project up to scale: xyz1 = (x, y, 1) on the normalized plane.
//   * models are templated on the scalar (double, float, ceres::Jet) and `cast<T>()` rebinds one.
//
// The tracker and the estimator take the model as a template parameter; programs choose one at
// run time with CameraModelKind (see io/calibration.hpp: detect_camera_model).
#pragma once

#include <Eigen/Core>

#include <concepts>
#include <string>
#include <type_traits>

namespace roft::camera {

/// The camera models roft implements (for run-time dispatch to compile-time instantiations).
enum class CameraModelKind {
  PinholeRadtan,  ///< pinhole + radial-tangential (OpenCV k1 k2 p1 p2; EuRoC, Kalibr "radtan")
  Equidistant,    ///< pinhole + Kannala-Brandt equidistant (OpenCV fisheye k1..k4; Kalibr "equidistant")
};

inline const char* to_string(CameraModelKind k) {
  switch (k) {
    case CameraModelKind::PinholeRadtan: return "pinhole-radtan";
    case CameraModelKind::Equidistant: return "equidistant";
  }
  return "?";
}

/// A dual number of automatic differentiation, duck-typed: a value part `a` and an Eigen vector of
/// derivatives `v` (ceres::Jet<T, N>; roft::camera does not include Ceres, so a user of the models
/// alone does not need it).
template <class S>
concept DualNumber = requires(const S& s) {
  s.a;
  { s.v.size() } -> std::convertible_to<Eigen::Index>;
};

/// The real number type under a scalar: T for a dual number on T (ceres::Jet<T, N>), the scalar itself otherwise.
template <class S>
struct RealOf {
  using type = S;
};
template <DualNumber S>
struct RealOf<S> {
  using type = typename RealOf<std::remove_cvref_t<decltype(std::declval<const S&>().a)>>::type;
};
template <class S>
using real_t = typename RealOf<S>::type;

/// The value part of a scalar, as double: used for branch decisions (domain checks, convergence),
/// which must not depend on derivative parts.
inline double value_of(double s) { return s; }
inline double value_of(float s) { return static_cast<double>(s); }
template <DualNumber S>
double value_of(const S& s) {
  return value_of(s.a);
}

/// A camera model: projection pixel <- camera-frame point and its inverse up to scale.
template <class C>
concept CameraModel = requires(const C& c, const typename C::Vec3& p_c, typename C::Vec2& uv,
                               typename C::Vec3& xyz1, typename C::Mat23* J_p,
                               const typename C::Vec2& uv_in, typename C::Scalar border) {
  typename C::Scalar;
  typename C::Vec2;                  // Eigen::Matrix<Scalar, 2, 1>
  typename C::Vec3;                  // Eigen::Matrix<Scalar, 3, 1>
  typename C::Mat23;                 // Eigen::Matrix<Scalar, 2, 3>
  typename C::VecP;                  // Eigen::Matrix<Scalar, num_params, 1>
  typename C::template Rebind<float>;  // the same model on another scalar
  requires std::same_as<std::remove_cv_t<decltype(C::num_params)>, int>;
  requires std::same_as<std::remove_cv_t<decltype(C::kind)>, CameraModelKind>;
  { c.width() } -> std::same_as<int>;
  { c.height() } -> std::same_as<int>;
  { c.params() } -> std::convertible_to<const typename C::VecP&>;
  { c.project(p_c, uv) } -> std::same_as<bool>;
  { c.project(p_c, uv, J_p) } -> std::same_as<bool>;
  { c.unproject(uv_in, xyz1) } -> std::same_as<bool>;
  { c.in_image(uv_in) } -> std::same_as<bool>;
  { c.in_image(uv_in, border) } -> std::same_as<bool>;
  { c.template cast<double>() } -> std::same_as<typename C::template Rebind<double>>;
};

/// The model C on scalar T, e.g. camera_cast_t<PinholeRadtan<double>, ceres::Jet<double, 3>>.
template <class C, class T>
using camera_cast_t = typename C::template Rebind<T>;

/// True if uv lies inside the image of width x height pixels with `border` pixels kept free:
/// border <= u <= width - 1 - border and the same for v (pixel centres, OpenCV convention).
template <class Scalar>
bool in_image_bounds(const Eigen::Matrix<Scalar, 2, 1>& uv, int width, int height, Scalar border) {
  const double u = value_of(uv[0]), v = value_of(uv[1]), b = value_of(border);
  return u >= b && v >= b && u <= width - 1 - b && v <= height - 1 - b;
}

}  // namespace roft::camera
