// AnchoredFlow against RefinedFlow on a long synthetic track: the error after many frames.
//
// The texture (sinusoids of periods 11-37 px, rendered exactly at the true shift, 8-bit, with seeded
// Gaussian noise of 2 DN per frame) moves by a fractional (0.37, 0.23) px per frame for 120 frames;
// the Base flow is 0.5 px off every step, which both refinements correct. Chained frame to frame
// (RefinedFlow), each step keeps its own small error (bilinear interpolation's pull toward whole
// pixels, which depends on the fractional position, and the noise): the errors add up along the
// track. Aligned against the track's first patch (AnchoredFlow), the error after 120 frames is one
// alignment's. Measured (this seed): chained 0.07-0.46 px (mean 0.30), anchored 0.02-0.11 px (mean
// 0.06). Bounds: anchored < 0.15 px per point (one alignment's interpolation pull at an 11 px period,
// measured up to 0.11), anchored mean at most half the chained mean, and the chained mean above
// 0.2 px, so that the comparison means something.
#include <doctest/doctest.h>

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "roft/flow/anchored_refinement.hpp"
#include "fixed_flow.hpp"
#include "roft/flow/photometric_refinement.hpp"

using namespace roft::flow;

namespace {

double texture(double x, double y, int variant) {
  if (variant == 1) return 128 + 60 * std::sin(0.45 * x - 0.33 * y) * std::cos(0.19 * x + 0.4 * y);
  return 128 + 40 * std::sin(0.57 * x + 0.21 * y) + 30 * std::cos(0.17 * x - 0.26 * y) +
         20 * std::sin(0.27 * x + 0.1) * std::cos(0.23 * y);
}

cv::Mat render(double sx, double sy, std::mt19937& rng, int variant = 0, int w = 200, int h = 140) {
  std::normal_distribution<double> noise(0.0, 2.0);
  cv::Mat m(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      m.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(texture(x - sx, y - sy, variant) + noise(rng));
  return m;
}

using roft::test::FixedFlow;

/// Runs a flow over `frames` steps from `start` (FeatureTracker's bookkeeping: next query = query +
/// flow); the position error against the truth after the last step, px, for each start point.
template <class Flow>
std::vector<double> final_errors(Flow& flow, const std::vector<Eigen::Vector2f>& start, int frames) {
  const Eigen::Vector2d step(0.37, 0.23);
  std::mt19937 rng(11);
  flow.reset(render(0, 0, rng));
  std::vector<Eigen::Vector2f> q = start, out(q.size());
  std::vector<std::uint8_t> ok(q.size());
  for (int k = 1; k <= frames; ++k) {
    flow.track(render(step.x() * k, step.y() * k, rng), q, out, ok);
    for (std::size_t i = 0; i < q.size(); ++i) q[i] = q[i] + out[i];
  }
  std::vector<double> err;
  for (std::size_t i = 0; i < q.size(); ++i)
    err.push_back((q[i].cast<double>() - (start[i].cast<double>() + frames * step)).norm());
  return err;
}

}  // namespace

TEST_SUITE("frontend") {
  TEST_CASE("AnchoredFlow: 120 frames of a fractional shift, the error stays one alignment's; chained grows") {
    FixedFlow base;
    base.d = {0.37f + 0.5f, 0.23f - 0.5f};
    const std::vector<Eigen::Vector2f> start{{40, 40}, {70, 50}, {100, 60}, {60, 80}, {90, 45}};
    RefinedFlow<FixedFlow> chained(base);
    AnchoredFlow<FixedFlow> anchored(base);
    const std::vector<double> ec = final_errors(chained, start, 120), ea = final_errors(anchored, start, 120);
    double mc = 0, ma = 0;
    for (std::size_t i = 0; i < start.size(); ++i) {
      MESSAGE("point " << i << ": chained " << ec[i] << " px, anchored " << ea[i] << " px after 120 frames");
      CHECK(ea[i] < 0.15);
      mc += ec[i] / start.size(), ma += ea[i] / start.size();
    }
    CHECK(mc > 0.2);
    CHECK(ma < 0.5 * mc);
    CHECK(anchored.anchor_stats().anchored == static_cast<int>(start.size()));
    CHECK(anchored.anchor_stats().reanchored == 0);
  }

  TEST_CASE("AnchoredFlow: new queries start tracks; a changed view re-anchors; bad parameters are refused") {
    FixedFlow base;
    base.d = {0.37f, 0.23f};
    AnchoredFlow<FixedFlow> flow(base);
    std::mt19937 rng(3);
    CHECK_THROWS_WITH(flow.track(render(0, 0, rng), {}, {}, {}), doctest::Contains("before reset"));
    flow.reset(render(0, 0, rng));
    std::vector<Eigen::Vector2f> q{{50, 50}, {120, 70}}, out(2);
    std::vector<std::uint8_t> ok(2);
    flow.track(render(0.37, 0.23, rng), q, out, ok);
    CHECK(flow.anchor_stats().started == 2);
    for (std::size_t i = 0; i < q.size(); ++i) q[i] = q[i] + out[i];
    q.push_back({150, 100});  // a new feature
    out.resize(3), ok.resize(3);
    flow.track(render(0.74, 0.46, rng), q, out, ok);
    CHECK(flow.anchor_stats().anchored == 2);
    CHECK(flow.anchor_stats().started == 1);
    // Another scene: the anchors no longer align (NCC), every track is anchored again on its patch.
    for (std::size_t i = 0; i < q.size(); ++i) q[i] = q[i] + out[i];
    flow.track(render(1.11, 0.69, rng, 1), q, out, ok);
    CHECK(flow.anchor_stats().reanchored == 3);
    CHECK(flow.anchor_stats().anchored == 0);
    AnchorParams bad;
    bad.max_correction_px = 0;
    CHECK_THROWS_WITH(AnchoredFlow<FixedFlow>(base, {}, bad), doctest::Contains("anchor's max correction must be > 0"));
    RefineParams bad_refine;
    bad_refine.half_window = 0;  // RefinedFlow's own check
    CHECK_THROWS_WITH(AnchoredFlow<FixedFlow>(base, bad_refine), doctest::Contains("half_window and max_iterations must be >= 1"));
  }

  TEST_CASE("AnchoredFlow with drop_untrusted: a point is lost only when neither the step nor the anchor accepts it, "
            "and not when most of the frame's points would be") {
    FixedFlow base;
    base.d = {0.37f + 0.5f, 0.23f};  // within the step's 1.5 px
    RefineParams rp;
    rp.drop_untrusted = true;
    AnchoredFlow<FixedFlow> flow(base, rp);
    std::mt19937 rng(7);
    flow.reset(render(0, 0, rng));
    std::vector<Eigen::Vector2f> q{{50, 50}, {120, 70}}, out(2);
    std::vector<std::uint8_t> ok(2);
    flow.track(render(0.37, 0.23, rng), q, out, ok);
    CHECK(flow.anchor_stats().started == 2);
    CHECK(ok[0] == 1);
    CHECK(ok[1] == 1);
    // Base 2 px off: the step refuses (moved too far, > 1.5 px), the anchor (3 px) corrects the
    // tracks it knows; a new query has no anchor and is lost.
    flow.base().d = {0.37f + 2.0f, 0.23f};
    for (std::size_t i = 0; i < q.size(); ++i) q[i] = q[i] + out[i];
    q.push_back({150, 100});
    out.resize(3), ok.resize(3);
    flow.track(render(0.74, 0.46, rng), q, out, ok);
    const RefineStats& st = flow.last_stats();
    CHECK(st.moved_too_far + st.diverged + st.low_correlation == 3);
    CHECK(flow.anchor_stats().anchored == 2);
    CHECK(flow.anchor_stats().dropped == 1);
    CHECK(ok[0] == 1);
    CHECK(ok[1] == 1);
    CHECK(ok[2] == 0);
    for (int i = 0; i < 2; ++i) CHECK((out[i] - Eigen::Vector2f(0.37f, 0.23f)).norm() < 0.1f);
    // Another scene: the step and the anchors both fail for every track. That is the frame's fault
    // (more than max_drop_fraction = 0.5 of its points): none is lost, all are anchored again (unless
    // AnchorParams::veto_keeps_anchor: the next test case).
    flow.base().d = {0.37f, 0.23f};
    q.pop_back(), out.pop_back(), ok.pop_back();
    for (std::size_t i = 0; i < q.size(); ++i) q[i] = q[i] + out[i];
    flow.track(render(1.11, 0.69, rng, 1), q, out, ok);
    CHECK(flow.anchor_stats().drop_vetoed == 2);
    CHECK(flow.anchor_stats().dropped == 0);
    CHECK(flow.anchor_stats().reanchored == 2);
    CHECK(ok[0] == 1);
    CHECK(ok[1] == 1);
    // With max_drop_fraction = 1 the same frame loses them all.
    AnchorParams all;
    all.max_drop_fraction = 1.0;
    AnchoredFlow<FixedFlow> strict(base, rp, all);
    std::mt19937 rng2(7);
    strict.reset(render(0, 0, rng2));
    std::vector<Eigen::Vector2f> q0{{50, 50}, {120, 70}};
    strict.track(render(0.37, 0.23, rng2), q0, out, ok);
    for (std::size_t i = 0; i < q0.size(); ++i) q0[i] = q0[i] + out[i];
    strict.track(render(1.11, 0.69, rng2, 1), q0, out, ok);
    CHECK(strict.anchor_stats().dropped == 2);
    CHECK(strict.anchor_stats().drop_vetoed == 0);
    CHECK(ok[0] == 0);
    CHECK(ok[1] == 0);
    AnchorParams bad;
    bad.max_drop_fraction = 1.5;
    CHECK_THROWS_WITH(AnchoredFlow<FixedFlow>(base, rp, bad), doctest::Contains("max_drop_fraction must be in [0, 1]"));
  }

  // A bad frame (here another scene: a gain jump's saturation or a blur does the same) makes every
  // alignment fail, and the veto keeps the points at the base's estimate. The next frame is good
  // again, with the base 0.9 px off: the anchors the tracks kept (veto_keeps_anchor) put them back on
  // the truth; anchored again on the bad frame's patch (the default), they cannot be aligned there,
  // the veto keeps them again, and the base's error stays. Measured: 0.084 px against 0.93 (bounds
  // 0.2 and 0.5: one anchor alignment under 2 DN of noise, against most of the base's 0.9 px).
  TEST_CASE("AnchoredFlow: the veto's kept points keep their anchors, so the next good frame aligns them") {
    auto run = [](bool keep, AnchorStats& bad_frame, AnchorStats& next_frame) {
      RefineParams rp;
      rp.drop_untrusted = true;
      AnchorParams ap;
      ap.veto_keeps_anchor = keep;
      AnchoredFlow<FixedFlow> flow(FixedFlow{{0.37f, 0.23f}}, rp, ap);
      std::mt19937 rng(7);
      flow.reset(render(0, 0, rng));
      const std::vector<Eigen::Vector2f> start{{50, 50}, {120, 70}};
      std::vector<Eigen::Vector2f> q = start, out(2);
      std::vector<std::uint8_t> ok(2);
      for (int k = 1; k <= 4; ++k) {
        if (k == 4) flow.base().d = {0.37f + 0.9f, 0.23f};
        flow.track(render(0.37 * k, 0.23 * k, rng, k == 3 ? 1 : 0), q, out, ok);
        REQUIRE(ok[0]);
        REQUIRE(ok[1]);
        if (k == 3) bad_frame = flow.anchor_stats();
        if (k == 4) next_frame = flow.anchor_stats();
        for (std::size_t i = 0; i < q.size(); ++i) q[i] = q[i] + out[i];
      }
      double worst = 0;
      for (std::size_t i = 0; i < q.size(); ++i)
        worst = std::max(worst, (q[i].cast<double>() - (start[i].cast<double>() + Eigen::Vector2d(1.48, 0.92))).norm());
      return worst;
    };
    AnchorStats bad_keep, next_keep, bad_renew, next_renew;
    const double e_keep = run(true, bad_keep, next_keep), e_renew = run(false, bad_renew, next_renew);
    MESSAGE("after a bad frame and a good one: kept anchors " << e_keep << " px, renewed " << e_renew << " px");
    CHECK_FALSE(AnchorParams{}.veto_keeps_anchor);
    CHECK(bad_keep.drop_vetoed == 2);
    CHECK(bad_keep.reanchored == 0);
    CHECK(next_keep.anchored == 2);
    CHECK(e_keep < 0.2);
    CHECK(bad_renew.drop_vetoed == 2);
    CHECK(bad_renew.reanchored == 2);
    CHECK(next_renew.anchored == 0);
    CHECK(e_renew > 0.5);
  }

  // In the dark (a quarter of the contrast, 6 DN of white noise: the `dark` variant's noise at its
  // signal) the absolute gates fail alignments the noise, not a mismatch, degrades, and with
  // drop_untrusted the tracks die; the noise-relative gates (RefineParams::estimate_noise) keep them,
  // and the kept tracks stay on the truth (anchored: the error does not grow with the frames).
  TEST_CASE("AnchoredFlow in the dark: noise-relative gates keep the tracks the absolute gates drop, on the truth") {
    auto dim = [](double sx, double sy, std::mt19937& rng) {
      std::normal_distribution<double> noise(0.0, 6.0);
      cv::Mat m(140, 200, CV_8UC1);
      for (int y = 0; y < 140; ++y)
        for (int x = 0; x < 200; ++x) {
          const double X = x - sx, Y = y - sy;
          const double v = 128 + 40 * std::sin(0.7 * X + 0.3 * Y) + 40 * std::cos(0.35 * X - 0.75 * Y) +
                           25 * std::sin(0.55 * X) * std::cos(0.6 * Y);
          m.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(0.25 * v + noise(rng));
        }
      return m;
    };
    const Eigen::Vector2d step(0.37, 0.23);
    const int frames = 30;
    auto run = [&](bool noise_relative, double window_noise_ref_dn, int& alive, double& mean_error) {
      FixedFlow base;
      base.d = step.cast<float>() + Eigen::Vector2f(0.5f, 0.0f);  // within the step's 1.5 px
      RefineParams rp;
      rp.drop_untrusted = true;
      rp.estimate_noise = noise_relative;
      rp.window_noise_ref_dn = window_noise_ref_dn;
      AnchorParams never_vetoed;  // the test is of the points' gates, not of the frame's veto
      never_vetoed.max_drop_fraction = 1.0;
      AnchoredFlow<FixedFlow> flow(base, rp, never_vetoed);
      std::mt19937 rng(3);
      flow.reset(dim(0, 0, rng));
      std::vector<Eigen::Vector2f> start, q, out;
      for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 6; ++i) start.push_back({25.0f + 28 * i, 25.0f + 28 * j});
      q = start;
      std::vector<int> index(q.size());
      for (std::size_t i = 0; i < index.size(); ++i) index[i] = static_cast<int>(i);
      for (int k = 1; k <= frames; ++k) {
        out.assign(q.size(), {0, 0});
        std::vector<std::uint8_t> ok(q.size());
        flow.track(dim(step.x() * k, step.y() * k, rng), q, out, ok);
        std::vector<Eigen::Vector2f> kept;
        std::vector<int> kept_index;
        for (std::size_t i = 0; i < q.size(); ++i)
          if (ok[i]) kept.push_back(q[i] + out[i]), kept_index.push_back(index[i]);
        q = kept, index = kept_index;
      }
      alive = static_cast<int>(q.size());
      mean_error = 0;
      for (std::size_t i = 0; i < q.size(); ++i)
        mean_error += (q[i].cast<double>() - (start[static_cast<std::size_t>(index[i])].cast<double>() + frames * step)).norm();
      mean_error /= std::max<std::size_t>(q.size(), 1);
    };
    int alive_abs = 0, alive_rel = 0, alive_grown = 0;
    double err_abs = 0, err_rel = 0, err_grown = 0;
    run(false, 0, alive_abs, err_abs);  // 11x11 patches in both: the gates alone
    run(true, 0, alive_rel, err_rel);
    run(true, 2.75, alive_grown, err_grown);  // the patch grown with the noise: 21x21 at 6 DN
    MESSAGE("after " << frames << " frames: absolute gates " << alive_abs << " of 24 tracks alive (mean error " << err_abs
                     << " px), noise-relative " << alive_rel << " (" << err_rel << " px), with the patch grown "
                     << alive_grown << " (" << err_grown << " px)");
    CHECK(alive_rel >= 20);
    CHECK(alive_rel > alive_abs);
    CHECK(err_rel < 0.35);
    CHECK(alive_grown >= alive_rel);
    CHECK(err_grown < 0.75 * err_rel);
  }

