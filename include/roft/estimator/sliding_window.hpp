// roft/estimator/sliding_window.hpp — VINS-Mono's sliding-window monocular-inertial estimator
// (estimator.cpp: processIMU, processImage, initialStructure, optimization, slideWindow,
// failureDetection), assembled from roft's building blocks.
//
// Frames and units: W is the world (gravity g_w = (0, 0, -g_norm), yaw fixed by the initialization
// so that the first window frame has yaw 0 and sits at the origin), B the body (IMU), C the camera,
// T_b_c the camera in the body. Positions in metres, velocities in m/s (in W), biases in m/s² and
// rad/s, times in nanoseconds (ImuSample::t_ns, FeatureFrame::timestamp_ns), td in seconds
// (t_imu = t_cam + td).
//
// The window holds N + 1 frames, index 0 (oldest) .. N (newest), as VINS-Mono's frame_count.
// Per frame (add_frame):
//   1. IMU: the buffered samples up to the frame time t = timestamp + td are consumed, a sample is
//      linearly interpolated at t (VINS-Mono's estimator_node), and everything since the previous
//      frame goes into that frame's ImuPreintegration pre_[k] (from k - 1 to k), linearized at the
//      previous frame's biases; the new state is propagated from the previous one with it (the
//      initial guess). A frame with no IMU after its time (or none before it) is dropped (Event
//      FrameDropped): the caller must add the IMU up to the frame first.
//   2. Features go to FeatureManager<N>; its parallax test decides the marginalization: keyframe →
//      OLD (marginalize frame 0), otherwise SECOND_NEW (drop frame N - 1).
//   3. Not initialized: when the window is full, try initialize() (SfM + visual-inertial
//      alignment over the window's frames, or with init_all_frames over every frame since the
//      last marginalized oldest, kept in init_frames_ and localized by PnP; Event Initialized or InitFailed
//      with the reason) if the last attempt is
//      more than init_attempt_spacing_ns old (VINS-Mono: 0.1 s), then slide. Initialized: triangulate
//      new features, optimize (Ceres), marginalize, detect failures (Event Reset, everything
//      cleared, initialization starts again), slide, remove features with negative depth, and return
//      the newest frame's state.
//   4. After a gap in the images (EstimatorParams::vision_gap_s, roft's addition): the tracks across it
//      are checked against the IMU after the solve and restarted if it contradicts them (Event
//      VisionGap), and too few tracked features is not a failure (docs/robustness.md).
//
// Parameter blocks (architecture.md, "The estimator's conventions"): pose [p_w_b, q_w_b (xyzw)] on
// PoseManifold, speed-bias [v_w, ba, bg], extrinsic [p_b_c, q_b_c] on PoseManifold, td [s], inverse
// depths [1/m] in the anchor camera. The parameter blocks live in this object (fixed addresses), which
// is why it can neither be copied nor moved: the marginalization prior refers to them by address.
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/internal/eigen_threads.hpp"
#include "roft/core/internal/quantile.hpp"
#include "roft/core/measurements.hpp"
#include "roft/core/so3.hpp"
#include "roft/estimator/feature_manager.hpp"
#include "roft/estimator/gauge.hpp"
#include "roft/estimator/imu_factor.hpp"
#include "roft/estimator/imu_noise.hpp"
#include "roft/estimator/imu_preintegration.hpp"
#include "roft/estimator/initial_alignment.hpp"
#include "roft/estimator/initial_sfm.hpp"
#include "roft/estimator/marginalization.hpp"
#include "roft/estimator/pose_manifold.hpp"
#include "roft/estimator/projection_factor.hpp"
#include "roft/estimator/window_types.hpp"
#include "roft/frontend/feature_frame.hpp"

namespace roft::estimator {

template <int N = 10>
class SlidingWindow {
  static_assert(N >= 4, "SlidingWindow: the window needs at least 5 frames");

 public:
  static constexpr int window_size = N;

  explicit SlidingWindow(EstimatorParams params) : params_(std::move(params)), features_(fm_options(params_)) {
    params_.noise.g_norm = params_.g_norm;
    params_.noise.validate();
    require(params_.T_b_c.matrix().allFinite(), "SlidingWindow: T_b_c is not finite");
    require(params_.max_num_iterations > 0 && params_.max_solver_time > 0,
            "SlidingWindow: max_num_iterations and max_solver_time must be > 0");
    require(params_.max_init_frames >= N + 1, "SlidingWindow: max_init_frames must be >= N + 1");
    if (!(params_.pixel_sigma > 0 && params_.focal_length > 0 && std::isfinite(params_.focal_length / params_.pixel_sigma)))
      throw Error("SlidingWindow: pixel_sigma and focal_length must be > 0 and finite, got pixel_sigma " +
                  std::to_string(params_.pixel_sigma) + ", focal_length " + std::to_string(params_.focal_length));
    clear_state();
  }
  SlidingWindow(const SlidingWindow&) = delete;
  SlidingWindow& operator=(const SlidingWindow&) = delete;

  /// Buffers an IMU sample; timestamps must increase strictly (roft::Error otherwise).
  void add_imu(const ImuSample& s) {
    const std::int64_t last = !imu_.empty() ? imu_.back().t_ns : (has_last_imu_ ? last_imu_t_ : INT64_MIN);
    if (!(s.t_ns > last)) {
      throw Error("SlidingWindow::add_imu: timestamp " + std::to_string(s.t_ns) + " ns is not after the previous " +
                  std::to_string(last) + " ns (strictly increasing timestamps expected)");
    }
    require(s.acc.allFinite() && s.gyro.allFinite(), "SlidingWindow::add_imu: non-finite sample");
    imu_.push_back(s);
  }

