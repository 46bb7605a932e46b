// Equidistant: the camera battery at UMA-VI Bumblebee and TUM-VI-like fisheye intrinsics,
// agreement with OpenCV's cv::fisheye::projectPoints / cv::fisheye::undistortPoints, the optical
// axis (r -> 0) without NaN, and the valid domain.
#include <doctest/doctest.h>

#include <opencv2/calib3d.hpp>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "../numerical_jacobian.hpp"
#include "camera_battery.hpp"
#include "roft/camera/equidistant.hpp"

using namespace roft;
using camera::Equidistant;
using test::cam::BumblebeeEquidistant;
using test::cam::TumViEquidistant;

namespace {

cv::Matx33d camera_matrix(const Equidistant<double>& c) { return {c.fx(), 0, c.cx(), 0, c.fy(), c.cy(), 0, 0, 1}; }
cv::Vec4d dist_coeffs(const Equidistant<double>& c) {
  return {c.params()[4], c.params()[5], c.params()[6], c.params()[7]};
}

template <class F>
void compare_with_opencv() {
  const auto cam = F::make_double();
  const auto pts = test::cam::random_points<F>(3000, 23);
  std::vector<cv::Point3d> obj;
  for (const auto& p : pts) obj.emplace_back(p[0], p[1], p[2]);
  std::vector<cv::Point2d> img;
  cv::fisheye::projectPoints(obj, img, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), camera_matrix(cam), dist_coeffs(cam));
  double worst = 0;
  std::vector<cv::Point2d> src;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    Eigen::Vector2d uv;
    REQUIRE(cam.project(pts[i], uv));
    worst = std::max({worst, std::abs(uv[0] - img[i].x), std::abs(uv[1] - img[i].y)});
    src.emplace_back(uv[0], uv[1]);
  }
  // OpenCV computes θ = atan(r / Z) on (X/Z, Y/Z), roft atan2(r, Z) on (X, Y, Z): the same
  // function, rounded differently. 1e-9 px is 1e-12 relative at these pixel magnitudes.
  std::printf("  %-46s vs cv::fisheye::projectPoints: max %.3g px over %zu points\n", F::name, worst, pts.size());
  CHECK(worst <= 1e-9);

  std::vector<cv::Point2d> dst;
  // OpenCV runs Newton on θ too and stops when the change of θ is below epsilon.
  cv::fisheye::undistortPoints(src, dst, camera_matrix(cam), dist_coeffs(cam), cv::noArray(), cv::noArray(),
                               cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-15));
  double worst_un = 0, worst_px_roft = 0, worst_px_cv = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector2d uv(src[i].x, src[i].y);
    Eigen::Vector3d x;
    REQUIRE(cam.unproject(uv, x));
    const Eigen::Vector3d xc(dst[i].x, dst[i].y, 1);
    worst_un = std::max(worst_un, (x - xc).cwiseAbs().maxCoeff() / std::max(1.0, x.head<2>().norm()));
    Eigen::Vector2d back;
    REQUIRE(cam.project(x, back));
    worst_px_roft = std::max(worst_px_roft, (back - uv).cwiseAbs().maxCoeff());
    REQUIRE(cam.project(xc, back));
    worst_px_cv = std::max(worst_px_cv, (back - uv).cwiseAbs().maxCoeff());
  }
  std::printf("  %-46s unproject vs cv::fisheye::undistortPoints: max %.3g relative on the normalized plane; "
              "re-projection error roft %.3g px, OpenCV %.3g px\n",
              F::name, worst_un, worst_px_roft, worst_px_cv);
  // Both run Newton on θ to machine precision; x = tan θ / θ_d m amplifies θ's rounding by
  // 1 / (sin θ cos θ), large near θ = π/2 (TUM-VI-like corners), hence relative to max(1, |x|).
  CHECK(worst_un <= 1e-12);
  CHECK(worst_px_roft <= 1e-9);
}

}  // namespace

static_assert(camera::CameraModel<Equidistant<ceres::Jet<double, 3>>>);
static_assert(camera::CameraModel<Equidistant<ceres::Jet<double, 8>>>);

