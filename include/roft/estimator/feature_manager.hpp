// roft/estimator/feature_manager.hpp — the features of the sliding window (VINS-Mono's FeatureManager).
//
// The window holds WindowSize + 1 frames, indexed 0 (oldest) .. WindowSize (newest), as VINS-Mono's
// frame_count. Every feature id seen in the window keeps its observations in consecutive frames
// start_frame .. end_frame() (a tracker's track never comes back once lost), and one depth: the z of the
// point in the camera of its first observation (its anchor), in metres; the optimizer works on the
// inverse depth λ = 1/z.
//
// Keyframe decision (add_frame), VINS-Mono's addFeatureCheckParallax. After the new frame's observations
// are stored at index frame_index:
//   1. it is a keyframe if frame_index < 2, or if fewer than min_tracked (20) of its features were
//      already in the window ("tracked"). VINS-Fusion adds two more triggers, off by default here
//      (VINS-Mono has neither): fewer than min_long_tracks (VINS-Fusion: 40) tracked features with
//      >= long_track_length (4) observations, or more new features than max_new_ratio (0.5) x tracked.
//   2. otherwise the mean parallax is taken over the features observed in both frame_index - 2 and
//      frame_index - 1 (the third- and second-newest frames): |p(frame_index-1) - p(frame_index-2)| on
//      the normalized plane, without rotation compensation (VINS-Mono computes a compensated value but
//      compensates with the identity). No such feature: keyframe. Otherwise keyframe iff
//      mean >= keyframe_parallax / focal_length (10 px / 460 px).
// The answer says whether the second-newest frame is kept: true → the estimator marginalizes the oldest
// frame (remove_oldest_shift_depth: features anchored there move to the next frame with their depth
// there, on that frame's raw observation ray, as VINS-Mono; or, FeatureManagerOptions::reanchor =
// KeepPoint, with their estimated 3-D point unchanged, the new anchor ray being its bearing), false →
// it drops the second-newest (remove_second_newest).
//
// Triangulation (triangulate): every "solvable" feature (VINS-Mono's rule: >= 2 observations and
// start_frame < WindowSize - 2) without a depth yet is triangulated by the linear (DLT) method from all
// its observations: with the anchor camera c0 as origin and T_c0_ck = (R_k, t_k) the pose of camera k in
// c0, a point X (homogeneous, in c0) seen along the unit ray f_k satisfies f_k × (P_k X) = 0 with
// P_k = [R_kᵀ | -R_kᵀ t_k]; two rows per observation, X = the right singular vector of the smallest
// singular value. Depth checks: X finite and not at infinity, depth in c0 within [min_depth, max_depth],
// and in front of every observing camera. A feature failing them gets VINS-Mono's init_depth (5 m,
// status DefaultDepth) when fallback_to_init_depth (VINS-Mono's behaviour), else stays without a depth
// (Rejected) and is left out of the optimizer's vector.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <unordered_set>
#include <utility>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/frontend/feature_frame.hpp"

namespace roft::estimator {

/// One observation of a feature in one frame of the window.
struct FeaturePerFrame {
  /// undistorted normalized point (x, y, 1); in a track's anchor after remove_oldest_shift_depth with
  /// FeatureManagerOptions::Reanchor::KeepPoint, the estimated point's bearing instead
  Eigen::Vector3d point = Eigen::Vector3d::UnitZ();
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();        ///< pixel in the raw image
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  ///< on the normalized plane, 1/s
  double td = 0;  ///< the camera-IMU time offset estimate when the frame was added, s
};

/// How a feature's depth came about.
enum class DepthStatus {
  None,          ///< not triangulated yet
  Triangulated,  ///< DLT passed the depth checks
  DefaultDepth,  ///< triangulation failed its checks; init_depth assigned (VINS-Mono)
  Rejected,      ///< triangulation failed its checks, no fallback: no depth
  Solved,        ///< set by the optimizer with a positive depth
  Failed,        ///< set by the optimizer with a negative depth: removed by remove_failures()
};

/// A feature of the window: its observations in frames start_frame .. end_frame().
struct FeatureTrack {
  int id = -1;
  int start_frame = 0;
  std::vector<FeaturePerFrame> observations;
  double depth = -1;  ///< z in the anchor camera (start_frame), m; <= 0: none
  DepthStatus status = DepthStatus::None;

