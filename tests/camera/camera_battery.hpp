// tests/camera/camera_battery.hpp — camera fixtures and the checks every camera model must pass.
//
// A fixture F gives `using Camera` (a model on scalar double or float), `make()`, a name, and
// `in_domain(uv)`: whether the pixel is the image of some point in the model's valid domain
// (computed in double from the model's equations, independently of unproject). The battery
// functions are templates over F; test_pinhole_radtan.cpp and test_equidistant.cpp instantiate
// them with TEST_CASE_TEMPLATE over their fixtures (double and float).
//
// Tolerances and why (the tests print the values reached):
//   * round trip pixel -> unproject -> project: double 1e-11 px (unproject iterates Newton to a
//     residual of 1e-12 and then takes one more step, which leaves rounding: a few ulps of
//     u ≈ 1000, 1.1e-13 px each); float 1e-3 px (the float ulp at u ≈ 1000 is 6e-5 px, and the
//     round trip chains about thirty float operations).
//   * point -> project -> unproject: the angle between the rays, double 1e-13 rad, float 5e-6 rad
//     (an angle, not a distance on the normalized plane, which grows like tan θ towards the edge
//     of a fisheye's image).
//   * analytic Jacobians vs central differences (double, step 1e-6 relative): 1e-6 relative
//     (max |A - N| / max |N|; the truncation error h² f''' is about 1e-10 relative here).
//   * analytic Jacobians vs ceres::Jet: 1e-12 relative (both exact up to rounding).
//   * d unproject / d uv by Jets through Newton's iterations: |J_project(:, 0:2) * J_unproject - I|
//     <= 1e-11 (exact identity; rounding grows like 1 / cos² θ near θ = π/2).
//   * float Jacobians vs double: 1e-5 relative (float epsilon 1.2e-7, times the conditioning of
//     the distortion polynomials).
#pragma once

#include <ceres/jet.h>
#include <doctest/doctest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <random>
#include <type_traits>
#include <vector>

#include "../numerical_jacobian.hpp"
#include "roft/camera/camera.hpp"
#include "roft/camera/equidistant.hpp"
#include "roft/camera/pinhole_radtan.hpp"

namespace roft::test::cam {

template <class S>
constexpr bool is_double = std::is_same_v<S, double>;

/// Tolerances (see the file comment).
template <class S>
struct Tol {
  static constexpr double round_trip_px = is_double<S> ? 1e-11 : 1e-3;
  static constexpr double round_trip_rad = is_double<S> ? 1e-13 : 5e-6;
};
constexpr double kNumericalJacobianRel = 1e-6;
constexpr double kNumericalStep = 1e-6;
constexpr double kJetRel = 1e-12;
constexpr double kJetInverseAbs = 1e-11;
constexpr double kFloatVsDoubleRel = 1e-5;

// ---- fixtures --------------------------------------------------------------------------------

/// EuRoC cam0 (V1_01 sensor.yaml): 752x480, radial-tangential.
template <class S>
struct EurocRadtan {
  using Camera = camera::PinholeRadtan<S>;
  static constexpr const char* name = "EuRoC cam0 radtan 752x480";
  static camera::PinholeRadtan<double> make_double() {
    return {752, 480, 458.654, 457.296, 367.215, 248.375, -0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  }
  static Camera make() { return make_double().template cast<S>(); }
  /// The radial distortion of EuRoC cam0 is monotonic everywhere (r2_max = inf): every pixel.
  static bool in_domain(const Eigen::Vector2d&) { return true; }
};

/// UMA-VI Bumblebee left camera (airvo_uma_bumblebee.yaml): 1024x768, equidistant.
template <class S>
struct BumblebeeEquidistant {
  using Camera = camera::Equidistant<S>;
  static constexpr const char* name = "UMA-VI Bumblebee LEFT equidistant 1024x768";
  static camera::Equidistant<double> make_double() {
    return {1024, 768, 548.675336190778, 549.8818969986276, 516.3866093184781, 399.5429120347567,
            -0.06871322616238257, 0.02451994273357104, -0.02288817712592593, 0.005970525621928401};
  }
  static Camera make() { return make_double().template cast<S>(); }
  static bool in_domain(const Eigen::Vector2d& uv) { return equidistant_in_domain(make_double(), uv); }