  // Points on a flat patch have only Base's estimate (docs/frontend.md section 9: dense flow drifts
  // there). A scene textured on its left half, flat (128 DN and 1.5 DN of noise: a structure-tensor
  // eigenvalue about 1.1 DN^2/px^2 against the gate's 4) on its right, moving 0.37 px per frame;
  // Base's estimate is 0.3 px off every frame. With drop_untrusted the 4 flat points of 10 live
  // max_flat_frames (3) frames and are lost at the 4th; the 6 textured ones stay. When every point is
  // flat (a textureless scene: more than max_drop_fraction of the frame) none is lost, and with
  // max_flat_frames = -1 the flat ones are kept.
  TEST_CASE("AnchoredFlow with drop_untrusted: a track flat for more than max_flat_frames frames is lost, unless the frame's veto keeps it") {
    auto half_flat = [](double sx, std::mt19937& rng, bool all_flat) {
      std::normal_distribution<double> noise(0.0, 1.5);
      cv::Mat m(140, 200, CV_8UC1);
      for (int y = 0; y < 140; ++y)
        for (int x = 0; x < 200; ++x)
          m.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(
              (x < 100 && !all_flat ? texture(x - sx, y, 0) : 128.0) + noise(rng));
      return m;
    };
    // Runs `frames` frames; per frame, how many of the points are still tracked, and the last stats.
    auto run = [&](bool all_flat, const AnchorParams& ap, int frames, AnchorStats& last) {
      FixedFlow base;
      base.d = {0.37f + 0.3f, 0.0f};
      RefineParams rp;
      rp.drop_untrusted = true;
      AnchoredFlow<FixedFlow> flow(base, rp, ap);
      std::mt19937 rng(5);
      flow.reset(half_flat(0, rng, all_flat));
      std::vector<Eigen::Vector2f> q;
      for (int i = 0; i < 6; ++i) q.push_back({20.0f + 12 * i, 35.0f + 14 * i});  // textured half
      for (int i = 0; i < 4; ++i) q.push_back({125.0f + 15 * i, 40.0f + 18 * i});  // flat half
      std::vector<int> alive;
      for (int k = 1; k <= frames; ++k) {
        std::vector<Eigen::Vector2f> out(q.size());
        std::vector<std::uint8_t> ok(q.size());
        flow.track(half_flat(0.37 * k, rng, all_flat), q, out, ok);
        std::vector<Eigen::Vector2f> kept;
        for (std::size_t i = 0; i < q.size(); ++i)
          if (ok[i]) kept.push_back(q[i] + out[i]);
        q = kept;
        alive.push_back(static_cast<int>(q.size()));
        last = flow.anchor_stats();
      }
      return alive;
    };
    AnchorStats last;
    const std::vector<int> alive = run(false, {}, 6, last);
    CHECK(alive == std::vector<int>{10, 10, 10, 6, 6, 6});
    CHECK(last.anchored == 6);
    AnchorStats at4;
    run(false, {}, 4, at4);
    CHECK(at4.flat_dropped == 4);
    CHECK(at4.flat_vetoed == 0);
    // Textureless: all 10 flat, more than max_drop_fraction of the frame: the veto keeps them.
    const std::vector<int> textureless = run(true, {}, 6, last);
    CHECK(textureless.back() == 10);
    CHECK(last.flat_vetoed == 10);
    CHECK(last.flat_dropped == 0);
    AnchorParams keep;
    keep.max_flat_frames = -1;
    CHECK(run(false, keep, 6, last).back() == 10);
    CHECK(last.flat_dropped + last.flat_vetoed == 0);
    AnchorParams immediately;
    immediately.max_flat_frames = 0;
    CHECK(run(false, immediately, 2, last) == std::vector<int>{6, 6});
    // The veto is against the frame's flat points: at max_drop_fraction 0.3 the 4 of 10 are most, and kept.
    AnchorParams low_veto;
    low_veto.max_drop_fraction = 0.3;
    CHECK(run(false, low_veto, 6, last).back() == 10);
    CHECK(last.flat_vetoed == 4);
  }

