// examples/common/refine_options.hpp — the RAFT tracker's refinement options, shared by roft_vio and
// roft_track: one parser, one usage text, one label, one way to wrap a flow backend in RefinedFlow or
// AnchoredFlow (docs/frontend.md measures each option).
#pragma once

#include <cstdio>
#include <string>
#include <utility>

#include "cli.hpp"
#include "roft/flow/anchored_refinement.hpp"
#include "roft/flow/photometric_refinement.hpp"
#include "roft/pipeline/tracker_choice.hpp"

/// The usage lines of RefineOptions' options, a string literal (to be concatenated into a usage text).
#define ROFT_REFINE_USAGE \
  "  --refine R            sub-pixel photometric refinement of RAFT's points: off; on (frame to frame,\n" \
  "                        flow::RefinedFlow); drop (a point whose refinement fails, textured and in the\n" \
  "                        image, is lost); anchor (also aligned against its track's first patch,\n" \
  "                        flow::AnchoredFlow); anchor-drop (default: anchor, and a point neither\n" \
  "                        alignment accepts is lost). The paper's RAFT tracker: --refine off --rejector kdtree\n" \
  "  --refine-smooth S     Gaussian pre-smoothing of the refinement's images, sigma in px (default 0: none;\n" \
  "                        docs/frontend.md section 7)\n" \
  "  --refine-noise on|off the refinement's gates relative to each frame's estimated noise: NCC of the\n" \
  "                        noise-free patches, convergence at the noise-limited precision (default on;\n" \
  "                        off: the absolute gates of before; docs/frontend.md section 8)\n" \
  "  --refine-window H     the refinement's patch half size: (2H+1)^2 pixels, H in [1, 20] (default 5)\n" \
  "  --refine-window-noise S  with --refine-noise on: the patch grows with the frame's noise, its half size\n" \
  "                        H * noise / S rounded, up to --refine-max-window (default 0: H always; S = 2.75\n" \
  "                        DN measured in docs/frontend.md section 15)\n" \
  "  --refine-max-window M the largest half size the noise may choose, in [1, 20] (default 10)\n" \
  "  --refine-anchor-window W  anchor modes, with --refine-window-noise: the anchor patches' size: grown\n" \
  "                        (default: as the step's) or fixed (--refine-window's whatever the noise)\n" \
  "  --refine-inside F     the fraction of a patch that must be inside the images for its point to be\n" \
  "                        refined, the rest left out, in (0, 1] (default 1: the whole patch; 0.5 measured in\n" \
  "                        docs/frontend.md section 12)\n" \
  "  --refine-max-drop F   with anchor-drop: when more than this fraction of a frame's points would be\n" \
  "                        lost, none is (the frame is at fault; default 0.5; 1: never vetoed)\n" \
  "  --refine-veto-anchor V with anchor-drop: what the veto's kept points anchor on: renew (default: the\n" \
  "                        vetoed frame's patch) or keep (the anchor they had; docs/frontend.md section 13)\n" \
  "  --refine-max-flat N   with anchor-drop: a track whose patch has been too flat to align for more than N\n" \
  "                        consecutive frames is lost, unless more than the --refine-max-drop fraction of\n" \
  "                        the frame's points are flat (default 3; -1: kept; docs/frontend.md section 9)\n" \
  "  --refine-warp W       anchor modes: how the anchor patch may deform: translation (the default before\n" \
  "                        2026-12-24), similarity (turned and scaled) or affine (default; flow::PatchWarp;\n" \
  "                        docs/frontend.md section 11)\n" \
  "  --refine-warp-f F     with a warp: it is updated only where it fits the patch better than the held one\n" \
  "                        with an F statistic above F (default 4, F's 99 %; 0: always)\n"

namespace roft::examples {

struct RefineOptions {
  /// off; on (RefinedFlow, frame to frame); drop (a point whose refinement fails, textured and in the
  /// image, is lost); anchor (AnchoredFlow: also against the track's first patch); anchor-drop (a
  /// point neither alignment accepts is lost).
  std::string mode = "anchor-drop";
  double smooth_px = flow::RefineParams{}.smooth_sigma_px;
  bool noise = flow::RefineParams{}.estimate_noise;
  int half_window = flow::RefineParams{}.half_window;
  double window_noise_ref_dn = flow::RefineParams{}.window_noise_ref_dn;
  int max_half_window = flow::RefineParams{}.max_half_window;
  double min_inside_fraction = flow::RefineParams{}.min_inside_fraction;
  double max_drop_fraction = flow::AnchorParams{}.max_drop_fraction;
  int max_flat_frames = flow::AnchorParams{}.max_flat_frames;
  bool veto_keeps_anchor = flow::AnchorParams{}.veto_keeps_anchor;
  flow::PatchWarp warp = flow::AnchorParams{}.warp;
  double warp_min_f = flow::AnchorParams{}.warp_min_f;
  bool anchor_grow_window = flow::AnchorParams{}.grow_window;
  std::string first_given;        ///< the first --refine-* option given (not --refine itself); for check()
  std::string first_anchor_drop;  ///< the first given of those only anchor-drop reads; for check()
  std::string first_grown;         ///< the first of --refine-max-window / --refine-anchor-window given (they need --refine-window-noise)
  std::string first_window_noise;  ///< the first of --refine-window-noise / --refine-max-window given (they need the noise estimate)
  std::string first_anchored;     ///< the first of --refine-warp / --refine-warp-f given (the anchor modes read them); for check()

