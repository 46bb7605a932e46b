// The anchor patch's warp (PatchWarp, align_template_warped, AnchorParams::warp) against the truth of
// an analytic scene seen through known 2-D warps.
//
// The scene is a corner-rich texture (waves of 7.6-8.3 px periods, as the refinement tests use). A
// camera that rolls and moves along its axis turns and scales the image; a slanted surface also
// shears it. A patch first seen unwarped and aligned later by translation alone is compared with a
// turned patch: its centre is pulled toward wherever the turned texture happens to match best, and
// the NCC drops. With the warp estimated (similarity or affine), the centre comes out at the truth.
// Bounds: 0.05 px and 0.01 in A for the exact (noise-free, 8-bit) images: the 8-bit rounding's
// pull on an 11x11 alignment is about 0.01 px here (measured 0.007 px, |A - M| 0.001-0.003, NCC
// 0.9998; translation alone 0.25 px off at 9 deg and x1.06 with NCC 0.92, 0.16 px and 0.95 sheared).
#include <doctest/doctest.h>

#include <Eigen/LU>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "roft/flow/anchored_refinement.hpp"
#include "roft/flow/photometric_refinement.hpp"

using namespace roft::flow;

namespace {

double corners(double x, double y) {
  return 128 + 40 * std::sin(0.7 * x + 0.3 * y) + 40 * std::cos(0.35 * x - 0.75 * y) +
         25 * std::sin(0.55 * x) * std::cos(0.6 * y);
}

/// The image in which the scene point u appears at M u + t (8-bit, rounded): I(y) = f(M^-1 (y - t)),
/// with white noise of std sigma (DN) drawn from *rng added before the rounding when rng is given.
cv::Mat render_warped(const Eigen::Matrix2d& M, const Eigen::Vector2d& t, double sigma = 0, std::mt19937* rng = nullptr,
                      int w = 200, int h = 160) {
  const Eigen::Matrix2d Mi = M.inverse();
  std::normal_distribution<double> noise(0.0, sigma > 0 ? sigma : 1.0);  // drawn only with rng
  cv::Mat m(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Eigen::Vector2d u = Mi * (Eigen::Vector2d(x, y) - t);
      m.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(corners(u.x(), u.y()) + (rng ? noise(*rng) : 0.0));
    }
  return m;
}

Eigen::Matrix2d similarity(double deg, double scale) {
  const double a = deg * M_PI / 180;
  return scale * (Eigen::Matrix2d() << std::cos(a), -std::sin(a), std::sin(a), std::cos(a)).finished();
}

/// The template (half window 5) around p of the unwarped scene.
Eigen::VectorXd scene_template(const Eigen::Vector2d& p) {
  RefineParams rp;
  Eigen::VectorXd T;
  REQUIRE(sample_template(RefineImage(render_warped(Eigen::Matrix2d::Identity(), {0, 0})), p, rp, T) ==
          RefineOutcome::refined);
  return T;
}

/// A Flow policy test double: each query's true displacement to the next frame plus a fixed error
/// (the base estimate a refinement corrects), the truth given by the test per frame.
struct TruthFlow {
  Eigen::Matrix2d M_prev = Eigen::Matrix2d::Identity(), M_next = Eigen::Matrix2d::Identity();
  Eigen::Vector2d t_prev = Eigen::Vector2d::Zero(), t_next = Eigen::Vector2d::Zero();
  Eigen::Vector2f error{0.4f, -0.3f};
  void reset(const cv::Mat&) {}
  void track(const cv::Mat&, std::span<const Eigen::Vector2f> q, std::span<Eigen::Vector2f> out, std::span<std::uint8_t> ok) {
    for (std::size_t i = 0; i < q.size(); ++i) {
      const Eigen::Vector2d u = M_prev.inverse() * (q[i].cast<double>() - t_prev);
      out[i] = (M_next * u + t_next - q[i].cast<double>()).cast<float>() + error;
      ok[i] = 1;
    }
  }
};

/// What a run of AnchoredFlow over a moving scene ends with: the worst position error of its points
/// against the truth after the last frame, and its anchor statistics summed over the frames.
struct SceneRun {
  double worst_px = 0;
  AnchorStats total;
};

/// AnchoredFlow (settings ap) with TruthFlow as its base over frames 0..frames of the scene seen
/// through M_at(k), t_at(k) (render_warped, noise sigma DN from a generator seeded `seed`), tracking
/// `start` as FeatureTracker does (next query = query + flow); every point must stay tracked.
template <class MAt, class TAt>
SceneRun track_scene(const AnchorParams& ap, MAt M_at, TAt t_at, int frames, const std::vector<Eigen::Vector2f>& start,
                     double sigma = 0, unsigned seed = 0, const RefineParams& rp = {}) {
  AnchoredFlow<TruthFlow> flow(TruthFlow{}, rp, ap);
  std::mt19937 rng(seed);
  std::mt19937* noise = sigma > 0 ? &rng : nullptr;
  flow.reset(render_warped(M_at(0), t_at(0), sigma, noise));
  std::vector<Eigen::Vector2f> q = start, out(q.size());
  std::vector<std::uint8_t> ok(q.size());
  SceneRun run;
  for (int k = 1; k <= frames; ++k) {
    flow.base().M_prev = M_at(k - 1), flow.base().t_prev = t_at(k - 1);
    flow.base().M_next = M_at(k), flow.base().t_next = t_at(k);
    flow.track(render_warped(M_at(k), t_at(k), sigma, noise), q, out, ok);
    for (std::size_t i = 0; i < q.size(); ++i) {
      REQUIRE(ok[i]);
      q[i] = q[i] + out[i];
    }
    run.total.anchored += flow.anchor_stats().anchored;
    run.total.reanchored += flow.anchor_stats().reanchored;
    run.total.warped += flow.anchor_stats().warped;
  }
  for (std::size_t i = 0; i < q.size(); ++i) {
    const Eigen::Vector2d truth = M_at(frames) * start[i].cast<double>() + t_at(frames);
    run.worst_px = std::max(run.worst_px, (q[i].cast<double>() - truth).norm());
  }
  return run;
}

}  // namespace

