// RefinedFlow / refine_point against known sub-pixel shifts of an analytic texture.
//
// The texture is a sum of low-frequency sinusoids (periods 17-40 px), rendered exactly at the true
// shift and quantized to 8 bits, so the reference is the shift itself, not another tracker. Bound:
// 0.03 px — bilinear interpolation attenuates a sinusoid of period P between samples by up to
// (π/P)²/2 (1.7 % at 17 px), which pulls the optimum toward whole pixels by ~0.01-0.02 px, and 8-bit
// quantization (±0.5 DN) over an 11x11 patch adds ~0.01 px. (With a 12 px period the pull reaches
// 0.044 px: the refinement, like OpenCV's KLT, inherits bilinear interpolation's bias.)
#include <doctest/doctest.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <vector>

#include "fixed_flow.hpp"
#include "roft/flow/photometric_refinement.hpp"

using namespace roft::flow;

namespace {

double texture(double x, double y) {
  return 128 + 40 * std::sin(0.31 * x + 0.21 * y) + 30 * std::cos(0.17 * x - 0.26 * y) +
         20 * std::sin(0.27 * x + 0.1) * std::cos(0.23 * y);
}

/// 8-bit image of gain * texture(x - sx, y - sy) + offset.
cv::Mat render(double sx, double sy, double gain = 1, double offset = 0, int w = 160, int h = 120) {
  cv::Mat m(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(gain * texture(x - sx, y - sy) + offset);
  return m;
}

/// A corner-rich texture (waves of 7.6-8.3 px periods in several directions: an 11x11 patch is well
/// conditioned; `texture` above is nearly a ramp within a patch, where noise moves the aperture).
double corners(double x, double y) {
  return 128 + 40 * std::sin(0.7 * x + 0.3 * y) + 40 * std::cos(0.35 * x - 0.75 * y) +
         25 * std::sin(0.55 * x) * std::cos(0.6 * y);
}

/// 8-bit image of contrast * f(x - sx, y - sy) + white noise of std sigma (seeded by rng).
template <class F>
cv::Mat noisy_render(F f, double sx, double sy, double contrast, double sigma, cv::RNG& rng, int w = 160, int h = 120) {
  cv::Mat img(h, w, CV_32F), n(h, w, CV_32F);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.at<float>(y, x) = static_cast<float>(contrast * f(x - sx, y - sy));
  rng.fill(n, cv::RNG::NORMAL, 0.0, sigma);
  cv::Mat out;
  cv::Mat(img + n).convertTo(out, CV_8U);  // rounds and saturates
  return out;
}

using roft::test::FixedFlow;

}  // namespace

TEST_SUITE("frontend") {
  TEST_CASE("refine_point recovers a sub-pixel shift from an estimate 0.8 px off, with and without a brightness change") {
    const Eigen::Vector2d truth(2.37, -1.62);
    const RefineImage prev(render(0, 0));
    struct Case { double gain, offset; };
    for (const Case c : {Case{1.0, 0.0}, Case{1.6, -40.0}, Case{0.5, 20.0}}) {
      CAPTURE(c.gain);
      const RefineImage next(render(truth.x(), truth.y(), c.gain, c.offset));
      for (const Eigen::Vector2d& p : {Eigen::Vector2d(40.3, 50.8), Eigen::Vector2d(80, 60), Eigen::Vector2d(111.6, 70.2)}) {
        CAPTURE(p.transpose());
        const RefineResult r = refine_point(prev, next, p, truth + Eigen::Vector2d(0.6, -0.5));
        REQUIRE(r.outcome == RefineOutcome::refined);
        CHECK((r.d - truth).norm() < 0.03);
        CHECK(r.gain == doctest::Approx(c.gain).epsilon(0.05));
        CHECK(r.ncc > 0.99);
      }
    }
  }

  TEST_CASE("refine_point keeps the estimate where it cannot be trusted, and says why") {
    const RefineImage prev(render(0, 0)), next(render(1.3, 0.4));
    const Eigen::Vector2d truth(1.3, 0.4);
    SUBCASE("the optimum is farther than max_correction_px from the estimate") {
      RefineParams rp;
      rp.max_correction_px = 0.5;
      const Eigen::Vector2d d0 = truth + Eigen::Vector2d(1.0, 0.0);
      const RefineResult r = refine_point(prev, next, {70, 60}, d0, rp);
      CHECK(r.outcome != RefineOutcome::refined);
      CHECK(r.d == d0);
    }
    SUBCASE("a flat patch") {
      const RefineImage flat(cv::Mat(120, 160, CV_8UC1, cv::Scalar(90)));
      const RefineResult r = refine_point(flat, flat, {70, 60}, {0.5, 0.5});
      CHECK(r.outcome == RefineOutcome::flat);
      CHECK(r.d == Eigen::Vector2d(0.5, 0.5));
    }
    SUBCASE("the patch leaves the image (any of it by default; more than min_inside_fraction of it)") {
      CHECK(refine_point(prev, next, {3, 60}, truth).outcome == RefineOutcome::outside);
      CHECK(refine_point(prev, next, {150, 60}, {8, 0}).outcome == RefineOutcome::outside);
      RefineParams part;
      part.min_inside_fraction = 0.5;
      CHECK(refine_point(prev, next, {1, 1}, truth, part).outcome == RefineOutcome::outside);       // 49 of 121 inside
      CHECK(refine_point(prev, next, {150, 60}, {13, 0}, part).outcome == RefineOutcome::outside);  // 2 of 11 columns in next
    }
    SUBCASE("the next image shows something else") {
      cv::Mat other(120, 160, CV_8UC1);
      cv::randu(other, 0, 255);
      const RefineResult r = refine_point(prev, RefineImage(other), {70, 60}, truth);
      CHECK(r.outcome != RefineOutcome::refined);
      CHECK(r.d == truth);
    }
    SUBCASE("a wrong image type is an error naming what was expected") {
      CHECK_THROWS_WITH(RefineImage(cv::Mat(10, 10, CV_32F)), doctest::Contains("8-bit single-channel"));
    }
  }

  TEST_CASE("RefinedFlow refines its base's flow over a sequence and counts the outcomes") {
    FixedFlow base;
    base.d = {1.0f, 1.0f};  // the true step is (1.25, 0.8) per frame
    RefinedFlow<FixedFlow> flow(base);
    CHECK_THROWS_WITH(flow.track(render(0, 0), {}, {}, {}), doctest::Contains("before reset"));
    flow.reset(render(0, 0));
    std::vector<Eigen::Vector2f> q{{40, 40}, {90, 70}, {2, 60}}, out(3);
    std::vector<std::uint8_t> ok(3);
    for (int k = 1; k <= 3; ++k) {
      flow.track(render(1.25 * k, 0.8 * k), q, out, ok);
      CHECK((out[0] - Eigen::Vector2f(1.25f, 0.8f)).norm() < 0.03f);
      CHECK((out[1] - Eigen::Vector2f(1.25f, 0.8f)).norm() < 0.03f);
      CHECK(out[2] == Eigen::Vector2f(1.0f, 1.0f));  // the patch leaves the image: the base's estimate
      CHECK(flow.last_stats().refined == 2);
      CHECK(flow.last_stats().outside == 1);
      CHECK(flow.last_stats().mean_correction_px == doctest::Approx(std::hypot(0.25, 0.2)).epsilon(0.1));
      for (auto& p : q) p += Eigen::Vector2f(1.25f, 0.8f);
      q[2] = {2, 60};
    }
    // With min_inside_fraction 0.5 the same point is refined from the 8 of its patch's 11 columns inside;
    // one with under half of its patch inside keeps the base's estimate.
    RefineParams part;
    part.min_inside_fraction = 0.5;
    RefinedFlow<FixedFlow> flow_part(base, part);
    flow_part.reset(render(0, 0));
    std::vector<Eigen::Vector2f> qp{{2, 60}, {1, 1}}, outp(2);
    std::vector<std::uint8_t> okp(2);
    flow_part.track(render(1.25, 0.8), qp, outp, okp);
    CHECK((outp[0] - Eigen::Vector2f(1.25f, 0.8f)).norm() < 0.03f);
    CHECK(outp[1] == Eigen::Vector2f(1.0f, 1.0f));
    CHECK(flow_part.last_stats().refined == 1);
    CHECK(flow_part.last_stats().outside == 1);
  }
}

TEST_SUITE("frontend") {
  // With RefineParams::min_inside_fraction 0.5, near the border the samples of the patch inside both
  // images are used: the shift is recovered as in the middle (same 0.03 px bound: 61-88 of the 121
  // samples, so the 8-bit rounding's share grows by at most sqrt(121 / 61) = 1.4); with the default 1
  // the same points are `outside`; away from the border the result is the same, bit for bit, whatever
  // the fraction.
  TEST_CASE("refine_point near the border with min_inside_fraction uses the part of the patch inside the images") {
    const Eigen::Vector2d truth(1.3, 0.4);
    const RefineImage prev(render(0, 0)), next(render(truth.x(), truth.y()));
    CHECK(RefineParams{}.min_inside_fraction == 1.0);
    const RefineParams whole;
    RefineParams part;
    part.min_inside_fraction = 0.5;
    struct Case { Eigen::Vector2d p; int inside_min, inside_max; };
    for (const Case& c : {Case{{2.2, 60}, 88, 88}, Case{{80, 1.5}, 66, 88}, Case{{155.5, 40.3}, 77, 88},
                          Case{{3.4, 116.8}, 61, 80}}) {
      CAPTURE(c.p.transpose());
      const Eigen::Vector2d d0 = truth + Eigen::Vector2d(0.5, -0.4);
      const RefineResult r = refine_point(prev, next, c.p, d0, part);
      REQUIRE(r.outcome == RefineOutcome::refined);
      CHECK((r.d - truth).norm() < 0.03);
      CHECK(r.ncc > 0.99);
      CHECK(r.samples >= c.inside_min);
      CHECK(r.samples <= c.inside_max);
      const RefineResult rw = refine_point(prev, next, c.p, d0, whole);
      CHECK(rw.outcome == RefineOutcome::outside);
      CHECK(rw.d == d0);
    }
    const RefineResult mid = refine_point(prev, next, {80, 60}, truth + Eigen::Vector2d(0.5, -0.4), part);
    const RefineResult mid_whole = refine_point(prev, next, {80, 60}, truth + Eigen::Vector2d(0.5, -0.4), whole);
    CHECK(mid.samples == 121);
    CHECK(mid.d == mid_whole.d);
    CHECK(mid.ncc == mid_whole.ncc);
    CHECK(mid.residual_ss == mid_whole.residual_ss);
    SUBCASE("a template cut by the border (NaN outside) is used where both images have the samples") {
      Eigen::VectorXd T, T_whole;
      REQUIRE(sample_template(prev, {2.2, 60}, part, T) == RefineOutcome::refined);
      CHECK(T.size() == 121);
      CHECK(T.array().isNaN().count() == 33);  // 3 of 11 columns outside: NaN
      CHECK(sample_template(prev, {2.2, 60}, whole, T_whole) == RefineOutcome::outside);
      const RefineResult r = align_template(T, next, {2.2, 60}, truth + Eigen::Vector2d(0.3, 0.3), part);
      CHECK(r.outcome == RefineOutcome::refined);
      CHECK(r.samples == 88);
      CHECK((r.d - truth).norm() < 0.03);
    }
    SUBCASE("the fraction must be in (0, 1]") {
      for (const double f : {0.0, -0.5, 1.5}) {
        RefineParams bad;
        bad.min_inside_fraction = f;
        CHECK_THROWS_WITH(RefinedFlow<FixedFlow>(FixedFlow{}, bad), doctest::Contains("min_inside_fraction must be in (0, 1]"));
      }
    }
  }

  TEST_CASE("RefinedFlow with drop_untrusted reports points whose refinement fails as lost, keeps flat ones") {
    FixedFlow base;
    base.d = {2.25f, 0.8f};  // 1 px off the true (1.25, 0.8)
    RefineParams rp;
    rp.max_correction_px = 0.5;  // the refinement finds the truth, 1 px away: too far
    rp.drop_untrusted = true;
    RefinedFlow<FixedFlow> flow(base, rp);
    cv::Mat a = render(0, 0), b = render(1.25, 0.8);
    a(cv::Rect(100, 0, 60, 120)).setTo(cv::Scalar(77));  // a flat region on the right
    b(cv::Rect(100, 0, 60, 120)).setTo(cv::Scalar(77));
    flow.reset(a);
    std::vector<Eigen::Vector2f> q{{40, 40}, {130, 60}}, out(2);
    std::vector<std::uint8_t> ok(2);
    flow.track(b, q, out, ok);
    CHECK(ok[0] == 0);  // moved too far: lost
    CHECK(flow.last_stats().moved_too_far + flow.last_stats().diverged == 1);
    CHECK(ok[1] == 1);  // flat: the base's estimate, kept
    CHECK(flow.last_stats().flat == 1);
    CHECK(out[1] == Eigen::Vector2f(2.25f, 0.8f));
  }
}

TEST_SUITE("frontend") {
  // Pre-smoothing (RefineParams::smooth_sigma_px): a Gaussian blur commutes with a shift, so on clean
  // images the refined shift keeps the 0.03 px bound; on a dim, noisy pair (a quarter of the contrast,
  // σ = 6 DN of white noise: the `dark` variant's noise at its ~31 DN of signal) it lowers the error
  // (averaged over 60 points, fixed seed; the blur cuts the noise's variance about 12x at σ = 1 while
  // a texture of ~8 px periods keeps 70-75 % of its amplitude).
  TEST_CASE("smooth_sigma_px keeps clean shifts exact and makes noisy ones more precise") {
    const Eigen::Vector2d truth(2.37, -1.62);
    RefineParams smooth;
    smooth.smooth_sigma_px = 1.0;
    SUBCASE("clean") {
      const RefineImage prev(render(0, 0), 1.0), next(render(truth.x(), truth.y(), 1.6, -40.0), 1.0);
      for (const Eigen::Vector2d& p : {Eigen::Vector2d(40.3, 50.8), Eigen::Vector2d(80, 60), Eigen::Vector2d(111.6, 70.2)}) {
        CAPTURE(p.transpose());
        const RefineResult r = refine_point(prev, next, p, truth + Eigen::Vector2d(0.6, -0.5), smooth);
        REQUIRE(r.outcome == RefineOutcome::refined);
        CHECK((r.d - truth).norm() < 0.03);
      }
    }
    SUBCASE("dim and noisy") {
      cv::RNG rng(7);
      const cv::Mat a = noisy_render(corners, 0, 0, 0.25, 6.0, rng), b = noisy_render(corners, truth.x(), truth.y(), 0.25, 6.0, rng);
      const RefineImage raw_a(a), raw_b(b), sm_a(a, 1.0), sm_b(b, 1.0);
      RefineParams loose;  // every converged alignment counts: the comparison is of precision, not of gates
      loose.min_ncc = -1;
      loose.min_eigenvalue = 0;
      loose.max_correction_px = 3;
      RefineParams loose_smooth = loose;
      loose_smooth.smooth_sigma_px = 1.0;
      double err_raw = 0, err_smooth = 0;
      int n_raw = 0, n_smooth = 0, pass_raw = 0, pass_smooth = 0;
      for (int j = 0; j < 6; ++j)
        for (int i = 0; i < 10; ++i) {
          const Eigen::Vector2d p(20 + 12 * i, 20 + 14 * j), d0 = truth + Eigen::Vector2d(0.5, 0.4);
          const RefineResult r0 = refine_point(raw_a, raw_b, p, d0, loose), r1 = refine_point(sm_a, sm_b, p, d0, loose_smooth);
          if (r0.outcome == RefineOutcome::refined) err_raw += (r0.d - truth).norm(), ++n_raw;
          if (r1.outcome == RefineOutcome::refined) err_smooth += (r1.d - truth).norm(), ++n_smooth;
          pass_raw += r0.ncc >= RefineParams{}.min_ncc;
          pass_smooth += r1.ncc >= RefineParams{}.min_ncc;
        }
      MESSAGE("converged: raw " << n_raw << " of 60, mean error " << err_raw / std::max(n_raw, 1) << " px, "
                                << pass_raw << " pass the NCC gate; smoothed " << n_smooth << ", "
                                << err_smooth / std::max(n_smooth, 1) << " px, " << pass_smooth);
      // Measured: 60 and 60 converge, 0.205 -> 0.165 px; the bound leaves half the gain as margin.
      REQUIRE(n_raw > 0);
      CHECK(n_smooth >= n_raw);
      CHECK(err_smooth / n_smooth < 0.9 * err_raw / n_raw);
      CHECK(pass_smooth > pass_raw);  // the noise lowers the raw patches' correlation: the gate drops them
    }
    SUBCASE("RefinedFlow prepares its images with the sigma: its result is refine_point's on smoothed images") {
      FixedFlow base;
      base.d = {1.0f, 1.0f};  // the true step is (1.25, 0.8)
      RefinedFlow<FixedFlow> plain(base), smoothed(base, smooth);
      plain.reset(render(0, 0));
      smoothed.reset(render(0, 0));
      const std::vector<Eigen::Vector2f> q{{40, 40}, {90, 70}};
      std::vector<Eigen::Vector2f> out_plain(2), out_smooth(2);
      std::vector<std::uint8_t> ok(2);
      const cv::Mat next = render(1.25, 0.8, 1.3, -10.0);
      plain.track(next, q, out_plain, ok);
      smoothed.track(next, q, out_smooth, ok);
      const RefineImage a(render(0, 0), 1.0), b(next, 1.0);
      for (std::size_t i = 0; i < q.size(); ++i) {
        const RefineResult r = refine_point(a, b, q[i].cast<double>(), {1.0, 1.0}, smoothed.frame_params());
        REQUIRE(r.outcome == RefineOutcome::refined);
        CHECK(out_smooth[i] == r.d.cast<float>());
        CHECK(out_smooth[i] != out_plain[i]);  // the sigma reached the images
        CHECK((out_smooth[i] - Eigen::Vector2f(1.25f, 0.8f)).norm() < 0.03f);
      }
    }
    SUBCASE("a negative, huge or non-finite sigma is an error naming the parameter") {
      CHECK_THROWS_WITH(RefineImage(render(0, 0), -1.0), doctest::Contains("smooth_sigma_px"));
      CHECK_THROWS_WITH(RefineImage(render(0, 0), 1e12), doctest::Contains("smooth_sigma_px must be in [0, 50] px, got 1e+12"));
      CHECK_THROWS_WITH(RefineImage(render(0, 0), std::nan("")), doctest::Contains("smooth_sigma_px"));
      RefineParams bad;
      bad.smooth_sigma_px = -0.5;
      CHECK_THROWS_WITH(RefinedFlow<FixedFlow>(FixedFlow{}, bad), doctest::Contains("smooth_sigma_px"));
    }
  }
}

TEST_SUITE("frontend") {
  // Noise-relative gates (RefineParams::noise_dn, estimate_noise): on a dim, noisy pair the absolute
  // NCC gate (0.8) rejects alignments that are as precise as the ones it keeps (the noise, not a
  // mismatch, lowers their correlation), and the 0.01 px convergence test is below what 6 DN of noise
  // lets the iterations settle to. With the noise known, the gates measure the noise-free patches.

  // Bound: the estimator's median is of an integer histogram (steps of 1 / (0.6745 * 6) = 0.25 DN), and
  // 8-bit rounding adds 0.29 DN of uniform noise; the smooth texture's response to the mask is < 0.2 DN.
  TEST_CASE("estimate_noise_dn finds the white noise added to a textured image") {
    cv::RNG rng(11);
    for (const double sigma : {0.0, 2.0, 6.0, 12.0}) {
      CAPTURE(sigma);
      const cv::Mat img = noisy_render(texture, 0, 0, 1.0, sigma, rng, 752, 480);
      const double est = estimate_noise_dn(img);
      CHECK(std::abs(est - std::sqrt(sigma * sigma + 0.29 * 0.29)) < 0.05 * sigma + 0.3);
    }
    CHECK_THROWS_WITH(estimate_noise_dn(cv::Mat()), doctest::Contains("estimate_noise_dn"));
    CHECK_THROWS_WITH(estimate_noise_dn(cv::Mat(10, 10, CV_32F, cv::Scalar(0))), doctest::Contains("8-bit"));
    CHECK(estimate_noise_dn(cv::Mat(2, 2, CV_8U, cv::Scalar(0))) == 0.0);  // too small for the mask
  }

  TEST_CASE("noise-relative gates accept the noisy alignments the absolute gates drop, and still reject mismatches") {
    const Eigen::Vector2d truth(2.37, -1.62);
    cv::RNG rng(7);
    const cv::Mat a = noisy_render(corners, 0, 0, 0.25, 6.0, rng), b = noisy_render(corners, truth.x(), truth.y(), 0.25, 6.0, rng);
    const RefineImage A(a), B(b);
    RefineParams absolute, relative;
    relative.noise_dn = std::sqrt(0.5 * (std::pow(estimate_noise_dn(a), 2) + std::pow(estimate_noise_dn(b), 2)));
    CHECK(relative.noise_dn == doctest::Approx(6.0).epsilon(0.15));
    int pass_abs = 0, pass_rel = 0;
    double err_abs = 0, err_rel = 0;
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 10; ++i) {
        const Eigen::Vector2d p(20 + 12 * i, 20 + 14 * j), d0 = truth + Eigen::Vector2d(0.5, 0.4);
        const RefineResult r0 = refine_point(A, B, p, d0, absolute), r1 = refine_point(A, B, p, d0, relative);
        if (r0.outcome == RefineOutcome::refined) err_abs += (r0.d - truth).norm(), ++pass_abs;
        if (r1.outcome == RefineOutcome::refined) err_rel += (r1.d - truth).norm(), ++pass_rel;
      }
    MESSAGE("accepted: absolute gates " << pass_abs << " of 60 (mean error " << err_abs / std::max(pass_abs, 1)
                                        << " px), noise-relative " << pass_rel << " (" << err_rel / std::max(pass_rel, 1) << " px)");
    // Measured: see the MESSAGE; the relative gates must keep nearly all, as precisely (the estimate
    // started 0.64 px off: an accepted point must have moved most of the way to the truth).
    CHECK(pass_rel >= 55);
    CHECK(pass_rel > pass_abs + 10);
    CHECK(err_rel / pass_rel < 0.3);
    SUBCASE("a pair of unrelated noisy images is still rejected everywhere") {
      auto other = [](double x, double y) { return 128 + 60 * std::sin(0.45 * x - 0.8 * y) * std::cos(0.9 * x + 0.2 * y); };
      const RefineImage C(noisy_render(other, 0, 0, 0.25, 6.0, rng));
      int accepted = 0;
      for (int j = 0; j < 6; ++j)
        for (int i = 0; i < 10; ++i)
          accepted += refine_point(A, C, Eigen::Vector2d(20 + 12 * i, 20 + 14 * j), truth, relative).outcome == RefineOutcome::refined;
      CHECK(accepted <= 3);
    }
    SUBCASE("on clean images the relative gates keep the shift exact") {
      const RefineImage prev(render(0, 0)), next(render(truth.x(), truth.y(), 1.6, -40.0));
      RefineParams clean;
      clean.noise_dn = estimate_noise_dn(render(0, 0));
      for (const Eigen::Vector2d& p : {Eigen::Vector2d(40.3, 50.8), Eigen::Vector2d(80, 60), Eigen::Vector2d(111.6, 70.2)}) {
        const RefineResult r = refine_point(prev, next, p, truth + Eigen::Vector2d(0.6, -0.5), clean);
        REQUIRE(r.outcome == RefineOutcome::refined);
        CHECK((r.d - truth).norm() < 0.03);
      }
    }
    SUBCASE("RefinedFlow with estimate_noise (the default) uses the two frames' RMS noise") {
      CHECK(RefineParams{}.estimate_noise);
      RefineParams est;
      est.estimate_noise = true;
      est.noise_dn = 100;  // replaced
      FixedFlow base;
      base.d = truth.cast<float>() + Eigen::Vector2f(0.5f, 0.4f);
      RefineParams absolute_gates;
      absolute_gates.estimate_noise = false;
      RefinedFlow<FixedFlow> flow(base, est), plain(base, absolute_gates);
      flow.reset(a);
      plain.reset(a);
      const std::vector<Eigen::Vector2f> q{{40, 48}, {80, 62}, {116, 90}};
      std::vector<Eigen::Vector2f> out(3), out_plain(3);
      std::vector<std::uint8_t> ok(3);
      flow.track(b, q, out, ok);
      plain.track(b, q, out_plain, ok);
      CHECK(flow.frame_params().noise_dn == doctest::Approx(relative.noise_dn));
      CHECK(flow.frame_params().half_window == 5);  // the default does not grow the patch (the next test does)
      // With pre-smoothing the estimate (on the 8-bit frames) is scaled by what the blur leaves of white
      // noise: sigma 1 px keeps sum g_i^2 = 0.28 of its std (checked on blurred noise itself).
      RefineParams smoothed = est;
      smoothed.smooth_sigma_px = 1.0;
      RefinedFlow<FixedFlow> sflow(base, smoothed);
      CHECK(sflow.frame_params().smooth_sigma_px == 1.0);  // the configured parameters before the first frame
      std::vector<Eigen::Vector2f> out_smoothed(3);
      std::vector<std::uint8_t> ok_smoothed(3);
      sflow.reset(a);
      sflow.track(b, q, out_smoothed, ok_smoothed);
      const double gain = RefinedFlow<FixedFlow>::smoothed_noise_gain(1.0);
      CHECK(gain == doctest::Approx(0.282).epsilon(0.01));
      CHECK(sflow.frame_params().noise_dn == doctest::Approx(gain * relative.noise_dn));
      cv::Mat white(240, 320, CV_32F), blurred;
      cv::RNG(3).fill(white, cv::RNG::NORMAL, 0.0, 10.0);
      cv::GaussianBlur(white, blurred, cv::Size(7, 7), 1.0, 1.0, cv::BORDER_REPLICATE);
      cv::Scalar mean, sd;
      cv::meanStdDev(blurred, mean, sd);
      CHECK(sd[0] / 10.0 == doctest::Approx(gain).epsilon(0.05));
      CHECK(flow.image().noise_dn == doctest::Approx(estimate_noise_dn(b)));
      CHECK(flow.last_stats().refined >= plain.last_stats().refined);
      for (std::size_t i = 0; i < q.size(); ++i) {
        const RefineResult r = refine_point(A, B, q[i].cast<double>(), base.d.cast<double>(), flow.frame_params());
        CHECK(out[i] == (r.outcome == RefineOutcome::refined ? r.d.cast<float>() : base.d));
      }
    }
  }