  int end_frame() const { return start_frame + static_cast<int>(observations.size()) - 1; }
  bool has_depth() const { return depth > 0; }
  /// The observation in window frame `frame` (start_frame <= frame <= end_frame()).
  const FeaturePerFrame& at(int frame) const { return observations[static_cast<std::size_t>(frame - start_frame)]; }
};

struct FeatureManagerOptions {
  double focal_length = 460.0;     ///< virtual focal length of the parallax test, px
  double keyframe_parallax = 10.0; ///< px at focal_length
  int min_tracked = 20;            ///< fewer tracked features than this forces a keyframe
  int min_long_tracks = 0;         ///< VINS-Fusion: 40 (0: off, VINS-Mono)
  int long_track_length = 4;       ///< observations that make a "long" track (VINS-Fusion)
  double max_new_ratio = std::numeric_limits<double>::infinity();  ///< VINS-Fusion: 0.5
  double min_depth = 0.1;          ///< m, VINS-Mono's lower bound
  double max_depth = std::numeric_limits<double>::infinity();  ///< m
  double init_depth = 5.0;         ///< m, VINS-Mono's INIT_DEPTH
  bool fallback_to_init_depth = true;
  /// What a feature keeps when its anchor frame is marginalized (remove_oldest_shift_depth): as
  /// VINS-Mono's removeBackShiftDepth, only the depth, on the next frame's raw observation ray (the
  /// default), or its estimated 3-D point, the new anchor ray being that point's bearing. KeepPoint is
  /// better under white pixel noise (60 s MH_05 synthetic, 1 px: ATE 0.031-0.081 m against
  /// 0.053-0.149 m), KeepDepth with real trackers' errors, which drift with the track (real MH_01 with
  /// KLT and RAFT, 12 of 16 rendered runs: docs/estimator.md).
  enum class Reanchor { KeepDepth, KeepPoint };
  Reanchor reanchor = Reanchor::KeepDepth;
};

/// What add_frame saw, for logs and tests.
struct KeyframeDecision {
  bool keyframe = true;
  int tracked = 0;        ///< features of the frame already in the window
  int new_features = 0;
  int long_tracks = 0;    ///< tracked features with >= long_track_length observations (this one included)
  int parallax_count = 0; ///< features seen in both frames of the parallax test
  double mean_parallax_px = 0;  ///< at focal_length; 0 when not computed
  int restarted = 0;      ///< known ids observed after a gap: their old observations were dropped
  enum class Reason { FirstFrames, FewTracked, FewLongTracks, ManyNew, NoCommonFeatures, Parallax, LowParallax };
  Reason reason = Reason::FirstFrames;
};

/// A camera pose T_w_c for the shift of depths: R_w_c, p_w_c.
struct CameraPose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
};

/// Counts of one triangulate() call.
struct TriangulationStats {
  int attempted = 0, triangulated = 0, default_depth = 0, rejected = 0;
};

/// The result of triangulate_dlt: the point in the anchor camera and whether it passed the checks.
struct TriangulatedPoint {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< in the anchor camera, m
  bool valid = false;
  std::string why;  ///< empty if valid
};

/// DLT triangulation from unit-free rays: `rays[k]` (any scale, z need not be 1) seen from camera k
/// whose pose in the anchor camera is (R_c0_ck[k], t_c0_ck[k]); the anchor itself is usually entry 0 with
/// the identity. Checks as described at the top of the file.
inline TriangulatedPoint triangulate_dlt(std::span<const Eigen::Vector3d> rays,
                                         std::span<const Eigen::Matrix3d> R_c0_ck,
                                         std::span<const Eigen::Vector3d> t_c0_ck, double min_depth = 0.1,
                                         double max_depth = std::numeric_limits<double>::infinity()) {
  require(rays.size() == R_c0_ck.size() && rays.size() == t_c0_ck.size(),
          "triangulate_dlt: " + std::to_string(rays.size()) + " rays but " + std::to_string(R_c0_ck.size()) +
              " rotations and " + std::to_string(t_c0_ck.size()) + " translations");
  TriangulatedPoint out;
  if (rays.size() < 2) {
    out.why = "fewer than 2 observations";
    return out;
  }
  Eigen::MatrixXd A(2 * rays.size(), 4);
  for (std::size_t k = 0; k < rays.size(); ++k) {
    Eigen::Matrix<double, 3, 4> P;
    P.leftCols<3>() = R_c0_ck[k].transpose();
    P.col(3) = -R_c0_ck[k].transpose() * t_c0_ck[k];
    const Eigen::Vector3d f = rays[k].normalized();
    A.row(static_cast<Eigen::Index>(2 * k)) = f.x() * P.row(2) - f.z() * P.row(0);
    A.row(static_cast<Eigen::Index>(2 * k + 1)) = f.y() * P.row(2) - f.z() * P.row(1);
  }
  const Eigen::Vector4d X = Eigen::JacobiSVD<Eigen::MatrixXd>(A, Eigen::ComputeFullV).matrixV().col(3);
  if (!X.allFinite() || std::abs(X[3]) <= 1e-12 * X.head<3>().norm()) {
    out.why = "point at infinity (no parallax)";
    return out;
  }
  out.point = X.head<3>() / X[3];
  const double z = out.point.z();
  if (!(z >= min_depth && z <= max_depth)) {
    out.why = "depth " + std::to_string(z) + " m in the anchor camera outside [" + std::to_string(min_depth) + ", " +
              std::to_string(max_depth) + "]";
    return out;
  }
  for (std::size_t k = 1; k < rays.size(); ++k) {
    const Eigen::Vector3d Xk = R_c0_ck[k].transpose() * (out.point - t_c0_ck[k]);
    if (!(Xk.dot(rays[k]) > 0 && Xk.z() > 0)) {
      out.why = "behind observing camera " + std::to_string(k);
      return out;
    }
  }
  out.valid = true;
  return out;
}

