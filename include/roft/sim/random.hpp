// roft/sim/random.hpp — portable deterministic random numbers for the simulator.
//
// std::normal_distribution and std::uniform_real_distribution are implementation-defined (their
// outputs differ between libstdc++, libc++ and MSVC for the same engine state), so the simulator
// draws from std::mt19937_64 (whose output sequence the standard fixes) through these functions,
// which give the same numbers on every platform for a seed.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace roft::sim {

/// A seeded generator: uniform doubles in [0, 1) from the top 53 bits, standard normals by the
/// Box-Muller transform (both values of each pair are used), integers in [0, n) by rejection.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}

  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  /// Uniform in [a, b).
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  /// Standard normal N(0, 1).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = uniform();
    while (u1 <= 0.0) u1 = uniform();
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1)), a = 6.283185307179586 * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }
  /// Normal N(mean, sigma²).
  double normal(double mean, double sigma) { return mean + sigma * normal(); }
  /// Uniform integer in [0, n), n >= 1 (rejection sampling, no modulo bias).
  std::uint64_t index(std::uint64_t n) {
    const std::uint64_t limit = ~std::uint64_t{0} - (~std::uint64_t{0} % n);
    std::uint64_t x;
    do x = engine_();
    while (x >= limit);
    return x % n;
  }
  /// A 64-bit word (for seeding sub-generators).
  std::uint64_t bits() { return engine_(); }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace roft::sim
