// roft/eval/interpolate_pose.hpp — a ground-truth pose at any time inside the trajectory.
#pragma once

#include <Eigen/Geometry>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <vector>

#include "roft/core/measurements.hpp"

namespace roft::eval {

/// T_w_b at t_ns from a time-sorted ground truth: position interpolated linearly, orientation by
/// slerp, between the two samples around t (a sample at exactly t is returned as is). nullopt
/// outside the trajectory or where the two samples are more than max_gap_ns apart.
inline std::optional<Eigen::Isometry3d> interpolate_pose(const std::vector<GroundTruthState>& gt, std::int64_t t_ns,
                                                         std::int64_t max_gap_ns) {
  const auto it =
      std::lower_bound(gt.begin(), gt.end(), t_ns, [](const GroundTruthState& s, std::int64_t x) { return s.t_ns < x; });
  if (it == gt.end()) return std::nullopt;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (it->t_ns == t_ns) {
    T.linear() = it->q_w_b.toRotationMatrix();
    T.translation() = it->p_w_b;
    return T;
  }
  if (it == gt.begin()) return std::nullopt;
  const GroundTruthState& a = *(it - 1);
  const GroundTruthState& b = *it;
  if (b.t_ns - a.t_ns > max_gap_ns) return std::nullopt;
  const double s = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  T.linear() = a.q_w_b.slerp(s, b.q_w_b).toRotationMatrix();
  T.translation() = (1 - s) * a.p_w_b + s * b.p_w_b;
  return T;
}

}  // namespace roft::eval