  // The patch grown with the noise (RefineParams::window_noise_ref_dn = 2.75 DN; off by default):
  // a translation's noise-limited std falls like sigma / sqrt(pixels), so the rule keeps the side of the
  // patch proportional to the noise. On the dim 6 DN pair above, 21x21 patches (what the rule gives
  // there) against 11x11: measured (this seed) see the MESSAGE; bound: the grown patches' mean error at
  // most 0.75 of the fixed ones', none of the fixed ones' accepted points lost.
  TEST_CASE("noise_half_window grows the patch with the noise, and the grown patch is more precise in the dark") {
    CHECK(RefineParams{}.window_noise_ref_dn == 0);  // off by default (docs/frontend.md section 15)
    CHECK(RefineParams{}.max_half_window == 10);
    RefineParams p;
    p.window_noise_ref_dn = 2.75;  // what section 15 measured
    auto h_at = [&](double noise) { RefineParams q = p; q.noise_dn = noise; return noise_half_window(q); };
    CHECK(h_at(0) == 5);     // no noise estimate: half_window
    CHECK(h_at(1.6) == 5);   // never below half_window (the recorded MH_01)
    CHECK(h_at(2.97) == 5);  // the renders' normal noise: 5 * 2.97 / 2.75 = 5.4
    CHECK(h_at(4.0) == 7);   // 7.27
    CHECK(h_at(4.94) == 9);  // 8.98: the dark renders, the recorded MH_01's low-light variant
    CHECK(h_at(6.0) == 10);  // 10.9, clamped at max_half_window
    CHECK(h_at(50) == 10);
    RefineParams fixed = p;
    fixed.window_noise_ref_dn = 0;
    fixed.noise_dn = 6;
    CHECK(noise_half_window(fixed) == 5);
    RefineParams wide = p;  // a half_window above max_half_window is kept
    wide.half_window = 12;
    wide.noise_dn = 1;
    CHECK(noise_half_window(wide) == 12);
    CHECK_THROWS_WITH(RefinedFlow<FixedFlow>(FixedFlow{}, [] { RefineParams b; b.window_noise_ref_dn = -1; return b; }()),
                      doctest::Contains("window_noise_ref_dn must be >= 0"));
    CHECK_THROWS_WITH(RefinedFlow<FixedFlow>(FixedFlow{}, [] { RefineParams b; b.max_half_window = 0; return b; }()),
                      doctest::Contains("max_half_window in [1, 50]"));

    const Eigen::Vector2d truth(2.37, -1.62);
    cv::RNG rng(7);
    const cv::Mat a = noisy_render(corners, 0, 0, 0.25, 6.0, rng), b = noisy_render(corners, truth.x(), truth.y(), 0.25, 6.0, rng);
    const RefineImage A(a), B(b);
    RefineParams small;
    small.window_noise_ref_dn = 2.75;  // (refine_point takes half_window as given)
    small.noise_dn = std::sqrt(0.5 * (std::pow(estimate_noise_dn(a), 2) + std::pow(estimate_noise_dn(b), 2)));
    RefineParams grown = small;
    grown.half_window = noise_half_window(small);
    CHECK(grown.half_window == 10);
    int pass_small = 0, pass_grown = 0;
    double err_small = 0, err_grown = 0;
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 10; ++i) {
        const Eigen::Vector2d q(20 + 12 * i, 20 + 14 * j), d0 = truth + Eigen::Vector2d(0.5, 0.4);
        const RefineResult r0 = refine_point(A, B, q, d0, small), r1 = refine_point(A, B, q, d0, grown);
        if (r0.outcome == RefineOutcome::refined) err_small += (r0.d - truth).norm(), ++pass_small;
        if (r1.outcome == RefineOutcome::refined) err_grown += (r1.d - truth).norm(), ++pass_grown;
      }
    err_small /= std::max(pass_small, 1);
    err_grown /= std::max(pass_grown, 1);
    MESSAGE("6 DN, quarter contrast: 11x11 accepts " << pass_small << " of 60 (mean error " << err_small << " px), 21x21 "
                                                     << pass_grown << " (" << err_grown << " px)");
    CHECK(pass_grown >= pass_small);
    CHECK(err_grown < 0.75 * err_small);
    SUBCASE("RefinedFlow uses the grown patch, and the frame's half_window says so") {
      FixedFlow base;
      base.d = (truth + Eigen::Vector2d(0.5, 0.4)).cast<float>();
      RefinedFlow<FixedFlow> flow(base, p);
      flow.reset(a);
      const std::vector<Eigen::Vector2f> q{{40, 48}, {80, 62}, {116, 90}};
      std::vector<Eigen::Vector2f> out(3);
      std::vector<std::uint8_t> ok(3);
      flow.track(b, q, out, ok);
      CHECK(flow.frame_params().half_window == 10);
      for (std::size_t i = 0; i < q.size(); ++i) {
        const RefineResult r = refine_point(A, B, q[i].cast<double>(), base.d.cast<double>(), grown);
        CHECK(out[i] == (r.outcome == RefineOutcome::refined ? r.d.cast<float>() : base.d));
      }
    }
  }
}
