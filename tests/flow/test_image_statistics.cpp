// flow/image_statistics.hpp: image_contrast_dn against images of known contrast and noise
// (estimate_noise_dn's own test is in test_photometric_refinement.cpp, beside the gates that use it).
#include "roft/flow/image_statistics.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>

#include "../test_support.hpp"

using namespace roft;

namespace {
/// Two halves at lo and hi DN (std (hi - lo) / 2) under Gaussian noise of std sigma, rounded to 8 bits.
cv::Mat halves(double lo, double hi, double sigma, unsigned seed = 11) {
  cv::Mat f(480, 752, CV_32F, cv::Scalar(lo));
  f.colRange(376, 752).setTo(hi);
  cv::Mat n(f.size(), CV_32F);
  cv::RNG rng(seed);
  rng.fill(n, cv::RNG::NORMAL, 0.0, sigma);
  cv::Mat img;
  cv::Mat(f + n).convertTo(img, CV_8U);
  return img;
}
}  // namespace

TEST_SUITE("flow") {
  TEST_CASE("image_contrast_dn: the standard deviation above the noise") {
    // 50 DN of contrast under 3 DN of noise: the noise's share removed, within 0.5 DN (rounding to 8 bits
    // adds 1/12 DN^2; the noise estimate's 0.25 DN steps move the result by < 0.02 DN at this contrast).
    const cv::Mat a = halves(50, 150, 3.0);
    const double s = flow::estimate_noise_dn(a);
    CHECK(s == doctest::Approx(3.0).epsilon(0.1));
    CHECK(flow::image_contrast_dn(a, s) == doctest::Approx(50.0).epsilon(0.01));
    CHECK(flow::image_contrast_dn(a, 0.0) > flow::image_contrast_dn(a, s));
    // Noise alone (the lights off): about zero, below the noise.
    const cv::Mat n = halves(100, 100, 2.0);
    const double sn = flow::estimate_noise_dn(n);
    CHECK(sn == doctest::Approx(2.0).epsilon(0.15));
    CHECK(flow::image_contrast_dn(n, sn) < 0.5 * sn);
    // A noise estimate above the image's spread: zero, not NaN.
    CHECK(flow::image_contrast_dn(n, 10.0) == 0.0);
    CHECK(flow::image_contrast_dn(cv::Mat(20, 20, CV_8UC1, cv::Scalar(7)), 0.0) == 0.0);
  }

  TEST_CASE("image_contrast_dn: bad input") {
    CHECK_THROWS_WITH_AS(flow::image_contrast_dn(cv::Mat(), 1.0), test::contains("image_contrast_dn: expected a non-empty 8-bit"), Error);
    CHECK_THROWS_WITH_AS(flow::image_contrast_dn(cv::Mat(10, 10, CV_32F, cv::Scalar(0)), 1.0), test::contains("8-bit single-channel"), Error);
    for (const double bad : {-1.0, std::nan(""), std::numeric_limits<double>::infinity()})
      CHECK_THROWS_WITH_AS(flow::image_contrast_dn(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)), bad),
                           test::contains("noise_dn must be finite and >= 0"), Error);
  }
}
