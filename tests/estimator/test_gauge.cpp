// tests/estimator/test_gauge.cpp — turn_about_gravity (roft/estimator/gauge.hpp) against rotations built from
// their parts, at EuRoC's IMU mount (body x up), where the Euler yaw VINS-Mono differences is ill-conditioned.
#include "roft/estimator/gauge.hpp"

#include <doctest/doctest.h>

#include <cmath>

namespace {
using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;

Quaterniond rz(double a) { return Quaterniond(AngleAxisd(a, Vector3d::UnitZ())); }
/// A rotation about a horizontal axis (in W's xy plane at angle phi) by e: a tilt, no turn about gravity.
Quaterniond tilt(double phi, double e) { return Quaterniond(AngleAxisd(e, Vector3d(std::cos(phi), std::sin(phi), 0))); }
double euler_yaw(const Quaterniond& q) {
  const Eigen::Matrix3d R = q.toRotationMatrix();
  return std::atan2(R(1, 0), R(0, 0));
}
/// A body with x up (EuRoC's IMU), heading h, tilted by t towards phi.
Quaterniond body_x_up(double h, double t, double phi) {
  const Quaterniond x_up(AngleAxisd(-M_PI / 2, Vector3d::UnitY()));  // body x -> W z
  return tilt(phi, t) * rz(h) * x_up;
}
/// alpha == beta modulo 2 pi, to 1e-12 rad.
bool same_angle(double alpha, double beta) { return std::abs(std::remainder(alpha - beta, 2 * M_PI)) < 1e-12; }
}  // namespace

TEST_CASE("turn_about_gravity: the turn, not the tilt, at any heading and with body x up") {
  for (const double h : {0.0, 1.0, -2.5, 3.0})
    for (const double t : {0.02, 0.1, 0.3})
      for (const double beta : {0.0, 1e-3, -0.2, 2.9}) {
        CAPTURE(h);
        CAPTURE(t);
        CAPTURE(beta);
        const Quaterniond b = body_x_up(h, t, 0.7);
        // A pure turn about gravity: exactly beta.
        CHECK(same_angle(roft::estimator::turn_about_gravity(rz(beta) * b, b), beta));
        // A tilt on top of the turn (the solve moved frame 0's tilt): still beta; Rz(alpha) b has a's heading.
        const Quaterniond a = tilt(-0.4, 0.01) * rz(beta) * b;
        const double alpha = roft::estimator::turn_about_gravity(a, b);
        CHECK(same_angle(alpha, beta));
        // The same by a sign flip of the quaternion.
        CHECK(same_angle(roft::estimator::turn_about_gravity(Quaterniond(-a.w(), -a.x(), -a.y(), -a.z()), b), beta));
      }
}

TEST_CASE("turn_about_gravity: a tilt change alone is no turn; the Euler yaw difference (VINS-Mono's) is one") {
  const Quaterniond b = body_x_up(0.5, 0.1, 0.3);  // 0.1 rad from vertical
  const Quaterniond a = tilt(0.3 + M_PI / 2, 0.01) * b;  // 0.01 rad of tilt across the tilt's direction
  CHECK(std::abs(roft::estimator::turn_about_gravity(a, b)) < 1e-12);
  // The heading of body x turns by about e / sin(tilt) = 0.1 rad: ten times the tilt change.
  const double euler = euler_yaw(a) - euler_yaw(b);
  CHECK(std::abs(euler) > 0.05);
}