  /// Processes one frame (see the top of the file); the newest state once initialized, else nullopt.
  std::optional<State> add_frame(const frontend::FeatureFrame& frame) {
    const roft::internal::ScopedEigenThreads eigen_threads(params_.eigen_threads);
    const std::int64_t t_f = frame.timestamp_ns + static_cast<std::int64_t>(std::llround(td_[0] * 1e9));
    std::vector<ImuPreintegration::Sample> steps;
    if (!consume_imu(t_f, steps)) {
      record(frame.timestamp_ns, Event::Kind::FrameDropped, "no IMU sample before and after the frame time");
      return std::nullopt;
    }
    const int k = frame_count_;
    after_gap_ = k > 0 && params_.vision_gap_s > 0 &&
                 1e-9 * static_cast<double>(frame.timestamp_ns - t_ns_[k - 1]) > params_.vision_gap_s;
    gap_restarted_ = false;
    t_ns_[k] = frame.timestamp_ns;
    if (k == 0) {
      pre_[0].reset();
    } else {
      const Eigen::Map<const Eigen::Vector3d> ba(sb_[k - 1] + 3), bg(sb_[k - 1] + 6);
      ImuPreintegration pre(steps_first_acc_, steps_first_gyr_, ba, bg, params_.noise);
      for (const auto& s : steps) pre.push_back(s.dt, s.acc, s.gyr);
      pre_[k] = std::move(pre);
      propagate(k);
      predicted_p_ = Eigen::Map<const Eigen::Vector3d>(pose_[k]);  // the jump checks' reference after a gap
      predicted_q_ = Eigen::Map<const Eigen::Quaterniond>(pose_[k] + 3);
      // Without an IMU factor over the gap nothing would hold the frame: VINS-Mono's checks.
      if (after_gap_ && !gets_imu_factor(*pre_[k])) after_gap_ = false;
    }
    bool keyframe = true;
    try {
      keyframe = features_.add_frame(k, frame, td_[0]);
    } catch (const Error& e) {
      reset(frame.timestamp_ns, std::string("bad feature frame: ") + e.what());
      return std::nullopt;
    }
    marginalize_old_ = keyframe;
    if (!keyframe && params_.keep_imu_chain && k >= 2 && pre_[k] && pre_[k - 1] &&
        pre_[k - 1]->sum_dt() + pre_[k]->sum_dt() > params_.max_imu_factor_dt)
      marginalize_old_ = true;  // dropping frame k - 1 would leave no IMU factor to frame k
    if (!initialized_ && params_.init_all_frames) add_init_frame(frame, k);

    if (!initialized_) {
      if (k < N) {
        ++frame_count_;
        return std::nullopt;
      }
      // VINS-Mono tries when more than 0.1 s passed since the last try (initial_timestamp): at 20 Hz every third frame.
      if (has_init_attempt_ && frame.timestamp_ns - last_init_attempt_ns_ <= params_.init_attempt_spacing_ns) {
        slide();
        return std::nullopt;
      }
      has_init_attempt_ = true;
      last_init_attempt_ns_ = frame.timestamp_ns;
      if (initialize(frame.timestamp_ns)) {
        initialized_ = true;
        record(frame.timestamp_ns, Event::Kind::Initialized, init_summary_);
        if (!solve_and_check(frame.timestamp_ns)) return std::nullopt;
        const State out = state(N);
        slide();
        features_.remove_failures();
        return out;
      }
      slide();
      return std::nullopt;
    }
    if (!solve_and_check(frame.timestamp_ns)) return std::nullopt;
    const State out = state(N);
    slide();
    features_.remove_failures();
    return out;
  }

  const std::vector<Event>& events() const { return events_; }
  bool initialized() const { return initialized_; }
  int frame_count() const { return frame_count_; }
  const SolveStats& last_solve() const { return stats_; }
  const EstimatorParams& params() const { return params_; }
  const FeatureManager<N>& features() const { return features_; }
  /// The state of window frame k (0 .. frame_count()).
  State state(int k) const {
    State s;
    s.t_ns = t_ns_[k];
    s.p_w_b = Eigen::Map<const Eigen::Vector3d>(pose_[k]);
    s.q_w_b = Eigen::Map<const Eigen::Quaterniond>(pose_[k] + 3);
    s.v_w = Eigen::Map<const Eigen::Vector3d>(sb_[k]);
    s.ba = Eigen::Map<const Eigen::Vector3d>(sb_[k] + 3);
    s.bg = Eigen::Map<const Eigen::Vector3d>(sb_[k] + 6);
    return s;
  }
  /// The camera-IMU extrinsic and time offset estimates.
  Eigen::Isometry3d T_b_c() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Map<const Eigen::Quaterniond>(ex_ + 3).toRotationMatrix();
    T.translation() = Eigen::Map<const Eigen::Vector3d>(ex_);
    return T;
  }
  double td() const { return td_[0]; }
  /// The last successful initialization: gravity in the SfM frame l, scale, gyroscope bias, and the
  /// body poses and velocities in l of the frames it aligned (EstimatorParams::init_all_frames: every
  /// frame after the last marginalized oldest, else the window's; the first at the origin), whose timestamps (ns) are
  /// last_alignment_frames() (index k of q_l_b / p_l_b / v_l is its frame k).
  const AlignmentResult& last_alignment() const { return alignment_; }
  const std::vector<std::int64_t>& last_alignment_frames() const { return alignment_t_ns_; }

 private:
  using Clock = std::chrono::steady_clock;

  static Eigen::Map<Eigen::Vector3d> mv3(double* d) { return Eigen::Map<Eigen::Vector3d>(d); }
  static Eigen::Map<Eigen::Quaterniond> mq(double* d) { return Eigen::Map<Eigen::Quaterniond>(d); }