TEST_SUITE("frontend") {
  TEST_CASE("align_template_warped recovers a turned, scaled (and sheared) patch's position and warp; translation is pulled off") {
    const Eigen::Vector2d p(100, 80), c(100, 80);
    const Eigen::VectorXd T = scene_template(p);
    RefineParams rp;
    rp.max_correction_px = 3;
    struct Case {
      std::string name;
      Eigen::Matrix2d M;
      PatchWarp warp;
    };
    Eigen::Matrix2d shear = similarity(9, 1.06);
    shear(0, 1) += 0.08;
    const std::vector<Case> cases{{"similarity 9 deg x1.06", similarity(9, 1.06), PatchWarp::similarity},
                                  {"similarity 9 deg x1.06 (affine)", similarity(9, 1.06), PatchWarp::affine},
                                  {"sheared (affine)", shear, PatchWarp::affine}};
    for (const Case& k : cases) {
      CAPTURE(k.name);
      const Eigen::Vector2d t = c - k.M * c + Eigen::Vector2d(0.37, -0.21);  // turned about c, then shifted
      const RefineImage next(render_warped(k.M, t));
      const Eigen::Vector2d d_true = k.M * p + t - p;
      const Eigen::Vector2d d0 = d_true + Eigen::Vector2d(0.6, -0.5);
      Eigen::Matrix2d A = Eigen::Matrix2d::Identity();  // a new anchor: the warp starts at the identity
      const RefineResult r = align_template_warped(T, next, p, d0, A, k.warp, rp);
      REQUIRE(r.outcome == RefineOutcome::refined);
      MESSAGE(k.name << ": |d - truth| " << (r.d - d_true).norm() << " px, |A - M| " << (A - k.M).norm() << ", NCC "
                     << r.ncc);
      CHECK((r.d - d_true).norm() < 0.05);
      CHECK((A - k.M).norm() < 0.01);
      CHECK(r.ncc > 0.99);
      // The same patch aligned by translation alone: its NCC drops, and where it still aligns its
      // position is farther from the truth.
      Eigen::Matrix2d I2 = Eigen::Matrix2d::Identity();
      RefineParams loose = rp;
      loose.min_ncc = -1;
      const RefineResult rt = align_template_warped(T, next, p, d0, I2, PatchWarp::translation, loose);
      CHECK(I2 == Eigen::Matrix2d::Identity());  // translation leaves the warp untouched
      MESSAGE("  translation alone: " << static_cast<int>(rt.outcome) << ", |d - truth| " << (rt.d - d_true).norm()
                                     << " px, NCC " << rt.ncc);
      CHECK(rt.ncc < r.ncc - 0.02);
      if (rt.outcome == RefineOutcome::refined) CHECK((rt.d - d_true).norm() > 2 * (r.d - d_true).norm());
    }
  }

  TEST_CASE("align_template_warped: a similarity cannot take a shear; a warp beyond max_warp_scale is refused; bad input named") {
    const Eigen::Vector2d p(100, 80);
    const Eigen::VectorXd T = scene_template(p);
    RefineParams rp;
    rp.max_correction_px = 3;
    // Scaled by 1.6 about p: within a max_warp_scale of 2, refused with 1.4.
    const Eigen::Matrix2d M = similarity(0, 1.6);
    const Eigen::Vector2d t = p - M * p;
    const RefineImage next(render_warped(M, t));
    Eigen::Matrix2d A = similarity(0, 1.5);  // carried from earlier frames
    const Eigen::Matrix2d A_before = A;
    CHECK(align_template_warped(T, next, p, {0.3, 0.2}, A, PatchWarp::similarity, rp, 2.0).outcome == RefineOutcome::refined);
    CHECK((A - M).norm() < 0.01);
    A = A_before;
    const RefineResult refused = align_template_warped(T, next, p, {0.3, 0.2}, A, PatchWarp::similarity, rp, 1.4);
    CHECK(refused.outcome == RefineOutcome::diverged);
    CHECK(A == A_before);  // untouched unless refined
    CHECK(refused.d == Eigen::Vector2d(0.3, 0.2));
    // A strong shear: the similarity's best fit correlates worse than the affine's.
    Eigen::Matrix2d S = Eigen::Matrix2d::Identity();
    S(0, 1) = 0.3;
    const RefineImage sheared(render_warped(S, p - S * p));
    RefineParams loose = rp;
    loose.min_ncc = -1;
    Eigen::Matrix2d As = Eigen::Matrix2d::Identity(), Aa = Eigen::Matrix2d::Identity();
    const RefineResult rs = align_template_warped(T, sheared, p, {0, 0}, As, PatchWarp::similarity, loose);
    const RefineResult ra = align_template_warped(T, sheared, p, {0, 0}, Aa, PatchWarp::affine, loose);
    REQUIRE(ra.outcome == RefineOutcome::refined);
    CHECK(ra.ncc > 0.99);
    CHECK(ra.d.norm() < 0.05);
    CHECK(rs.ncc < ra.ncc - 0.05);
    // Wrong template size and a max_warp_scale below 1.
    Eigen::Matrix2d I2 = Eigen::Matrix2d::Identity();
    CHECK_THROWS_WITH(align_template_warped(Eigen::VectorXd::Zero(10), next, p, {0, 0}, I2, PatchWarp::affine, rp),
                      doctest::Contains("the template has 10 samples, expected 121"));
    CHECK_THROWS_WITH(align_template_warped(T, next, p, {0, 0}, I2, PatchWarp::affine, rp, 0.5),
                      doctest::Contains("max_warp_scale must be >= 1"));
    AnchorParams bad;
    bad.max_warp_scale = 0.9;
    CHECK_THROWS_WITH(AnchoredFlow<TruthFlow>(TruthFlow{}, {}, bad), doctest::Contains("max_warp_scale must be >= 1"));
  }

  TEST_CASE("AnchoredFlow over 20 frames of roll and zoom: warped anchors stay on the truth, translation's drift") {
    // The camera rolls 1.2 deg and zooms 1.5 % per frame about the image centre, with a small shift:
    // after 20 frames the anchor patches are turned 24 deg and scaled 1.35x. Measured (worst of these
    // points): translation 1.20 px (all 5 re-anchored as the NCC falls, and what was chained before
    // stays), similarity and affine 0.004 px, never re-anchored.
    const Eigen::Vector2d centre(100, 80);
    auto M_at = [](int k) { return similarity(1.2 * k, std::pow(1.015, k)); };
    auto t_at = [&](int k) { return Eigen::Vector2d(centre - M_at(k) * centre + Eigen::Vector2d(0.3 * k, -0.2 * k)); };
    const std::vector<Eigen::Vector2f> start{{85, 70}, {115, 72}, {92, 92}, {108, 88}, {100, 80}};
    auto run = [&](PatchWarp warp, AnchorStats& stats) {
      AnchorParams ap;
      ap.warp = warp;
      const SceneRun r = track_scene(ap, M_at, t_at, 20, start);
      stats = r.total;
      return r.worst_px;
    };
    AnchorStats st, ss, sa;
    const double e_t = run(PatchWarp::translation, st), e_s = run(PatchWarp::similarity, ss), e_a = run(PatchWarp::affine, sa);
    MESSAGE("worst error after 20 frames: translation " << e_t << " px (" << st.reanchored << " re-anchored), similarity "
                                                        << e_s << " (" << ss.reanchored << "), affine " << e_a << " ("
                                                        << sa.reanchored << ")");
    CHECK(e_s < 0.05);
    CHECK(e_a < 0.05);
    CHECK(e_t > 4 * std::max(e_s, e_a));
    CHECK(ss.anchored == 19 * static_cast<int>(start.size()));  // anchored in frame 1, never again
    CHECK(sa.anchored == 19 * static_cast<int>(start.size()));
    CHECK(st.reanchored > 0);  // the turned patch no longer correlates
  }

  TEST_CASE("AnchoredFlow into the border: with min_inside_fraction the part of the patch inside keeps the track anchored; whole patches lose it") {
    // The scene moves (-0.35, +0.3) px per frame for 20 frames, taking points from 8-9 px off the left
    // and bottom borders to 1.6-2 px (7-8 of their patches' 11 columns inside, 64-73 %). TruthFlow's
    // estimate is 0.5 px off in every step. With min_inside_fraction 0.5 the anchors keep
    // aligning the part of the patch inside (measured: 0.0006 px worst after 20 frames, the 3 points
    // anchored in all 19 frames after their first); with whole patches only (1, the default) the
    // refinement stops once the patch touches the border, and from there on every step's
    // 0.5 px adds up (4.5 px).
    auto M_at = [](int) { return Eigen::Matrix2d::Identity().eval(); };
    auto t_at = [](int k) { return Eigen::Vector2d(-0.35 * k, 0.3 * k); };
    const std::vector<Eigen::Vector2f> start{{9.0f, 60.3f}, {100.4f, 146.0f}, {8.6f, 146.0f}};
    RefineParams inside_half;
    inside_half.min_inside_fraction = 0.5;
    const SceneRun part = track_scene(AnchorParams{}, M_at, t_at, 20, start, 0, 0, inside_half);
    const SceneRun cut = track_scene(AnchorParams{}, M_at, t_at, 20, start);
    MESSAGE("worst error after 20 frames into the border: the part inside " << part.worst_px << " px ("
            << part.total.anchored << " anchor alignments), whole patches only " << cut.worst_px << " px ("
            << cut.total.anchored << ")");
    CHECK(part.worst_px < 0.05);
    CHECK(part.total.anchored == 19 * static_cast<int>(start.size()));
    CHECK(cut.worst_px > 1.0);
    CHECK(cut.total.anchored < part.total.anchored);
  }

  TEST_CASE("warp_min_f: on a noisy shift without deformation the warp is rarely updated; without the test it follows the noise") {
    // 30 frames of a (0.31, -0.17) px per frame shift with 4 DN of noise: nothing to warp. The F test
    // (99 %) should update the warp in about one alignment of a hundred, and the error stays
    // translation's; without it (warp_min_f 0) every alignment fits its 4 extra parameters to the
    // noise. Measured (worst of 5 points after 30 frames): translation 0.046 px, affine with the test
    // the same 0.046 (0 of 145 alignments warped), without it 0.060 (145 of 145).
    const std::vector<Eigen::Vector2f> start{{85, 70}, {115, 72}, {92, 92}, {108, 88}, {100, 80}};
    auto M_at = [](int) { return Eigen::Matrix2d::Identity().eval(); };
    auto t_at = [](int k) { return Eigen::Vector2d(0.31 * k, -0.17 * k); };
    auto run = [&](PatchWarp warp, double min_f, AnchorStats& stats) {
      AnchorParams ap;
      ap.warp = warp;
      ap.warp_min_f = min_f;
      const SceneRun r = track_scene(ap, M_at, t_at, 30, start, 4.0, 5);
      stats = r.total;
      return r.worst_px;
    };
    AnchorStats st, sf, s0;
    const double e_t = run(PatchWarp::translation, 4.0, st), e_f = run(PatchWarp::affine, 4.0, sf),
                 e_0 = run(PatchWarp::affine, 0.0, s0);
    MESSAGE("worst error after 30 frames: translation " << e_t << " px, affine with the F test " << e_f << " ("
                                                        << sf.warped << " of " << sf.anchored << " warped), without "
                                                        << e_0 << " (" << s0.warped << " of " << s0.anchored << ")");
    CHECK(st.warped == 0);
    CHECK(sf.warped <= sf.anchored / 20);
    CHECK(s0.warped == s0.anchored);
    CHECK(e_f < 1.5 * e_t + 0.02);
  }
}
