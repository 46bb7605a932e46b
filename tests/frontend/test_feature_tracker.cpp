// FeatureTracker (Algorithm 1) with a scripted Flow policy on a synthetic textured image:
// mask spacing, replenishment count, id continuity, velocity sign and scale, out-of-image removal,
// track-count ordering, bad input; then both real backends on a real EuRoC frame shifted by a known
// sub-pixel translation.
#include <doctest/doctest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <map>
#include <random>
#include <set>

#include "roft/camera/pinhole_radtan.hpp"
#include "roft/frontend.hpp"
#include "roft/raft/model.hpp"
#include "../test_support.hpp"

using namespace roft;
using namespace roft::frontend;
using Camera = camera::PinholeRadtan<double>;

namespace {

/// EuRoC cam0 without distortion, so that normalized points are (u - cx) / fx exactly.
Camera pinhole() { return Camera(752, 480, 458.654, 457.296, 367.215, 248.375, 0, 0, 0, 0); }
Camera euroc_cam0() {
  return Camera(752, 480, 458.654, 457.296, 367.215, 248.375, -0.28340811, 0.07395907, 0.00019359, 1.76187114e-05);
}

/// A scripted backend: every query moves by `shift`, or to `move_to[i]` (by position in the query
/// list); queries listed in `lose` get ok = 0. Counts its calls.
struct ScriptedFlow {
  Eigen::Vector2f shift = Eigen::Vector2f::Zero();
  std::set<std::size_t> lose;
  std::map<std::size_t, Eigen::Vector2f> move_to;
  int resets = 0, tracks = 0;
  std::size_t last_queries = 0;
  void reset(const cv::Mat&) { ++resets; }
  void track(const cv::Mat&, std::span<const Eigen::Vector2f> q, std::span<Eigen::Vector2f> out,
             std::span<std::uint8_t> ok) {
    ++tracks;
    last_queries = q.size();
    for (std::size_t i = 0; i < q.size(); ++i) {
      out[i] = move_to.count(i) ? Eigen::Vector2f(move_to.at(i) - q[i]) : shift;
      ok[i] = lose.count(i) ? 0 : 1;
    }
  }
};
static_assert(flow::FlowPolicy<ScriptedFlow>);
static_assert(flow::FlowPolicy<flow::KltFlow>);
static_assert(flow::FlowPolicy<flow::RaftFlow<raft::RaftSmall>>);

/// 752x480 random blobs: plenty of corners everywhere.
cv::Mat texture(unsigned seed = 1) {
  cv::Mat img(480, 752, CV_8UC1, cv::Scalar(128));
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> x(0, 751), y(0, 479), r(3, 12), g(0, 255);
  for (int i = 0; i < 1500; ++i) cv::circle(img, {x(rng), y(rng)}, r(rng), g(rng), -1);
  cv::GaussianBlur(img, img, {3, 3}, 0.8);
  return img;
}

using Tracker = FeatureTracker<ScriptedFlow, NoRejection, GfttDetector, Camera>;
constexpr std::int64_t kDt = 50'000'000;  // 20 Hz

double min_pairwise(const FeatureFrame& f) {
  double m = 1e9;
  for (std::size_t i = 0; i < f.features.size(); ++i)
    for (std::size_t j = i + 1; j < f.features.size(); ++j)
      m = std::min(m, (f.features[i].uv - f.features[j].uv).norm());
  return m;
}

}  // namespace