template <int WindowSize>
class FeatureManager {
  static_assert(WindowSize >= 3, "FeatureManager: the window needs at least 4 frames");

 public:
  static constexpr int window_size = WindowSize;

  explicit FeatureManager(FeatureManagerOptions options = {}) : options_(options) {
    require(options_.focal_length > 0 && options_.keyframe_parallax >= 0,
            "FeatureManager: focal_length must be > 0 and keyframe_parallax >= 0");
    require(options_.min_depth > 0 && options_.max_depth > options_.min_depth && options_.init_depth > 0,
            "FeatureManager: need 0 < min_depth < max_depth and init_depth > 0");
  }

  const FeatureManagerOptions& options() const { return options_; }

  /// Stores the frame's observations at window index `frame_index` (0 .. WindowSize) and decides whether
  /// the second-newest frame is a keyframe (see the top of the file). `td`: the current time-offset
  /// estimate (s), kept with each observation. Throws roft::Error for a frame index outside the window or
  /// a feature id repeated within the frame.
  bool add_frame(int frame_index, const frontend::FeatureFrame& frame, double td) {
    require(frame_index >= 0 && frame_index <= WindowSize,
            "FeatureManager::add_frame: frame index " + std::to_string(frame_index) + " outside the window 0.." +
                std::to_string(WindowSize));
    KeyframeDecision d;
    std::unordered_set<int> seen;
    seen.reserve(frame.features.size());
    for (const frontend::FeatureObservation& f : frame.features) {  // checked before anything changes
      require(seen.insert(f.id).second, "FeatureManager::add_frame: feature id " + std::to_string(f.id) +
                                            " appears twice in the frame at " + std::to_string(frame.timestamp_ns) +
                                            " ns");
    }
    for (const frontend::FeatureObservation& f : frame.features) {
      FeaturePerFrame obs{f.xyz1 / f.xyz1.z(), f.uv, f.velocity, td};
      auto it = features_.find(f.id);
      if (it != features_.end() && it->second.end_frame() != frame_index - 1) {
        features_.erase(it);  // a gap (or a frame index that went back): restart the track
        it = features_.end();
        ++d.restarted;
      }
      if (it == features_.end()) {
        FeatureTrack t;
        t.id = f.id;
        t.start_frame = frame_index;
        t.observations.push_back(obs);
        features_.emplace(f.id, std::move(t));
        ++d.new_features;
      } else {
        it->second.observations.push_back(obs);
        ++d.tracked;
        if (static_cast<int>(it->second.observations.size()) >= options_.long_track_length) ++d.long_tracks;
      }
    }

    using R = KeyframeDecision::Reason;
    if (frame_index < 2) {
      d.reason = R::FirstFrames;
    } else if (d.tracked < options_.min_tracked) {
      d.reason = R::FewTracked;
    } else if (d.long_tracks < options_.min_long_tracks) {
      d.reason = R::FewLongTracks;
    } else if (d.new_features > options_.max_new_ratio * d.tracked) {
      d.reason = R::ManyNew;
    } else {
      double sum = 0;
      for (const auto& [id, t] : features_) {
        if (t.start_frame <= frame_index - 2 && t.end_frame() >= frame_index - 1) {
          const Eigen::Vector3d dp = t.at(frame_index - 1).point - t.at(frame_index - 2).point;
          sum += std::hypot(dp.x(), dp.y());
          ++d.parallax_count;
        }
      }
      if (d.parallax_count == 0) {
        d.reason = R::NoCommonFeatures;
      } else {
        d.mean_parallax_px = sum / d.parallax_count * options_.focal_length;
        d.keyframe = d.mean_parallax_px >= options_.keyframe_parallax;
        d.reason = d.keyframe ? R::Parallax : R::LowParallax;
      }
    }
    last_decision_ = d;
    return d.keyframe;
  }

