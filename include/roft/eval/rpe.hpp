// roft/eval/rpe.hpp — relative pose error: evo's RPE, translation part (evo/core/metrics.py: RPE,
// id_pairs_from_delta; evo/core/filters.py: filter_pairs_by_index, filter_pairs_by_path), on
// matched trajectories (aligned like the ATE's when evo_rpe is given -a / -s / --align_origin).
//
// For each pose pair (i, j), with Q the reference and P the estimate (4x4 rigid transforms):
//   E_ij = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j),   e_ij = | trans(E_ij) |   (metres)
// An SE(3) alignment or origin alignment leaves e_ij unchanged; a Sim(3) one scales P's translations.
//
// Pairs (evo's defaults: delta 1 frame, consecutive pairs, picked on the ESTIMATE's poses unless
// pairs_from_reference, evo's --pairs_from_reference):
//   frames, consecutive:  ids 0, d, 2d, ...; pairs (ids[k], ids[k+1])
//   frames, all pairs:    (i, i + d) for every i
//   metres, consecutive:  walking the path, an id each time the distance travelled since the last
//                         id (or since pose 0) reaches d (>= d); pairs (ids[k], ids[k+1]). Pose 0 is
//                         NOT an id (evo's filter_pairs_by_path), so the first pair starts at
//                         the first pose at least d along the path.
//   metres, all pairs:    for each i, the j > i whose path distance from i is nearest to d, kept
//                         when it is within rel_delta_tol * d of d (evo's --delta_tol, 0.1).
// No pair is an error (evo: "produced an empty index list").
#pragma once

#include <Eigen/Geometry>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/measurements.hpp"
#include "roft/eval/statistics.hpp"

namespace roft::eval {

enum class DeltaUnit { frames, metres };

struct RpeOptions {
  double delta = 1;                     ///< evo's --delta (an integer for frames)
  DeltaUnit unit = DeltaUnit::frames;  ///< evo's --delta_unit f | m
  bool all_pairs = false;              ///< evo's --all_pairs
  bool pairs_from_reference = false;   ///< evo's --pairs_from_reference
  double rel_delta_tol = 0.1;          ///< evo's --delta_tol (metres, all pairs only)
};

struct RpeResult {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;  ///< (i, j) indices into the matched poses
  std::vector<double> errors;                              ///< e_ij per pair [m]
  std::vector<std::int64_t> t_ns;                          ///< the estimate's timestamp at j (evo's "timestamps")
  Statistics stats;
};

/// evo's pose pairs for `poses` (positions matter for metres only).
inline std::vector<std::pair<std::size_t, std::size_t>> rpe_pairs(const std::vector<StampedPose>& poses,
                                                                  const RpeOptions& opt) {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  const std::size_t n = poses.size();
  if (opt.unit == DeltaUnit::frames) {
    require(opt.delta >= 1 && opt.delta == std::floor(opt.delta) && opt.delta < 1e9,
            "rpe: delta in frames must be an integer >= 1, got " + std::to_string(opt.delta));
    const auto d = static_cast<std::size_t>(opt.delta);
    if (opt.all_pairs) {
      for (std::size_t i = 0; i + d < n; ++i) pairs.emplace_back(i, i + d);
    } else {
      for (std::size_t i = 0; i + d < n; i += d) pairs.emplace_back(i, i + d);
    }
  } else {
    require(opt.delta > 0 && std::isfinite(opt.delta), "rpe: delta in metres must be > 0, got " + std::to_string(opt.delta));
    if (opt.all_pairs) {
      std::vector<double> acc(n, 0.0);
      for (std::size_t i = 1; i < n; ++i) acc[i] = acc[i - 1] + (poses[i].p_w_b - poses[i - 1].p_w_b).norm();
      const double tol = opt.delta * opt.rel_delta_tol;
      for (std::size_t i = 0; i + 1 < n; ++i) {
        std::size_t best = i + 1;
        double best_d = std::abs(acc[i + 1] - acc[i] - opt.delta);
        for (std::size_t j = i + 2; j < n; ++j) {
          const double dj = std::abs(acc[j] - acc[i] - opt.delta);
          if (dj < best_d) best = j, best_d = dj;  // argmin: the first on ties
        }
        if (best_d > tol) continue;
        pairs.emplace_back(i, best);
      }
    } else {
      std::vector<std::size_t> ids;
      double path = 0;
      for (std::size_t i = 0; i < n; ++i) {
        if (i > 0) path += (poses[i].p_w_b - poses[i - 1].p_w_b).norm();
        if (path >= opt.delta) {
          ids.push_back(i);
          path = 0;
        }
      }
      for (std::size_t k = 0; k + 1 < ids.size(); ++k) pairs.emplace_back(ids[k], ids[k + 1]);
    }
  }
  require(!pairs.empty(), "rpe: delta = " + std::to_string(opt.delta) +
                              (opt.unit == DeltaUnit::frames ? " frames" : " m") + " gives no pose pair among " +
                              std::to_string(n) + " matched poses (try a smaller delta)");
  return pairs;
}

inline Eigen::Isometry3d to_isometry(const StampedPose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = p.q_w_b.normalized().toRotationMatrix();
  T.translation() = p.p_w_b;
  return T;
}

/// RPE of `est` against `ref` (matched pose by pose, aligned as wanted).
inline RpeResult rpe(const std::vector<StampedPose>& ref, const std::vector<StampedPose>& est, const RpeOptions& opt = {}) {
  require(ref.size() == est.size(), "rpe: " + std::to_string(est.size()) + " estimated vs " +
                                        std::to_string(ref.size()) + " reference poses, expected matched trajectories");
  RpeResult r;
  r.pairs = rpe_pairs(opt.pairs_from_reference ? ref : est, opt);
  r.errors.reserve(r.pairs.size());
  r.t_ns.reserve(r.pairs.size());
  for (const auto& [i, j] : r.pairs) {
    const Eigen::Isometry3d Q = to_isometry(ref[i]).inverse() * to_isometry(ref[j]);
    const Eigen::Isometry3d P = to_isometry(est[i]).inverse() * to_isometry(est[j]);
    const Eigen::Isometry3d E = Q.inverse() * P;
    r.errors.push_back(E.translation().norm());
    r.t_ns.push_back(est[j].t_ns);
  }
  r.stats = statistics(r.errors);
  return r;
}

}  // namespace roft::eval
