// roft/eval/association.hpp — pairing an estimated trajectory with its ground truth by timestamp,
// as evo does it (evo/core/sync.py: associate_trajectories, matching_time_indices).
//
// evo's semantics, reproduced exactly (see docs/evaluation.md):
//   * The SHORTER of the two trajectories (fewer poses) is matched into the longer one; with equal
//     lengths the estimate is matched into the reference. For every pose of the shorter one, in
//     its order, the pose of the longer one nearest in time is found (the first such pose on a
//     tie, numpy's argmin), and the pair is kept when |t_long + offset - t_short| <= max_diff.
//     The offset is added to the ESTIMATE's timestamps (evo's --t_offset).
//   * A pose of the longer trajectory can therefore be used by several pairs (a 20 Hz reference
//     with a 200 Hz estimate pairs each reference pose with the one nearest estimate, and a
//     duplicated timestamp in the shorter one gives two pairs with the same partner).
//   * No pair at all is an error (evo: "found no matching timestamps").
// evo compares float64 seconds; roft compares integer nanoseconds. The two can differ only for a
// time difference within a float64 ulp (~0.2 us at EuRoC's epoch) of max_diff, or for a tie.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/measurements.hpp"

namespace roft::eval {

/// evo's --t_max_diff (default 0.01 s) and --t_offset (default 0), in nanoseconds.
struct AssociationParams {
  std::int64_t max_diff_ns = 10'000'000;  ///< largest |t_ref - (t_est + offset)| of a pair [ns]
  std::int64_t offset_ns = 0;             ///< added to the estimate's timestamps [ns]
};

/// The matched index pairs: ref[ref_index[k]] belongs with est[est_index[k]].
struct Association {
  std::vector<std::size_t> ref_index, est_index;
  std::size_t max_pairs = 0;    ///< size of the shorter trajectory (evo's "of max. N possible")
  bool est_is_shorter = false;  ///< the estimate was matched into the reference (the usual case)
  std::size_t size() const { return ref_index.size(); }
};

/// The index in `t` (sorted non-decreasing) nearest to x, the first one on ties; t non-empty.
inline std::size_t nearest_index(const std::vector<std::int64_t>& t, std::int64_t x) {
  const auto it = std::lower_bound(t.begin(), t.end(), x);
  if (it == t.begin()) return 0;
  const auto below = std::lower_bound(t.begin(), it, *(it - 1));  // first of its value (argmin)
  if (it == t.end()) return static_cast<std::size_t>(below - t.begin());
  // |x - below| <= |above - x| picks the earlier index on a tie, as argmin over a sorted array.
  const auto d_below = static_cast<unsigned long long>(x - *below);
  const auto d_above = static_cast<unsigned long long>(*it - x);
  return static_cast<std::size_t>((d_below <= d_above ? below : it) - t.begin());
}

/// evo's association of timestamp lists (each sorted non-decreasing; duplicates allowed).
/// Throws roft::Error if a list is empty or unsorted, or if no pair is found.
inline Association associate_timestamps(const std::vector<std::int64_t>& ref_t, const std::vector<std::int64_t>& est_t,
                             const AssociationParams& params = {}) {
  require(!ref_t.empty(), "associate: the reference trajectory has no poses");
  require(!est_t.empty(), "associate: the estimated trajectory has no poses");
  require(params.max_diff_ns >= 0, "associate: max_diff must be >= 0, got " + std::to_string(params.max_diff_ns) + " ns");
  require(std::is_sorted(ref_t.begin(), ref_t.end()), "associate: reference timestamps are not in increasing order");
  require(std::is_sorted(est_t.begin(), est_t.end()), "associate: estimate timestamps are not in increasing order");
  Association a;
  a.est_is_shorter = !(est_t.size() > ref_t.size());  // evo: snd_longer = len(est) > len(ref)
  const std::vector<std::int64_t>& shorter = a.est_is_shorter ? est_t : ref_t;
  std::vector<std::int64_t> longer = a.est_is_shorter ? ref_t : est_t;
  // Shift the longer list into the shorter one's clock: est + offset vs ref.
  const std::int64_t shift = a.est_is_shorter ? -params.offset_ns : params.offset_ns;
  for (auto& t : longer) t += shift;
  a.max_pairs = shorter.size();
  for (std::size_t i = 0; i < shorter.size(); ++i) {
    const std::size_t j = nearest_index(longer, shorter[i]);
    const std::int64_t d = longer[j] > shorter[i] ? longer[j] - shorter[i] : shorter[i] - longer[j];
    if (d > params.max_diff_ns) continue;
    a.ref_index.push_back(a.est_is_shorter ? j : i);
    a.est_index.push_back(a.est_is_shorter ? i : j);
  }
  require(!a.ref_index.empty(),
          "associate: no matching timestamps between the reference (" + std::to_string(ref_t.size()) + " poses, " +
              std::to_string(1e-9 * static_cast<double>(ref_t.front())) + " .. " +
              std::to_string(1e-9 * static_cast<double>(ref_t.back())) + " s) and the estimate (" +
              std::to_string(est_t.size()) + " poses, " + std::to_string(1e-9 * static_cast<double>(est_t.front())) +
              " .. " + std::to_string(1e-9 * static_cast<double>(est_t.back())) + " s) with max. time difference " +
              std::to_string(1e-9 * static_cast<double>(params.max_diff_ns)) + " s and offset " +
              std::to_string(1e-9 * static_cast<double>(params.offset_ns)) + " s");
  return a;
}

/// Timestamps of a trajectory (StampedPose or GroundTruthState).
template <class Pose>
std::vector<std::int64_t> timestamps(const std::vector<Pose>& poses) {
  std::vector<std::int64_t> t;
  t.reserve(poses.size());
  for (const auto& p : poses) t.push_back(p.t_ns);
  return t;
}

/// Ground-truth states as poses (velocity and biases dropped).
inline std::vector<StampedPose> to_stamped_poses(const std::vector<GroundTruthState>& gt) {
  std::vector<StampedPose> out;
  out.reserve(gt.size());
  for (const auto& g : gt) out.push_back({g.t_ns, g.p_w_b, g.q_w_b});
  return out;
}

/// Two trajectories of equal length, pose k of one matched with pose k of the other.
struct MatchedTrajectories {
  std::vector<StampedPose> ref, est;
  Association association;
};

/// associate_timestamps() on the poses' timestamps, then both trajectories reduced to the pairs (evo's
/// reduce_to_ids on each), in the order of the shorter trajectory.
inline MatchedTrajectories associate(const std::vector<StampedPose>& ref, const std::vector<StampedPose>& est,
                                     const AssociationParams& params = {}) {
  MatchedTrajectories m;
  m.association = associate_timestamps(timestamps(ref), timestamps(est), params);
  m.ref.reserve(m.association.size());
  m.est.reserve(m.association.size());
  for (std::size_t k = 0; k < m.association.size(); ++k) {
    m.ref.push_back(ref[m.association.ref_index[k]]);
    m.est.push_back(est[m.association.est_index[k]]);
  }
  return m;
}

}  // namespace roft::eval