  static FeatureManagerOptions fm_options(const EstimatorParams& p) {
    FeatureManagerOptions o = p.features;
    o.focal_length = p.focal_length;
    o.keyframe_parallax = p.keyframe_parallax;
    return o;
  }

  void record(std::int64_t t, Event::Kind kind, std::string what) { events_.push_back({t, kind, std::move(what)}); }

  // ---- IMU -----------------------------------------------------------------------------------
  /// Moves the integration state (last_imu_*) to t_f, collecting the steps; false (nothing consumed)
  /// if the buffer does not reach t_f or the frame is not after the integration state.
  bool consume_imu(std::int64_t t_f, std::vector<ImuPreintegration::Sample>& steps) {
    if (imu_.empty() || imu_.back().t_ns < t_f) return false;
    if (has_last_imu_ && t_f <= last_imu_t_) return false;
    if (!has_last_imu_) {
      if (imu_.front().t_ns > t_f) return false;
      while (imu_.size() >= 2 && imu_[1].t_ns <= t_f) imu_.pop_front();
      set_last(imu_.front().t_ns, imu_.front().acc, imu_.front().gyro);
      imu_.pop_front();
    }
    steps_first_acc_ = last_acc_;
    steps_first_gyr_ = last_gyr_;
    while (!imu_.empty() && imu_.front().t_ns <= t_f) {
      const ImuSample& s = imu_.front();
      steps.push_back({1e-9 * static_cast<double>(s.t_ns - last_imu_t_), s.acc, s.gyro});
      set_last(s.t_ns, s.acc, s.gyro);
      imu_.pop_front();
    }
    if (last_imu_t_ < t_f) {  // interpolate at the frame time; the next sample stays buffered
      const ImuSample& s = imu_.front();
      const double w = static_cast<double>(t_f - last_imu_t_) / static_cast<double>(s.t_ns - last_imu_t_);
      const Eigen::Vector3d acc = (1 - w) * last_acc_ + w * s.acc, gyr = (1 - w) * last_gyr_ + w * s.gyro;
      steps.push_back({1e-9 * static_cast<double>(t_f - last_imu_t_), acc, gyr});
      set_last(t_f, acc, gyr);
    }
    return true;
  }
  void set_last(std::int64_t t, const Eigen::Vector3d& acc, const Eigen::Vector3d& gyr) {
    last_imu_t_ = t;
    last_acc_ = acc;
    last_gyr_ = gyr;
    has_last_imu_ = true;
  }

  /// The state of frame k from frame k - 1 and pre_[k] (the preintegration's midpoint integration).
  void propagate(int k) {
    const ImuPreintegration& pre = *pre_[k];
    const Eigen::Map<const Eigen::Vector3d> p(pose_[k - 1]), v(sb_[k - 1]), ba(sb_[k - 1] + 3), bg(sb_[k - 1] + 6);
    const Eigen::Map<const Eigen::Quaterniond> q(pose_[k - 1] + 3);
    const double T = pre.sum_dt();
    const Eigen::Vector3d g = params_.noise.gravity_w();
    mv3(pose_[k]) = p + v * T + 0.5 * g * T * T + q * pre.corrected_delta_p(ba, bg);
    mq(pose_[k] + 3) = (q * pre.corrected_delta_q(bg)).normalized();
    mv3(sb_[k]) = v + g * T + q * pre.corrected_delta_v(ba, bg);
    for (int i = 3; i < 9; ++i) sb_[k][i] = sb_[k - 1][i];
  }

  // ---- initialization ------------------------------------------------------------------------
  /// A frame kept for the initialization (init_all_frames): its normalized points and the
  /// preintegration from the previous kept frame (none for the first after a reset).
  struct InitFrame {
    std::int64_t t_ns = 0;
    std::vector<std::pair<int, Eigen::Vector2d>> points;
    std::optional<ImuPreintegration> pre;
  };

  /// Appends window frame k (just added) to init_frames_; beyond max_init_frames the oldest frame
  /// outside the window is dropped (older than the window) or merged into its successor.
  void add_init_frame(const frontend::FeatureFrame& frame, int k) {
    InitFrame f;
    f.t_ns = frame.timestamp_ns;
    f.points.reserve(frame.features.size());
    for (const auto& o : frame.features) f.points.emplace_back(o.id, (o.xyz1 / o.xyz1.z()).template head<2>());
    if (k > 0 && !init_frames_.empty()) f.pre = pre_[k];
    init_frames_.push_back(std::move(f));
    if (static_cast<int>(init_frames_.size()) <= params_.max_init_frames) return;
    int w = 0;
    for (std::size_t i = 0; i + 1 < init_frames_.size(); ++i) {
      while (w < k && t_ns_[w] < init_frames_[i].t_ns) ++w;
      if (t_ns_[w] == init_frames_[i].t_ns) continue;  // a window frame
      if (i == 0) {  // before the window's oldest: dropped (its successor's preintegration is then unused)
        init_frames_.pop_front();
        return;
      }
      InitFrame& next = init_frames_[i + 1];
      require(init_frames_[i].pre.has_value() && next.pre.has_value(),
              "SlidingWindow: an initialization frame without its preintegration (internal)");
      ImuPreintegration merged = *init_frames_[i].pre;
      for (const auto& s : next.pre->samples()) merged.push_back(s.dt, s.acc, s.gyr);
      next.pre = std::move(merged);
      init_frames_.erase(init_frames_.begin() + static_cast<std::ptrdiff_t>(i));
      return;
    }
  }