  /// θ_d of the pixel below θ_d(θ_max) (θ_d is increasing on [0, θ_max)), with a 1e-6 margin.
  static bool equidistant_in_domain(const camera::Equidistant<double>& c, const Eigen::Vector2d& uv) {
    const auto& p = c.params();
    const double t = c.theta_max(), t2 = t * t;
    const double td_max = t * (1 + t2 * (p[4] + t2 * (p[5] + t2 * (p[6] + t2 * p[7]))));
    const double mx = (uv[0] - p[2]) / p[0], my = (uv[1] - p[3]) / p[1];
    return std::hypot(mx, my) < td_max * (1 - 1e-6);
  }
};

/// A TUM-VI-like fisheye (TUM-VI cam0 at 512x512, Kalibr equidistant): a > 180 degree lens, so
/// the image corners are outside the model's domain (θ >= π/2) and unproject must say so.
template <class S>
struct TumViEquidistant {
  using Camera = camera::Equidistant<S>;
  static constexpr const char* name = "TUM-VI-like equidistant 512x512";
  static camera::Equidistant<double> make_double() {
    return {512, 512, 190.97847715128717, 190.9733070521226, 254.93170605935475, 256.8974428996504,
            0.0034823894022493434, 0.0007150348452162257, -0.0020532361418706202, 0.00020293673591811182};
  }
  static Camera make() { return make_double().template cast<S>(); }
  static bool in_domain(const Eigen::Vector2d& uv) {
    return BumblebeeEquidistant<double>::equidistant_in_domain(make_double(), uv);
  }
};

// ---- helpers ---------------------------------------------------------------------------------

/// `n` points in the camera frame (double) that project inside the image of F's camera: a
/// uniformly drawn in-domain pixel, unprojected in double, at a depth in [0.3, 30] m.
template <class F>
std::vector<Eigen::Vector3d> random_points(int n, unsigned seed) {
  const auto cam = F::make_double();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(2.0, cam.width() - 3.0), V(2.0, cam.height() - 3.0), D(0.3, 30.0);
  std::vector<Eigen::Vector3d> pts;
  while (static_cast<int>(pts.size()) < n) {
    const Eigen::Vector2d uv(U(rng), V(rng));
    if (!F::in_domain(uv)) continue;
    Eigen::Vector3d xyz1;
    REQUIRE(cam.unproject(uv, xyz1));
    pts.push_back(xyz1 * D(rng));
  }
  return pts;
}

/// The pixels of a grid with `step` px spacing, plus the image's last row and column.
inline std::vector<Eigen::Vector2d> pixel_grid(int width, int height, int step) {
  std::vector<double> us, vs;
  for (int u = 0; u < width; u += step) us.push_back(u);
  if (us.back() != width - 1) us.push_back(width - 1);
  for (int v = 0; v < height; v += step) vs.push_back(v);
  if (vs.back() != height - 1) vs.push_back(height - 1);
  std::vector<Eigen::Vector2d> out;
  for (double v : vs)
    for (double u : us) out.emplace_back(u, v);
  return out;
}

template <class S, class Vec>
Eigen::Vector2d to_double2(const Vec& v) {
  return Eigen::Vector2d(static_cast<double>(v[0]), static_cast<double>(v[1]));
}

// ---- the battery -----------------------------------------------------------------------------

/// pixel -> unproject -> project on a 4 px grid over the whole image.
template <class F>
void check_pixel_round_trip() {
  using Camera = typename F::Camera;
  using S = typename Camera::Scalar;
  const Camera cam = F::make();
  int in = 0, out = 0;
  double worst = 0;
  for (const Eigen::Vector2d& g : pixel_grid(cam.width(), cam.height(), 4)) {
    const typename Camera::Vec2 uv = g.cast<S>();
    typename Camera::Vec3 xyz1;
    const bool ok = cam.unproject(uv, xyz1);
    if (!F::in_domain(g)) {
      // Outside the domain by the model's own equations (with a margin): must be refused,
      // unless it is within the margin (float rounding), where either answer is right.
      if (ok && is_double<S>) {
        typename Camera::Vec2 back;
        CHECK_FALSE_MESSAGE(cam.project(xyz1, back), "pixel (" << g.transpose() << ") outside the domain");
      }
      ++out;
      continue;
    }
    REQUIRE_MESSAGE(ok, F::name << ": unproject failed at pixel (" << g.transpose() << ")");
    CHECK(xyz1[2] == S(1));
    typename Camera::Vec2 back;
    REQUIRE_MESSAGE(cam.project(xyz1, back), F::name << ": project failed at pixel (" << g.transpose() << ")");
    worst = std::max(worst, (to_double2<S>(back) - g).cwiseAbs().maxCoeff());
    ++in;
  }
  std::printf("  %-46s %-6s pixel round trip: max %.3g px over %d pixels (%d outside the domain)\n", F::name,
              is_double<S> ? "double" : "float", worst, in, out);
  CHECK(in > 0);
  CHECK(worst <= Tol<S>::round_trip_px);
}

/// point -> project -> unproject against (X/Z, Y/Z, 1).
template <class F>
void check_point_round_trip() {
  using Camera = typename F::Camera;
  using S = typename Camera::Scalar;
  const Camera cam = F::make();
  double worst = 0;
  for (const Eigen::Vector3d& p : random_points<F>(2000, 7)) {
    typename Camera::Vec2 uv;
    REQUIRE(cam.project(p.cast<S>(), uv));
    CHECK(cam.in_image(uv, S(-1)));
    typename Camera::Vec3 xyz1;
    REQUIRE(cam.unproject(uv, xyz1));
    const Eigen::Vector3d a = xyz1.template cast<double>();
    worst = std::max(worst, std::atan2(a.cross(p).norm(), a.dot(p)));
  }
  std::printf("  %-46s %-6s point round trip: max %.3g rad between the rays\n", F::name,
              is_double<S> ? "double" : "float", worst);
  CHECK(worst <= Tol<S>::round_trip_rad);
}

/// Points behind the camera or on its plane: project refuses and writes nothing.
template <class F>
void check_behind_camera() {
  using Camera = typename F::Camera;
  using S = typename Camera::Scalar;
  const Camera cam = F::make();
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(0.1, -0.2, -3), Eigen::Vector3d(1, 1, 0),
                                   Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1e-3, 0, -1e-9)}) {
    typename Camera::Vec2 uv(S(-7), S(-7));
    typename Camera::Mat23 J = Camera::Mat23::Constant(S(5));
    CHECK_FALSE(cam.project(p.cast<S>(), uv, &J));
    CHECK(uv == typename Camera::Vec2(S(-7), S(-7)));
    CHECK(J == Camera::Mat23::Constant(S(5)));
  }
  typename Camera::Vec2 uv;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  CHECK_FALSE(cam.project(typename Camera::Vec3(nan, S(0), S(1)), uv));
  CHECK_FALSE(cam.project(typename Camera::Vec3(S(0), S(0), nan), uv));
  CHECK_FALSE(cam.in_image(typename Camera::Vec2(nan, S(3))));
  CHECK_FALSE(cam.in_image(typename Camera::Vec2(S(-0.5), S(3))));
  CHECK(cam.in_image(typename Camera::Vec2(S(0), S(0))));
  CHECK(cam.in_image(typename Camera::Vec2(S(cam.width() - 1), S(cam.height() - 1))));
  CHECK_FALSE(cam.in_image(typename Camera::Vec2(S(cam.width() - 1), S(cam.height() - 1)), S(1)));
}

