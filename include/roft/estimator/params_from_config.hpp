// roft/estimator/params_from_config.hpp — the estimator's settings from a VINS-Mono / VINS-Fusion
// configuration (io::VinsConfig): the mapping of the config's fields onto EstimatorParams, the rest at
// EstimatorParams' defaults.
#pragma once

#include <Eigen/Geometry>

#include "roft/estimator/imu_noise.hpp"
#include "roft/estimator/window_types.hpp"
#include "roft/io/vins_config.hpp"

namespace roft::estimator {

/// EstimatorParams with the config's extrinsic (T_b_c), IMU noise densities and g_norm, td and its
/// estimation, extrinsic estimation, solver limits, keyframe parallax, max speed, the initialization's
/// scale check, pixel sigma and keep_imu_chain.
inline EstimatorParams params_from_config(const io::VinsConfig& c) {
  EstimatorParams p;
  p.T_b_c = Eigen::Isometry3d(c.T_b_c);
  p.noise = ImuNoise{c.acc_n, c.gyr_n, c.acc_w, c.gyr_w, c.g_norm, ImuNoiseModel::vins_mono};
  p.g_norm = c.g_norm;
  p.td = c.td;
  p.estimate_td = c.estimate_td;
  p.estimate_extrinsic = c.estimate_extrinsic != 0;
  p.max_num_iterations = c.max_num_iterations;
  p.max_solver_time = c.max_solver_time;
  p.keyframe_parallax = c.keyframe_parallax;
  p.max_speed = c.max_speed;
  p.alignment.max_scale_rel_std = c.init_max_scale_rel_std;
  p.pixel_sigma = c.pixel_sigma;
  p.keep_imu_chain = c.keep_imu_chain;
  return p;
}

}  // namespace roft::estimator