TEST_SUITE("frontend") {
TEST_CASE("first frame: max_cnt features, min_dist apart, fresh ids, zero velocity") {
  Tracker tr(ScriptedFlow{}, NoRejection{}, GfttDetector{}, pinhole());
  const FeatureFrame f = tr.track(0, texture());
  CHECK(tr.flow().resets == 1);
  CHECK(tr.flow().tracks == 0);
  REQUIRE(f.features.size() == 150);
  CHECK(min_pairwise(f) >= 30.0 - 1e-9);
  std::set<int> ids;
  for (const auto& o : f.features) {
    ids.insert(o.id);
    CHECK(o.track_count == 1);
    CHECK(o.velocity.isZero());
    CHECK(o.xyz1.z() == 1.0);
    CHECK(o.xyz1.x() == doctest::Approx((o.uv.x() - 367.215) / 458.654).epsilon(1e-12));
    CHECK(o.xyz1.y() == doctest::Approx((o.uv.y() - 248.375) / 457.296).epsilon(1e-12));
  }
  CHECK(ids.size() == 150);
  CHECK(*ids.begin() == 0);
  CHECK(*ids.rbegin() == 149);
}

TEST_CASE("tracked features keep ids and grow counts; lost ones are replaced by new ids") {
  const cv::Mat img = texture();
  Tracker tr(ScriptedFlow{}, NoRejection{}, GfttDetector{}, pinhole());
  const FeatureFrame f0 = tr.track(0, img);
  tr.flow().shift = Eigen::Vector2f(2.0f, -1.0f);
  tr.flow().lose = {0, 5, 17, 42, 99};
  const FeatureFrame f1 = tr.track(kDt, img);
  CHECK(tr.flow().last_queries == 150);
  CHECK(tr.stats().lost_by_flow == 5);
  CHECK(tr.stats().tracked + tr.stats().too_close + tr.stats().left_image == 145);
  std::map<int, FeatureObservation> before;
  for (const auto& o : f0.features) before[o.id] = o;
  int carried = 0, fresh = 0;
  for (const auto& o : f1.features) {
    if (o.id < 150) {
      ++carried;
      const auto& b = before.at(o.id);
      CHECK(o.track_count == 2);
      CHECK((o.uv - b.uv - Eigen::Vector2d(2.0, -1.0)).norm() < 1e-6);
      // velocity: normalized-plane displacement per second, same sign as the pixel motion
      CHECK(o.velocity.x() == doctest::Approx(2.0 / 458.654 / 0.05).epsilon(1e-6));
      CHECK(o.velocity.y() == doctest::Approx(-1.0 / 457.296 / 0.05).epsilon(1e-6));
    } else {
      ++fresh;
      CHECK(o.id >= 150);  // never reused
      CHECK(o.track_count == 1);
      CHECK(o.velocity.isZero());
    }
  }
  for (int lost : {f0.features[0].id, f0.features[5].id, f0.features[17].id})
    CHECK(std::none_of(f1.features.begin(), f1.features.end(), [&](const auto& o) { return o.id == lost; }));
  CHECK(carried == tr.stats().tracked);
  CHECK(fresh == tr.stats().detected);
  CHECK(f1.features.size() == 150);  // replenished to max_cnt
  CHECK(min_pairwise(f1) >= 30.0 - 1e-6);
}

/// A frame taken with the lights off: Gaussian noise of std `sigma` around `mean` DN, rounded and clipped.
cv::Mat lights_off(double mean, double sigma, unsigned seed = 7) {
  cv::Mat f(480, 752, CV_32F);
  cv::RNG rng(seed);
  rng.fill(f, cv::RNG::NORMAL, mean, sigma);
  cv::Mat img;
  f.convertTo(img, CV_8U);  // rounds and saturates
  return img;
}

TEST_CASE("hold_contrast_dn: a frame that is noise alone is held; the next one is tracked from the last frame tracked") {
  const cv::Mat img = texture();
  TrackerParams p;
  p.hold_contrast_dn = 2;
  Tracker tr(ScriptedFlow{}, NoRejection{}, GfttDetector{}, pinhole(), p);
  const FeatureFrame f0 = tr.track(0, img);
  REQUIRE(f0.features.size() == 150);
  CHECK_FALSE(tr.stats().held);
  CHECK(tr.stats().contrast_dn > 40);  // the blobs: std 52 DN
  // The lights go off (1 DN of noise around 1.5 DN, as the lighting preset's 1.2 DN frames), then a
  // black frame (no noise either).
  const cv::Mat dark = lights_off(1.5, 1.0), black(480, 752, CV_8UC1, cv::Scalar(0));
  std::int64_t t = 0;
  for (const cv::Mat* m : {&dark, &black, &dark}) {
    t += kDt;
    const FeatureFrame h = tr.track(t, *m);
    CHECK(h.timestamp_ns == t);
    CHECK(h.features.empty());
    CHECK(tr.stats().held);
    CHECK(tr.stats().previous == 150);
    CHECK(tr.stats().tracked + tr.stats().detected == 0);
    CHECK(tr.stats().contrast_dn < 1.0);
  }
  CHECK(tr.flow().tracks == 0);  // no flow was asked of the held frames
  CHECK(tr.flow().resets == 1);
  // The lights come back: tracked from frame 0, 4 frames (0.2 s) later.
  tr.flow().shift = Eigen::Vector2f(6.0f, -3.0f);
  t += kDt;
  const FeatureFrame f4 = tr.track(t, img);
  CHECK_FALSE(tr.stats().held);
  CHECK(tr.flow().tracks == 1);
  CHECK(tr.flow().last_queries == 150);
  std::map<int, FeatureObservation> before;
  for (const auto& o : f0.features) before[o.id] = o;
  int carried = 0;
  for (const auto& o : f4.features) {
    if (o.id >= 150) continue;
    ++carried;
    CHECK(o.track_count == 2);  // held frames do not count
    CHECK((o.uv - before.at(o.id).uv - Eigen::Vector2d(6.0, -3.0)).norm() < 1e-6);
    CHECK(o.velocity.x() == doctest::Approx(6.0 / 458.654 / 0.2).epsilon(1e-6));  // over the 0.2 s since frame 0
    CHECK(o.velocity.y() == doctest::Approx(-3.0 / 457.296 / 0.2).epsilon(1e-6));
  }
  CHECK(carried == tr.stats().tracked);
  CHECK(carried > 100);
  // Timestamps must still increase across held frames.
  CHECK_THROWS_WITH_AS(tr.track(t, dark), test::contains("does not follow the previous frame's"), Error);
}

TEST_CASE("hold_contrast_dn: dim, noisy or textureless frames with contrast above the noise are tracked; 0 tracks all") {
  // Dim: the blobs at 15 % of their contrast under 2 DN of noise; dark and noisy: at 8.5 % (about
  // 4.4 DN) under 4 DN of noise, the dark preset's darker segment (contrast 1.1 times the noise);
  // textureless: a smooth shading ramp of 40 DN under 2.5 DN of noise (the renders' textureless
  // scenes: std 8 DN, noise 2.3 DN).
  cv::Mat dim, dark, ramp(480, 752, CV_32F);
  cv::Mat texf;
  texture().convertTo(texf, CV_32F, 0.15, 5.0);
  cv::Mat noise(480, 752, CV_32F);
  cv::RNG rng(3);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 2.0);
  cv::Mat(texf + noise).convertTo(dim, CV_8U);
  texture().convertTo(texf, CV_32F, 0.085, 3.0);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 4.0);
  cv::Mat(texf + noise).convertTo(dark, CV_8U);
  for (int y = 0; y < ramp.rows; ++y)
    for (int x = 0; x < ramp.cols; ++x) ramp.at<float>(y, x) = 80.0f + 40.0f * static_cast<float>(x) / 751.0f;
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 2.5);
  cv::Mat textureless;
  cv::Mat(ramp + noise).convertTo(textureless, CV_8U);
  for (const cv::Mat* m : {&dim, &dark, &textureless}) {
    TrackerParams p;
    p.hold_contrast_dn = 2;
    Tracker tr(ScriptedFlow{}, NoRejection{}, GfttDetector{}, pinhole(), p);
    tr.track(0, texture());
    tr.track(kDt, *m);
    CHECK_FALSE(tr.stats().held);
    CHECK(tr.flow().tracks == 1);
    CHECK(tr.stats().contrast_dn > 3);
  }
  // hold_contrast_dn 0 (the default, VINS-Mono): the frame with the lights off is tracked as any other.
  Tracker all(ScriptedFlow{}, NoRejection{}, GfttDetector{}, pinhole());
  all.track(0, texture());
  all.track(kDt, lights_off(1.5, 1.0));
  CHECK_FALSE(all.stats().held);
  CHECK(all.flow().tracks == 1);
  CHECK(all.stats().contrast_dn == -1);
  // A held first frame: nothing to track from; the first frame with contrast starts the tracker.
  TrackerParams p;
  p.hold_contrast_dn = 2;
  Tracker first(ScriptedFlow{}, NoRejection{}, GfttDetector{}, pinhole(), p);
  CHECK(first.track(0, lights_off(1.5, 1.0)).features.empty());
  CHECK(first.stats().held);
  CHECK(first.flow().resets == 0);
  CHECK(first.track(kDt, texture()).features.size() == 150);
  CHECK(first.flow().resets == 1);
  // Bad settings.
  for (const double bad : {-1.0, std::nan("")}) {
    TrackerParams q;
    q.hold_contrast_dn = bad;
    CHECK_THROWS_WITH_AS(Tracker(ScriptedFlow{}, NoRejection{}, GfttDetector{}, pinhole(), q),
                         test::contains("hold_contrast_dn must be finite and >= 0"), Error);
  }
}

