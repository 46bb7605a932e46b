// roft/flow/anchored_refinement.hpp — sub-pixel refinement against each track's first patch, so that
// chained frame-to-frame errors stop accumulating (a Flow policy wrapper).
//
// RefinedFlow aligns a point's patch of the previous frame in the next one: each step is precise, but
// the steps chain, and a track's error after k frames grows like a random walk of the step errors
// (with a drift where the patch slides along an edge). AnchoredFlow<Base> keeps, per track, the patch
// where the track began (its anchor) and, after Base's step and a frame-to-frame refinement, aligns
// the anchor patch in the next image as well (the drift correction of Matthews, Ishikawa and Baker,
// "The template update problem", PAMI 2004, with RefinedFlow's translation + gain/offset model):
//
//   d1 = RefinedFlow's step (refine_point(prev, next, q, d_base); d_base if it fails)
//   d  = align_template(T_anchor, next, q, d1)                (accepted within anchor.max_correction_px
//                                                              of d1 and with NCC >= anchor.min_ncc)
//
// With refine.drop_untrusted, a point is lost (ok = 0) only when neither the step nor the anchor
// accepts it (the step's outcome untrusted: diverged, moved too far, low correlation; and the anchor
// fails or the track has none); a flat or border point keeps its estimate as in RefinedFlow. When
// more than anchor.max_drop_fraction of the frame's tracked points would be lost, none is: they keep
// the flow's estimate and are anchored again (a blurred or noisy frame, not bad points).
// When the anchor no longer aligns (the view changed too much: perspective, scale, occlusion), the
// track is re-anchored on its current patch in the next image at d1, and the correction starts again
// from there. A track is recognized from call to call by its position: a query equal, bit for bit, to
// a position this policy returned for the previous frame (query + flow, as FeatureTracker computes
// it) continues that track; any other query starts a new one, anchored in the previous image.
//
// roft's addition to the paper's tracker; docs/frontend.md measures it.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <bit>
#include <cstdint>
#include <span>
#include <unordered_map>
#include <utility>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/flow/flow_policy.hpp"
#include "roft/flow/photometric_refinement.hpp"

namespace roft::flow {

/// Gates of the anchor alignment (the frame-to-frame step uses RefineParams as RefinedFlow does).
struct AnchorParams {
  double max_correction_px = 3.0;  ///< farthest the anchor alignment may move the chained estimate
  double min_ncc = 0.85;           ///< zero-mean NCC of the anchor patch and the aligned patch
  /// With drop_untrusted: when more than this fraction of a frame's tracked points would be lost,
  /// none is (they keep the flow's estimate): the frame is at fault, not the points.
  double max_drop_fraction = 0.5;
};

/// Per frame: how many tracked points the anchor corrected, how many were re-anchored, how many new.
struct AnchorStats {
  int anchored = 0, reanchored = 0, started = 0;
  int dropped = 0;                ///< lost: neither the step nor the anchor accepted them (drop_untrusted)
  int drop_vetoed = 0;            ///< would have been lost, but were more than max_drop_fraction of the frame
  double mean_correction_px = 0;  ///< |d - d1| over the anchored points
};

template <FlowPolicy Base>
class AnchoredFlow {
 public:
  explicit AnchoredFlow(Base base, const RefineParams& refine = {}, const AnchorParams& anchor = {})
      : refined_(std::move(base), keep_untrusted(refine)), refine_(refine), anchor_(anchor) {
    require(anchor.max_correction_px > 0, "AnchoredFlow: the anchor's max correction must be > 0");
    require(anchor.max_drop_fraction >= 0 && anchor.max_drop_fraction <= 1,
            "AnchoredFlow: max_drop_fraction must be in [0, 1]");
  }

  void reset(const cv::Mat& first) {
    refined_.reset(first);
    anchors_.clear();
  }

