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
// with the anchor patch warped (anchor.warp, PatchWarp::affine by default since 2026-12-24): its samples
// x compared at q + d + A x, the 2x2 warp A carried with the track from frame to frame and updated where
// an F test (anchor.warp_min_f) says the updated warp fits the patch better than the held one, so that a
// patch the view has turned, scaled or sheared is still aligned at its centre (docs/frontend.md section 11).
//
// With refine.drop_untrusted, a point is lost (ok = 0) only when neither the step nor the anchor
// accepts it (the step's outcome untrusted: diverged, moved too far, low correlation; and the anchor
// fails or the track has none); a flat or border point keeps its estimate as in RefinedFlow. When
// more than anchor.max_drop_fraction of the frame's tracked points would be lost, none is: they keep
// the flow's estimate (a blurred, noisy or saturated frame, not bad points) and are anchored again on
// this frame's patch there; with anchor.veto_keeps_anchor they keep their anchor instead, to be
// aligned again in the next frame.
// A track whose patch is flat (too little texture for either alignment: RefineOutcome::flat) has only
// Base's estimate, and dense flow drifts there (docs/frontend.md section 9: on the renders such points
// err 2.2-11 px median against 0.3-0.4 px for the textured ones): with refine.drop_untrusted, a track
// flat for more than anchor.max_flat_frames consecutive frames is lost as well, unless more than
// anchor.max_drop_fraction of the frame's tracked points are flat, however long (a textureless scene,
// or a frame gone dark: the flow's estimate is all there is).
// An anchor patch keeps the size it was sampled at (RefineParams::window_noise_ref_dn, off by default,
// grows the patch in noisy frames) and is aligned at that size.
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
#include <cmath>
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
  /// Also the veto of max_flat_frames, counted against the frame's flat points.
  double max_drop_fraction = 0.5;
  /// With drop_untrusted: a track whose patch has been flat (no texture to refine or anchor it) for
  /// more than this many consecutive frames is lost, unless more than max_drop_fraction of the frame's
  /// tracked points are flat, for any number of frames; negative: flat tracks are kept (as before
  /// 2026-12-21).
  int max_flat_frames = 3;
  /// When the veto keeps a frame's points: true, a point that had an anchor keeps it (and its warp), so
  /// the next frame aligns it against a good frame's patch again; false (the default), it is anchored
  /// again on the vetoed frame's patch, where the flow put it, and a gain jump's frame moves the kept
  /// tracks' anchors for good. Measured (docs/frontend.md section 13): true removes the recorded MH_01
  /// auto-exposure variant's position jumps at the gain jumps during its standstill, and its ATE over
  /// the 30 s is higher (0.0106 m against 0.0093; gain steps 0.0087 against 0.0068): not the default.
  bool veto_keeps_anchor = false;
  /// How the anchor patch may deform (PatchWarp): translation (the patch as it was first seen, only
  /// moved; the default before 2026-12-24), similarity (turned and scaled) or affine (the default); the
  /// warp is carried from frame to frame with the track and reset to the identity when it is anchored
  /// again (docs/frontend.md section 11).
  PatchWarp warp = PatchWarp::affine;
  /// The warp's singular values must stay in [1 / max_warp_scale, max_warp_scale] (else the track is
  /// anchored again on its current patch).
  double max_warp_scale = 2.0;
  /// With a warp: the warp is updated only where it explains the patch better than the warp held from
  /// the last frame by more than noise would: the F statistic
  ///   F = ((SSR_held - SSR_warped) / k) / (SSR_warped / (n - 4 - k))
  /// (SSR: the alignments' residual sums of squares, k = 2 or 4 warp parameters, n the patch's pixels)
  /// above this; else the held warp's alignment (displacement, gain and offset only) is used. 4 is about
  /// F's 99 % quantile at 11x11 patches (4.8 for k = 2, 3.5 for k = 4); 0: the warp always.
  double warp_min_f = 4.0;
  /// Anchor patches sampled at the frame's patch size (RefineParams::window_noise_ref_dn: grown in noisy
  /// frames) like the frame-to-frame step's; false: at RefineParams::half_window whatever the noise.
  bool grow_window = true;
};

