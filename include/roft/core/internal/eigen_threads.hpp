// roft/core/internal/eigen_threads.hpp — Eigen's thread count set for a scope and restored after it
// (the estimator's update runs its dense products on one thread); not part of the public API.
//
// Eigen::setNbThreads is process-wide: a guard is only safe where no other thread runs Eigen
// products meanwhile (roft's pipeline runs the tracker and the estimator one after the other).
#pragma once

#include <Eigen/Core>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace roft::internal {

class ScopedEigenThreads {
 public:
  /// n > 0: Eigen uses n threads until the guard ends; n <= 0: leaves the setting alone.
  explicit ScopedEigenThreads(int n) : active_(n > 0), saved_(Eigen::nbThreads()) {
    if (active_) Eigen::setNbThreads(n);
  }
  ~ScopedEigenThreads() {
    if (!active_) return;
#ifdef _OPENMP
    // Eigen reports its default (OpenMP's max threads) as a number; restore "default", not the number,
    // so that a later omp_set_num_threads still applies.
    if (saved_ == omp_get_max_threads()) {
      Eigen::setNbThreads(0);
      return;
    }
#endif
    Eigen::setNbThreads(saved_);
  }
  ScopedEigenThreads(const ScopedEigenThreads&) = delete;
  ScopedEigenThreads& operator=(const ScopedEigenThreads&) = delete;

 private:
  bool active_;
  int saved_;
};

}  // namespace roft::internal