/// Analytic J_p and J_params against central differences (double fixtures only).
template <class F>
void check_jacobians_numerical() {
  using Camera = typename F::Camera;
  static_assert(is_double<typename Camera::Scalar>);
  constexpr int P = Camera::num_params;
  const Camera cam = F::make();
  double worst_p = 0, worst_k = 0;
  for (const Eigen::Vector3d& p : random_points<F>(200, 11)) {
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> Jp;
    Eigen::Matrix<double, 2, P> Jk;
    REQUIRE(cam.project(p, uv, &Jp, &Jk));
    const Eigen::MatrixXd Np = numerical_jacobian(
        [&](const Eigen::VectorXd& x) {
          Eigen::Vector2d o;
          REQUIRE(cam.project(Eigen::Vector3d(x), o));
          return Eigen::VectorXd(o);
        },
        Eigen::VectorXd(p), kNumericalStep);
    const Eigen::MatrixXd Nk = numerical_jacobian(
        [&](const Eigen::VectorXd& k) {
          Eigen::Vector2d o;
          REQUIRE(Camera(cam.width(), cam.height(), typename Camera::VecP(k)).project(p, o));
          return Eigen::VectorXd(o);
        },
        Eigen::VectorXd(cam.params()), kNumericalStep);
    worst_p = std::max(worst_p, relative_difference(Jp, Np));
    worst_k = std::max(worst_k, relative_difference(Jk, Nk));
  }
  std::printf("  %-46s J_p vs central differences: %.3g relative; J_params: %.3g (step %g)\n", F::name, worst_p,
              worst_k, kNumericalStep);
  CHECK(worst_p <= kNumericalJacobianRel);
  CHECK(worst_k <= kNumericalJacobianRel);
}