  bool initialize(std::int64_t t) {
    std::vector<SfmFeature> sfm;
    for (const auto& [id, tr] : features_.tracks()) {
      SfmFeature f;
      f.id = id;
      for (int k = tr.start_frame; k <= tr.end_frame(); ++k) f.obs[k] = tr.at(k).point.template head<2>();
      sfm.push_back(std::move(f));
    }
    std::string why;
    const auto fail = [&](const std::string& w) {
      record(t, Event::Kind::InitFailed, w);
      return false;
    };
    std::optional<RelativePose> rel;
    SfmResult sr;
    try {
      rel = relative_pose(sfm, N + 1, params_.sfm, &why);
      if (!rel) return fail("sfm: " + why);
      sr = global_sfm(sfm, N + 1, *rel, params_.sfm);
    } catch (const std::exception& e) {
      return fail(std::string("sfm: ") + e.what());
    }
    if (!sr.ok) return fail("sfm: " + sr.why);
    // The frames to align: the window's, or (init_all_frames) every frame after the last marginalized oldest,
    // those outside the window localized by PnP. window_index[k]: window frame k's index among them.
    std::vector<Eigen::Quaterniond> q_l_c;
    std::vector<Eigen::Vector3d> p_l_c;
    std::vector<ImuPreintegration> pre;
    std::vector<std::int64_t> frame_t;
    std::array<std::size_t, N + 1> window_index{};
    if (!params_.init_all_frames) {
      q_l_c = sr.q_l_c;
      p_l_c = sr.p_l_c;
      for (int k = 1; k <= N; ++k) pre.push_back(*pre_[k]);
      for (int k = 0; k <= N; ++k) window_index[static_cast<std::size_t>(k)] = static_cast<std::size_t>(k), frame_t.push_back(t_ns_[k]);
    } else {
      if (init_frames_.empty() || init_frames_.front().t_ns > t_ns_[0] || init_frames_.back().t_ns != t_ns_[N])
        return fail("internal: the initialization frames do not span the window");
      int w = 0, matched = 0;
      for (std::size_t i = 0; i < init_frames_.size(); ++i) {
        const InitFrame& f = init_frames_[i];
        while (w < N && t_ns_[w] < f.t_ns) ++w;  // the first window frame at or after f
        if (t_ns_[w] == f.t_ns) {
          window_index[static_cast<std::size_t>(w)] = i;
          ++matched;
          q_l_c.push_back(sr.q_l_c[static_cast<std::size_t>(w)]);
          p_l_c.push_back(sr.p_l_c[static_cast<std::size_t>(w)]);
        } else {
          std::string lw;
          const std::optional<CameraPoseL> c = localize_frame(
              sfm, f.points, {sr.q_l_c[static_cast<std::size_t>(w)], sr.p_l_c[static_cast<std::size_t>(w)]}, params_.sfm, &lw);
          if (!c) return fail("sfm: the frame at " + std::to_string(f.t_ns) + " ns outside the window: " + lw);
          q_l_c.push_back(c->q_l_c);
          p_l_c.push_back(c->p_l_c);
        }
        if (i > 0) {
          if (!f.pre) return fail("internal: an initialization frame has no preintegration");
          pre.push_back(*f.pre);
        }
        frame_t.push_back(f.t_ns);
      }
      if (matched != N + 1) return fail("internal: a window frame is missing from the initialization frames");
    }
    AlignmentResult ar;
    try {
      ar = visual_inertial_alignment(q_l_c, p_l_c, pre, params_.T_b_c, params_.g_norm, params_.alignment);
    } catch (const std::exception& e) {
      return fail(std::string("alignment: ") + e.what());
    }
    if (!ar.ok) return fail("alignment: " + ar.why);

    // W from l: gravity to -z, then the yaw of window frame 0 to zero, its position the origin.
    Eigen::Matrix3d R_w_l = Eigen::Quaterniond::FromTwoVectors(ar.g_l.normalized(), -Eigen::Vector3d::UnitZ())
                                .toRotationMatrix();
    const Eigen::Matrix3d R0 = R_w_l * ar.q_l_b[window_index[0]].toRotationMatrix();
    const Eigen::Vector3d p0 = ar.p_l_b[window_index[0]];
    R_w_l = Eigen::AngleAxisd(-std::atan2(R0(1, 0), R0(0, 0)), Eigen::Vector3d::UnitZ()).toRotationMatrix() * R_w_l;
    const Eigen::Quaterniond q_w_l(R_w_l);
    for (int k = 0; k <= N; ++k) {
      const std::size_t i = window_index[static_cast<std::size_t>(k)];
      mv3(pose_[k]) = R_w_l * (ar.p_l_b[i] - p0);
      mq(pose_[k] + 3) = (q_w_l * ar.q_l_b[i]).normalized();
      mv3(sb_[k]) = R_w_l * ar.v_l[i];
      mv3(sb_[k] + 3).setZero();
      mv3(sb_[k] + 6) = ar.bg;
    }
    for (int k = 1; k <= N; ++k) pre_[k]->repropagate(Eigen::Vector3d::Zero(), ar.bg);  // ba = 0, as the alignment
    init_frames_.clear();
    // Features: all depths from the metric poses.
    std::vector<int> ids;
    for (const auto& [id, tr] : features_.tracks()) ids.push_back(id);
    for (int id : ids) features_.set_depth(id, -1, DepthStatus::None);
    const TriangulationStats ts = triangulate_all(true);
    alignment_ = ar;
    alignment_t_ns_ = frame_t;
    init_summary_ = "scale " + std::to_string(ar.scale) + " (relative std " + std::to_string(ar.scale_rel_std) +
                    ", alignment residual rms " + std::to_string(ar.residual_rms) + ") over " +
                    std::to_string(frame_t.size()) + " frames, bg (" + std::to_string(ar.bg.x()) + ", " +
                    std::to_string(ar.bg.y()) + ", " + std::to_string(ar.bg.z()) + ") rad/s, " +
                    std::to_string(ts.triangulated) + " features triangulated, " + std::to_string(ts.default_depth) +
                    " at the default depth";
    last_p_ = Eigen::Map<const Eigen::Vector3d>(pose_[N]);
    last_q_ = Eigen::Map<const Eigen::Quaterniond>(pose_[N] + 3);
    predicted_p_ = last_p_;  // the prediction before the initialization was in no world frame
    predicted_q_ = last_q_;
    return true;
  }

