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
    SUBCASE("the patch leaves the image") {
      CHECK(refine_point(prev, next, {3, 60}, truth).outcome == RefineOutcome::outside);
      CHECK(refine_point(prev, next, {150, 60}, {8, 0}).outcome == RefineOutcome::outside);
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
  }
}

TEST_SUITE("frontend") {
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