/// Per frame: how many tracked points the anchor corrected, how many were re-anchored, how many new.
struct AnchorStats {
  int anchored = 0, reanchored = 0, started = 0;
  int warped = 0;                 ///< of the anchored, those whose warp was updated (AnchorParams::warp_min_f)
  int dropped = 0;                ///< lost: neither the step nor the anchor accepted them (drop_untrusted)
  int drop_vetoed = 0;            ///< would have been lost, but were more than max_drop_fraction of the frame
  int flat_dropped = 0;           ///< lost: flat for more than max_flat_frames frames (drop_untrusted)
  int flat_vetoed = 0;            ///< would have been lost so, but the frame's veto kept them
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
    require(anchor.max_warp_scale >= 1, "AnchoredFlow: max_warp_scale must be >= 1");
    require(anchor.warp_min_f >= 0, "AnchoredFlow: warp_min_f must be >= 0");
  }

  void reset(const cv::Mat& first) {
    refined_.reset(first);
    tracks_.clear();
  }

  void track(const cv::Mat& next, std::span<const Eigen::Vector2f> queries, std::span<Eigen::Vector2f> flow,
             std::span<std::uint8_t> ok) {
    const RefineImage prev = refined_.image();  // shares the pixels; RefinedFlow replaces its own with next's
    refined_.track(next, queries, flow, ok);    // Base's step, refined frame to frame
    const RefineImage& cur = refined_.image();
    stats_ = {};
    RefineParams ap = refined_.frame_params();  // noise_dn and half_window as the step used them
    ap.max_correction_px = anchor_.max_correction_px;
    ap.min_ncc = anchor_.min_ncc;
    RefineParams sp = refine_;  // new anchors: at this frame's patch size, or the configured one
    if (anchor_.grow_window) sp.half_window = ap.half_window;
    std::unordered_map<std::uint64_t, Track> next_tracks;
    next_tracks.reserve(queries.size());
    double corrected = 0;
    const std::span<const RefineOutcome> step = refined_.last_outcomes();
    pending_.clear();
    int tracked = 0, doubtful = 0, flat = 0;  // flat: now, for any number of frames
    for (std::size_t i = 0; i < queries.size(); ++i) {
      if (!ok[i]) continue;
      ++tracked;
      const Eigen::Vector2d q = queries[i].cast<double>();
      Eigen::Vector2d d = flow[i].cast<double>();
      Track t;
      const auto it = tracks_.find(key(queries[i]));
      const bool known = it != tracks_.end();
      const bool had_anchor = known && it->second.T.size() > 0;
      bool aligned = false;
      if (had_anchor) {
        Eigen::Matrix2d A = it->second.A;
        const RefineResult r = align_anchor(it->second.T, cur, q, d, A, ap);
        if (r.outcome == RefineOutcome::refined) {
          corrected += (r.d - d).norm();
          d = r.d;
          t.T = std::move(it->second.T);
          t.A = A;
          aligned = true;
          ++stats_.anchored;
        }
      }
      if (!aligned) {  // a new track (or one without an anchor), or the view moved on: anchor (again)
        auto anchor_new = [&] {  // on this frame at the estimate for a track that had one, else on the previous
          const bool have = had_anchor ? sample_template(cur, q + d, sp, t.T) == RefineOutcome::refined
                                       : sample_template(prev, q, sp, t.T) == RefineOutcome::refined;
          if (!have) t.T.resize(0);
        };
        // A point the veto may keep: with veto_keeps_anchor a track that had an anchor keeps it (and its
        // warp), else it is anchored on this frame.
        const bool keep_old = had_anchor && anchor_.veto_keeps_anchor;
        auto pend = [&](bool is_flat, int flat_frames) {
          if (!keep_old) anchor_new();
          Track kept = keep_old ? std::move(it->second) : std::move(t);
          kept.flat_frames = flat_frames;
          pending_.push_back({i, had_anchor, is_flat, keep_old, std::move(kept)});
        };
        if (refine_.drop_untrusted && untrusted(step[i])) {  // neither the step nor the anchor vouches for it
          pend(false, 0);
          ++doubtful;
          continue;
        }
        t.flat_frames = step[i] == RefineOutcome::flat ? (known ? it->second.flat_frames : 0) + 1 : 0;
        flat += t.flat_frames > 0;
        if (refine_.drop_untrusted && anchor_.max_flat_frames >= 0 && t.flat_frames > anchor_.max_flat_frames) {
          pend(true, t.flat_frames);
          continue;
        }
        anchor_new();
        ++(had_anchor ? stats_.reanchored : stats_.started);
      }
      flow[i] = d.cast<float>();
      next_tracks.emplace(key(queries[i] + flow[i]), std::move(t));
    }
    // The doubtful points are lost, unless they are most of the frame's: then the frame (blur, noise, a
    // sudden change) is at fault rather than the points, and they keep the flow's estimate and are
    // anchored again, as without drop_untrusted. The long-flat ones likewise, unless most of the
    // frame's points are flat (a textureless scene, darkness); counted over all the flat ones, however
    // long, or a dark stretch would lose its tracks in staggered turns, each under the fraction
    // (docs/frontend.md section 9).
    const double bound = anchor_.max_drop_fraction * tracked;
    const bool veto_doubtful = doubtful > bound, veto_flat = flat > bound;
    for (Pending& p : pending_) {
      const bool veto = p.flat ? veto_flat : veto_doubtful;
      ++(veto ? (p.flat ? stats_.flat_vetoed : stats_.drop_vetoed) : (p.flat ? stats_.flat_dropped : stats_.dropped));
      if (!veto) {
        ok[p.i] = 0;
        continue;
      }
      if (!p.kept_anchor) ++(p.had_anchor ? stats_.reanchored : stats_.started);  // else aligned again next frame
      next_tracks.emplace(key(queries[p.i] + flow[p.i]), std::move(p.track));
    }
    stats_.mean_correction_px = stats_.anchored > 0 ? corrected / stats_.anchored : 0.0;
    tracks_ = std::move(next_tracks);
  }

  /// The frame-to-frame refinement's outcomes (RefinedFlow's) and the anchor's, for the last frame.
  const RefineStats& last_stats() const { return refined_.last_stats(); }
  const AnchorStats& anchor_stats() const { return stats_; }
  /// The parameters the last frame's alignments used (RefinedFlow::frame_params: the estimated noise and
  /// the patch size it gives; an anchor sampled at another size is aligned at its own).
  const RefineParams& frame_params() const { return refined_.frame_params(); }
  Base& base() { return refined_.base(); }
  const Base& base() const { return refined_.base(); }

 private:
  static RefineParams keep_untrusted(RefineParams p) {
    p.drop_untrusted = false;  // AnchoredFlow decides, after the anchor had its say
    return p;
  }
  /// The anchor's alignment: translation alone (align_template), or with the warp (A carried in and
  /// out) where it explains the patch significantly better than the held warp (warp_min_f).
  RefineResult align_anchor(const Eigen::VectorXd& T, const RefineImage& cur, const Eigen::Vector2d& q,
                            const Eigen::Vector2d& d, Eigen::Matrix2d& A, RefineParams ap) {
    ap.half_window = template_half_window(T);  // the size it was sampled at (RefineParams::window_noise_ref_dn)
    if (anchor_.warp == PatchWarp::translation) return align_template(T, cur, q, d, ap);
    Eigen::Matrix2d A_w = A, A_h = A;
    const RefineResult rw = align_template_warped(T, cur, q, d, A_w, anchor_.warp, ap, anchor_.max_warp_scale);
    if (anchor_.warp_min_f <= 0) {
      if (rw.outcome == RefineOutcome::refined) A = A_w, ++stats_.warped;
      return rw;
    }
    const RefineResult rh = internal::align_warped<0>(T, cur, q, d, A_h, ap, anchor_.max_warp_scale);
    if (rw.outcome == RefineOutcome::refined) {
      const int k = anchor_.warp == PatchWarp::affine ? 4 : 2;
      // (near the border the two alignments may use different samples: the held one's SSR is scaled to
      // the warped one's count; away from it both use the whole patch)
      const double dof = static_cast<double>(rw.samples) - 4 - k;
      const bool held = rh.outcome == RefineOutcome::refined;
      const double ssr_held = !held || rh.samples == rw.samples ? rh.residual_ss : rh.residual_ss * rw.samples / rh.samples;
      const bool better = !held || (ssr_held - rw.residual_ss) / k > anchor_.warp_min_f * rw.residual_ss / dof;
      if (better) {
        A = A_w;
        ++stats_.warped;
        return rw;
      }
    }
    return rh;
  }
  /// The half size h of a square template of (2h+1)^2 samples.
  static int template_half_window(const Eigen::VectorXd& T) {
    const int side = static_cast<int>(std::lround(std::sqrt(static_cast<double>(T.size()))));
    return (side - 1) / 2;
  }
  /// A pixel position's identity: its two floats' bits.
  static std::uint64_t key(const Eigen::Vector2f& p) {
    return (static_cast<std::uint64_t>(std::bit_cast<std::uint32_t>(p.x())) << 32) | std::bit_cast<std::uint32_t>(p.y());
  }

  RefinedFlow<Base> refined_;
  RefineParams refine_;
  AnchorParams anchor_;
  /// A track's state between frames: its anchor patch (empty: none, the patch was flat or left the
  /// image), its warp, and for how many consecutive frames its patch has been flat.
  struct Track {
    Eigen::VectorXd T;
    Eigen::Matrix2d A = Eigen::Matrix2d::Identity();  ///< the anchor patch's warp in the last frame (PatchWarp)
    int flat_frames = 0;
  };
  std::unordered_map<std::uint64_t, Track> tracks_;
  AnchorStats stats_;
  /// A point to be lost unless the frame's veto keeps it (neither alignment accepted it, or `flat`: it
  /// has been flat for too long), with the track state it keeps if it is kept: its old anchor
  /// (`kept_anchor`, AnchorParams::veto_keeps_anchor) or one on this frame.
  struct Pending {
    std::size_t i;
    bool had_anchor, flat, kept_anchor;
    Track track;
  };
  std::vector<Pending> pending_;
};

}  // namespace roft::flow
