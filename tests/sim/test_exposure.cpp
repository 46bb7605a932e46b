// sim::ExposureSchedule and sim::relight (the real-image variants of roft_relight): the gain over
// time against its closed form, the pixel arithmetic exactly without noise, and the noise's mean and
// standard deviation on a flat image against the model's (shot + read noise).
#include <doctest/doctest.h>

#include <opencv2/core.hpp>

#include <cmath>

#include "roft/sim/exposure.hpp"

using namespace roft::sim;

TEST_SUITE("sim") {
  TEST_CASE("ExposureSchedule: held levels cycle every period; auto exposure recovers as L^exp(-t/tau)") {
    ExposureSchedule s;
    s.levels = {1.0, 0.45, 1.0, 2.2};
    CHECK(s.gain(0.0) == 1.0);
    CHECK(s.gain(1.5) == 0.45);
    CHECK(s.gain(3.999) == 2.2);
    CHECK(s.gain(4.0) == 1.0);  // cycled
    CHECK(s.gain(5.2) == 0.45);
    s.levels = {0.4, 2.5};
    s.recover_tau_s = 0.3;
    CHECK(s.gain(0.0) == doctest::Approx(0.4));
    CHECK(s.gain(0.3) == doctest::Approx(std::pow(0.4, std::exp(-1.0))));
    CHECK(s.gain(1.0) == doctest::Approx(2.5));
    CHECK(s.gain(1.99) == doctest::Approx(1.0).epsilon(0.02));  // 3.3 tau after the jump: within 2 % of 1
    ExposureSchedule bad;
    bad.levels = {1.0, 0.0};
    CHECK_THROWS_WITH(bad.check(), doctest::Contains("every level must be finite and > 0"));
    bad.levels.clear();
    CHECK_THROWS_WITH(bad.check(), doctest::Contains("levels must not be empty"));
    bad = {};
    bad.period_s = 0;
    CHECK_THROWS_WITH(bad.check(), doctest::Contains("period_s must be > 0"));
  }

  TEST_CASE("relight: without noise each pixel is round(I * exposure * gain), saturated at 255") {
    cv::Mat img(4, 64, CV_8UC1);
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x) img.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(4 * x + y);
    SensorNoise sensor;
    sensor.exposure = 0.5;
    const cv::Mat out = relight(img, 2.2, sensor, 1);
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x) {
        const long want = std::min(255L, std::lround(img.at<std::uint8_t>(y, x) * 1.1));
        REQUIRE(out.at<std::uint8_t>(y, x) == want);
      }
    CHECK_THROWS_WITH(relight(cv::Mat(), 1.0, sensor, 1), doctest::Contains("non-empty 8-bit single-channel"));
    CHECK_THROWS_WITH(relight(cv::Mat(4, 4, CV_32F), 1.0, sensor, 1), doctest::Contains("got type 5"));
    CHECK_THROWS_WITH(relight(img, 0.0, sensor, 1), doctest::Contains("gain must be finite and > 0"));
    sensor.exposure = -1;
    CHECK_THROWS_WITH(relight(img, 1.0, sensor, 1), doctest::Contains("exposure and electrons_per_dn must be > 0"));
  }

  TEST_CASE("relight: shot and read noise have the model's mean and spread; the seed decides the noise") {
    // A flat 80 DN image at exposure 0.25: 20 DN of signal, sigma = sqrt(20 / 1 + 2^2) = 4.90 DN.
    const cv::Mat flat(300, 300, CV_8UC1, cv::Scalar(80));
    SensorNoise sensor;
    sensor.exposure = 0.25;
    sensor.noise = true;
    const cv::Mat a = relight(flat, 1.0, sensor, 7);
    cv::Scalar mean, sd;
    cv::meanStdDev(a, mean, sd);
    // 90 000 samples: the mean's standard error is 0.016 DN; rounding adds 1/12 DN^2 to the variance.
    CHECK(mean[0] == doctest::Approx(20.0).epsilon(0.005));
    CHECK(sd[0] == doctest::Approx(std::sqrt(24.0 + 1.0 / 12)).epsilon(0.02));
    CHECK(cv::norm(a, relight(flat, 1.0, sensor, 7), cv::NORM_INF) == 0);
    CHECK(cv::norm(a, relight(flat, 1.0, sensor, 8), cv::NORM_INF) > 0);
  }
}
