// pipeline::Odometry with a scripted tracker and a recording estimator: the stream order (a frame
// waits until the IMU passes its time + td), VINS-Mono's rate control, and bad input.
#include "roft/pipeline/odometry.hpp"

#include <doctest/doctest.h>

#include <set>
#include <vector>

#include "../test_support.hpp"
#include "roft/estimator/sliding_window.hpp"

using namespace roft;

namespace {

struct FakeTracker {
  int calls = 0;
  std::set<int> without_features;  // calls (0-based) that return no feature, as a held frame does
  frontend::FeatureFrame track(std::int64_t t_ns, const cv::Mat&) {
    frontend::FeatureFrame f;
    f.timestamp_ns = t_ns;
    if (!without_features.count(calls)) f.features.resize(3);
    ++calls;
    return f;
  }
};

/// Records what it is given; "initialized" from the third frame on.
struct FakeEstimator {
  double td_s = 0;
  std::vector<std::int64_t> imu, frames;
  std::vector<std::int64_t> imu_at_frame;  // the newest IMU time when each frame came
  void add_imu(const ImuSample& s) { imu.push_back(s.t_ns); }
  std::optional<estimator::State> add_frame(const frontend::FeatureFrame& f) {
    frames.push_back(f.timestamp_ns);
    imu_at_frame.push_back(imu.empty() ? -1 : imu.back());
    if (frames.size() < 3) return std::nullopt;
    estimator::State s;
    s.t_ns = f.timestamp_ns;
    return s;
  }
  double td() const { return td_s; }
};

static_assert(pipeline::TrackerPolicy<FakeTracker>);
static_assert(pipeline::EstimatorPolicy<FakeEstimator>);
static_assert(pipeline::EstimatorPolicy<estimator::SlidingWindow<10>>);

constexpr std::int64_t kMs = 1'000'000;

ImuSample imu_at(std::int64_t t) { return {t, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.81)}; }

/// 20 Hz images and 200 Hz IMU over `frames` frames, merged as a sensor driver would deliver them.
template <class Odo>
void stream(Odo& odo, int frames, std::int64_t image_offset_ns = 2 * kMs) {
  const cv::Mat img(48, 64, CV_8UC1, cv::Scalar(0));
  std::int64_t t_imu = 0;
  for (int k = 0; k < frames; ++k) {
    const std::int64_t t_img = image_offset_ns + 50 * kMs * k;
    while (t_imu <= t_img) odo.add_imu(imu_at(t_imu)), t_imu += 5 * kMs;
    odo.add_image(t_img, img);
  }
  odo.add_imu(imu_at(t_imu));
}

}  // namespace

