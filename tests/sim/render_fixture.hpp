// tests/sim/render_fixture.hpp — EuRoC cam0 and simple trajectories for the rendering tests.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

#include "roft/camera/pinhole_radtan.hpp"
#include "roft/io/calibration.hpp"
#include "roft/sim/trajectory.hpp"
#include "sim_test_support.hpp"

namespace roft::test::sim {

using Camera = roft::camera::PinholeRadtan<double>;

/// EuRoC cam0 (752x480, radtan) and its T_b_c from the committed sensor.yaml.
inline roft::io::CameraCalibration<Camera> euroc_cam0() {
  return roft::io::read_euroc_sensor_yaml<Camera>(euroc_cam0_yaml());
}

/// The base orientation of roft::sim random trajectories: body x up, body z (cam0's axis) along +x.
inline Eigen::Matrix3d level_orientation(double yaw = 0.0) {
  Eigen::Matrix3d R0;
  R0 << 0, 0, 1, 0, -1, 0, 1, 0, 0;
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R0;
}

/// A body standing still at p_w with R_w_b for `duration` seconds.
inline roft::sim::Trajectory still(const Eigen::Vector3d& p_w, const Eigen::Matrix3d& R_w_b, double duration = 10.0) {
  std::vector<roft::StampedPose> poses(2);
  poses[0].p_w_b = poses[1].p_w_b = p_w;
  poses[0].q_w_b = poses[1].q_w_b = Eigen::Quaterniond(R_w_b);
  poses[1].t_ns = static_cast<int64_t>(duration * 1e9);
  return roft::sim::Trajectory::fit(poses);
}

}  // namespace roft::test::sim