/// Analytic J_p and J_params against ceres::Jet automatic differentiation (double fixtures):
/// project instantiated with Jet<double, 3> (point seeded) and Jet<double, num_params>
/// (parameters seeded); unproject with Jet<double, 2> against central differences of unproject.
template <class F>
void check_jacobians_jet() {
  using Camera = typename F::Camera;
  static_assert(is_double<typename Camera::Scalar>);
  constexpr int P = Camera::num_params;
  using J3 = ceres::Jet<double, 3>;
  using JP = ceres::Jet<double, P>;
  using J2 = ceres::Jet<double, 2>;
  static_assert(camera::CameraModel<camera::camera_cast_t<Camera, J3>>);
  static_assert(camera::CameraModel<camera::camera_cast_t<Camera, JP>>);
  const Camera cam = F::make();
  const auto cam3 = cam.template cast<J3>();
  typename Camera::template Rebind<JP>::VecP kj;
  for (int i = 0; i < P; ++i) kj[i] = JP(cam.params()[i], i);
  const typename Camera::template Rebind<JP> camP(cam.width(), cam.height(), kj);
  const auto cam2 = cam.template cast<J2>();
  double worst_p = 0, worst_k = 0, worst_val = 0, worst_un = 0;
  for (const Eigen::Vector3d& p : random_points<F>(200, 13)) {
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> Jp;
    Eigen::Matrix<double, 2, P> Jk;
    REQUIRE(cam.project(p, uv, &Jp, &Jk));

    Eigen::Matrix<J3, 3, 1> pj(J3(p[0], 0), J3(p[1], 1), J3(p[2], 2));
    Eigen::Matrix<J3, 2, 1> uvj;
    Eigen::Matrix<J3, 2, 3> Jpj;  // the analytic Jacobian evaluated on Jets: its values must match too
    REQUIRE(cam3.project(pj, uvj, &Jpj));
    Eigen::Matrix<double, 2, 3> Ap;
    for (int r = 0; r < 2; ++r) {
      Ap.row(r) = uvj[r].v.transpose();
      worst_val = std::max(worst_val, std::abs(uvj[r].a - uv[r]));
      for (int c = 0; c < 3; ++c) worst_val = std::max(worst_val, std::abs(Jpj(r, c).a - Jp(r, c)));
    }
    worst_p = std::max(worst_p, relative_difference(Jp, Ap));

    Eigen::Matrix<JP, 3, 1> pk = p.cast<JP>();
    Eigen::Matrix<JP, 2, 1> uvk;
    REQUIRE(camP.project(pk, uvk));
    Eigen::Matrix<double, 2, P> Ak;
    for (int r = 0; r < 2; ++r) Ak.row(r) = uvk[r].v.transpose();
    worst_k = std::max(worst_k, relative_difference(Jk, Ak));

    // d unproject / d uv by Jets through Newton's iterations: the inverse of d project / d(x, y)
    // at z = 1 (project(unproject(uv)) = uv), i.e. J_p(:, 0:2) * A = I.
    Eigen::Matrix<J2, 2, 1> uv2(J2(uv[0], 0), J2(uv[1], 1));
    Eigen::Matrix<J2, 3, 1> xj;
    REQUIRE(cam2.unproject(uv2, xj));
    Eigen::Matrix<double, 2, 2> Au;
    for (int r = 0; r < 2; ++r) Au.row(r) = xj[r].v.transpose();
    Eigen::Vector3d x1(xj[0].a, xj[1].a, 1.0);
    Eigen::Matrix<double, 2, 3> J1;
    REQUIRE(cam.project(x1, uv, &J1));
    worst_un = std::max(worst_un, (J1.leftCols<2>() * Au - Eigen::Matrix2d::Identity()).cwiseAbs().maxCoeff());
  }
  std::printf("  %-46s vs ceres::Jet: J_p %.3g, J_params %.3g relative, values %.3g; "
              "|J_project * J_unproject - I| %.3g\n",
              F::name, worst_p, worst_k, worst_val, worst_un);
  CHECK(worst_p <= kJetRel);
  CHECK(worst_k <= kJetRel);
  CHECK(worst_val <= 1e-9);
  CHECK(worst_un <= kJetInverseAbs);
}