TEST_CASE("features leaving the image are removed and counted") {
  const cv::Mat img = texture();
  Tracker tr(ScriptedFlow{}, NoRejection{}, GfttDetector{}, pinhole());
  const FeatureFrame f0 = tr.track(0, img);
  int expect_out = 0;
  for (const auto& o : f0.features) expect_out += std::lround(o.uv.x() + 100.0) >= 751;
  tr.flow().shift = Eigen::Vector2f(100.0f, 0.0f);
  const FeatureFrame f1 = tr.track(kDt, img);
  CHECK(tr.stats().left_image == expect_out);
  CHECK(expect_out > 0);
  for (const auto& o : f1.features) {
    CHECK(o.uv.x() >= 1);
    CHECK(o.uv.x() < 751);
  }
}

TEST_CASE("longer tracks win the min-distance contest; equal counts go to the older id") {
  const cv::Mat img = texture();
  TrackerParams p;
  p.max_cnt = 40;
  Tracker tr(ScriptedFlow{}, NoRejection{}, GfttDetector{}, pinhole(), p);
  const FeatureFrame f0 = tr.track(0, img);  // ids 0..39, count 1
  REQUIRE(f0.features.size() == 40);
  tr.flow().lose = {3};                       // id of query 3 is replaced by a new, younger track
  const FeatureFrame f1 = tr.track(kDt, img);
  REQUIRE(f1.features.size() == 40);
  // f1's order is the tracker's query order for the next frame: 39 old tracks (count 2), then the new one.
  const auto& young = f1.features.back();
  REQUIRE(young.track_count == 1);
  const auto& old_a = f1.features[0];
  const auto& old_b = f1.features[1];
  REQUIRE(old_a.track_count == 2);
  REQUIRE(old_b.id > old_a.id);
  tr.flow().lose.clear();
  // The young track moves onto old_a (5 px away): it must go, old_a must stay.
  // old_b moves onto old_a's place too: equal counts, the older id (old_a) wins.
  const Eigen::Vector2f target = old_a.uv.cast<float>();
  tr.flow().move_to = {{39, target + Eigen::Vector2f(5, 0)}, {1, target + Eigen::Vector2f(0, 5)}};
  const FeatureFrame f2 = tr.track(2 * kDt, img);
  CHECK(tr.stats().too_close == 2);
  auto has = [&](int id) {
    return std::any_of(f2.features.begin(), f2.features.end(), [&](const auto& o) { return o.id == id; });
  };
  CHECK(has(old_a.id));
  CHECK_FALSE(has(old_b.id));
  CHECK_FALSE(has(young.id));
  CHECK(min_pairwise(f2) >= 30.0 - 1e-6);
}

