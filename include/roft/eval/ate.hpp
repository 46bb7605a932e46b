// roft/eval/ate.hpp — absolute trajectory error: evo's APE, translation part (`evo_ape ... -r trans_part`,
// its default), on matched and aligned trajectories:
//   e_k = | p_est,k - p_ref,k |          (metres; the estimate already aligned, see alignment.hpp)
// with the statistics of statistics.hpp over all matched poses. "ATE" in roft = this RMSE.
#pragma once

#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/measurements.hpp"
#include "roft/eval/statistics.hpp"

namespace roft::eval {

struct AteResult {
  std::vector<double> errors;           ///< e_k per matched pose [m]
  std::vector<std::int64_t> t_ns;       ///< the estimate's timestamp of each
  Statistics stats;
};

/// ATE of `est` (aligned) against `ref`, matched pose by pose. Throws roft::Error on a length
/// mismatch or empty input.
inline AteResult ate(const std::vector<StampedPose>& ref, const std::vector<StampedPose>& est) {
  require(ref.size() == est.size(), "ate: " + std::to_string(est.size()) + " estimated vs " +
                                        std::to_string(ref.size()) + " reference poses, expected matched trajectories");
  require(!est.empty(), "ate: no matched poses");
  AteResult r;
  r.errors.reserve(est.size());
  r.t_ns.reserve(est.size());
  for (std::size_t k = 0; k < est.size(); ++k) {
    r.errors.push_back((est[k].p_w_b - ref[k].p_w_b).norm());
    r.t_ns.push_back(est[k].t_ns);
  }
  r.stats = statistics(r.errors);
  return r;
}

}  // namespace roft::eval
