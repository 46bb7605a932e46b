#include <doctest/doctest.h>

#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/internal/quantile.hpp"

using roft::internal::quantile;

TEST_SUITE("core") {
  TEST_CASE("quantile: rank floor(q (n - 1)), numpy's method='lower'") {
    // numpy.quantile([4, 1, 3, 2, 5], [0, 0.5, 0.9, 1], method='lower') = [1, 3, 4, 5].
    std::vector<double> odd{4, 1, 3, 2, 5};
    CHECK(quantile(odd, 0.0) == 1);
    CHECK(quantile(odd, 0.5) == 3);
    CHECK(quantile(odd, 0.9) == 4);
    CHECK(quantile(odd, 1.0) == 5);
    // Even count: the lower middle (numpy 'lower': 2 of [1, 2, 3, 4]), not the mean 2.5.
    std::vector<int> even{3, 1, 4, 2};
    CHECK(quantile(even, 0.5) == 2);
    std::vector<double> one{7.5};
    CHECK(quantile(one, 0.9) == 7.5);
  }
  TEST_CASE("quantile: an empty sample or q outside [0, 1] is refused") {
    std::vector<double> none;
    CHECK_THROWS_AS(quantile(none, 0.5), roft::Error);
    std::vector<double> v{1, 2};
    CHECK_THROWS_AS(quantile(v, 1.5), roft::Error);
    CHECK_THROWS_AS(quantile(v, -0.1), roft::Error);
  }
}
