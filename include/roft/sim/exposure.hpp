// roft/sim/exposure.hpp — photometric variants of real images: an auto-exposure camera's gain jumps,
// and low light with sensor noise (roft_relight writes whole EuRoC/ASL sequences with them).
//
// A pixel of the recorded 8-bit image, I (DN), becomes
//   v = I · exposure · g(t)                                   (the scene's light reaching the sensor)
//   v += sqrt(max(v, 0) / electrons_per_dn) · n1 + read_noise_dn · n2       (only when noise is on)
//   out = clamp(round(v), 0, 255)
// with n1, n2 standard normals per pixel (shot noise: a signal of v DN holds v · electrons_per_dn
// electrons; read noise in DN), drawn from sim::Rng seeded per frame, so a frame's noise depends on
// the seed and its index only. The gain g(t), t [s] from the first frame:
//   period k = floor(t / period_s) has the level L_k = levels[k mod levels.size()];
//   recover_tau_s = 0: g(t) = L_k (held until the next jump);
//   recover_tau_s > 0: g(t) = L_k^exp(-(t - k period_s) / recover_tau_s) (the camera's auto exposure
//   pulls the brightness back to 1, as sim/lighting.hpp's gain_jump does for rendered scenes).
// The recorded image already holds its own sensor noise: the added noise is what a darker exposure
// adds on top (the recorded noise is scaled down with the signal).
#pragma once

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/sim/random.hpp"

namespace roft::sim {

/// Brightness over time (header comment).
struct ExposureSchedule {
  double period_s = 1.0;                         ///< a jump every period [s]
  std::vector<double> levels = {1.0};            ///< gain of successive periods, cycled (> 0)
  double recover_tau_s = 0;                      ///< auto-exposure recovery time constant [s]; 0 holds the level

  void check() const {
    require(period_s > 0 && recover_tau_s >= 0, "ExposureSchedule: period_s must be > 0 and recover_tau_s >= 0");
    require(!levels.empty(), "ExposureSchedule: levels must not be empty");
    for (double l : levels) require(l > 0 && std::isfinite(l), "ExposureSchedule: every level must be finite and > 0");
  }
  /// g(t), t >= 0 [s] from the first frame.
  double gain(double t_s) const {
    const double k = std::floor(std::max(t_s, 0.0) / period_s);
    const double level = levels[static_cast<std::size_t>(k) % levels.size()];
    if (recover_tau_s <= 0) return level;
    return std::pow(level, std::exp(-(t_s - k * period_s) / recover_tau_s));
  }
};

/// The sensor of the darker exposure (header comment).
struct SensorNoise {
  double exposure = 1.0;          ///< light reaching the sensor relative to the recording (> 0)
  bool noise = false;             ///< add shot and read noise
  double electrons_per_dn = 1.0;  ///< conversion gain: electrons per DN (> 0)
  double read_noise_dn = 2.0;     ///< read noise standard deviation [DN] (>= 0)

  void check() const {
    require(exposure > 0 && electrons_per_dn > 0 && read_noise_dn >= 0,
            "SensorNoise: exposure and electrons_per_dn must be > 0, read_noise_dn >= 0");
  }
};

/// The variant of one 8-bit gray image under gain `gain` (header comment); `seed` draws its noise.
inline cv::Mat relight(const cv::Mat& gray8, double gain, const SensorNoise& sensor, std::uint64_t seed) {
  require(!gray8.empty() && gray8.type() == CV_8UC1,
          "relight: expected a non-empty 8-bit single-channel image, got type " + std::to_string(gray8.type()));
  require(gain > 0 && std::isfinite(gain), "relight: the gain must be finite and > 0");
  sensor.check();
  cv::Mat out(gray8.size(), CV_8UC1);
  Rng rng(seed);
  const double scale = sensor.exposure * gain;
  for (int y = 0; y < gray8.rows; ++y) {
    const std::uint8_t* src = gray8.ptr<std::uint8_t>(y);
    std::uint8_t* dst = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < gray8.cols; ++x) {
      double v = src[x] * scale;
      if (sensor.noise) {
        const double n1 = rng.normal(), n2 = rng.normal();
        v += std::sqrt(std::max(v, 0.0) / sensor.electrons_per_dn) * n1 + sensor.read_noise_dn * n2;
      }
      dst[x] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  }
  return out;
}

}  // namespace roft::sim