  TriangulationStats triangulate_all(bool all) {
    std::vector<Eigen::Vector3d> p(N + 1);
    std::vector<Eigen::Quaterniond> q(N + 1);
    for (int k = 0; k <= frame_count_; ++k) {
      p[static_cast<std::size_t>(k)] = Eigen::Map<const Eigen::Vector3d>(pose_[k]);
      q[static_cast<std::size_t>(k)] = Eigen::Map<const Eigen::Quaterniond>(pose_[k] + 3);
    }
    return features_.triangulate(p, q, Eigen::Map<const Eigen::Vector3d>(ex_),
                                 Eigen::Map<const Eigen::Quaterniond>(ex_ + 3), all);
  }

  // ---- optimization and marginalization ------------------------------------------------------
  bool solve_and_check(std::int64_t t) {
    try {
      triangulate_all(false);
      optimize();
    } catch (const std::exception& e) {
      reset(t, std::string("solver error: ") + e.what());
      return false;
    }
    const std::string why = failure();
    if (!why.empty()) {
      reset(t, why);
      return false;
    }
    last_p_ = Eigen::Map<const Eigen::Vector3d>(pose_[N]);
    last_q_ = Eigen::Map<const Eigen::Quaterniond>(pose_[N] + 3);
    return true;
  }

