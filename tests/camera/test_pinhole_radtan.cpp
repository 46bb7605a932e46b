// PinholeRadtan: the camera battery (round trips, Jacobians vs central differences and
// ceres::Jet, behind the camera, float vs double) at EuRoC cam0 and UMA-VI cam2 intrinsics,
// agreement with OpenCV's cv::projectPoints / cv::undistortPoints, and the valid domain.
#include <doctest/doctest.h>

#include <opencv2/calib3d.hpp>

#include <cmath>
#include <cstdio>
#include <limits>
#include <type_traits>
#include <vector>

#include "../numerical_jacobian.hpp"
#include "camera_battery.hpp"
#include "roft/camera/pinhole_radtan.hpp"

using namespace roft;
using camera::PinholeRadtan;
using test::cam::EurocRadtan;

namespace {

/// UMA-VI cam2 (umavi_cam2_pinhole.yaml): 752x480, radial-tangential, milder than EuRoC.
template <class S>
struct UmaCam2Radtan {
  using Camera = PinholeRadtan<S>;
  static constexpr const char* name = "UMA-VI cam2 radtan 752x480";
  static PinholeRadtan<double> make_double() {
    return {752, 480, 6.0574557772998530e+02, 6.0797354149955750e+02, 3.7036057368013400e+02, 2.0606348100221066e+02,
            -1.1566634307511932e-01, 8.9876999685287520e-02, -5.5827940209186630e-04, -1.8357664315637888e-03};
  }
  static Camera make() { return make_double().template cast<S>(); }
  static bool in_domain(const Eigen::Vector2d&) { return true; }
};

cv::Matx33d camera_matrix(const PinholeRadtan<double>& c) {
  return {c.fx(), 0, c.cx(), 0, c.fy(), c.cy(), 0, 0, 1};
}
cv::Vec4d dist_coeffs(const PinholeRadtan<double>& c) {
  return {c.params()[4], c.params()[5], c.params()[6], c.params()[7]};
}

}  // namespace

static_assert(camera::CameraModel<PinholeRadtan<ceres::Jet<double, 3>>>);
// camera.hpp recognizes ceres::Jet without including Ceres (camera::DualNumber), nested ones too.
static_assert(camera::DualNumber<ceres::Jet<double, 3>> && !camera::DualNumber<double>);
static_assert(std::is_same_v<camera::real_t<ceres::Jet<ceres::Jet<float, 2>, 3>>, float>);
static_assert(std::is_same_v<camera::real_t<double>, double>);
static_assert(camera::CameraModel<PinholeRadtan<ceres::Jet<double, 8>>>);

