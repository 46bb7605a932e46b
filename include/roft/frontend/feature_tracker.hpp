// roft/frontend/feature_tracker.hpp — the robust feature tracker (the paper's Algorithm 1).
//
// FeatureTracker<Flow, Rejector, Detector, Camera>, all compile-time policies:
//   Flow      flow::FlowPolicy        (flow::RaftFlow<raft::RaftSmall>, flow::KltFlow)
//   Rejector  RejectorPolicy          (KdTreeMotionRejector, FundamentalRansacRejector, Both<A, B>)
//   Detector  DetectorPolicy          (GfttDetector)
//   Camera    camera::CameraModel       (camera::PinholeRadtan<double>, camera::Equidistant<double>)
//
// Per frame t (track(t_ns, image)):
//   0. with TrackerParams::hold_contrast_dn > 0, a frame without information is held: its contrast
//      above the noise (flow::image_contrast_dn: the pixels' standard deviation with the noise's,
//      flow::estimate_noise_dn, removed) is below hold_contrast_dn, as when the lights go off. It gets
//      no flow and no detection and emits no feature (stats().held); the next frame is tracked from the
//      last one not held, which RAFT's large displacements allow (VINS-Mono's KLT tracks every frame:
//      hold_contrast_dn 0);
//   1. optional CLAHE equalization (VINS-Mono's EQUALIZE: clip 3, 8x8 tiles);
//   2. flow from frame t-1 to t read at the features of t-1;
//   3. drop features the flow lost, that left the image (border_px), or that cannot be undistorted;
//   4. the rejector removes outliers among the rest;
//   5. survivors' track counts grow by one; sorted by track count (longest first, ties by id), a
//      feature within min_dist of an already kept one is dropped (VINS-Mono's setMask);
//   6. goodFeaturesToTrack tops up to max_cnt under the mask of the kept features (min_dist);
//   7. each feature is emitted with id, pixel, undistorted normalized point, velocity on the
//      normalized plane ((xy_t - xy_t-1) / dt, 1/s, t-1 the last frame not held; zero for new
//      features) and track count (frames seen in; held frames do not count).
// Nothing is dropped silently: stats() counts each reason for the last frame.
// If a policy throws inside track(), the tracker is left mid-frame (its Flow may be a frame ahead):
// construct a new one to go on.
#pragma once

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <string>
#include <vector>

#include "roft/camera/camera.hpp"
#include "roft/core/error.hpp"
#include "roft/flow/flow_policy.hpp"
#include "roft/flow/image_statistics.hpp"
#include "roft/frontend/detector.hpp"
#include "roft/frontend/feature_frame.hpp"
#include "roft/frontend/rejector.hpp"

namespace roft::frontend {

/// Settings of FeatureTracker; defaults are VINS-Mono's EuRoC configuration.
struct TrackerParams {
  int max_cnt = 150;         ///< features per frame after replenishment
  double min_dist = 30.0;    ///< minimum distance between features, pixels
  bool equalize = false;     ///< CLAHE before tracking and detection (VINS-Mono: on for EuRoC's KLT)
  double clahe_clip = 3.0;
  int clahe_tiles = 8;
  int border_px = 1;         ///< features must stay this far inside the image (VINS-Mono's BORDER_SIZE)
  cv::Mat mask;              ///< optional CV_8UC1 region of interest (0 = never place features), e.g. a fisheye mask
  /// DN: a frame whose contrast above its noise is below this is held (step 0 above); 0: every frame
  /// is tracked (VINS-Mono). 2 (roft_vio's RAFT default): less than one bit of the scene is left in
  /// the 8-bit image (docs/frontend.md section 10).
  double hold_contrast_dn = 0;
};

/// Why features left the tracker in the last frame.
struct TrackerStats {
  int previous = 0;         ///< features of frame t-1
  int lost_by_flow = 0;     ///< the flow backend had no estimate
  int left_image = 0;       ///< moved outside the border
  int not_undistorted = 0;  ///< the camera model could not unproject the pixel
  int rejected = 0;         ///< outliers of the rejector
  int too_close = 0;        ///< within min_dist of a longer track
  int outside_mask = 0;     ///< moved into the zero region of TrackerParams::mask
  int tracked = 0;          ///< carried into frame t
  int detected = 0;         ///< new features
  bool held = false;        ///< the frame was held (TrackerParams::hold_contrast_dn): nothing above counts
  double contrast_dn = -1;  ///< the frame's contrast above its noise, DN (flow::image_contrast_dn; -1: no hold)
  double noise_dn = -1;     ///< its noise, DN (flow::estimate_noise_dn; -1: no hold)
};

template <flow::FlowPolicy Flow, RejectorPolicy Rejector, DetectorPolicy Detector, camera::CameraModel Camera>
class FeatureTracker {
 public:
  FeatureTracker(Flow flow, Rejector rejector, Detector detector, Camera camera, const TrackerParams& params = {})
      : flow_(std::move(flow)), rejector_(std::move(rejector)), detector_(std::move(detector)),
        camera_(std::move(camera)), p_(params) {
    require(p_.max_cnt >= 1, "FeatureTracker: max_cnt must be >= 1");
    require(p_.min_dist >= 0 && p_.border_px >= 0, "FeatureTracker: min_dist and border_px must be >= 0");
    require(p_.mask.empty() || (p_.mask.type() == CV_8UC1 && p_.mask.cols == camera_.width() &&
                                p_.mask.rows == camera_.height()),
            "FeatureTracker: mask must be CV_8UC1 of the camera's size");
    require(!p_.equalize || (p_.clahe_clip > 0 && p_.clahe_tiles >= 1),
            "FeatureTracker: clahe_clip must be > 0 and clahe_tiles >= 1");
    require(std::isfinite(p_.hold_contrast_dn) && p_.hold_contrast_dn >= 0,
            "FeatureTracker: hold_contrast_dn must be finite and >= 0 (0: no hold)");
    p_.mask = p_.mask.clone();  // the caller's later edits must not leak in
    if (p_.equalize) clahe_ = cv::createCLAHE(p_.clahe_clip, cv::Size(p_.clahe_tiles, p_.clahe_tiles));
  }