  void track(const cv::Mat& next, std::span<const Eigen::Vector2f> queries, std::span<Eigen::Vector2f> flow,
             std::span<std::uint8_t> ok) {
    const RefineImage prev = refined_.image();  // shares the pixels; RefinedFlow replaces its own with next's
    refined_.track(next, queries, flow, ok);    // Base's step, refined frame to frame
    const RefineImage& cur = refined_.image();
    stats_ = {};
    RefineParams ap = refined_.frame_params();  // noise_dn as the step used it
    ap.max_correction_px = anchor_.max_correction_px;
    ap.min_ncc = anchor_.min_ncc;
    std::unordered_map<std::uint64_t, Eigen::VectorXd> next_anchors;
    next_anchors.reserve(queries.size());
    double corrected = 0;
    const std::span<const RefineOutcome> step = refined_.last_outcomes();
    doubtful_.clear();
    int tracked = 0;
    for (std::size_t i = 0; i < queries.size(); ++i) {
      if (!ok[i]) continue;
      ++tracked;
      const Eigen::Vector2d q = queries[i].cast<double>();
      Eigen::Vector2d d = flow[i].cast<double>();
      Eigen::VectorXd T;
      bool have = false;
      const auto it = anchors_.find(key(queries[i]));
      const bool known = it != anchors_.end();
      if (known) {
        const RefineResult r = align_template(it->second, cur, q, d, ap);
        if (r.outcome == RefineOutcome::refined) {
          corrected += (r.d - d).norm();
          d = r.d;
          T = std::move(it->second);
          have = true;
          ++stats_.anchored;
        }
      }
      if (!have) {  // a new track, or the view moved on: anchor (again) on the current patch
        have = known ? sample_template(cur, q + d, refine_, T) == RefineOutcome::refined
                     : sample_template(prev, q, refine_, T) == RefineOutcome::refined;
        if (refine_.drop_untrusted && untrusted(step[i])) {  // neither the step nor the anchor vouches for it
          doubtful_.push_back({i, known, have, std::move(T)});
          continue;
        }
        ++(known ? stats_.reanchored : stats_.started);
      }
      flow[i] = d.cast<float>();
      if (have) next_anchors.emplace(key(queries[i] + flow[i]), std::move(T));
    }
    // The doubtful points are lost, unless they are most of the frame's: then the frame (blur, noise,
    // a sudden change) is at fault rather than the points, and they keep the flow's estimate and are
    // anchored again, as without drop_untrusted.
    if (static_cast<double>(doubtful_.size()) <= anchor_.max_drop_fraction * tracked) {
      for (const Doubtful& p : doubtful_) ok[p.i] = 0;
      stats_.dropped = static_cast<int>(doubtful_.size());
    } else {
      stats_.drop_vetoed = static_cast<int>(doubtful_.size());
      for (Doubtful& p : doubtful_) {
        ++(p.known ? stats_.reanchored : stats_.started);
        if (p.have) next_anchors.emplace(key(queries[p.i] + flow[p.i]), std::move(p.T));
      }
    }
    stats_.mean_correction_px = stats_.anchored > 0 ? corrected / stats_.anchored : 0.0;
    anchors_ = std::move(next_anchors);
  }

  /// The frame-to-frame refinement's outcomes (RefinedFlow's) and the anchor's, for the last frame.
  const RefineStats& last_stats() const { return refined_.last_stats(); }
  const AnchorStats& anchor_stats() const { return stats_; }
  Base& base() { return refined_.base(); }
  const Base& base() const { return refined_.base(); }

 private:
  static RefineParams keep_untrusted(RefineParams p) {
    p.drop_untrusted = false;  // AnchoredFlow decides, after the anchor had its say
    return p;
  }
  /// A pixel position's identity: its two floats' bits.
  static std::uint64_t key(const Eigen::Vector2f& p) {
    return (static_cast<std::uint64_t>(std::bit_cast<std::uint32_t>(p.x())) << 32) | std::bit_cast<std::uint32_t>(p.y());
  }

  RefinedFlow<Base> refined_;
  RefineParams refine_;
  AnchorParams anchor_;
  std::unordered_map<std::uint64_t, Eigen::VectorXd> anchors_;
  AnchorStats stats_;
  /// A point neither alignment accepted, with the template it would be anchored on if kept.
  struct Doubtful {
    std::size_t i;
    bool known, have;
    Eigen::VectorXd T;
  };
  std::vector<Doubtful> doubtful_;
};

}  // namespace roft::flow