  void optimize() {
    // After a gap in the images (vision_gap_s), the values before the solve, to solve again from them
    // if the tracks across the gap are restarted.
    const bool check_gap = after_gap_ && !gap_restarted_ && frame_count_ > 0;
    double pose0[N + 1][7], sb0[N + 1][9], ex0[7], td0[1];
    if (check_gap) {
      std::memcpy(pose0, pose_, sizeof pose_);
      std::memcpy(sb0, sb_, sizeof sb_);
      std::memcpy(ex0, ex_, sizeof ex_);
      std::memcpy(td0, td_, sizeof td_);
    }
    const auto t0 = Clock::now();
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    std::shared_ptr<ceres::LossFunction> loss;
    if (params_.loss == EstimatorParams::Loss::Huber)
      loss = std::make_shared<ceres::HuberLoss>(params_.loss_scale);
    else
      loss = std::make_shared<ceres::CauchyLoss>(params_.loss_scale);

    for (int k = 0; k <= N; ++k) {
      problem.AddParameterBlock(pose_[k], 7, &manifold_);
      problem.AddParameterBlock(sb_[k], 9);
    }
    problem.AddParameterBlock(ex_, 7, &manifold_);
    if (!params_.estimate_extrinsic) problem.SetParameterBlockConstant(ex_);
    problem.AddParameterBlock(td_, 1);
    if (!params_.estimate_td) problem.SetParameterBlockConstant(td_);
    Eigen::Quaterniond q0_before(Eigen::Map<const Eigen::Quaterniond>(pose_[0] + 3));
    const Eigen::Vector3d p0_before = Eigen::Map<const Eigen::Vector3d>(pose_[0]);

    int blocks = 0;
    if (prior_) {
      problem.AddResidualBlock(prior_.get(), nullptr, prior_blocks_);
      ++blocks;
    }
    std::array<std::shared_ptr<ImuFactor>, N + 1> imu;
    for (int k = 1; k <= N; ++k) {
      ImuPreintegration& pre = *pre_[k];
      const Eigen::Map<const Eigen::Vector3d> ba(sb_[k - 1] + 3), bg(sb_[k - 1] + 6);
      if (pre.bias_moved_far(ba, bg)) pre.repropagate(ba, bg);
      if (!gets_imu_factor(pre)) continue;
      imu[static_cast<std::size_t>(k)] = std::make_shared<ImuFactor>(pre, params_.noise.gravity_w());
      problem.AddResidualBlock(imu[static_cast<std::size_t>(k)].get(), nullptr, pose_[k - 1], sb_[k - 1], pose_[k],
                               sb_[k]);
      ++blocks;
    }
    // Features: the inverse depths of FeatureManager::optimized_ids(), in its order.
    Eigen::VectorXd inv = features_.inverse_depths();
    struct Proj {
      std::shared_ptr<ProjectionTdFactor> f;
      int i, j;
      Eigen::Index feature;
    };
    std::vector<Proj> proj;
    Eigen::Index fi = 0;
    for (const auto& [id, tr] : features_.tracks()) {
      if (!FeatureManager<N>::solvable(tr) || !tr.has_depth()) continue;
      const FeaturePerFrame& oi = tr.at(tr.start_frame);
      for (int j = tr.start_frame + 1; j <= tr.end_frame(); ++j) {
        const FeaturePerFrame& oj = tr.at(j);
        auto f = std::make_shared<ProjectionTdFactor>(oi.point, oj.point, oi.velocity, oj.velocity, oi.td, oj.td,
                                                      params_.focal_length / params_.pixel_sigma);
        problem.AddResidualBlock(f.get(), loss.get(), pose_[tr.start_frame], pose_[j], ex_, &inv[fi], td_);
        proj.push_back({std::move(f), tr.start_frame, j, fi});
        ++blocks;
      }
      ++fi;
    }

    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_SCHUR;
    so.trust_region_strategy_type = ceres::DOGLEG;
    so.max_num_iterations = params_.max_num_iterations;
    so.max_solver_time_in_seconds = params_.max_solver_time;
    so.num_threads = 1;
    so.minimizer_progress_to_stdout = false;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (check_gap && imu[static_cast<std::size_t>(frame_count_)]) {
      // The IMU factor over the gap, and the tracks across it (every projection into the newest frame:
      // a track new in it has no residual yet), at the solved values (r^T r is unchanged by the gauge
      // fix below).
      const int k = frame_count_;
      constexpr double kFailed = std::numeric_limits<double>::infinity();  // an evaluation that failed
      const double imu_chi2 = imu_factor_chi2(*imu[static_cast<std::size_t>(k)], k).value_or(kFailed);
      std::vector<double> track_px;
      for (const Proj& pr : proj)
        if (pr.j == k) track_px.push_back(reprojection_error_px(pr, inv).value_or(kFailed));
      const double tracks_px = track_px.empty() ? 0.0 : roft::internal::quantile(track_px, 0.5);
      if (!(imu_chi2 <= params_.max_gap_imu_chi2) || !(tracks_px <= params_.max_gap_track_px)) {
        std::memcpy(pose_, pose0, sizeof pose_);
        std::memcpy(sb_, sb0, sizeof sb_);
        std::memcpy(ex_, ex0, sizeof ex_);
        std::memcpy(td_, td0, sizeof td_);
        const int n = features_.restart_tracks_at(k);
        gap_restarted_ = true;
        marginalize_old_ = true;  // the frame shares no feature with the window now: a keyframe
        char what[300];
        std::snprintf(what, sizeof what,
                      "%.2f s after the previous frame: the IMU contradicts the tracks across the gap (IMU factor r^T r "
                      "%.1f, limit %.1f; the tracks' median reprojection error %.1f px, limit %.1f), %d restarted",
                      1e-9 * static_cast<double>(t_ns_[k] - t_ns_[k - 1]), imu_chi2, params_.max_gap_imu_chi2,
                      tracks_px, params_.max_gap_track_px, n);
        record(t_ns_[k], Event::Kind::VisionGap, what);
        const double first_solve_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        triangulate_all(false);
        optimize();  // once: gap_restarted_ is set (this problem is not used again)
        stats_.solve_ms += first_solve_ms;
        return;
      }
    }

    // Write back: unit quaternions; without a prior the gauge (yaw and position of frame 0) is free:
    // keep frame 0's yaw and position (VINS-Mono's double2vector). The yaw kept is frame 0's turn about
    // gravity (estimator/gauge.hpp; VINS-Mono differences Euler yaws, which with EuRoC's body-x-up IMU
    // turned the window with every tilt change: a 30-minute run drifted 170 deg in yaw by 7 minutes,
    // docs/robustness.md section 6).
    for (int k = 0; k <= N; ++k) Eigen::Map<Eigen::Quaterniond>(pose_[k] + 3).normalize();
    mq(ex_ + 3).normalize();
    {
      const double dyaw = turn_about_gravity(q0_before, Eigen::Map<const Eigen::Quaterniond>(pose_[0] + 3));
      const Eigen::Quaterniond rot(Eigen::AngleAxisd(dyaw, Eigen::Vector3d::UnitZ()));
      const Eigen::Vector3d p0_after = Eigen::Map<const Eigen::Vector3d>(pose_[0]);
      for (int k = 0; k <= N; ++k) {
        Eigen::Map<Eigen::Vector3d> p(pose_[k]), v(sb_[k]);
        Eigen::Map<Eigen::Quaterniond> q(pose_[k] + 3);
        p = rot * (p - p0_after) + p0_before;
        q = (rot * q).normalized();
        v = rot * v;
      }
    }
    features_.set_inverse_depths(inv);
    const auto t1 = Clock::now();

    // Marginalization, at the values just written.
    const std::shared_ptr<const ceres::LossFunction> loss_c = loss;
    stats_.prior_dim = 0;
    if (!params_.marginalize) {
      prior_.reset();
      prior_blocks_.clear();
    } else if (marginalize_old_) {
      auto info = std::make_unique<MarginalizationInfo>();
      if (prior_) {
        std::vector<int> drop;
        for (std::size_t b = 0; b < prior_blocks_.size(); ++b)
          if (prior_blocks_[b] == pose_[0] || prior_blocks_[b] == sb_[0]) drop.push_back(static_cast<int>(b));
        info->add_residual_block(prior_, nullptr, prior_blocks_, drop);
      }
      if (imu[1]) info->add_residual_block(imu[1], nullptr, {pose_[0], sb_[0], pose_[1], sb_[1]}, {0, 1});
      for (const Proj& pr : proj) {
        if (pr.i != 0) continue;
        info->add_residual_block(pr.f, loss_c, {pose_[0], pose_[pr.j], ex_, &inv[pr.feature], td_}, {0, 3});
      }
      std::unordered_map<const double*, double*> shift;
      for (int k = 1; k <= N; ++k) {
        shift[pose_[k]] = pose_[k - 1];
        shift[sb_[k]] = sb_[k - 1];
      }
      finish_marginalization(std::move(info), shift);
    } else if (prior_) {
      std::vector<int> drop;
      for (std::size_t b = 0; b < prior_blocks_.size(); ++b)
        if (prior_blocks_[b] == pose_[N - 1] || prior_blocks_[b] == sb_[N - 1]) drop.push_back(static_cast<int>(b));
      if (!drop.empty()) {
        auto info = std::make_unique<MarginalizationInfo>();
        info->add_residual_block(prior_, nullptr, prior_blocks_, drop);
        std::unordered_map<const double*, double*> shift;
        shift[pose_[N]] = pose_[N - 1];
        shift[sb_[N]] = sb_[N - 1];
        finish_marginalization(std::move(info), shift);
      }
      // else: the prior does not involve frame N - 1 and, never involving N, keeps its addresses.
    }
    const auto t2 = Clock::now();
    stats_.solve_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    stats_.marginalization_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
    stats_.features = static_cast<int>(inv.size());
    stats_.residual_blocks = blocks;
    stats_.iterations = static_cast<int>(summary.iterations.size());
    stats_.has_prior = prior_ != nullptr;
    // At the solved values (marginalization does not change them), outside the timed solve.
    reprojection_stats(proj, inv);
    imu_stats(imu);
    depth_stats(inv);
    stats_.newest_long_tracks = gap_restarted_ ? 0 : features_.last_decision().long_tracks;
  }

