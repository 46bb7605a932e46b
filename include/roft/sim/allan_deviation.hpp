// roft/sim/allan_deviation.hpp — the overlapping Allan deviation of a uniformly sampled signal,
// to check an IMU's noise against its densities.
//
// With θ_j = Σ_{i<j} y_i Δt (the integrated signal), averaging time τ = m Δt and N samples:
//   σ²(τ) = 1 / (2 τ² (N - 2m)) Σ_{j=0}^{N-2m-1} (θ_{j+2m} - 2 θ_{j+m} + θ_j)²
// For white noise of density n: σ(τ) = n / √τ; for a random walk of density w: σ(τ) = w √(τ/3).
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "roft/core/error.hpp"

namespace roft::sim {

/// σ(τ) of y (units of y) at τ = m Δt; needs N > 2m samples.
inline double allan_deviation(const std::vector<double>& y, double dt, int m) {
  const std::size_t N = y.size();
  require(m >= 1 && N > 2 * static_cast<std::size_t>(m),
          "allan_deviation: " + std::to_string(N) + " samples for m = " + std::to_string(m) + ", expected more than 2m");
  std::vector<double> th(N + 1, 0.0);
  for (std::size_t i = 0; i < N; ++i) th[i + 1] = th[i] + y[i] * dt;
  const double tau = m * dt;
  double s = 0;
  const std::size_t M = N + 1 - 2 * static_cast<std::size_t>(m);
  for (std::size_t j = 0; j < M; ++j) {
    const double d = th[j + 2 * m] - 2 * th[j + m] + th[j];
    s += d * d;
  }
  return std::sqrt(s / (2.0 * tau * tau * M));
}

}  // namespace roft::sim
