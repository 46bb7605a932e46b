// roft::internal::ScopedEigenThreads: Eigen's thread count inside the guard, and the caller's after it.
#include <doctest/doctest.h>

#include <Eigen/Core>
#include <omp.h>

#include "roft/core/internal/eigen_threads.hpp"

TEST_SUITE("core") {
  TEST_CASE("ScopedEigenThreads sets Eigen's threads for its scope and restores the caller's") {
    const int omp = omp_get_max_threads();
    Eigen::setNbThreads(0);  // Eigen's default: OpenMP's count
    REQUIRE(Eigen::nbThreads() == omp);
    {
      const roft::internal::ScopedEigenThreads one(1);
      CHECK(Eigen::nbThreads() == 1);
      {
        const roft::internal::ScopedEigenThreads keep(0);  // <= 0 leaves the setting alone
        CHECK(Eigen::nbThreads() == 1);
      }
      CHECK(Eigen::nbThreads() == 1);
    }
    CHECK(Eigen::nbThreads() == omp);
    // The default is restored as the default: a later OpenMP change still reaches Eigen.
    omp_set_num_threads(omp + 3);
    CHECK(Eigen::nbThreads() == omp + 3);
    omp_set_num_threads(omp);
    // An explicit caller setting comes back as it was.
    Eigen::setNbThreads(omp + 1);
    {
      const roft::internal::ScopedEigenThreads one(1);
      CHECK(Eigen::nbThreads() == 1);
    }
    CHECK(Eigen::nbThreads() == omp + 1);
    Eigen::setNbThreads(0);
  }
}
