// roft/pipeline/odometry.hpp — Odometry<Tracker, Estimator>: the feature tracker and the
// sliding-window estimator composed over a real sensor stream (VINS-Mono's feature_tracker_node +
// estimator_node, without ROS).
//
// Input: images and IMU samples in timestamp order, interleaved as they arrive (add_image,
// add_imu). Every image is tracked (KLT needs consecutive frames), or with
// OdometryParams::track_every_image = false only the images the rate control would publish (a flow
// that handles large motion, RAFT, needs no frame in between; below); a tracked frame with features is
// handed to the estimator at publish_hz at most (VINS-Mono's FREQ rate control, below), and only once the
// IMU has reached its time t + td (the estimator interpolates the IMU at the frame time, so it
// needs the first sample after it: VINS-Mono's getMeasurements waits the same way). Output: one
// estimator::State per frame the estimator processed after its initialization, collected by
// take_states(), and one FrameRecord per image, collected by take_records() once its frame is done
// (tracked and, if published, processed by the estimator); neither is kept after it is taken, so a
// stream of any length runs in bounded memory when the caller takes them. Events (initialization,
// resets) stay with the estimator.
//
// A frame without any feature (a tracker's held frame: frontend::TrackerParams::hold_contrast_dn, or a
// replay's frame without a row) is not handed to the estimator and does not count in the rate
// control: it constrains nothing, and the IMU carries the state to the next frame with features
// (SlidingWindow would reset on it: fewer than min_tracked features). After such a stretch the rate
// control publishes every frame until the rate since its clock's start is back at publish_hz, as it
// does after a gap in the images.
//
// Rate control (VINS-Mono feature_tracker_node): with n frames published since t0 (the frame at
// t0 included),
//   publish this frame  iff  round(n / (t - t0)) <= publish_hz,
// and when n / (t - t0) is within 1 % of publish_hz, t0 restarts at this frame (so the rate
// follows the target instead of averaging over the whole run). At 20 Hz and publish_hz 10 this is
// every other frame. The first frame is published (VINS-Mono only starts its clock on it).
// publish_hz = 0 publishes every frame.
//
// Tracking the published images only (track_every_image = false): the rate control decides before
// the tracker runs (as VINS-Mono's PUB_THIS_FRAME does) and an image it would not publish is neither
// tracked nor looked at (add_image accepts an empty image for it, so a caller that asks tracks(t_ns)
// first need not decode it); its record says tracked = false. A tracked image without features is
// counted by nothing, as above, so the next image is tracked. At 20 Hz and publish_hz 10 the tracker
// sees every other image, its flow spans 0.1 s instead of 0.05 s, and it costs half as much per
// image (docs/frontend.md section 14).
//
// Policies (compile time; concepts below):
//   Tracker    frontend::FeatureFrame track(std::int64_t t_ns, const cv::Mat& gray8)
//              (frontend::FeatureTracker<Flow, Rejector, Detector, Camera>)
//   Estimator  add_imu(const ImuSample&), std::optional<estimator::State> add_frame(const
//              frontend::FeatureFrame&), double td() const   (estimator::SlidingWindow<N>);
//              optional: last_solve() returning estimator::SolveStats (recorded per frame when present)
// Odometry holds references: the tracker and the estimator outlive it (SlidingWindow is
// neither copyable nor movable).
#pragma once

#include <opencv2/core.hpp>

#include <chrono>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <iterator>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/measurements.hpp"
#include "roft/estimator/window_types.hpp"
#include "roft/frontend/feature_frame.hpp"