  /// The counts and reason of the last add_frame.
  const KeyframeDecision& last_decision() const { return last_decision_; }

  /// VINS-Mono's rule for a feature the optimizer estimates: >= 2 observations and an anchor older than
  /// the three newest frames.
  static bool solvable(const FeatureTrack& t) {
    return t.observations.size() >= 2 && t.start_frame < WindowSize - 2;
  }

  /// Triangulates every solvable feature without a depth (all solvable features if `all`), from the body
  /// poses of the window frames (p_w_b[k], q_w_b[k] for k = 0 .. the newest frame index) and T_b_c.
  TriangulationStats triangulate(std::span<const Eigen::Vector3d> p_w_b, std::span<const Eigen::Quaterniond> q_w_b,
                                 const Eigen::Vector3d& p_b_c, const Eigen::Quaterniond& q_b_c, bool all = false) {
    require(p_w_b.size() == q_w_b.size(), "FeatureManager::triangulate: " + std::to_string(p_w_b.size()) +
                                              " positions but " + std::to_string(q_w_b.size()) + " rotations");
    TriangulationStats s;
    std::vector<Eigen::Vector3d> rays, t_rel;
    std::vector<Eigen::Matrix3d> R_rel;
    const Eigen::Matrix3d R_bc = q_b_c.toRotationMatrix();
    for (auto& [id, t] : features_) {
      if (!solvable(t) || (!all && t.has_depth())) continue;
      require(t.end_frame() < static_cast<int>(p_w_b.size()),
              "FeatureManager::triangulate: feature " + std::to_string(id) + " is seen in frame " +
                  std::to_string(t.end_frame()) + " but only " + std::to_string(p_w_b.size()) + " poses were given");
      ++s.attempted;
      const Eigen::Matrix3d R0 = q_w_b[static_cast<std::size_t>(t.start_frame)].toRotationMatrix() * R_bc;
      const Eigen::Vector3d t0 = p_w_b[static_cast<std::size_t>(t.start_frame)] +
                                 q_w_b[static_cast<std::size_t>(t.start_frame)] * p_b_c;
      rays.clear();
      R_rel.clear();
      t_rel.clear();
      for (int k = t.start_frame; k <= t.end_frame(); ++k) {
        const auto kk = static_cast<std::size_t>(k);
        const Eigen::Matrix3d Rk = q_w_b[kk].toRotationMatrix() * R_bc;
        const Eigen::Vector3d tk = p_w_b[kk] + q_w_b[kk] * p_b_c;
        R_rel.push_back(R0.transpose() * Rk);
        t_rel.push_back(R0.transpose() * (tk - t0));
        rays.push_back(t.at(k).point);
      }
      const TriangulatedPoint X = triangulate_dlt(rays, R_rel, t_rel, options_.min_depth, options_.max_depth);
      if (X.valid) {
        t.depth = X.point.z();
        t.status = DepthStatus::Triangulated;
        ++s.triangulated;
      } else if (options_.fallback_to_init_depth) {
        t.depth = options_.init_depth;
        t.status = DepthStatus::DefaultDepth;
        ++s.default_depth;
      } else {
        t.depth = -1;
        t.status = DepthStatus::Rejected;
        ++s.rejected;
      }
    }
    return s;
  }

  /// The ids of the features in the optimizer's vector, in its order: solvable and with a depth.
  std::vector<int> optimized_ids() const {
    std::vector<int> ids;
    for (const auto& [id, t] : features_)
      if (solvable(t) && t.has_depth()) ids.push_back(id);
    return ids;
  }

  /// Inverse depths (1/m) of optimized_ids(), in that order.
  Eigen::VectorXd inverse_depths() const {
    std::vector<double> v;
    for (const auto& [id, t] : features_)
      if (solvable(t) && t.has_depth()) v.push_back(1.0 / t.depth);
    return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
  }