TEST_SUITE("pipeline") {
  TEST_CASE("odometry: every image is tracked; a frame reaches the estimator once the IMU passed its time + td") {
    for (const double td : {0.0, 0.012, -0.004}) {
      CAPTURE(td);
      FakeTracker trk;
      FakeEstimator est;
      est.td_s = td;
      pipeline::Odometry odo(trk, est);
      stream(odo, 20);
      odo.finish();
      CHECK(trk.calls == 20);
      REQUIRE(est.frames.size() == 20);
      for (std::size_t k = 0; k < est.frames.size(); ++k) {
        const std::int64_t t_imu = est.frames[k] + static_cast<std::int64_t>(std::llround(td * 1e9));
        if (k + 1 < est.frames.size()) CHECK(est.imu_at_frame[k] >= t_imu);      // the IMU covers it
        if (k + 1 < est.frames.size()) CHECK(est.imu_at_frame[k] < t_imu + 5 * kMs);  // and no later than needed
      }
      std::vector<estimator::State> s = odo.take_states();
      CHECK(s.size() == 18);
      CHECK(odo.take_states().empty());
      const std::vector<pipeline::FrameRecord> rec = odo.take_records();
      CHECK(rec.size() == 20);
      CHECK(rec[5].published);
      CHECK(rec[5].estimated);
      CHECK_FALSE(rec[1].estimated);
      CHECK(odo.take_records().empty());  // taken: not kept
    }
  }

  TEST_CASE("odometry: records are handed out once their frame is done, and not kept") {
    // The IMU lags the images: a published frame waits for it, and so do the records after it.
    FakeTracker trk;
    FakeEstimator est;
    pipeline::Odometry odo(trk, est);
    cv::Mat img(8, 8, CV_8UC1, cv::Scalar(0));
    std::vector<pipeline::FrameRecord> all;
    for (int k = 0; k < 10; ++k) {
      odo.add_image(2 * kMs + 50 * kMs * k, img);  // no IMU yet: every frame waits
      CHECK(odo.take_records().empty());
    }
    CHECK(odo.pending() == 10);
    for (int i = 0; i <= 120; ++i) {  // IMU at 200 Hz up to 0.6 s: frames 0-9 (at most 0.452 s) covered
      odo.add_imu({5 * kMs * i, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.81)});
      for (auto& r : odo.take_records()) all.push_back(r);
    }
    CHECK(odo.pending() == 0);
    REQUIRE(all.size() == 10);
    for (int k = 0; k < 10; ++k) {
      CHECK(all[static_cast<std::size_t>(k)].t_ns == 2 * kMs + 50 * kMs * k);  // in image order, each once
      CHECK(all[static_cast<std::size_t>(k)].published);
    }
    odo.add_image(600 * kMs, img);
    odo.finish();
    const std::vector<pipeline::FrameRecord> last = odo.take_records();
    REQUIRE(last.size() == 1);
    CHECK(last[0].t_ns == 600 * kMs);
  }

  TEST_CASE("odometry: VINS-Mono's rate control publishes every other 20 Hz frame at 10 Hz") {
    FakeTracker trk;
    FakeEstimator est;
    pipeline::Odometry odo(trk, est, {10.0});
    stream(odo, 40);
    odo.finish();
    CHECK(trk.calls == 40);
    REQUIRE(est.frames.size() == 20);
    for (std::size_t k = 0; k < est.frames.size(); ++k) CHECK(est.frames[k] == 2 * kMs + 100 * kMs * static_cast<std::int64_t>(k));
    // 0 publishes everything; 20 Hz at 20 Hz too.
    for (const double hz : {0.0, 20.0}) {
      FakeTracker t2;
      FakeEstimator e2;
      pipeline::Odometry o2(t2, e2, {hz});
      stream(o2, 40);
      o2.finish();
      CHECK(e2.frames.size() == 40);
    }
  }

  TEST_CASE("odometry: a frame without features is tracked but neither published nor counted by the rate control") {
    // Frames 7-12 are held (the lights went off): at 10 Hz, frames 0, 2, 4, 6 are published; the rate
    // control sees a gap of 0.35 s after frame 6, so it publishes 13-18, each while the rate since frame
    // 6 is below 10 Hz (2 frames / 0.40 s, ..., 6 / 0.60 s = 10 Hz: its clock restarts), then every other.
    FakeTracker trk;
    trk.without_features = {7, 8, 9, 10, 11, 12};
    FakeEstimator est;
    pipeline::Odometry odo(trk, est, {10.0});
    stream(odo, 20);
    odo.finish();
    CHECK(trk.calls == 20);
    const std::vector<pipeline::FrameRecord> rec = odo.take_records();
    REQUIRE(rec.size() == 20);
    std::vector<std::int64_t> expect;
    for (int k : {0, 2, 4, 6, 13, 14, 15, 16, 17, 18}) expect.push_back(2 * kMs + 50 * kMs * k);
    CHECK(est.frames == expect);
    for (int k = 7; k <= 12; ++k) {
      CHECK(rec[static_cast<std::size_t>(k)].features == 0);
      CHECK_FALSE(rec[static_cast<std::size_t>(k)].published);
    }
    // Without rate control, every frame with features.
    FakeTracker t2;
    t2.without_features = {0, 5};
    FakeEstimator e2;
    pipeline::Odometry o2(t2, e2);
    stream(o2, 8);
    o2.finish();
    CHECK(e2.frames.size() == 6);
    CHECK(e2.frames.front() == 2 * kMs + 50 * kMs);
  }

  TEST_CASE("odometry: track_every_image = false tracks only what the rate control publishes") {
    // At 10 Hz over 20 Hz images: frames 0, 2, 4 tracked and published; frame 6 is tracked but has no
    // feature (the tracker's fourth call), so it is not counted and frame 7 is tracked too (1 frame in
    // 0.15 s since frame 4's clock: 6.7 Hz, due) and published; frame 8 (2 in 0.20 s: 10 Hz, the clock
    // restarts), then every other. The estimator gets the same frames as when every image is tracked
    // and the tracker had no feature at frame 6 alone; the skipped images are never looked at.
    FakeTracker trk;
    trk.without_features = {3};
    FakeEstimator est;
    pipeline::OdometryParams p;
    p.publish_hz = 10;
    p.track_every_image = false;
    pipeline::Odometry odo(trk, est, p);
    const cv::Mat img(48, 64, CV_8UC1, cv::Scalar(0));
    std::int64_t t_imu = 0;
    std::vector<int> tracked_frames, asked;
    for (int k = 0; k < 20; ++k) {
      const std::int64_t t_img = 2 * kMs + 50 * kMs * k;
      while (t_imu <= t_img) odo.add_imu(imu_at(t_imu)), t_imu += 5 * kMs;
      const bool tracks = odo.tracks(t_img);
      if (tracks) asked.push_back(k);
      odo.add_image(t_img, tracks ? img : cv::Mat());  // a skipped image need not be decoded
    }
    odo.add_imu(imu_at(t_imu));
    odo.finish();
    const std::vector<pipeline::FrameRecord> rec = odo.take_records();
    REQUIRE(rec.size() == 20);
    for (int k = 0; k < 20; ++k)
      if (rec[static_cast<std::size_t>(k)].tracked) tracked_frames.push_back(k);
    CHECK(tracked_frames == std::vector<int>{0, 2, 4, 6, 7, 8, 10, 12, 14, 16, 18});
    CHECK(asked == tracked_frames);
    CHECK(trk.calls == 11);
    std::vector<std::int64_t> expect;
    for (int k : {0, 2, 4, 7, 8, 10, 12, 14, 16, 18}) expect.push_back(2 * kMs + 50 * kMs * k);
    CHECK(est.frames == expect);
    CHECK_FALSE(rec[1].published);
    CHECK(rec[1].features == 0);
    CHECK(rec[1].track_ms == 0);
    CHECK_FALSE(rec[6].published);  // tracked, no feature

    // The same frames reach the estimator when every image is tracked (the tracker then has no
    // feature at its seventh call, frame 6).
    FakeTracker t2;
    t2.without_features = {6};
    FakeEstimator e2;
    pipeline::Odometry o2(t2, e2, {10.0});
    stream(o2, 20);
    o2.finish();
    CHECK(t2.calls == 20);
    CHECK(e2.frames == expect);

    // A tracked image must still be an image; without rate control every image is tracked.
    FakeTracker t3;
    FakeEstimator e3;
    pipeline::OdometryParams p3;
    p3.track_every_image = false;
    pipeline::Odometry o3(t3, e3, p3);
    CHECK(o3.tracks(10 * kMs));
    CHECK_THROWS_WITH_AS(o3.add_image(10 * kMs, cv::Mat()), test::contains("8-bit single-channel"), Error);
    stream(o3, 5, 20 * kMs);
    CHECK(t3.calls == 5);
  }

  TEST_CASE("odometry: a frame the IMU never passes waits, and finish() hands it on") {
    FakeTracker trk;
    FakeEstimator est;
    pipeline::Odometry odo(trk, est);
    const cv::Mat img(48, 64, CV_8UC1, cv::Scalar(0));
    odo.add_imu(imu_at(0));
    odo.add_image(10 * kMs, img);
    CHECK(odo.pending() == 1);
    CHECK(est.frames.empty());
    odo.add_imu(imu_at(5 * kMs));
    CHECK(odo.pending() == 1);
    odo.add_imu(imu_at(10 * kMs));  // at the frame time: enough (no interpolation needed)
    CHECK(odo.pending() == 0);
    odo.add_image(60 * kMs, img);
    CHECK(odo.pending() == 1);
    odo.finish();
    CHECK(odo.pending() == 0);
    CHECK(est.frames.size() == 2);
  }

  TEST_CASE("odometry: bad input") {
    FakeTracker trk;
    FakeEstimator est;
    pipeline::Odometry odo(trk, est);
    const cv::Mat img(48, 64, CV_8UC1, cv::Scalar(0));
    odo.add_image(100 * kMs, img);
    CHECK_THROWS_WITH_AS(odo.add_image(100 * kMs, img), test::contains("is not after the previous at 100000000 ns"),
                         Error);
    CHECK_THROWS_WITH_AS(odo.add_image(50 * kMs, img), test::contains("timestamps must increase"), Error);
    const cv::Mat color(48, 64, CV_8UC3, cv::Scalar(0, 0, 0));
    CHECK_THROWS_WITH_AS(odo.add_image(200 * kMs, color), test::contains("8-bit single-channel"), Error);
    CHECK_THROWS_WITH_AS(odo.add_image(300 * kMs, cv::Mat()), test::contains("8-bit single-channel"), Error);
    CHECK_THROWS_AS(pipeline::Odometry(trk, est, {-1.0}), Error);
    CHECK(trk.calls == 1);  // nothing bad reached the tracker
  }
}