  /// Tracks into the next image (8-bit gray, the camera's size); timestamps strictly increase. A held
  /// frame (TrackerParams::hold_contrast_dn) returns no feature and leaves the tracker as it was.
  FeatureFrame track(std::int64_t t_ns, const cv::Mat& raw) {
    require(!raw.empty() && raw.type() == CV_8UC1,
            "FeatureTracker: frame " + std::to_string(t_ns) + " is not an 8-bit single-channel image");
    require(raw.cols == camera_.width() && raw.rows == camera_.height(),
            "FeatureTracker: frame " + std::to_string(t_ns) + " is " + std::to_string(raw.cols) + "x" +
                std::to_string(raw.rows) + ", the camera is " + std::to_string(camera_.width()) + "x" +
                std::to_string(camera_.height()));
    require(!last_t_ || t_ns > *last_t_, "FeatureTracker: timestamp " + std::to_string(t_ns) +
                                             " does not follow the previous frame's " +
                                             std::to_string(last_t_ ? *last_t_ : 0));
    last_t_ = t_ns;
    stats_ = TrackerStats{};
    stats_.previous = static_cast<int>(tracks_.size());
    if (p_.hold_contrast_dn > 0) {
      stats_.noise_dn = flow::estimate_noise_dn(raw);
      stats_.contrast_dn = flow::image_contrast_dn(raw, stats_.noise_dn);
      if (stats_.contrast_dn < p_.hold_contrast_dn) {
        stats_.held = true;
        FeatureFrame held;
        held.timestamp_ns = t_ns;
        return held;
      }
    }
    last_raw_ = raw;
    const cv::Mat* img = &raw;
    if (clahe_) {
      clahe_->apply(raw, equalized_);
      img = &equalized_;
    }
    const std::size_t n = tracks_.size();
    prev_px_.resize(n);
    prev_xy_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      prev_px_[i] = tracks_[i].px;
      prev_xy_[i] = tracks_[i].xy;
    }
    if (!prev_t_) {
      flow_.reset(*img);
    } else {
      flow_out_.resize(n);
      ok_.assign(n, 0);
      flow_.track(*img, prev_px_, flow_out_, ok_);
    }
    cur_px_.resize(n);
    cur_xy_.assign(n, Eigen::Vector2d::Zero());
    inlier_.assign(n, 1);
    for (std::size_t i = 0; i < n; ++i) {
      cur_px_[i] = prev_px_[i] + flow_out_[i];
      if (!ok_[i]) {
        inlier_[i] = 0;
        ++stats_.lost_by_flow;
      } else if (!in_border(cur_px_[i])) {
        inlier_[i] = 0;
        ++stats_.left_image;
      } else if (!undistort(cur_px_[i], cur_xy_[i])) {
        inlier_[i] = 0;
        ++stats_.not_undistorted;
      }
    }
    const int before = count(inlier_);
    rejector_.reject(MotionPairs{prev_px_, cur_px_, prev_xy_, cur_xy_}, inlier_);
    stats_.rejected = before - count(inlier_);