TEST_SUITE("camera") {
  TEST_CASE_TEMPLATE("equidistant battery: pixel and point round trips, behind the camera", F,
                     BumblebeeEquidistant<double>, BumblebeeEquidistant<float>, TumViEquidistant<double>,
                     TumViEquidistant<float>) {
    test::cam::check_pixel_round_trip<F>();
    test::cam::check_point_round_trip<F>();
    test::cam::check_behind_camera<F>();
  }

  TEST_CASE_TEMPLATE("equidistant battery: Jacobians vs central differences and ceres::Jet", F,
                     BumblebeeEquidistant<double>, TumViEquidistant<double>) {
    test::cam::check_jacobians_numerical<F>();
    test::cam::check_jacobians_jet<F>();
  }

  TEST_CASE_TEMPLATE("equidistant battery: float against double", F, BumblebeeEquidistant<float>,
                     TumViEquidistant<float>) {
    test::cam::check_float_vs_double<F>();
  }

  TEST_CASE("equidistant: project and unproject equal OpenCV's fisheye model") {
    compare_with_opencv<BumblebeeEquidistant<double>>();
    compare_with_opencv<TumViEquidistant<double>>();
  }

  TEST_CASE("equidistant: the optical axis (r -> 0) gives finite values and Jacobians, continuous across the branch") {
    const auto cam = BumblebeeEquidistant<double>::make_double();
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> Jp;
    Eigen::Matrix<double, 2, 8> Jk;
    REQUIRE(cam.project(Eigen::Vector3d(0, 0, 2), uv, &Jp, &Jk));
    CHECK(uv[0] == cam.cx());
    CHECK(uv[1] == cam.cy());
    CHECK(Jp.allFinite());
    CHECK(Jk.allFinite());
    CHECK(Jp(0, 0) == doctest::Approx(cam.fx() / 2).epsilon(1e-15));
    CHECK(Jp(1, 1) == doctest::Approx(cam.fy() / 2).epsilon(1e-15));
    CHECK(Jp(0, 2) == 0.0);
    // Either side of the branch (r² = ε Z²), values and Jacobians agree with the general formula.
    const double eps = std::numeric_limits<double>::epsilon();
    for (double t : {0.0, 1e-300, 1e-20, 1e-12, 0.5 * std::sqrt(eps), 2 * std::sqrt(eps), 1e-7, 1e-5}) {
      const Eigen::Vector3d p(0.6 * t, -0.8 * t, 1.0);
      Eigen::Vector2d a;
      Eigen::Matrix<double, 2, 3> Ja;
      Eigen::Matrix<double, 2, 8> Jka;
      REQUIRE(cam.project(p, a, &Ja, &Jka));
      CHECK(a.allFinite());
      CHECK(Ja.allFinite());
      CHECK(Jka.allFinite());
      // Reference: the first-order expansion around the axis, u = fx X / Z (1 + (k1 - 1/3) θ²).
      const double k1 = cam.params()[4];
      CHECK(a[0] == doctest::Approx(cam.cx() + cam.fx() * p[0] * (1 + (k1 - 1.0 / 3) * t * t)).epsilon(1e-14));
      CHECK((Ja - Jp * 2).cwiseAbs().maxCoeff() <= (1e-6 + t) * cam.fx());  // Jp was at Z = 2
      Eigen::Vector3d x;
      REQUIRE(cam.unproject(a, x));
      CHECK(x.allFinite());
      CHECK((x - p).cwiseAbs().maxCoeff() <= 1e-15 + 1e-12 * t);
    }
    // Jets through the axis: sqrt(0) must not be reached (its derivative is infinite).
    using J3 = ceres::Jet<double, 3>;
    Eigen::Matrix<J3, 2, 1> uvj;
    REQUIRE(cam.cast<J3>().project(Eigen::Matrix<J3, 3, 1>(J3(0, 0), J3(0, 1), J3(1, 2)), uvj));
    CHECK(uvj[0].v.allFinite());
    CHECK(uvj[1].v.allFinite());
    CHECK(uvj[0].v[0] == doctest::Approx(cam.fx()));
    using J2 = ceres::Jet<double, 2>;
    Eigen::Matrix<J2, 3, 1> xj;
    REQUIRE(cam.cast<J2>().unproject(Eigen::Matrix<J2, 2, 1>(J2(cam.cx(), 0), J2(cam.cy(), 1)), xj));
    CHECK(xj[0].v.allFinite());
    CHECK(xj[0].v[0] == doctest::Approx(1 / cam.fx()));
  }

  TEST_CASE("equidistant: the valid domain ends where θ_d stops increasing, and at θ = π/2") {
    // k1 = -0.3: dθ_d/dθ = 1 - 0.9 θ² vanishes at θ = sqrt(1 / 0.9) = 1.0541 rad.
    const Equidistant<double> cam(640, 480, 300, 300, 320, 240, -0.3, 0, 0, 0);
    CHECK(cam.theta_max() == doctest::Approx(std::sqrt(1 / 0.9)).epsilon(1e-13));
    Eigen::Vector2d uv;
    CHECK(cam.project(Eigen::Vector3d(std::tan(1.0), 0, 1), uv));
    CHECK_FALSE(cam.project(Eigen::Vector3d(std::tan(1.1), 0, 1), uv));
    Eigen::Vector3d x;
    const double td_max = cam.theta_max() * (1 - 0.3 * cam.theta_max() * cam.theta_max());  // 0.7027
    CHECK(cam.unproject(Eigen::Vector2d(320 + 300 * 0.99 * td_max, 240), x));
    CHECK_FALSE(cam.unproject(Eigen::Vector2d(320 + 300 * 1.01 * td_max, 240), x));
    // No distortion: the domain is the half space Z > 0; a ray at 89.9 degrees still projects.
    const Equidistant<double> ideal(640, 480, 300, 300, 320, 240, 0, 0, 0, 0);
    CHECK(ideal.theta_max() == std::numbers::pi / 2);
    CHECK(ideal.project(Eigen::Vector3d(1, 0, std::tan(0.1 * std::numbers::pi / 180)), uv));
    CHECK(uv[0] == doctest::Approx(320 + 300 * 89.9 * std::numbers::pi / 180).epsilon(1e-12));
    CHECK_FALSE(ideal.project(Eigen::Vector3d(1, 0, 0), uv));
    CHECK_FALSE(ideal.unproject(Eigen::Vector2d(320 + 300 * std::numbers::pi / 2 * 1.001, 240), x));
  }

  TEST_CASE("equidistant: cast keeps the image size and parameters") {
    const auto cam = TumViEquidistant<double>::make_double();
    const Equidistant<float> f = cam.cast<float>();
    CHECK(f.width() == 512);
    CHECK(f.height() == 512);
    CHECK(f.params() == cam.params().cast<float>());
    CHECK(f.theta_max() == doctest::Approx(cam.theta_max()).epsilon(1e-6));
  }
}
