// roft/pipeline/tracker_choice.hpp — the feature tracker built from a VINS config and a choice: the one
// composition roft_vio, the benches and user code share (issue 20).
//
//   pipeline::TrackerChoice choice;                  // the default: roft_vio --tracker raft
//   choice.weights = "weights/raft-small.safetensors";
//   pipeline::with_tracker(cfg, cam, choice, [&](auto& tracker) { /* tracker.track(t_ns, gray) ... */ });
//
// with_tracker composes at compile time (one instantiation of the callable per flow, refinement and
// rejector) and calls it once with the tracker as an lvalue:
//   KLT   VINS-Mono's front end: flow::KltFlow (21x21, 3 levels), CLAHE as the config's `equalize`,
//         frontend::FundamentalRansacRejector at the config's F_threshold; the choice's rejector and
//         refinement are not used.
//   RAFT  flow::RaftFlow<raft::RaftSmall> at `video` (scale 0.5, 6 iterations), wrapped as `refine`
//         says (flow::AnchoredFlow, flow::RefinedFlow or not at all: with_refinement), then the rejector
//         (KD-tree, F-RANSAC at F_threshold, or both in that order); no CLAHE (RAFT is trained on raw
//         images).
//   Both  max_cnt and min_dist from the config; hold_contrast_dn as given, else 2 DN for RAFT and 0
//         (every frame tracked, VINS-Mono) for KLT (docs/frontend.md section 10).
// The paper's RAFT tracker is refine = off, rejector = kdtree, hold_contrast_dn = 0.
#pragma once

#include <optional>
#include <string>
#include <utility>

#include "roft/camera/camera.hpp"
#include "roft/flow/anchored_refinement.hpp"
#include "roft/flow/klt_flow.hpp"
#include "roft/flow/photometric_refinement.hpp"
#include "roft/flow/raft_flow.hpp"
#include "roft/frontend/detector.hpp"
#include "roft/frontend/feature_tracker.hpp"
#include "roft/frontend/fundamental_ransac_rejector.hpp"
#include "roft/frontend/kdtree_motion_rejector.hpp"
#include "roft/frontend/rejector.hpp"
#include "roft/io/vins_config.hpp"
#include "roft/raft/config.hpp"
#include "roft/raft/video.hpp"

namespace roft::pipeline {

/// How RAFT's points are refined: off; on (flow::RefinedFlow, frame to frame); drop (a point whose
/// refinement fails, textured and in the image, is lost); anchor (flow::AnchoredFlow: also against the
/// track's first patch); anchor_drop (a point neither alignment accepts is lost; the default).
enum class Refinement { off, on, drop, anchor, anchor_drop };

inline bool refines(Refinement r) { return r != Refinement::off; }
inline bool anchored(Refinement r) { return r == Refinement::anchor || r == Refinement::anchor_drop; }

struct TrackerChoice {
  enum class Flow { raft, klt };
  enum class Rejector { kdtree, fransac, both };
  Flow flow = Flow::raft;
  Rejector rejector = Rejector::both;  ///< RAFT's (KLT's is F-RANSAC, VINS-Mono's)
  std::string weights;                 ///< RAFT-small safetensors file (RAFT only)
  raft::VideoOptions video = [] {
    raft::VideoOptions v;
    v.scale = 0.5f;
    v.iters = 6;
    return v;
  }();
  Refinement refine = Refinement::anchor_drop;
  flow::RefineParams refine_params;  ///< drop_untrusted is set from `refine`
  flow::AnchorParams anchor_params;
  std::optional<double> hold_contrast_dn;  ///< DN; unset: 2 for RAFT, 0 for KLT

  /// The paper's RAFT tracker (no refinement, KD-tree rejector, no frame held).
  static TrackerChoice paper_raft(std::string weights) {
    TrackerChoice c;
    c.weights = std::move(weights);
    c.refine = Refinement::off;
    c.rejector = Rejector::kdtree;
    c.hold_contrast_dn = 0.0;
    return c;
  }
  /// VINS-Mono's KLT front end.
  static TrackerChoice klt() {
    TrackerChoice c;
    c.flow = Flow::klt;
    return c;
  }
};

/// The hold threshold when none is given, DN: 2 for RAFT (docs/frontend.md section 10), 0 (every frame
/// tracked, VINS-Mono) for KLT.
inline double default_hold_contrast_dn(TrackerChoice::Flow flow) { return flow == TrackerChoice::Flow::raft ? 2.0 : 0.0; }

/// The tracker's parameters from the config and the choice (see the file comment).
inline frontend::TrackerParams tracker_params(const io::VinsConfig& cfg, const TrackerChoice& c) {
  frontend::TrackerParams tp;
  tp.max_cnt = cfg.max_cnt;
  tp.min_dist = cfg.min_dist;
  const bool raft = c.flow == TrackerChoice::Flow::raft;
  tp.equalize = raft ? false : cfg.equalize;
  tp.hold_contrast_dn = c.hold_contrast_dn.value_or(default_hold_contrast_dn(c.flow));
  return tp;
}

/// Calls f with `base` wrapped as `refine` says: flow::AnchoredFlow<Base>, flow::RefinedFlow<Base> or
/// Base itself (drop_untrusted of `rp` set from `refine`).
template <class Base, class F>
void with_refinement(Base base, Refinement refine, flow::RefineParams rp, const flow::AnchorParams& ap, F&& f) {
  rp.drop_untrusted = refine == Refinement::drop || refine == Refinement::anchor_drop;
  if (anchored(refine)) f(flow::AnchoredFlow<Base>(std::move(base), rp, ap));
  else if (refines(refine)) f(flow::RefinedFlow<Base>(std::move(base), rp));
  else f(std::move(base));
}

/// Builds the tracker `c` names for camera `cam` with the config's settings, and calls f(tracker&).
template <camera::CameraModel Camera, class F>
void with_tracker(const io::VinsConfig& cfg, const Camera& cam, const TrackerChoice& c, F&& f) {
  const frontend::TrackerParams tp = tracker_params(cfg, c);
  frontend::FundamentalRansacParams fp;
  fp.threshold_px = cfg.F_threshold;
  if (c.flow == TrackerChoice::Flow::klt) {
    frontend::FeatureTracker<flow::KltFlow, frontend::FundamentalRansacRejector, frontend::GfttDetector, Camera> t(
        flow::KltFlow{}, frontend::FundamentalRansacRejector(fp), {}, cam, tp);
    f(t);
    return;
  }
  auto with_flow = [&](auto flow) {
    auto go = [&](auto rejector) {
      frontend::FeatureTracker<decltype(flow), decltype(rejector), frontend::GfttDetector, Camera> t(
          std::move(flow), std::move(rejector), {}, cam, tp);
      f(t);
    };
    using R = TrackerChoice::Rejector;
    if (c.rejector == R::kdtree) go(frontend::KdTreeMotionRejector{});
    else if (c.rejector == R::fransac) go(frontend::FundamentalRansacRejector(fp));
    else go(frontend::Both<frontend::KdTreeMotionRejector, frontend::FundamentalRansacRejector>{{}, frontend::FundamentalRansacRejector(fp)});
  };
  with_refinement(flow::RaftFlow<raft::RaftSmall>(c.weights, c.video), c.refine, c.refine_params, c.anchor_params, with_flow);
}

}  // namespace roft::pipeline