  /// The usage lines of the options below (ROFT_REFINE_USAGE, a literal for the programs' usage texts).
  static constexpr const char* usage = ROFT_REFINE_USAGE;

  /// Consumes option `opt` when it is one of these (its value from `value()`); false otherwise.
  template <class Value>
  bool parse(const Cli& cli, const std::string& opt, Value&& value) {
    if (opt == "--refine")
      mode = cli.choice<std::string>(opt, value(), {{"off", "off"}, {"on", "on"}, {"drop", "drop"}, {"anchor", "anchor"},
                                                    {"anchor-drop", "anchor-drop"}});
    else if (opt == "--refine-smooth")
      smooth_px = cli.number<double>(opt, value(), 0.0, 10.0, "a Gaussian sigma in px in [0, 10]");
    else if (opt == "--refine-noise")
      noise = cli.onoff(opt, value());
    else if (opt == "--refine-window")
      half_window = cli.number<int>(opt, value(), 1, 20, "an integer half size in [1, 20]");
    else if (opt == "--refine-window-noise")
      window_noise_ref_dn = cli.number<double>(opt, value(), 0.0, 255.0, "a noise level in DN in [0, 255] (0: fixed patches)");
    else if (opt == "--refine-max-window")
      max_half_window = cli.number<int>(opt, value(), 1, 20, "an integer half size in [1, 20]");
    else if (opt == "--refine-anchor-window")
      anchor_grow_window = cli.choice<bool>(opt, value(), {{"grown", true}, {"fixed", false}});
    else if (opt == "--refine-inside") {
      const std::string v = value();
      min_inside_fraction = cli.number<double>(opt, v, 0.0, 1.0, "a fraction in (0, 1]");
      if (!(min_inside_fraction > 0)) cli.usage_error(opt + " expects a fraction in (0, 1], got '" + v + "'");
    } else if (opt == "--refine-max-drop")
      max_drop_fraction = cli.number<double>(opt, value(), 0.0, 1.0, "a fraction in [0, 1]");
    else if (opt == "--refine-warp")
      warp = cli.choice<flow::PatchWarp>(opt, value(), {{"translation", flow::PatchWarp::translation},
                                                        {"similarity", flow::PatchWarp::similarity},
                                                        {"affine", flow::PatchWarp::affine}});
    else if (opt == "--refine-warp-f")
      warp_min_f = cli.number<double>(opt, value(), 0.0, 1000.0, "an F statistic in [0, 1000]");
    else if (opt == "--refine-veto-anchor")
      veto_keeps_anchor = cli.choice<bool>(opt, value(), {{"keep", true}, {"renew", false}});
    else if (opt == "--refine-max-flat")
      max_flat_frames = cli.number<int>(opt, value(), -1, 1000, "a number of frames in [-1, 1000] (-1: flat tracks kept)");
    else
      return false;
    if (opt != "--refine" && first_given.empty()) first_given = opt;
    if ((opt == "--refine-max-drop" || opt == "--refine-max-flat" || opt == "--refine-veto-anchor") && first_anchor_drop.empty())
      first_anchor_drop = opt;
    if ((opt == "--refine-window-noise" || opt == "--refine-max-window") && first_window_noise.empty()) first_window_noise = opt;
    if ((opt == "--refine-max-window" || opt == "--refine-anchor-window") && first_grown.empty()) first_grown = opt;
    if ((opt == "--refine-warp" || opt == "--refine-warp-f" || opt == "--refine-anchor-window") && first_anchored.empty())
      first_anchored = opt;
    return true;
  }

  /// A usage error for an option given that cannot take effect (nothing is silently ignored): any
  /// --refine-* when the flow is not refined (`applies` false, `why` says why) or --refine is off;
  /// --refine-max-drop / --refine-max-flat with a mode other than anchor-drop.
  void check(const Cli& cli, bool applies, const std::string& why) const {
    if (first_given.empty()) return;
    if (!applies) cli.usage_error(first_given + " has no effect: " + why);
    if (!refines()) cli.usage_error(first_given + " has no effect with --refine off");
    if (!first_anchor_drop.empty() && mode != "anchor-drop")
      cli.usage_error(first_anchor_drop + " has no effect with --refine " + mode + " (it is anchor-drop's)");
    if (!first_window_noise.empty() && !noise)
      cli.usage_error(first_window_noise + " has no effect with --refine-noise off (the patch grows with the estimated noise)");
    if (!first_grown.empty() && !(window_noise_ref_dn > 0))
      cli.usage_error(first_grown + " has no effect without --refine-window-noise (the patch is --refine-window's)");
    if (!first_anchored.empty() && !anchored())
      cli.usage_error(first_anchored + " has no effect with --refine " + mode + " (it is the anchor modes')");
  }

