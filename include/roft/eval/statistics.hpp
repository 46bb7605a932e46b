// roft/eval/statistics.hpp — the summary statistics of an error array, evo's StatisticsType:
// rmse = sqrt(mean(e^2)), mean, median (numpy's: the mean of the two middle values for an even
// count), std (population, numpy's default ddof = 0), min, max, sse = sum(e^2).
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "roft/core/error.hpp"

namespace roft::eval {

struct Statistics {
  double rmse = 0, mean = 0, median = 0, std = 0, min = 0, max = 0, sse = 0;
  std::size_t count = 0;
};

/// The statistics of `e` (non-empty). Sums are accumulated in order, as numpy's pairwise sums
/// differ from them only in the last bits.
inline Statistics statistics(const std::vector<double>& e) {
  require(!e.empty(), "statistics: no error values (nothing was compared)");
  Statistics s;
  s.count = e.size();
  const double n = static_cast<double>(e.size());
  double sum = 0, sse = 0;
  for (double v : e) sum += v, sse += v * v;
  s.sse = sse;
  s.mean = sum / n;
  s.rmse = std::sqrt(sse / n);
  double var = 0;
  for (double v : e) var += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(var / n);
  const auto [lo, hi] = std::minmax_element(e.begin(), e.end());
  s.min = *lo;
  s.max = *hi;
  std::vector<double> sorted = e;
  std::sort(sorted.begin(), sorted.end());
  const std::size_t m = sorted.size() / 2;
  s.median = sorted.size() % 2 ? sorted[m] : 0.5 * (sorted[m - 1] + sorted[m]);
  return s;
}

}  // namespace roft::eval