  /// stats_.depth_median_m: the median of 1 / inverse depth over the solved features (the lower middle
  /// of an even count, as reprojection_stats: roft::internal::quantile).
  void depth_stats(const Eigen::VectorXd& inv) {
    std::vector<double> d;
    d.reserve(static_cast<std::size_t>(inv.size()));
    for (Eigen::Index i = 0; i < inv.size(); ++i)
      if (inv[i] > 0) d.push_back(1.0 / inv[i]);
    stats_.depth_median_m = 0;
    if (!d.empty()) stats_.depth_median_m = roft::internal::quantile(d, 0.5);
  }

  /// stats_.imu_chi2_*: every IMU factor evaluated at the solved values.
  void imu_stats(const std::array<std::shared_ptr<ImuFactor>, N + 1>& imu) {
    stats_.imu_chi2_max = stats_.imu_chi2_mean = 0;
    stats_.imu_factors = 0;
    stats_.imu_span_max_s = 0;
    int n = 0;
    for (int k = 1; k <= N; ++k) {
      if (pre_[k]) stats_.imu_span_max_s = std::max(stats_.imu_span_max_s, pre_[k]->sum_dt());
      if (!imu[static_cast<std::size_t>(k)]) continue;
      ++stats_.imu_factors;
      const std::optional<double> chi2 = imu_factor_chi2(*imu[static_cast<std::size_t>(k)], k);
      if (!chi2) continue;
      stats_.imu_chi2_max = std::max(stats_.imu_chi2_max, *chi2);
      stats_.imu_chi2_mean += *chi2;
      ++n;
    }
    if (n > 0) stats_.imu_chi2_mean /= n;
  }

  /// Whether a frame's preintegration becomes an IMU factor in the solve (VINS-Mono: not over 10 s).
  bool gets_imu_factor(const ImuPreintegration& pre) const {
    return pre.sum_dt() <= params_.max_imu_factor_dt && pre.samples().size() >= 2;
  }
  /// r^T r of the IMU factor between window frames k - 1 and k at the current values (nullopt: the
  /// evaluation failed).
  std::optional<double> imu_factor_chi2(const ImuFactor& f, int k) const {
    const double* blocks[4] = {pose_[k - 1], sb_[k - 1], pose_[k], sb_[k]};
    Eigen::Matrix<double, 15, 1> r;
    if (!f.Evaluate(blocks, r.data(), nullptr)) return std::nullopt;
    return r.squaredNorm();
  }
  /// A projection factor's reprojection error at the current values, px at focal_length (nullopt: the
  /// evaluation failed).
  template <class P>
  std::optional<double> reprojection_error_px(const P& pr, const Eigen::VectorXd& inv) const {
    const double* blocks[5] = {pose_[pr.i], pose_[pr.j], ex_, &inv[pr.feature], td_};
    double r[2];
    if (!pr.f->Evaluate(blocks, r, nullptr)) return std::nullopt;
    return std::hypot(r[0], r[1]) / pr.f->sqrt_info() * params_.focal_length;
  }

  /// stats_.reprojection_*: every projection factor evaluated at the solved values.
  template <class P>
  void reprojection_stats(const std::vector<P>& proj, const Eigen::VectorXd& inv) {
    std::vector<double> e;
    e.reserve(proj.size());
    for (const P& pr : proj)
      if (const std::optional<double> px = reprojection_error_px(pr, inv)) e.push_back(*px);
    stats_.reprojection_median_px = stats_.reprojection_p90_px = 0;
    if (e.empty()) return;
    stats_.reprojection_median_px = roft::internal::quantile(e, 0.5);
    stats_.reprojection_p90_px = roft::internal::quantile(e, 0.9);
  }

  void finish_marginalization(std::unique_ptr<MarginalizationInfo> info,
                              const std::unordered_map<const double*, double*>& shift) {
    info->marginalize();
    stats_.prior_dim = info->kept_dim();
    stats_.prior_rank = info->rank();
    if (info->information_eigenvalues().size() > 0) {
      stats_.prior_min_eigenvalue = info->information_eigenvalues()(0);
      stats_.prior_max_eigenvalue = info->information_eigenvalues()(info->information_eigenvalues().size() - 1);
    }
    if (info->kept_dim() == 0) {
      prior_.reset();
      prior_blocks_.clear();
      return;
    }
    prior_ = std::make_shared<MarginalizationFactor>(*info);
    prior_blocks_ = info->kept_blocks(shift);
  }