TEST_CASE("a fisheye-style mask keeps features out of its zero region") {
  TrackerParams p;
  p.mask = cv::Mat(480, 752, CV_8UC1, cv::Scalar(0));
  cv::rectangle(p.mask, cv::Rect(0, 0, 376, 480), 255, -1);
  Tracker tr(ScriptedFlow{}, NoRejection{}, GfttDetector{}, pinhole(), p);
  const FeatureFrame f = tr.track(0, texture());
  CHECK(!f.features.empty());
  for (const auto& o : f.features) CHECK(o.uv.x() < 376);
  // Features carried into the zero region are counted as such, not as "too close".
  int crossing = 0;
  for (const auto& o : f.features) crossing += std::lround(o.uv.x() + 100.0) >= 376;
  tr.flow().shift = Eigen::Vector2f(100.0f, 0.0f);
  const FeatureFrame g = tr.track(kDt, texture());
  CHECK(tr.stats().outside_mask == crossing - tr.stats().left_image);
  CHECK(crossing > 0);
  for (const auto& o : g.features) CHECK(o.uv.x() < 376);
}

TEST_CASE("the tracker rejects bad frames with a message") {
  Tracker tr(ScriptedFlow{}, NoRejection{}, GfttDetector{}, pinhole());
  CHECK_THROWS_WITH_AS(tr.track(0, cv::Mat(480, 640, CV_8UC1, cv::Scalar(0))),
                       doctest::Contains("is 640x480, the camera is 752x480"), Error);
  CHECK_THROWS_WITH_AS(tr.track(0, cv::Mat(480, 752, CV_8UC3, cv::Scalar(0))),
                       doctest::Contains("not an 8-bit single-channel image"), Error);
  CHECK_THROWS_WITH_AS(tr.track(0, cv::Mat()), doctest::Contains("not an 8-bit single-channel image"), Error);
  tr.track(100, texture());
  CHECK_THROWS_WITH_AS(tr.track(100, texture()), doctest::Contains("timestamp 100 does not follow"), Error);
  TrackerParams bad;
  bad.mask = cv::Mat(10, 10, CV_8UC1);
  CHECK_THROWS_AS(Tracker(ScriptedFlow{}, NoRejection{}, GfttDetector{}, pinhole(), bad), Error);
}