  bool refines() const { return pipeline::refines(refinement()); }
  bool anchored() const { return pipeline::anchored(refinement()); }

  flow::RefineParams refine_params() const {
    flow::RefineParams rp;  // drop_untrusted: set from the mode by pipeline::with_refinement
    rp.smooth_sigma_px = smooth_px;
    rp.estimate_noise = noise;
    rp.half_window = half_window;
    rp.window_noise_ref_dn = window_noise_ref_dn;
    rp.max_half_window = max_half_window;
    rp.min_inside_fraction = min_inside_fraction;
    return rp;
  }
  flow::AnchorParams anchor_params() const {
    flow::AnchorParams ap;
    ap.max_drop_fraction = max_drop_fraction;
    ap.max_flat_frames = max_flat_frames;
    ap.veto_keeps_anchor = veto_keeps_anchor;
    ap.warp = warp;
    ap.warp_min_f = warp_min_f;
    ap.grow_window = anchor_grow_window;
    return ap;
  }

  /// "refined, anchored, drop, smoothed 1 px, ..." (what is not the default is named); empty when off.
  std::string label() const {
    if (!refines()) return "";
    std::string l = mode == "on" ? "refined" : mode == "drop" ? "refined, drop"
                    : mode == "anchor" ? "refined, anchored" : "refined, anchored, drop";
    char b[96];
    if (smooth_px > 0) std::snprintf(b, sizeof b, ", smoothed %g px", smooth_px), l += b;
    if (noise != flow::RefineParams{}.estimate_noise) l += noise ? ", noise-relative gates" : ", absolute gates";
    if (half_window != flow::RefineParams{}.half_window)
      std::snprintf(b, sizeof b, ", %dx%d patches", 2 * half_window + 1, 2 * half_window + 1), l += b;
    if (window_noise_ref_dn > 0 && noise)
      std::snprintf(b, sizeof b, ", patches grown from %g DN up to %dx%d", window_noise_ref_dn, 2 * max_half_window + 1,
                    2 * max_half_window + 1), l += b;
    if (anchored() && window_noise_ref_dn > 0 && anchor_grow_window != flow::AnchorParams{}.grow_window)
      l += anchor_grow_window ? ", anchor patches grown" : ", anchor patches fixed";
    if (min_inside_fraction != flow::RefineParams{}.min_inside_fraction)
      std::snprintf(b, sizeof b, ", %g of a patch inside", min_inside_fraction), l += b;
    if (mode == "anchor-drop" && max_drop_fraction != flow::AnchorParams{}.max_drop_fraction)
      std::snprintf(b, sizeof b, ", drop veto above %g", max_drop_fraction), l += b;
    if (mode == "anchor-drop" && max_flat_frames != flow::AnchorParams{}.max_flat_frames) {
      if (max_flat_frames < 0) l += ", flat tracks kept";
      else std::snprintf(b, sizeof b, ", flat tracks lost after %d frames", max_flat_frames), l += b;
    }
    if (mode == "anchor-drop" && veto_keeps_anchor != flow::AnchorParams{}.veto_keeps_anchor)
      l += veto_keeps_anchor ? ", the veto keeps anchors" : ", the veto renews anchors";
    if (anchored() && warp != flow::AnchorParams{}.warp)
      l += warp == flow::PatchWarp::similarity ? ", similarity-warped anchors"
           : warp == flow::PatchWarp::affine   ? ", affine-warped anchors"
                                               : ", translation-only anchors";
    if (anchored() && warp != flow::PatchWarp::translation && warp_min_f != flow::AnchorParams{}.warp_min_f) {
      char f[48];
      std::snprintf(f, sizeof f, " (F above %g)", warp_min_f);
      l += f;
    }
    return l;
  }

  /// The mode as pipeline::Refinement.
  pipeline::Refinement refinement() const {
    using R = pipeline::Refinement;
    return mode == "on" ? R::on : mode == "drop" ? R::drop : mode == "anchor" ? R::anchor : mode == "anchor-drop" ? R::anchor_drop : R::off;
  }
  /// Sets the choice's refinement from these options.
  void apply(pipeline::TrackerChoice& c) const {
    c.refine = refinement();
    c.refine_params = refine_params();
    c.anchor_params = anchor_params();
  }
  /// Calls f with `base` wrapped as the mode asks (pipeline::with_refinement): AnchoredFlow<Base>,
  /// RefinedFlow<Base> or Base itself (one instantiation of f per wrapper, composed at compile time).
  template <class Base, class F>
  void with_flow(Base base, F&& f) const {
    pipeline::with_refinement(std::move(base), refinement(), refine_params(), anchor_params(), std::forward<F>(f));
  }
};

}  // namespace roft::examples