/// Float model against the double model: values and Jacobians.
template <class F>
void check_float_vs_double() {
  using Camera = typename F::Camera;
  using S = typename Camera::Scalar;
  static_assert(!is_double<S>);
  constexpr int P = Camera::num_params;
  const Camera cam = F::make();
  const auto camd = F::make_double();
  double worst_uv = 0, worst_p = 0, worst_k = 0;
  for (const Eigen::Vector3d& p : random_points<F>(500, 17)) {
    Eigen::Vector2d uvd;
    Eigen::Matrix<double, 2, 3> Jpd;
    Eigen::Matrix<double, 2, P> Jkd;
    REQUIRE(camd.project(p, uvd, &Jpd, &Jkd));
    typename Camera::Vec2 uv;
    typename Camera::Mat23 Jp;
    typename Camera::Mat2P Jk;
    REQUIRE(cam.project(p.cast<S>(), uv, &Jp, &Jk));
    worst_uv = std::max(worst_uv, (to_double2<S>(uv) - uvd).cwiseAbs().maxCoeff());
    worst_p = std::max(worst_p, relative_difference(Jp.template cast<double>(), Jpd));
    worst_k = std::max(worst_k, relative_difference(Jk.template cast<double>(), Jkd));
  }
  std::printf("  %-46s float vs double: uv %.3g px, J_p %.3g, J_params %.3g relative\n", F::name, worst_uv, worst_p,
              worst_k);
  CHECK(worst_uv <= Tol<S>::round_trip_px);
  CHECK(worst_p <= kFloatVsDoubleRel);
  CHECK(worst_k <= kFloatVsDoubleRel);
}

}  // namespace roft::test::cam