TEST_CASE("draw_tracks colours by track count, blue to red, saturating at 20") {
  CHECK(track_colour(0) == cv::Scalar(255, 0, 0));
  CHECK(track_colour(10) == cv::Scalar(127.5, 0, 127.5));
  CHECK(track_colour(20) == cv::Scalar(0, 0, 255));
  CHECK(track_colour(35) == cv::Scalar(0, 0, 255));
  FeatureFrame f;
  FeatureObservation o;
  o.id = 1;
  o.uv = {100, 50};
  o.track_count = 20;
  f.features.push_back(o);
  const cv::Mat img = draw_tracks(cv::Mat(480, 752, CV_8UC1, cv::Scalar(0)), f);
  REQUIRE(img.type() == CV_8UC3);
  CHECK(img.at<cv::Vec3b>(50, 100) == cv::Vec3b(0, 0, 255));
}

// ---- real backends ---------------------------------------------------------------------------

namespace {
/// The first V1_01 cam0 frame and the same frame translated by (dx, dy) pixels (bicubic).
std::pair<cv::Mat, cv::Mat> shifted_pair(double dx, double dy) {
  const std::string path = test::data_dir() + "/euroc/V1_01_mini/mav0/cam0/data/1403715273262142976.png";
  cv::Mat a = cv::imread(path, cv::IMREAD_GRAYSCALE), b;
  REQUIRE_MESSAGE(!a.empty(), path);
  const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, dx, 0, 1, dy);
  cv::warpAffine(a, b, M, a.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT);
  return {a, b};
}

template <class Flow>
std::pair<double, int> shift_error(Flow& flow, double dx, double dy) {
  auto [a, b] = shifted_pair(dx, dy);
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(a, corners, 150, 0.01, 30);
  std::vector<Eigen::Vector2f> q, out;
  for (auto c : corners)
    if (c.x > 40 && c.y > 40 && c.x < 712 && c.y < 440) q.emplace_back(c.x, c.y);  // away from the border
  out.resize(q.size());
  std::vector<std::uint8_t> ok(q.size());
  flow.reset(a);
  flow.track(b, q, out, ok);
  std::vector<double> err;
  int lost = 0;
  for (std::size_t i = 0; i < q.size(); ++i)
    if (ok[i])
      err.push_back((out[i].cast<double>() - Eigen::Vector2d(dx, dy)).norm());
    else
      ++lost;
  std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
  return {err[err.size() / 2], lost};
}
}  // namespace

// Integer shifts are exact (no resampling); the sub-pixel one goes through bicubic
// interpolation, which blurs the image slightly. Bounds are about twice the measured medians
// (KLT 0.06 px, RAFT-small 0.15 px at full resolution, 0.24 px at half, sub-pixel shift).
TEST_CASE("KltFlow recovers known shifts of a real EuRoC frame") {
  flow::KltFlow klt;
  for (auto [dx, dy] : {std::pair{3.0, -2.0}, std::pair{3.3, -1.7}}) {
    auto [median, lost] = shift_error(klt, dx, dy);
    MESSAGE("KLT, shift (" << dx << ", " << dy << ") px: median error " << median << " px, " << lost << " lost");
    CHECK(median < 0.12);
    CHECK(lost <= 3);
  }
  flow::KltParams fb;
  fb.forward_backward = true;
  flow::KltFlow klt_fb(fb);
  auto [median_fb, lost_fb] = shift_error(klt_fb, 3.3, -1.7);
  CHECK(median_fb < 0.12);
  CHECK(lost_fb <= 5);
  std::vector<Eigen::Vector2f> q(1), o(2);
  std::vector<std::uint8_t> ok(1);
  CHECK_THROWS_WITH_AS(klt.track(shifted_pair(0, 0).first, q, o, ok), doctest::Contains("same length"), Error);
  flow::KltFlow fresh;
  CHECK_THROWS_WITH_AS(fresh.track(shifted_pair(0, 0).first, q, std::span(o).first(1), ok),
                       doctest::Contains("track() before reset()"), Error);
}