namespace roft::pipeline {

template <class T>
concept TrackerPolicy = requires(T t, std::int64_t t_ns, const cv::Mat& img) {
  { t.track(t_ns, img) } -> std::same_as<frontend::FeatureFrame>;
};

template <class E>
concept EstimatorPolicy = requires(E e, const E& ce, const ImuSample& s, const frontend::FeatureFrame& f) {
  e.add_imu(s);
  { e.add_frame(f) } -> std::same_as<std::optional<estimator::State>>;
  { ce.td() } -> std::convertible_to<double>;
};

struct OdometryParams {
  double publish_hz = 0;  ///< frames per second handed to the estimator (VINS-Mono FREQ; 0 = every frame)
  /// true: every image is tracked (VINS-Mono); false: only those the rate control would publish.
  bool track_every_image = true;
};

/// Per-frame record: what happened to each image (for timing logs and the CSV roft_vio writes).
struct FrameRecord {
  std::int64_t t_ns = 0;
  bool tracked = true;       ///< the tracker ran on it (false: skipped, OdometryParams::track_every_image)
  int features = 0;          ///< features the tracker emitted
  bool published = false;    ///< handed to the estimator (rate control; never a frame without features)
  bool estimated = false;    ///< the estimator returned a state for it
  double track_ms = 0;       ///< tracker time
  double estimate_ms = 0;    ///< estimator time (add_frame: triangulation, solve, marginalization, slide)
  /// Features with a depth in the estimator's last solve for this frame (-1: not published, no solve, or
  /// an estimator without last_solve()); a window that loses its visual constraints shows here first.
  int solve_features = -1;
  double solve_reprojection_px = -1;  ///< median reprojection error after that solve (last_solve().reprojection_median_px)
  double solve_imu_chi2 = -1;         ///< largest IMU-factor r^T r after that solve (last_solve().imu_chi2_max)
  double solve_depth_m = -1;          ///< median depth of the solved features, m (last_solve().depth_median_m)
  int solve_long_tracks = -1;         ///< the frame's features with >= 4 window observations (last_solve().newest_long_tracks)
};

template <TrackerPolicy Tracker, EstimatorPolicy Estimator>
class Odometry {
 public:
  Odometry(Tracker& tracker, Estimator& estimator, OdometryParams params = {})
      : tracker_(tracker), estimator_(estimator), params_(params) {
    require(std::isfinite(params_.publish_hz) && params_.publish_hz >= 0,
            "Odometry: publish_hz must be >= 0 (0 publishes every frame)");
  }
  Odometry(const Odometry&) = delete;
  Odometry& operator=(const Odometry&) = delete;

  /// An IMU sample (strictly increasing timestamps: roft::Error from the estimator otherwise);
  /// frames waiting for the IMU to pass their time are processed.
  void add_imu(const ImuSample& s) {
    estimator_.add_imu(s);
    last_imu_ns_ = s.t_ns;
    has_imu_ = true;
    drain();
  }

  /// Whether add_image(t_ns, ...) would run the tracker on that image (always with
  /// track_every_image; otherwise iff the rate control would publish it). A later image only.
  bool tracks(std::int64_t t_ns) const { return params_.track_every_image || publish_due(t_ns); }

  /// An 8-bit grayscale image at t_ns (strictly after the previous image: roft::Error otherwise). An
  /// image that tracks(t_ns) says is skipped may be empty: it is recorded, not looked at.
  void add_image(std::int64_t t_ns, const cv::Mat& gray) {
    if (has_image_ && t_ns <= last_image_ns_) {
      throw Error("Odometry::add_image: image at " + std::to_string(t_ns) + " ns is not after the previous at " +
                  std::to_string(last_image_ns_) + " ns (timestamps must increase)");
    }
    const bool track = tracks(t_ns);
    if (track) {
      require(!gray.empty() && gray.type() == CV_8UC1, "Odometry::add_image: image at " + std::to_string(t_ns) +
                                                           " ns is not a non-empty 8-bit single-channel image");
    }
    has_image_ = true;
    last_image_ns_ = t_ns;
    FrameRecord rec;
    rec.t_ns = t_ns;
    rec.tracked = track;
    if (!track) {
      records_.push_back(rec);
      drain();
      return;
    }
    const auto t0 = Clock::now();
    frontend::FeatureFrame f = tracker_.track(t_ns, gray);
    rec.track_ms = ms_since(t0);
    rec.features = static_cast<int>(f.features.size());
    rec.published = !f.features.empty() && publish_due(t_ns);
    if (rec.published) count_published(t_ns);
    records_.push_back(rec);
    if (rec.published) pending_.push_back({first_record_ + records_.size() - 1, std::move(f)});
    drain();
  }

