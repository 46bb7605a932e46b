// roft/sim/imu_synthesizer.hpp — accelerometer and gyroscope readings from a Trajectory.
//
// At t_k = t_first + k / rate (stamps rounded to integer ns; the trajectory is evaluated at the
// rounded stamp), in the body (= IMU) frame B, with g_w = (0, 0, -g_norm):
//   acc_k = R_w_bᵀ (a_w - g_w) + ba_k + n_a,k        gyro_k = ω_b + bg_k + n_g,k
//   n_a,k ~ N(0, acc_n² / Δt) per axis,              n_g,k ~ N(0, gyr_n² / Δt)
//   ba_{k+1} = ba_k + N(0, acc_w² Δt),               bg_{k+1} = bg_k + N(0, gyr_w² Δt)
// with Δt = 1 / rate and the continuous-time densities of ImuNoise (acc_n [m/s²/√Hz], gyr_n
// [rad/s/√Hz], acc_w [m/s³/√Hz], gyr_w [rad/s²/√Hz]; ImuNoise::euroc_kalibr() is EuRoC's). The
// Allan deviation of such a signal is σ(τ)² = n²/τ + w² τ/3. The truth holds, per sample, the
// pose, velocity and the biases that sample carries. Deterministic for a seed; with noise off the
// readings are exact (biases stay at their initial values, the random walk is off too).
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/measurements.hpp"
#include "roft/estimator/imu_noise.hpp"
#include "roft/sim/random.hpp"
#include "roft/sim/trajectory.hpp"

namespace roft::sim {

/// How synthesize_imu samples and corrupts the trajectory.
struct ImuSynthParams {
  double rate_hz = 200.0;                                          ///< sample rate [Hz]
  estimator::ImuNoise noise = estimator::ImuNoise::euroc_kalibr();  ///< densities and g_norm
  Eigen::Vector3d ba0 = Eigen::Vector3d::Zero();                   ///< initial accelerometer bias [m/s²]
  Eigen::Vector3d bg0 = Eigen::Vector3d::Zero();                   ///< initial gyroscope bias [rad/s]
  bool white_noise = true;                                         ///< add n_a, n_g
  bool bias_walk = true;                                           ///< let the biases random-walk
  std::uint64_t seed = 1;
  double t_begin_s = -1;  ///< first sample time [s, trajectory time]; < 0: trajectory start
  double t_end_s = -1;    ///< last sample at or before this [s]; < 0: trajectory end
};

/// The readings and, per reading, the true state (has_velocity_bias = true).
struct ImuSequence {
  std::vector<ImuSample> samples;
  std::vector<GroundTruthState> truth;
};

/// The exact (noise- and bias-free) specific force and angular rate at trajectory time t [s].
inline ImuSample ideal_imu(const Trajectory& traj, double t_s, double g_norm) {
  const PoseDerivatives d = traj.at(t_s);
  ImuSample s;
  s.t_ns = traj.stamp_ns(t_s);
  s.acc = d.T_w_b.linear().transpose() * (d.a_w - Eigen::Vector3d(0, 0, -g_norm));
  s.gyro = d.w_b;
  return s;
}

/// The IMU of the header's top over the trajectory.
inline ImuSequence synthesize_imu(const Trajectory& traj, const ImuSynthParams& p = {}) {
  require(p.rate_hz > 0 && std::isfinite(p.rate_hz),
          "synthesize_imu: rate_hz = " + std::to_string(p.rate_hz) + ", expected > 0");
  const bool noisy = p.white_noise || p.bias_walk;
  if (noisy) p.noise.validate();
  const double t_a = p.t_begin_s >= 0 ? p.t_begin_s : traj.t_begin();
  const double t_b = p.t_end_s >= 0 ? p.t_end_s : traj.t_end();
  require(t_a >= traj.t_begin() - 1e-9 && t_b <= traj.t_end() + 1e-9 && t_b > t_a,
          "synthesize_imu: window [" + std::to_string(t_a) + ", " + std::to_string(t_b) + "] s outside the trajectory [" +
              std::to_string(traj.t_begin()) + ", " + std::to_string(traj.t_end()) + "] s");
  const double dt = 1.0 / p.rate_hz;
  const int64_t first_ns = traj.stamp_ns(t_a);
  const double span_ns = (t_b - traj.seconds(first_ns)) * 1e9;
  const int64_t n = static_cast<int64_t>(std::floor(span_ns * p.rate_hz * 1e-9 + 1e-9)) + 1;
  const double sa = p.noise.acc_n / std::sqrt(dt), sg = p.noise.gyr_n / std::sqrt(dt);
  const double wa = p.noise.acc_w * std::sqrt(dt), wg = p.noise.gyr_w * std::sqrt(dt);
  const Eigen::Vector3d g_w(0, 0, -p.noise.g_norm);
  Rng rng(p.seed);
  auto gauss3 = [&](double s) { return Eigen::Vector3d(s * rng.normal(), s * rng.normal(), s * rng.normal()); };
  ImuSequence out;
  out.samples.reserve(n);
  out.truth.reserve(n);
  Eigen::Vector3d ba = p.ba0, bg = p.bg0;
  for (int64_t k = 0; k < n; ++k) {
    const int64_t t_ns = first_ns + static_cast<int64_t>(std::llround(k * 1e9 / p.rate_hz));
    double t = traj.seconds(t_ns);
    t = std::min(t, traj.t_end());
    const PoseDerivatives d = traj.at(t);
    const Eigen::Matrix3d R = d.T_w_b.linear();
    ImuSample s;
    s.t_ns = t_ns;
    s.acc = R.transpose() * (d.a_w - g_w) + ba;
    s.gyro = d.w_b + bg;
    if (p.white_noise) {
      s.acc += gauss3(sa);
      s.gyro += gauss3(sg);
    }
    GroundTruthState g;
    g.t_ns = t_ns;
    g.p_w_b = d.T_w_b.translation();
    g.q_w_b = Eigen::Quaterniond(R).normalized();
    g.v_w_b = d.v_w;
    g.ba = ba;
    g.bg = bg;
    g.has_velocity_bias = true;
    out.samples.push_back(s);
    out.truth.push_back(g);
    if (p.bias_walk) {
      ba += gauss3(wa);
      bg += gauss3(wg);
    }
  }
  return out;
}

}  // namespace roft::sim