  /// Writes the optimizer's inverse depths back, for the features of optimized_ids() (the same call order
  /// as inverse_depths(), nothing changed in between). A negative depth marks the feature Failed.
  void set_inverse_depths(const Eigen::VectorXd& inv) {
    std::vector<FeatureTrack*> targets;
    for (auto& [id, t] : features_)
      if (solvable(t) && t.has_depth()) targets.push_back(&t);
    require(static_cast<Eigen::Index>(targets.size()) == inv.size(),
            "FeatureManager::set_inverse_depths: " + std::to_string(inv.size()) + " values for " +
                std::to_string(targets.size()) + " optimized features");
    for (std::size_t k = 0; k < targets.size(); ++k) {
      const double depth = 1.0 / inv[static_cast<Eigen::Index>(k)];
      targets[k]->depth = depth;
      targets[k]->status = depth > 0 && std::isfinite(depth) ? DepthStatus::Solved : DepthStatus::Failed;
    }
  }

  /// Restarts every track observed in window frame `frame_index` that began before it: the track keeps
  /// only that frame's observation (anchored there, no depth), as a feature first seen in it; returns
  /// how many. The estimator's answer to tracks carried across a gap in the images that the IMU
  /// contradicts (SlidingWindow, EstimatorParams::vision_gap_s).
  int restart_tracks_at(int frame_index) {
    int n = 0;
    for (auto& [id, t] : features_) {
      if (t.start_frame >= frame_index || t.end_frame() != frame_index) continue;
      const FeaturePerFrame last = t.observations.back();
      t.observations.assign(1, last);
      t.start_frame = frame_index;
      t.depth = -1;
      t.status = DepthStatus::None;
      ++n;
    }
    return n;
  }

  /// Removes the features whose optimized depth came out negative (VINS-Mono's removeFailures);
  /// returns how many.
  int remove_failures() {
    int n = 0;
    for (auto it = features_.begin(); it != features_.end();) {
      if (it->second.status == DepthStatus::Failed) {
        it = features_.erase(it);
        ++n;
      } else {
        ++it;
      }
    }
    return n;
  }

  /// Removes the given features (e.g. outliers found by the estimator); returns how many existed.
  int remove_features(std::span<const int> ids) {
    int n = 0;
    for (int id : ids) n += static_cast<int>(features_.erase(id));
    return n;
  }

  /// The oldest frame leaves the window (marginalized), and every frame index moves down by one. A
  /// feature anchored in it loses that observation and, with fewer than 2 left, is removed; otherwise
  /// its estimated point X = old_cam.R (depth · p_old) + old_cam.p gives the new anchor (the next frame)
  /// its depth: z of X_new = new_cam⁻¹ X. With options().reanchor = KeepDepth (the default, VINS-Mono's
  /// removeBackShiftDepth) the new anchor keeps its raw observation as the ray, so the point moves onto
  /// that ray; with KeepPoint the ray (its `point`) becomes X_new / z, the estimate's bearing, and X is
  /// unchanged. A depth that is not positive there falls back to init_depth (the raw ray kept).
  /// `old_cam`, `new_cam`: T_w_c of frames 0 and 1 before the removal. `td` (s), when given: the current
  /// camera-IMU offset; the rays are then taken at the state times as ProjectionTdFactor takes them
  /// (point - (td - obs.td) velocity).
  ///
  /// The anchor-based reprojection factor treats the anchor ray as exact. Under white pixel noise
  /// KeepDepth thus replaces each surviving feature's estimated bearing by one fresh noisy measurement
  /// at every marginalized keyframe: on issue 4's 60 s MH_05 run with 1 px noise the scale came out
  /// 1-2 % large (ATE 0.05-0.15 m), with KeepPoint within 0.6 % (0.03-0.08 m). Real trackers' errors
  /// drift along the track instead, and there the raw ray agrees better with the track's later
  /// observations: KeepDepth is better on real EuRoC MH_01 and on 12 of 16 rendered sequences
  /// (docs/estimator.md), hence the default.
  void remove_oldest_shift_depth(const CameraPose& old_cam, const CameraPose& new_cam,
                                 std::optional<double> td = std::nullopt) {
    const auto at_state_time = [&](const FeaturePerFrame& o) {
      return td ? Eigen::Vector3d(o.point - (*td - o.td) * Eigen::Vector3d(o.velocity.x(), o.velocity.y(), 0.0))
                : o.point;
    };
    for (auto it = features_.begin(); it != features_.end();) {
      FeatureTrack& t = it->second;
      if (t.start_frame != 0) {
        --t.start_frame;
        ++it;
        continue;
      }
      const Eigen::Vector3d p_old = at_state_time(t.observations.front());
      t.observations.erase(t.observations.begin());
      if (t.observations.size() < 2) {
        it = features_.erase(it);
        continue;
      }
      if (t.has_depth()) {
        const Eigen::Vector3d X = old_cam.R * (t.depth * p_old) + old_cam.p;
        const Eigen::Vector3d X_new = new_cam.R.transpose() * (X - new_cam.p);
        const double z = X_new.z();
        if (z > 0) {
          t.depth = z;
          if (options_.reanchor == FeatureManagerOptions::Reanchor::KeepPoint) {
            FeaturePerFrame& anchor = t.observations.front();
            anchor.point = X_new / z;
            if (td) anchor.point += (*td - anchor.td) * Eigen::Vector3d(anchor.velocity.x(), anchor.velocity.y(), 0.0);
          }
        } else {
          t.depth = options_.init_depth;
          t.status = DepthStatus::DefaultDepth;
        }
      }
      ++it;
    }
  }

