// roft/estimator/imu_noise.hpp — the IMU noise parameters of the preintegration, and how they are
// turned into the discrete noise of one integration step.
//
// The four numbers of a VINS-Mono / VINS-Fusion config and of a Kalibr imu.yaml:
//   acc_n  accelerometer white noise      [m/s² /√Hz]   (Kalibr: accelerometer_noise_density)
//   gyr_n  gyroscope white noise          [rad/s /√Hz]  (Kalibr: gyroscope_noise_density)
//   acc_w  accelerometer bias random walk [m/s³ /√Hz]   (Kalibr: accelerometer_random_walk)
//   gyr_w  gyroscope bias random walk     [rad/s² /√Hz] (Kalibr: gyroscope_random_walk)
//   g_norm gravity magnitude [m/s²]; the world gravity vector is g_w = (0, 0, -g_norm) in a z-up world
//
// The midpoint step over [t_k, t_k + Δt] (roft/estimator/imu_preintegration.hpp) is driven by an
// 18-dim noise n = [n_a0, n_g0, n_a1, n_g1, n_ba, n_bg] (white noise at both ends of the step, then
// the bias random walks; the noise Jacobian V puts Δt on the walks), with a diagonal covariance Q
// chosen by `model`:
//
//   vins_mono (default): VINS-Mono's integration_base.h, digit for digit
//     Q = diag(acc_n², gyr_n², acc_n², gyr_n², acc_w², gyr_w²)            (no Δt in Q)
//     Config values are then per-sample standard deviations rather than densities, and the walks
//     add acc_w² Δt² per step instead of acc_w² Δt. VINS-Mono's published configs (EuRoC: 0.08,
//     0.004, 4e-5, 2e-6) are tuned for this model; use it to reproduce VINS-Mono's weighting.
//
//   continuous_time: the values are the continuous-time densities above. A white-noise density σ
//     sampled at 1/Δt gives samples of variance σ²/Δt; every sample is the end of one step and the
//     start of the next, with weight ½ in each, while the midpoint model takes n_a0 and n_a1 as
//     independent. Giving each end twice the sample variance makes the propagated covariance match
//     the accumulated one, (½Δt)²·2·(2σ²/Δt) = σ²Δt per step, i.e. σ²T over T seconds:
//     Q = diag(2 acc_n²/Δt, 2 gyr_n²/Δt, 2 acc_n²/Δt, 2 gyr_n²/Δt, acc_w²/Δt, gyr_w²/Δt)
//     (the walks: V = Δt I, so acc_w² Δt per step). Checked by Monte Carlo with per-sample noise in
//     tests/estimator/test_imu_preintegration.cpp; use it with Kalibr's values.
//
// In vins_mono a config value n corresponds, at the same propagated covariance, to the density
// n·√(Δt/2) (EuRoC at 200 Hz: acc_n 0.08 -> 0.004 m/s²/√Hz, twice Kalibr's 0.002), and a walk w to
// w·√Δt (acc_w 4e-5 -> 2.8e-6 m/s³/√Hz, a thousandth of Kalibr's 3e-3).
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <sstream>
#include <string>

#include "roft/core/error.hpp"

namespace roft::estimator {

/// How ImuNoise's values enter the per-step noise covariance (see the header's top).
enum class ImuNoiseModel { vins_mono, continuous_time };

/// IMU noise; units and the meaning of each model at the header's top.
struct ImuNoise {
  double acc_n = 0;         ///< accelerometer white noise [m/s²/√Hz]
  double gyr_n = 0;         ///< gyroscope white noise [rad/s/√Hz]
  double acc_w = 0;         ///< accelerometer bias random walk [m/s³/√Hz]
  double gyr_w = 0;         ///< gyroscope bias random walk [rad/s²/√Hz]
  double g_norm = 9.81007;  ///< gravity magnitude [m/s²] (VINS-Mono's EuRoC value)
  ImuNoiseModel model = ImuNoiseModel::vins_mono;

  /// VINS-Mono's config/euroc/euroc_config.yaml: acc_n 0.08, gyr_n 0.004, acc_w 4e-5, gyr_w 2e-6,
  /// g_norm 9.81007, with VINS-Mono's discretization.
  static ImuNoise euroc_vins_mono() { return {0.08, 0.004, 0.00004, 2.0e-6, 9.81007, ImuNoiseModel::vins_mono}; }

  /// EuRoC's ADIS16448 from the dataset's Kalibr imu chain (accelerometer_noise_density 2.0e-3,
  /// gyroscope_noise_density 1.6968e-4, accelerometer_random_walk 3.0e-3, gyroscope_random_walk
  /// 1.9393e-5), as continuous-time densities.
  static ImuNoise euroc_kalibr() {
    return {2.0e-3, 1.6968e-4, 3.0e-3, 1.9393e-5, 9.81007, ImuNoiseModel::continuous_time};
  }

  /// The gravity vector in a z-up world [m/s²]: (0, 0, -g_norm). (VINS-Mono's G is its negative.)
  Eigen::Vector3d gravity_w() const { return {0.0, 0.0, -g_norm}; }

  /// Throws roft::Error unless every value is finite and > 0.
  void validate() const {
    const auto check = [](double v, const char* name, const char* unit) {
      if (std::isfinite(v) && v > 0) return;
      std::ostringstream msg;
      msg << "ImuNoise: " << name << " = " << v << ", expected a finite value > 0 [" << unit << "]";
      throw Error(msg.str());
    };
    check(acc_n, "acc_n", "m/s^2/sqrt(Hz)");
    check(gyr_n, "gyr_n", "rad/s/sqrt(Hz)");
    check(acc_w, "acc_w", "m/s^3/sqrt(Hz)");
    check(gyr_w, "gyr_w", "rad/s^2/sqrt(Hz)");
    check(g_norm, "g_norm", "m/s^2");
  }

  /// The 18 diagonal entries of Q for a step of dt seconds, order [n_a0, n_g0, n_a1, n_g1, n_ba, n_bg].
  Eigen::Matrix<double, 18, 1> step_covariance_diagonal(double dt) const {
    Eigen::Matrix<double, 18, 1> q;
    const bool vins = model == ImuNoiseModel::vins_mono;
    const double white = vins ? 1.0 : 2.0 / dt, walk = vins ? 1.0 : 1.0 / dt;
    q.segment<3>(0).setConstant(white * acc_n * acc_n);
    q.segment<3>(3).setConstant(white * gyr_n * gyr_n);
    q.segment<3>(6).setConstant(white * acc_n * acc_n);
    q.segment<3>(9).setConstant(white * gyr_n * gyr_n);
    q.segment<3>(12).setConstant(walk * acc_w * acc_w);
    q.segment<3>(15).setConstant(walk * gyr_w * gyr_w);
    return q;
  }
};

}  // namespace roft::estimator