TEST_CASE("RaftFlow recovers known shifts of a real EuRoC frame") {
  raft::VideoOptions opt;
  opt.iters = 12;
  flow::RaftFlow<raft::RaftSmall> raft(test::weights_dir() + "/raft-small.safetensors", opt);
  for (auto [dx, dy] : {std::pair{3.0, -2.0}, std::pair{3.3, -1.7}}) {
    auto [median, lost] = shift_error(raft, dx, dy);
    MESSAGE("RAFT-small 12 it, shift (" << dx << ", " << dy << ") px: median error " << median << " px");
    CHECK(median < 0.3);
    CHECK(lost == 0);
  }
  raft::VideoOptions half;
  half.scale = 0.5f;
  half.iters = 6;
  flow::RaftFlow<raft::RaftSmall> raft_half(test::weights_dir() + "/raft-small.safetensors", half);
  auto [median_half, lost_half] = shift_error(raft_half, 3.3, -1.7);
  MESSAGE("RAFT-small scale 0.5, 6 it, shift (3.3, -1.7) px: median error " << median_half << " px");
  CHECK(median_half < 0.5);
  CHECK(lost_half == 0);
  cv::Mat colour(480, 752, CV_8UC3);
  CHECK_THROWS_WITH_AS(raft.reset(colour), doctest::Contains("8-bit single-channel"), Error);
}

TEST_CASE("the tracker on real frames with both backends; deterministic for a fixed thread count") {
  const std::string dir = test::data_dir() + "/euroc/V1_01_mini/mav0/cam0/data/";
  const std::vector<std::string> names = {"1403715273262142976.png", "1403715273312143104.png",
                                          "1403715273362142976.png", "1403715273412143104.png"};
  auto run = [&](auto& tracker) {
    std::vector<FeatureFrame> frames;
    std::int64_t t = 0;
    for (const auto& n : names) frames.push_back(tracker.track(t += kDt, cv::imread(dir + n, cv::IMREAD_GRAYSCALE)));
    return frames;
  };
  using RaftTracker = FeatureTracker<flow::RaftFlow<raft::RaftSmall>, KdTreeMotionRejector, GfttDetector, Camera>;
  raft::VideoOptions opt;
  opt.scale = 0.5f;
  opt.iters = 4;
  RaftTracker a(flow::RaftFlow<raft::RaftSmall>(test::weights_dir() + "/raft-small.safetensors", opt), {}, {},
                euroc_cam0());
  RaftTracker b(flow::RaftFlow<raft::RaftSmall>(test::weights_dir() + "/raft-small.safetensors", opt), {}, {},
                euroc_cam0());
  const auto fa = run(a), fb = run(b);
  REQUIRE(fa.size() == fb.size());
  for (std::size_t k = 0; k < fa.size(); ++k) {
    REQUIRE(fa[k].features.size() == fb[k].features.size());
    for (std::size_t i = 0; i < fa[k].features.size(); ++i) {
      CHECK(fa[k].features[i].id == fb[k].features[i].id);
      CHECK(fa[k].features[i].uv == fb[k].features[i].uv);
    }
  }
  // The MAV stands on the ground in these frames: nearly all tracks survive and barely move
  // (measured with scale 0.5, 4 iterations: median 0.28 px per frame, 90th percentile 0.55 px).
  CHECK(a.stats().tracked >= 140);
  std::vector<double> px_per_frame;
  for (const auto& o : fa.back().features)
    if (o.track_count > 1) px_per_frame.push_back(o.velocity.norm() * 0.05 * 458.654);
  REQUIRE(px_per_frame.size() >= 140);
  std::nth_element(px_per_frame.begin(), px_per_frame.begin() + px_per_frame.size() / 2, px_per_frame.end());
  CHECK(px_per_frame[px_per_frame.size() / 2] < 0.5);

  FeatureTracker<flow::KltFlow, Both<KdTreeMotionRejector, FundamentalRansacRejector>, GfttDetector, Camera> klt(
      flow::KltFlow{}, {}, {}, euroc_cam0(), [] {
        TrackerParams p;
        p.equalize = true;
        return p;
      }());
  run(klt);
  CHECK(klt.stats().tracked >= 140);
}
}