  /// The oldest frame leaves the window without depth bookkeeping (before initialization: VINS-Mono's
  /// removeBack). Features anchored in it lose that observation (removed when none is left) and their
  /// depth, which referred to the removed camera.
  void remove_oldest() {
    for (auto it = features_.begin(); it != features_.end();) {
      FeatureTrack& t = it->second;
      if (t.start_frame != 0) {
        --t.start_frame;
        ++it;
        continue;
      }
      t.observations.erase(t.observations.begin());
      if (t.observations.empty()) {
        it = features_.erase(it);
        continue;
      }
      t.depth = -1;
      t.status = DepthStatus::None;
      ++it;
    }
  }

  /// The second-newest frame (newest_index - 1) leaves the window and the newest takes its index
  /// (VINS-Mono's removeFront(frame_count)). A feature anchored in the removed frame loses its depth.
  void remove_second_newest(int newest_index = WindowSize) {
    require(newest_index >= 1 && newest_index <= WindowSize,
            "FeatureManager::remove_second_newest: newest index " + std::to_string(newest_index) +
                " outside 1.." + std::to_string(WindowSize));
    const int removed = newest_index - 1;
    for (auto it = features_.begin(); it != features_.end();) {
      FeatureTrack& t = it->second;
      if (t.start_frame == newest_index) {
        --t.start_frame;
      } else if (t.end_frame() >= removed) {
        t.observations.erase(t.observations.begin() + (removed - t.start_frame));
        if (t.observations.empty()) {
          it = features_.erase(it);
          continue;
        }
        if (t.start_frame == removed) {
          t.depth = -1;
          t.status = DepthStatus::None;
        }
      }
      ++it;
    }
  }

  /// Pairs of normalized points of the features seen in both frames l and r (VINS-Mono's
  /// getCorresponding, for the initialization).
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> correspondences(int l, int r) const {
    std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> out;
    for (const auto& [id, t] : features_)
      if (t.start_frame <= std::min(l, r) && t.end_frame() >= std::max(l, r)) out.emplace_back(t.at(l).point, t.at(r).point);
    return out;
  }

  /// Forgets everything.
  void clear() {
    features_.clear();
    last_decision_ = {};
  }

  /// Number of features in the window.
  std::size_t size() const { return features_.size(); }
  /// Number of solvable features (VINS-Mono's getFeatureCount).
  int solvable_count() const {
    int n = 0;
    for (const auto& [id, t] : features_) n += solvable(t);
    return n;
  }

  /// The feature `id`; throws roft::Error if it is not in the window.
  const FeatureTrack& track(int id) const {
    const auto it = features_.find(id);
    require(it != features_.end(), "FeatureManager: no feature " + std::to_string(id) + " in the window");
    return it->second;
  }
  bool contains(int id) const { return features_.count(id) != 0; }
  /// All features, by id.
  const std::map<int, FeatureTrack>& tracks() const { return features_; }
  /// Sets a feature's depth in its anchor camera (m), e.g. from the initialization's structure.
  void set_depth(int id, double depth, DepthStatus status = DepthStatus::Triangulated) {
    auto it = features_.find(id);
    require(it != features_.end(), "FeatureManager::set_depth: no feature " + std::to_string(id) + " in the window");
    it->second.depth = depth;
    it->second.status = status;
  }

 private:
  FeatureManagerOptions options_;
  std::map<int, FeatureTrack> features_;
  KeyframeDecision last_decision_;
};

}  // namespace roft::estimator
