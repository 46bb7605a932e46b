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
//   d1 = refine_point(prev, next, q, d_base)                  (frame to frame; d_base if it fails)
//   d  = align_template(T_anchor, next, q, d1)                (accepted within anchor.max_correction_px
//                                                              of d1 and with NCC >= anchor.min_ncc)
//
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

#include "roft/core/error.hpp"
#include "roft/flow/flow_policy.hpp"
#include "roft/flow/photometric_refinement.hpp"

namespace roft::flow {

/// Gates of the anchor alignment (the frame-to-frame step uses RefineParams as RefinedFlow does).
struct AnchorParams {
  double max_correction_px = 3.0;  ///< farthest the anchor alignment may move the chained estimate
  double min_ncc = 0.85;           ///< zero-mean NCC of the anchor patch and the aligned patch
};

/// Per frame: how many tracked points the anchor corrected, how many were re-anchored, how many new.
struct AnchorStats {
  int anchored = 0, reanchored = 0, started = 0;
  double mean_correction_px = 0;  ///< |d - d1| over the anchored points
};

template <FlowPolicy Base>
class AnchoredFlow {
 public:
  explicit AnchoredFlow(Base base, const RefineParams& refine = {}, const AnchorParams& anchor = {})
      : base_(std::move(base)), refine_(refine), anchor_(anchor) {
    require(refine.half_window >= 1 && refine.max_iterations >= 1 && refine.max_correction_px > 0 &&
                anchor.max_correction_px > 0,
            "AnchoredFlow: half_window and max_iterations must be >= 1, the max corrections > 0");
  }

  void reset(const cv::Mat& first) {
    base_.reset(first);
    prev_ = RefineImage(first);
    anchors_.clear();
  }

  void track(const cv::Mat& next, std::span<const Eigen::Vector2f> queries, std::span<Eigen::Vector2f> flow,
             std::span<std::uint8_t> ok) {
    require(!prev_.intensity.empty(), "AnchoredFlow: track() before reset()");
    base_.track(next, queries, flow, ok);
    RefineImage cur(next);
    refine_stats_ = {};
    stats_ = {};
    std::unordered_map<std::uint64_t, Eigen::VectorXd> next_anchors;
    next_anchors.reserve(queries.size());
    double moved = 0, corrected = 0;
    for (std::size_t i = 0; i < queries.size(); ++i) {
      if (!ok[i]) {
        refine_stats_.count(RefineOutcome::not_tracked);
        continue;
      }
      const Eigen::Vector2d q = queries[i].cast<double>();
      const RefineResult r1 = refine_point(prev_, cur, q, flow[i].cast<double>(), refine_);
      refine_stats_.count(r1.outcome);
      if (refine_.drop_untrusted && (r1.outcome == RefineOutcome::diverged || r1.outcome == RefineOutcome::moved_too_far ||
                                     r1.outcome == RefineOutcome::low_correlation)) {
        ok[i] = 0;
        continue;
      }
      if (r1.outcome == RefineOutcome::refined) moved += (r1.d - flow[i].cast<double>()).norm();
      Eigen::Vector2d d = r1.d;

      Eigen::VectorXd T;
      bool have = false;
      if (auto it = anchors_.find(key(queries[i])); it != anchors_.end()) {
        RefineParams ap = refine_;
        ap.max_correction_px = anchor_.max_correction_px;
        ap.min_ncc = anchor_.min_ncc;
        const RefineResult r2 = align_template(it->second, cur, q, d, ap);
        if (r2.outcome == RefineOutcome::refined) {
          corrected += (r2.d - d).norm();
          d = r2.d;
          T = std::move(it->second);
          have = true;
          ++stats_.anchored;
        } else {
          ++stats_.reanchored;  // the view moved on: anchor again on the current patch
          have = sample_template(cur, q + d, refine_, T) == RefineOutcome::refined;
        }
      } else {
        ++stats_.started;
        have = sample_template(prev_, q, refine_, T) == RefineOutcome::refined;
      }
      flow[i] = d.cast<float>();
      if (have) next_anchors.emplace(key(queries[i] + flow[i]), std::move(T));
    }
    refine_stats_.mean_correction_px = refine_stats_.refined > 0 ? moved / refine_stats_.refined : 0.0;
    stats_.mean_correction_px = stats_.anchored > 0 ? corrected / stats_.anchored : 0.0;
    anchors_ = std::move(next_anchors);
    prev_ = std::move(cur);
  }

  /// The frame-to-frame refinement's outcomes and the anchor's, for the last frame.
  const RefineStats& last_stats() const { return refine_stats_; }
  const AnchorStats& anchor_stats() const { return stats_; }
  Base& base() { return base_; }
  const Base& base() const { return base_; }

 private:
  /// A pixel position's identity: its two floats' bits.
  static std::uint64_t key(const Eigen::Vector2f& p) {
    return (static_cast<std::uint64_t>(std::bit_cast<std::uint32_t>(p.x())) << 32) | std::bit_cast<std::uint32_t>(p.y());
  }

  Base base_;
  RefineParams refine_;
  AnchorParams anchor_;
  RefineImage prev_;
  std::unordered_map<std::uint64_t, Eigen::VectorXd> anchors_;
  RefineStats refine_stats_;
  AnchorStats stats_;
};

}  // namespace roft::flow
