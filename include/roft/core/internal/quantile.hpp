// roft/core/internal/quantile.hpp — the q-quantile of a sample by partial sort, for the diagnostics
// (SolveStats' medians and percentiles); not part of the public API.
//
//   quantile(v, q) = the element of rank floor(q (n - 1)) (0-based) of v, n = v.size(), q in [0, 1]:
//   the lower middle for a median of an even count, the minimum at q = 0, the maximum at q = 1.
//   No interpolation (numpy's method='lower'). v is reordered (std::nth_element, O(n)).
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

#include "roft/core/error.hpp"

namespace roft::internal {

/// The q-quantile (q in [0, 1]) of v as above; v must not be empty. Reorders v.
template <class T>
T quantile(std::vector<T>& v, double q) {
  require(!v.empty() && q >= 0.0 && q <= 1.0, "quantile: needs a non-empty sample and q in [0, 1]");
  const auto it = v.begin() + static_cast<std::ptrdiff_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), it, v.end());
  return *it;
}

}  // namespace roft::internal