  // ---- failure detection and reset -----------------------------------------------------------
  std::string failure() const {
    const KeyframeDecision& d = features_.last_decision();
    if (d.tracked < params_.min_tracked && !after_gap_)  // after a gap: re-attaching, not a failure
      return "only " + std::to_string(d.tracked) + " features tracked in the newest frame";
    const State s = state(N);
    if (s.ba.norm() > params_.max_ba) return "accelerometer bias " + std::to_string(s.ba.norm()) + " m/s^2 too large";
    if (s.bg.norm() > params_.max_bg) return "gyroscope bias " + std::to_string(s.bg.norm()) + " rad/s too large";
    if (!s.p_w_b.allFinite() || !s.q_w_b.coeffs().allFinite() || !s.v_w.allFinite()) return "non-finite state";
    // After a gap in the images the newest frame is compared with its IMU prediction, not with the frame
    // before the gap (a camera may well turn 50 deg in 2 s).
    const Eigen::Vector3d& ref_p = after_gap_ ? predicted_p_ : last_p_;
    const Eigen::Quaterniond& ref_q = after_gap_ ? predicted_q_ : last_q_;
    const double dp = (s.p_w_b - ref_p).norm();
    if (dp > params_.max_translation_jump) return "translation jump of " + std::to_string(dp) + " m";
    const double dz = std::abs(s.p_w_b.z() - ref_p.z());
    if (dz > params_.max_vertical_jump) return "vertical jump of " + std::to_string(dz) + " m";
    if (params_.max_speed > 0 && s.v_w.norm() > params_.max_speed)
      return "speed " + std::to_string(s.v_w.norm()) + " m/s above max_speed " + std::to_string(params_.max_speed) + " m/s";
    const double dq = Eigen::AngleAxisd(ref_q.conjugate() * s.q_w_b).angle() * 180.0 / M_PI;
    if (dq > params_.max_rotation_jump_deg) return "rotation jump of " + std::to_string(dq) + " deg";
    return {};
  }

  void reset(std::int64_t t, const std::string& why) {
    record(t, Event::Kind::Reset, why);
    clear_state();
  }

  void clear_state() {
    frame_count_ = 0;
    initialized_ = false;
    has_init_attempt_ = false;
    marginalize_old_ = true;
    features_.clear();
    init_frames_.clear();
    prior_.reset();
    prior_blocks_.clear();
    for (int k = 0; k <= N; ++k) {
      pre_[k].reset();
      t_ns_[k] = 0;
      for (int i = 0; i < 7; ++i) pose_[k][i] = i == 6 ? 1.0 : 0.0;
      for (int i = 0; i < 9; ++i) sb_[k][i] = 0;
    }
    const Eigen::Quaterniond q(params_.T_b_c.linear());
    mv3(ex_) = params_.T_b_c.translation();
    mq(ex_ + 3) = q.normalized();
    td_[0] = params_.td;
    last_p_.setZero();
    last_q_.setIdentity();
  }

  // ---- sliding -------------------------------------------------------------------------------
  void copy_frame(int from, int to) {
    t_ns_[to] = t_ns_[from];
    for (int i = 0; i < 7; ++i) pose_[to][i] = pose_[from][i];
    for (int i = 0; i < 9; ++i) sb_[to][i] = sb_[from][i];
  }

  CameraPose camera(int k) const {
    const Eigen::Quaterniond q = Eigen::Map<const Eigen::Quaterniond>(pose_[k] + 3);
    const Eigen::Vector3d p = Eigen::Map<const Eigen::Vector3d>(pose_[k]);
    const Eigen::Quaterniond q_bc = Eigen::Map<const Eigen::Quaterniond>(ex_ + 3);
    return {(q * q_bc).toRotationMatrix(), p + q * Eigen::Map<const Eigen::Vector3d>(ex_)};
  }

  void slide() {
    if (marginalize_old_) {
      const std::int64_t t_old0 = t_ns_[0];
      if (initialized_) {
        features_.remove_oldest_shift_depth(camera(0), camera(1), td_[0]);
      } else {
        features_.remove_oldest();
      }
      for (int k = 0; k < N; ++k) {
        copy_frame(k + 1, k);
        pre_[k] = pre_[k + 1];
      }
      pre_[N].reset();  // frame N keeps a copy of its state: the base of the next propagation
      // VINS-Mono: what came up to the old frame 0 goes; the frames between it and the new frame 0 stay.
      while (!init_frames_.empty() && init_frames_.front().t_ns <= t_old0) init_frames_.pop_front();
    } else {
      if (pre_[N] && pre_[N - 1]) {
        for (const auto& s : pre_[N]->samples()) pre_[N - 1]->push_back(s.dt, s.acc, s.gyr);
      }
      copy_frame(N, N - 1);
      pre_[N].reset();
      features_.remove_second_newest(N);
    }
  }

  EstimatorParams params_;
  FeatureManager<N> features_;
  PoseManifold manifold_;
  std::deque<ImuSample> imu_;
  bool has_last_imu_ = false;
  std::int64_t last_imu_t_ = 0;
  Eigen::Vector3d last_acc_ = Eigen::Vector3d::Zero(), last_gyr_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d steps_first_acc_ = Eigen::Vector3d::Zero(), steps_first_gyr_ = Eigen::Vector3d::Zero();

  int frame_count_ = 0;
  bool initialized_ = false;
  bool after_gap_ = false;      // the newest frame follows a gap in the images (vision_gap_s)
  bool gap_restarted_ = false;  // and its tracks across the gap were restarted (once per frame)
  bool marginalize_old_ = true;
  bool has_init_attempt_ = false;
  std::int64_t last_init_attempt_ns_ = 0;
  std::array<std::int64_t, N + 1> t_ns_{};
  double pose_[N + 1][7];
  double sb_[N + 1][9];
  double ex_[7];
  double td_[1];
  std::array<std::optional<ImuPreintegration>, N + 1> pre_;  // pre_[k]: frame k - 1 → k

  std::shared_ptr<MarginalizationFactor> prior_;
  std::vector<double*> prior_blocks_;

  Eigen::Vector3d last_p_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond last_q_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d predicted_p_ = Eigen::Vector3d::Zero();  // the newest frame's IMU propagation (add_frame)
  Eigen::Quaterniond predicted_q_ = Eigen::Quaterniond::Identity();
  AlignmentResult alignment_;
  std::vector<std::int64_t> alignment_t_ns_;
  std::deque<InitFrame> init_frames_;  // init_all_frames: every frame since the last marginalized oldest, until initialized
  std::string init_summary_;
  std::vector<Event> events_;
  SolveStats stats_;
};

}  // namespace roft::estimator
