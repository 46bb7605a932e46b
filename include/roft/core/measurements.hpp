// roft/core/measurements.hpp — timestamped sensor samples and poses shared by io, estimator and eval.
//
// Conventions (all of roft):
//   * timestamps are int64 nanoseconds (EuRoC's clock: ns since the Unix epoch; simulated
//     sequences may start at 0); never doubles of seconds, which lose the nanoseconds.
//   * frames: W is the world (ground-truth) frame, B the body frame, which is the IMU frame
//     (EuRoC's and TUM-VI's "S" of imu0, with T_BS = identity in body.yaml).
//   * p_w_b is the position of B's origin in W, in metres; q_w_b rotates B vectors into W
//     (x_W = q_w_b * x_B); quaternions are Eigen's, Hamilton convention, unit norm.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>

namespace roft {

/// One IMU reading, in the IMU (= body) frame.
struct ImuSample {
  int64_t t_ns = 0;                               ///< timestamp [ns]
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();  ///< angular rate [rad/s], IMU frame
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();   ///< specific force [m/s^2], IMU frame (gravity included)
};

/// A ground-truth state: EuRoC's state_groundtruth_estimate0 row (or a pose-only source, in which
/// case v_w_b, bg and ba are zero and has_velocity_bias is false).
struct GroundTruthState {
  int64_t t_ns = 0;                                          ///< timestamp [ns]
  Eigen::Vector3d p_w_b = Eigen::Vector3d::Zero();           ///< position of the body in W [m]
  Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();  ///< orientation, body to W (unit)
  Eigen::Vector3d v_w_b = Eigen::Vector3d::Zero();           ///< velocity of the body in W [m/s]
  Eigen::Vector3d bg = Eigen::Vector3d::Zero();              ///< gyroscope bias [rad/s], IMU frame
  Eigen::Vector3d ba = Eigen::Vector3d::Zero();              ///< accelerometer bias [m/s^2], IMU frame
  bool has_velocity_bias = false;                            ///< v_w_b, bg, ba are known
};

/// A timestamped body pose (a trajectory sample: TUM files, estimator output).
struct StampedPose {
  int64_t t_ns = 0;                                          ///< timestamp [ns]
  Eigen::Vector3d p_w_b = Eigen::Vector3d::Zero();           ///< position of the body in W [m]
  Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();  ///< orientation, body to W (unit)
};

}  // namespace roft