  /// Hands the frames still waiting for IMU to the estimator (it drops those the IMU does not
  /// cover, with a FrameDropped event); call at the end of a stream.
  void finish() { drain(true); }

  /// The states produced since the last call.
  std::vector<estimator::State> take_states() { return std::exchange(states_, {}); }
  /// The records of the images done since the last call, in image order: every image before the
  /// oldest frame still waiting for the IMU (after finish(): every image).
  std::vector<FrameRecord> take_records() {
    const std::size_t done = pending_.empty() ? records_.size() : pending_.front().record - first_record_;
    std::vector<FrameRecord> out(std::make_move_iterator(records_.begin()),
                                 std::make_move_iterator(records_.begin() + static_cast<std::ptrdiff_t>(done)));
    records_.erase(records_.begin(), records_.begin() + static_cast<std::ptrdiff_t>(done));
    first_record_ += done;
    return out;
  }
  /// Frames tracked but not yet handed to the estimator (waiting for the IMU).
  std::size_t pending() const { return pending_.size(); }

 private:
  using Clock = std::chrono::steady_clock;
  static double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  }

  // The rate control, in two halves: whether a frame at t_ns is due (no state change), and the
  // count once it is published.
  bool publish_due(std::int64_t t_ns) const {
    if (params_.publish_hz <= 0 || !has_first_pub_) return true;  // VINS-Mono only starts its clock at the first
    const double dt = 1e-9 * static_cast<double>(t_ns - first_pub_ns_);
    return std::round(pub_count_ / dt) <= params_.publish_hz;
  }
  void count_published(std::int64_t t_ns) {
    if (params_.publish_hz <= 0) return;
    if (!has_first_pub_) {  // roft also publishes this first frame
      has_first_pub_ = true;
      first_pub_ns_ = t_ns;
      pub_count_ = 1;
      return;
    }
    const double rate = pub_count_ / (1e-9 * static_cast<double>(t_ns - first_pub_ns_));
    if (std::abs(rate - params_.publish_hz) < 0.01 * params_.publish_hz) {
      first_pub_ns_ = t_ns;
      pub_count_ = 0;
    }
    ++pub_count_;
  }

  void drain(bool all = false) {
    while (!pending_.empty()) {
      const Pending& p = pending_.front();
      const std::int64_t t_imu = p.frame.timestamp_ns + static_cast<std::int64_t>(std::llround(estimator_.td() * 1e9));
      if (!all && (!has_imu_ || last_imu_ns_ < t_imu)) break;
      FrameRecord& rec = records_[p.record - first_record_];
      const auto t0 = Clock::now();
      const std::optional<estimator::State> s = estimator_.add_frame(p.frame);
      rec.estimate_ms = ms_since(t0);
      if constexpr (requires { estimator_.last_solve(); }) {  // estimator::SolveStats
        if (s) {
          const auto& st = estimator_.last_solve();
          rec.solve_features = st.features;
          rec.solve_reprojection_px = st.reprojection_median_px;
          rec.solve_imu_chi2 = st.imu_chi2_max;
          rec.solve_depth_m = st.depth_median_m;
          rec.solve_long_tracks = st.newest_long_tracks;
        }
      }
      if (s) {
        rec.estimated = true;
        states_.push_back(*s);
      }
      pending_.pop_front();
    }
  }

  struct Pending {
    std::size_t record;  // absolute index of the image (records_[record - first_record_])
    frontend::FeatureFrame frame;
  };

  Tracker& tracker_;
  Estimator& estimator_;
  OdometryParams params_;
  std::deque<Pending> pending_;
  std::vector<estimator::State> states_;
  std::deque<FrameRecord> records_;  // not yet taken; records_.front() is image first_record_
  std::size_t first_record_ = 0;
  bool has_imu_ = false, has_image_ = false, has_first_pub_ = false;
  std::int64_t last_imu_ns_ = 0, last_image_ns_ = 0, first_pub_ns_ = 0;
  int pub_count_ = 0;
};

}  // namespace roft::pipeline
