// One short sequence per committed preset (0.75 s, 16 frames at 752x480), generated on the same
// trajectory window (EuRoC V1_03's committed ground truth, from its fastest rotation between 5 and
// 25 s), read back with roft::io::read_euroc,
// and checked for what the preset promises:
//   normal       mean 60-140 DN, unsaturated, >= 120 GFTT corners 30 px apart (VINS-Mono's detector)
//   textureless  image gradient energy (mean |Sobel|, sensor noise included) below 40 % of normal's
//   dark         mean intensity below half of normal's, noisier (std of a 3x3 high-pass higher)
//   lighting     frame means vary by more than 1.5x (the auto-exposure jump at 0.5 s) and a part
//                of some frame saturates (the sun patch)
//   aggressive   the same first view (same room, same pose at mid-exposure) is blurred: gradient
//                energy below 90 % of normal's; the gyro's mean rate is ~1.6x normal's (> 1.3x: the
//                windows span different stretches of the ground truth)
#include <doctest/doctest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "render_fixture.hpp"
#include "roft/io/euroc.hpp"
#include "roft/sim/scenario.hpp"
#include "roft/sim/sequence.hpp"

using namespace roft;
using namespace roft::sim;
namespace fs = std::filesystem;

namespace {

struct Stats {
  double mean = 0, grad = 0, highpass = 0, min_mean = 1e9, max_mean = 0, max_saturated = 0, grad0 = 0, gyro = 0;
  int frames = 0, corners0 = 0;
};

double gradient_energy(const cv::Mat& img) {
  cv::Mat gx, gy;
  cv::Sobel(img, gx, CV_32F, 1, 0);
  cv::Sobel(img, gy, CV_32F, 0, 1);
  cv::Mat mag;
  cv::magnitude(gx, gy, mag);
  return cv::mean(mag)[0];
}

Stats read_back(const std::string& dir, int expect_frames) {
  const io::EurocDataset ds = io::read_euroc(dir);
  Stats s;
  REQUIRE(ds.cameras.size() == 1);
  CHECK(ds.warnings.empty());
  CHECK(static_cast<int>(ds.cameras[0].images.size()) == expect_frames);
  CHECK(ds.imu.size() >= 150);
  CHECK(ds.groundtruth.size() == ds.imu.size());
  CHECK(ds.groundtruth.front().has_velocity_bias);
  for (const auto& im : ds.cameras[0].images) {
    const cv::Mat img = cv::imread(im.path, cv::IMREAD_UNCHANGED);
    REQUIRE(img.type() == CV_8UC1);
    REQUIRE(img.cols == 752);
    REQUIRE(img.rows == 480);
    const double m = cv::mean(img)[0], g = gradient_energy(img);
    cv::Mat blur, hp;
    cv::blur(img, blur, {3, 3});
    cv::absdiff(img, blur, hp);
    if (s.frames == 0) {
      s.grad0 = g;
      std::vector<cv::Point2f> corners;  // VINS-Mono's detector settings: 150 features, 30 px apart
      cv::goodFeaturesToTrack(img, corners, 150, 0.01, 30);
      s.corners0 = static_cast<int>(corners.size());
    }
    s.mean += m, s.grad += g, s.highpass += cv::mean(hp)[0];
    s.min_mean = std::min(s.min_mean, m), s.max_mean = std::max(s.max_mean, m);
    s.max_saturated = std::max(s.max_saturated, cv::countNonZero(img >= 255) / double(img.total()));
    ++s.frames;
  }
  s.mean /= s.frames, s.grad /= s.frames, s.highpass /= s.frames;
  for (const auto& m : ds.imu) s.gyro += m.gyro.norm();
  s.gyro /= ds.imu.size();
  return s;
}

}  // namespace

TEST_SUITE("sim") {
  TEST_CASE("one short sequence per preset, read back, doing what the preset says") {
    auto poses = io::read_euroc_groundtruth_csv(test::sim::euroc_groundtruth("V1_03_difficult.csv"));
    REQUIRE(poses.size() > 200 * 30);
    poses.resize(200 * 30);  // the first 30 s (the room: around them)
    const Trajectory tr = Trajectory::fit(poses);
    double start = 20.0;
    // The window starts at the fastest rotation between 5 s and 25 s (the blur check needs motion).
    double best = 0;
    const double t_search = start;
    for (double t = 5.0; t < std::min(25.0, tr.t_end() - 2.0); t += 0.05)
      if (const double w = tr.at(t).w_b.norm(); w > best) best = w, start = t;
    std::printf("[sim] presets: window from %.2f s (|w| %.2f rad/s there; default start %.1f s)\n", start, best, t_search);
    std::map<std::string, Stats> st;
    for (const char* name : {"normal", "textureless", "dark", "lighting", "aggressive"}) {
      const Scenario sc = read_scenario(test::sim::scenarios_dir() + "/" + name + ".json");
      const std::string dir = test::sim::scratch_dir() + "/preset_" + name;
      fs::remove_all(dir);
      SequenceOptions opt;
      opt.start_s = start / sc.time_scale;  // the same ground-truth instant for every preset
      opt.duration_s = 0.75;
      const SequenceReport rep = generate_sequence(sc, tr, opt, dir);
      CHECK(rep.frames == 16);
      st[name] = read_back(dir, 16);
      const Stats& s = st[name];
      std::printf("[sim] preset %-11s: %2d frames, %.2f frames/s; mean %.1f DN (%.1f..%.1f), |grad| %.1f (first %.1f), "
                  "high-pass %.2f, saturated up to %.1f %%, mean |gyro| %.3f rad/s, GFTT corners (first frame) %d\n",
                  name, rep.frames, rep.frames_per_second(), s.mean, s.min_mean, s.max_mean, s.grad, s.grad0, s.highpass,
                  100 * s.max_saturated, s.gyro, s.corners0);
    }
    const Stats &n = st["normal"], &t = st["textureless"], &d = st["dark"], &l = st["lighting"], &a = st["aggressive"];
    CHECK(n.mean > 60);
    CHECK(n.mean < 140);
    CHECK(n.max_saturated < 0.01);
    CHECK(n.corners0 >= 120);  // VINS-Mono's 150 features, 30 px apart: a well-textured frame offers them
    CHECK(t.grad < 0.4 * n.grad);
    CHECK(d.mean < 0.5 * n.mean);
    CHECK(d.highpass > n.highpass * 0.6);  // noisier relative to its signal: high-pass does not shrink with it
    CHECK(d.highpass / d.mean > 2 * n.highpass / n.mean);
    CHECK(l.max_mean > 1.5 * l.min_mean);
    CHECK(l.max_saturated > 0.02);
    CHECK(a.grad0 < 0.9 * n.grad0);
    CHECK(a.gyro > 1.3 * n.gyro);
  }
}
