// roft/estimator/gauge.hpp — the turn about gravity between two orientations: what the sliding window keeps
// of frame 0 after each solve (the unobservable yaw of a visual-inertial estimate).
//
// W is gravity-aligned (g_w = (0, 0, -g)). For body orientations q_w_a and q_w_b, dq = q_w_a q_w_b^-1 is
// split as dq = swing * twist (swing-twist): twist a rotation about W's z by alpha, swing a rotation about a
// horizontal axis. Then Rz(alpha) q_w_b has q_w_a's heading (they differ by a tilt only), and
//   alpha = 2 atan2(dq_z, dq_w)   (the twist's quaternion is (dq_w, 0, 0, dq_z), normalized).
// VINS-Mono instead differences the Euler yaws atan2(R(1,0), R(0,0)) of the two, the heading of body x:
// ill-conditioned when body x is near vertical (EuRoC's IMU mount: body x up), where it is the direction of
// the tilt, so a tilt change e turns it by about e / sin(tilt) (docs/robustness.md section 6).
#pragma once

#include <Eigen/Geometry>

#include <cmath>

namespace roft::estimator {

/// alpha [rad, in (-pi, pi]] such that Rz(alpha) q_w_b has the heading of q_w_a (see the header's top).
inline double turn_about_gravity(const Eigen::Quaterniond& q_w_a, const Eigen::Quaterniond& q_w_b) {
  const Eigen::Quaterniond dq = q_w_a * q_w_b.conjugate();
  double alpha = 2.0 * std::atan2(dq.z(), dq.w());
  if (alpha > M_PI) alpha -= 2.0 * M_PI;  // q and -q: the same rotation
  if (alpha <= -M_PI) alpha += 2.0 * M_PI;
  return alpha;
}

}  // namespace roft::estimator