  TEST_CASE("align_template refuses a template of the wrong size, naming both sizes") {
    std::mt19937 rng(5);
    const RefineImage img(render(0, 0, rng));
    CHECK_THROWS_WITH(align_template(Eigen::VectorXd::Zero(10), img, {50, 50}, {0, 0}),
                      doctest::Contains("the template has 10 samples, expected 121 (half_window 5)"));
  }

  // The patch grown with the frame's noise (RefineParams::window_noise_ref_dn = 2.75 DN): an anchor keeps the size
  // it was sampled at and is aligned at that size. The corner texture moves 0.37, 0.23 px per frame;
  // every 5 frames the light changes between bright (full contrast, 1.5 DN of noise: 11x11 patches) and
  // dim (half contrast, 7 DN: 21x21), so tracks anchored in one regime are aligned in the other.
  // The tracks start in a dim frame. Measured (this seed): every track aligned against its anchor in every
  // frame, none re-anchored; mean error after 30 frames 0.053 px with the anchors grown (21x21, sampled
  // dim), 0.113 with 11x11 anchors (AnchorParams::grow_window false); bounds: no re-anchoring, 24 of 24
  // alive, mean error < 0.15 px, the grown anchors the more precise.
  TEST_CASE("AnchoredFlow: anchors sampled at one patch size are aligned at it when the noise changes the frame's") {
    auto scene = [](int k, std::mt19937& rng) {
      const bool dim = (k / 5) % 2 == 1;
      std::normal_distribution<double> noise(0.0, dim ? 7.0 : 1.5);
      const double sx = 0.37 * k, sy = 0.23 * k, contrast = dim ? 0.5 : 1.0;
      cv::Mat m(140, 200, CV_8UC1);
      for (int y = 0; y < 140; ++y)
        for (int x = 0; x < 200; ++x) {
          const double X = x - sx, Y = y - sy;
          const double v = 40 * std::sin(0.7 * X + 0.3 * Y) + 40 * std::cos(0.35 * X - 0.75 * Y) +
                           25 * std::sin(0.55 * X) * std::cos(0.6 * Y);
          m.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(128 + contrast * v + noise(rng));
        }
      return m;
    };
    double err_of[2] = {0, 0};  // [grow_anchor]
    for (const bool grow_anchor : {true, false}) {
      CAPTURE(grow_anchor);
      FixedFlow base;
      base.d = Eigen::Vector2f(0.37f + 0.5f, 0.23f);
      RefineParams grown;
      grown.window_noise_ref_dn = 2.75;
      AnchorParams ap;
      ap.grow_window = grow_anchor;  // false: the anchors 11x11 in every frame, only the step's patch grown
      AnchoredFlow<FixedFlow> flow(base, grown, ap);
      std::mt19937 rng(5);
      const int k0 = 5;  // the tracks start dim: their anchors 21x21 when grown, aligned so in the bright frames
      flow.reset(scene(k0, rng));
      std::vector<Eigen::Vector2f> start, q;
      for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 6; ++i) start.push_back({30.0f + 28 * i, 28.0f + 28 * j});
      q = start;
      int reanchored = 0, anchored = 0, alive = 0;
      std::vector<int> windows;
      const int frames = 30;
      for (int k = k0 + 1; k <= k0 + frames; ++k) {
        std::vector<Eigen::Vector2f> out(q.size());
        std::vector<std::uint8_t> ok(q.size());
        flow.track(scene(k, rng), q, out, ok);
        windows.push_back(flow.frame_params().half_window);
        reanchored += flow.anchor_stats().reanchored;
        anchored += flow.anchor_stats().anchored;
        alive = 0;
        for (std::size_t i = 0; i < q.size(); ++i) q[i] = q[i] + out[i], alive += ok[i];
      }
      double err = 0;
      for (std::size_t i = 0; i < q.size(); ++i)
        err += (q[i].cast<double>() - (start[i].cast<double>() + frames * Eigen::Vector2d(0.37, 0.23))).norm();
      err /= static_cast<double>(q.size());
      MESSAGE("30 frames, light changing every 5, anchors grown " << grow_anchor << ": " << anchored << " anchor alignments of " << 24 * (frames - 1) << ", "
                                                    << reanchored << " re-anchored, mean error " << err << " px");
      // windows[w]: the pair (k0 + w, k0 + w + 1); frames 5-9, 15-19 and 25-29 are dim
      CHECK(windows[0] == 10);                        // both dim: 7 DN gives 12.7, clamped
      CHECK((windows[4] >= 8 && windows[4] <= 10));   // dim to bright: the RMS of the two frames' noise, ~5.1 DN
      CHECK(windows[5] == 5);                         // both bright
      CHECK((windows[9] >= 8 && windows[9] <= 10));   // bright to dim
      CHECK(windows[10] == 10);
      CHECK(alive == 24);
      CHECK(reanchored == 0);
      CHECK(anchored == 24 * (frames - 1));  // frame 1 starts the tracks
      CHECK(err < 0.15);
      err_of[grow_anchor] = err;
    }
    CHECK(err_of[1] < err_of[0]);
  }
}