TEST_SUITE("camera") {
  TEST_CASE("value_of reads the value part of a dual number, nested or not") {
    using J2 = ceres::Jet<double, 2>;
    CHECK(camera::value_of(J2(1.25, 0)) == 1.25);
    CHECK(camera::value_of(ceres::Jet<J2, 3>(J2(-2.5, 1))) == -2.5);
    CHECK(camera::value_of(0.5f) == 0.5);
  }
  TEST_CASE_TEMPLATE("pinhole-radtan battery: pixel and point round trips, behind the camera", F, EurocRadtan<double>,
                     EurocRadtan<float>, UmaCam2Radtan<double>, UmaCam2Radtan<float>) {
    test::cam::check_pixel_round_trip<F>();
    test::cam::check_point_round_trip<F>();
    test::cam::check_behind_camera<F>();
  }

  TEST_CASE_TEMPLATE("pinhole-radtan battery: Jacobians vs central differences and ceres::Jet", F, EurocRadtan<double>,
                     UmaCam2Radtan<double>) {
    test::cam::check_jacobians_numerical<F>();
    test::cam::check_jacobians_jet<F>();
  }

  TEST_CASE_TEMPLATE("pinhole-radtan battery: float against double", F, EurocRadtan<float>, UmaCam2Radtan<float>) {
    test::cam::check_float_vs_double<F>();
  }

  TEST_CASE("pinhole-radtan: project equals cv::projectPoints (EuRoC cam0)") {
    const auto cam = EurocRadtan<double>::make_double();
    const auto pts = test::cam::random_points<EurocRadtan<double>>(3000, 21);
    std::vector<cv::Point3d> obj;
    for (const auto& p : pts) obj.emplace_back(p[0], p[1], p[2]);
    std::vector<cv::Point2d> img;
    cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), camera_matrix(cam), dist_coeffs(cam), img);
    double worst = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      Eigen::Vector2d uv;
      REQUIRE(cam.project(pts[i], uv));
      worst = std::max({worst, std::abs(uv[0] - img[i].x), std::abs(uv[1] - img[i].y)});
    }
    std::printf("  radtan vs cv::projectPoints: max %.3g px over %zu points\n", worst, pts.size());
    CHECK(worst <= 1e-9);  // the same formula in double: only the order of operations differs
  }

  TEST_CASE("pinhole-radtan: unproject vs cv::undistortPoints (EuRoC cam0, whole image)") {
    const auto cam = EurocRadtan<double>::make_double();
    const auto grid = test::cam::pixel_grid(cam.width(), cam.height(), 8);
    std::vector<cv::Point2d> src, dst;
    for (const auto& g : grid) src.emplace_back(g[0], g[1]);
    // OpenCV iterates a fixed point x <- (x_d - tangential(x)) / radial(x) and stops when the
    // re-projection error is below epsilon pixels: asked for 1e-11 px within 10000 iterations.
    cv::undistortPoints(src, dst, camera_matrix(cam), dist_coeffs(cam), cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 10000, 1e-11));
    double worst = 0, worst_px_roft = 0, worst_px_cv = 0;
    for (std::size_t i = 0; i < grid.size(); ++i) {
      Eigen::Vector3d x;
      REQUIRE(cam.unproject(grid[i], x));
      worst = std::max({worst, std::abs(x[0] - dst[i].x), std::abs(x[1] - dst[i].y)});
      Eigen::Vector2d back;
      REQUIRE(cam.project(x, back));
      worst_px_roft = std::max(worst_px_roft, (back - grid[i]).cwiseAbs().maxCoeff());
      REQUIRE(cam.project(Eigen::Vector3d(dst[i].x, dst[i].y, 1), back));
      worst_px_cv = std::max(worst_px_cv, (back - grid[i]).cwiseAbs().maxCoeff());
    }
    std::printf("  radtan unproject vs cv::undistortPoints: max %.3g on the normalized plane over %zu pixels; "
                "re-projection error roft %.3g px, OpenCV %.3g px\n",
                worst, grid.size(), worst_px_roft, worst_px_cv);
    // Both solve the same equation; the difference is bounded by OpenCV's stopping error
    // (1e-11 px) divided by fx and the distortion's slope (>= 0.3 here): 1e-10 leaves margin.
    CHECK(worst <= 1e-10);
    CHECK(worst_px_roft <= 1e-9);
  }

  TEST_CASE("pinhole-radtan: distort's Jacobian, undistort, cast") {
    const auto cam = EurocRadtan<double>::make_double();
    double worst = 0;
    for (const Eigen::Vector3d& p : test::cam::random_points<EurocRadtan<double>>(100, 5)) {
      const Eigen::Vector2d xn = p.head<2>() / p[2];
      Eigen::Vector2d xd;
      Eigen::Matrix2d J;
      REQUIRE(cam.distort(xn, xd, &J));
      const Eigen::MatrixXd N = test::numerical_jacobian(
          [&](const Eigen::VectorXd& x) {
            Eigen::Vector2d o;
            REQUIRE(cam.distort(Eigen::Vector2d(x), o));
            return Eigen::VectorXd(o);
          },
          Eigen::VectorXd(xn), 1e-6);
      worst = std::max(worst, test::relative_difference(J, N));
      Eigen::Vector2d back;
      REQUIRE(cam.undistort(xd, back));
      CHECK((back - xn).cwiseAbs().maxCoeff() <= 1e-12);
    }
    CHECK(worst <= 1e-6);
    const PinholeRadtan<float> f = cam.cast<float>();
    CHECK(f.width() == 752);
    CHECK(f.height() == 480);
    CHECK(f.fx() == static_cast<float>(458.654));
    CHECK(f.params()[7] == static_cast<float>(1.76187114e-05));
    CHECK(cam.r2_max() == std::numeric_limits<double>::infinity());  // EuRoC cam0: monotonic everywhere
  }

  TEST_CASE("pinhole-radtan: the valid domain ends where the radial distortion folds back") {
    // k1 = -0.5, k2 = 0: r (1 - 0.5 r²) increases up to r² = 2/3, where it reaches 0.544.
    const PinholeRadtan<double> cam(640, 480, 400, 400, 320, 240, -0.5, 0, 0, 0);
    CHECK(cam.r2_max() == doctest::Approx(2.0 / 3.0).epsilon(1e-15));
    Eigen::Vector2d uv;
    CHECK(cam.project(Eigen::Vector3d(std::sqrt(0.6), 0, 1), uv));
    CHECK_FALSE(cam.project(Eigen::Vector3d(std::sqrt(0.7), 0, 1), uv));
    CHECK_FALSE(cam.project(Eigen::Vector3d(1e300, 0, 1e-300), uv));
    Eigen::Vector3d x;
    CHECK(cam.unproject(Eigen::Vector2d(320 + 400 * 0.5, 240), x));    // r_d = 0.5 < 0.544
    CHECK(x[0] - 0.5 * x[0] * x[0] * x[0] == doctest::Approx(0.5).epsilon(1e-12));
    CHECK_FALSE(cam.unproject(Eigen::Vector2d(320 + 400 * 0.6, 240), x));  // r_d = 0.6: no solution
    // k1 = 0.1, k2 = -0.05: 1 + 0.3 s - 0.25 s² = 0 at s = (0.3 + sqrt(1.09)) / 0.5.
    CHECK(PinholeRadtan<double>::monotonic_r2_limit(0.1, -0.05) ==
          doctest::Approx((0.3 + std::sqrt(1.09)) / 0.5).epsilon(1e-14));
    CHECK(PinholeRadtan<double>::monotonic_r2_limit(0.1, 0.05) == std::numeric_limits<double>::infinity());
    CHECK(PinholeRadtan<double>::monotonic_r2_limit(0, 0) == std::numeric_limits<double>::infinity());
  }

  TEST_CASE("pinhole-radtan: the principal point and Jets on the optical axis") {
    const auto cam = EurocRadtan<double>::make_double();
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> J;
    REQUIRE(cam.project(Eigen::Vector3d(0, 0, 2), uv, &J));
    CHECK(uv[0] == cam.cx());
    CHECK(uv[1] == cam.cy());
    CHECK(J(0, 0) == doctest::Approx(cam.fx() / 2));
    using J3 = ceres::Jet<double, 3>;
    Eigen::Matrix<J3, 2, 1> uvj;
    REQUIRE(cam.cast<J3>().project(Eigen::Matrix<J3, 3, 1>(J3(0, 0), J3(0, 1), J3(2, 2)), uvj));
    CHECK(uvj[0].v.allFinite());
    CHECK(uvj[0].v[0] == doctest::Approx(cam.fx() / 2));
  }
}