    // Survivors, longest tracks first (ties: older ids first), thinned to min_dist.
    order_.clear();
    for (std::size_t i = 0; i < n; ++i)
      if (inlier_[i]) order_.push_back(i);
    std::stable_sort(order_.begin(), order_.end(),
                     [&](std::size_t a, std::size_t b) { return tracks_[a].count > tracks_[b].count; });
    mask_.create(camera_.height(), camera_.width(), CV_8UC1);
    mask_.setTo(255);
    const double dt = prev_t_ ? 1e-9 * static_cast<double>(t_ns - *prev_t_) : 0.0;
    FeatureFrame out;
    out.timestamp_ns = t_ns;
    next_tracks_.clear();
    for (std::size_t i : order_) {
      const cv::Point c(static_cast<int>(std::lround(cur_px_[i].x())), static_cast<int>(std::lround(cur_px_[i].y())));
      if (!p_.mask.empty() && p_.mask.at<std::uint8_t>(c) == 0) {
        ++stats_.outside_mask;
        continue;
      }
      if (mask_.at<std::uint8_t>(c) == 0) {
        ++stats_.too_close;
        continue;
      }
      cv::circle(mask_, c, static_cast<int>(p_.min_dist), 0, -1);
      Track t = tracks_[i];
      t.px = cur_px_[i];
      t.xy = cur_xy_[i];
      t.count += 1;
      next_tracks_.push_back(t);
      out.features.push_back(observation(t, (cur_xy_[i] - prev_xy_[i]) / dt));
    }
    stats_.tracked = static_cast<int>(next_tracks_.size());
    if (!p_.mask.empty()) mask_.setTo(0, p_.mask == 0);

    const int wanted = p_.max_cnt - static_cast<int>(next_tracks_.size());
    if (wanted > 0) {
      detector_.detect(*img, mask_, wanted, p_.min_dist, detected_);
      for (const Eigen::Vector2f& px : detected_) {
        Eigen::Vector2d xy;
        if (!in_border(px) || !undistort(px, xy)) continue;
        const Track t{next_id_++, px, xy, 1};
        next_tracks_.push_back(t);
        out.features.push_back(observation(t, Eigen::Vector2d::Zero()));
        ++stats_.detected;
      }
    }
    std::swap(tracks_, next_tracks_);
    prev_t_ = t_ns;
    return out;
  }

  const TrackerStats& stats() const { return stats_; }
  const TrackerParams& params() const { return p_; }
  const Camera& camera() const { return camera_; }
  Flow& flow() { return flow_; }
  Rejector& rejector() { return rejector_; }
  /// The image the last frame not held was tracked on (equalized if `equalize`).
  const cv::Mat& last_image() const { return p_.equalize ? equalized_ : last_raw_; }

 private:
  struct Track {
    int id;
    Eigen::Vector2f px;
    Eigen::Vector2d xy;
    int count;
  };

  bool in_border(const Eigen::Vector2f& p) const {
    const long x = std::lround(p.x()), y = std::lround(p.y());
    const long b = p_.border_px;
    return x >= b && y >= b && x < camera_.width() - b && y < camera_.height() - b;
  }
  bool undistort(const Eigen::Vector2f& px, Eigen::Vector2d& xy) const {
    using S = typename Camera::Scalar;
    Eigen::Matrix<S, 3, 1> xyz1;
    if (!camera_.unproject(Eigen::Matrix<S, 2, 1>(S(px.x()), S(px.y())), xyz1)) return false;
    xy = Eigen::Vector2d(double(xyz1.x()), double(xyz1.y()));
    return std::isfinite(xy.x()) && std::isfinite(xy.y());
  }
  static int count(const std::vector<std::uint8_t>& v) { return static_cast<int>(std::count(v.begin(), v.end(), 1)); }
  static FeatureObservation observation(const Track& t, const Eigen::Vector2d& velocity) {
    FeatureObservation o;
    o.id = t.id;
    o.uv = t.px.template cast<double>();
    o.xyz1 = Eigen::Vector3d(t.xy.x(), t.xy.y(), 1.0);
    o.velocity = velocity;
    o.track_count = t.count;
    return o;
  }

  Flow flow_;
  Rejector rejector_;
  Detector detector_;
  Camera camera_;
  TrackerParams p_;
  cv::Ptr<cv::CLAHE> clahe_;
  cv::Mat equalized_, last_raw_, mask_;
  std::optional<std::int64_t> prev_t_;  ///< the last frame tracked (not held)
  std::optional<std::int64_t> last_t_;  ///< the last frame seen
  int next_id_ = 0;
  std::vector<Track> tracks_, next_tracks_;
  std::vector<Eigen::Vector2f> prev_px_, cur_px_, flow_out_, detected_;
  std::vector<Eigen::Vector2d> prev_xy_, cur_xy_;
  std::vector<std::uint8_t> ok_, inlier_;
  std::vector<std::size_t> order_;
  TrackerStats stats_;
};

}  // namespace roft::frontend
