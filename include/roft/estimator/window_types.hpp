// roft/estimator/window_types.hpp — the sliding-window estimator's types: its settings (EstimatorParams),
// the estimate of a frame (State), what it reports (Event, SolveStats). Apart from the window itself
// (sliding_window.hpp), so that code which only carries estimates (pipeline::Odometry) or builds the
// settings (params_from_config.hpp) does not include the solver. Frames and units: sliding_window.hpp.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <string>

#include "roft/estimator/feature_manager.hpp"
#include "roft/estimator/imu_noise.hpp"
#include "roft/estimator/initial_alignment.hpp"
#include "roft/estimator/initial_sfm.hpp"

namespace roft::estimator {

/// The estimator's settings (VINS-Mono's parameters.cpp).
struct EstimatorParams {
  Eigen::Isometry3d T_b_c = Eigen::Isometry3d::Identity();  ///< camera in the body, metres
  ImuNoise noise = ImuNoise::euroc_vins_mono();               ///< densities; noise.g_norm is overwritten by g_norm
  double g_norm = 9.81007;                                    ///< m/s²
  double td = 0;                                              ///< initial camera-IMU offset, s
  bool estimate_td = false;
  bool estimate_extrinsic = false;
  int max_num_iterations = 8;
  double max_solver_time = 0.04;      ///< s per solve
  double keyframe_parallax = 10.0;    ///< px at focal_length
  double focal_length = 460.0;        ///< VINS-Mono's virtual focal length, px
  /// The feature positions' standard deviation, px at focal_length: the reprojection residual is
  /// whitened by sqrt_info = focal_length / pixel_sigma (VINS-Mono: 460 / 1.5, its KLT's precision).
  double pixel_sigma = 1.5;
  enum class Loss { Huber, Cauchy };
  Loss loss = Loss::Huber;
  double loss_scale = 1.0;            ///< on the whitened residual (VINS-Mono: Huber 1.0)
  // Failure detection (VINS-Mono's failureDetection).
  int min_tracked = 2;                ///< fewer tracked features in the newest frame → reset
  double max_ba = 2.5;                ///< m/s²
  double max_bg = 1.0;                ///< rad/s
  double max_translation_jump = 5.0;  ///< m between consecutive solves (newest frame)
  double max_rotation_jump_deg = 50.0;
  double max_vertical_jump = 1.0;     ///< m of z between consecutive solves (VINS-Mono's "big z translation")
  /// m/s: a newest-frame speed above it is a failure (0: no bound). roft's addition, not VINS-Mono's: a
  /// window whose visual residuals stop constraining it (bad tracks down-weighted by the robust loss)
  /// follows the IMU alone and accelerates away for seconds before any jump check fires.
  double max_speed = 0;
  double max_imu_factor_dt = 10.0;    ///< s; longer preintegrations get no IMU factor
  /// roft's addition (VINS-Mono: false): a frame the parallax test would drop (SECOND_NEW) is kept as a
  /// keyframe when dropping it would merge the IMU on both its sides into one preintegration longer than
  /// max_imu_factor_dt. Otherwise a camera standing still for longer than that (no parallax, no
  /// keyframe) loses the IMU factor to its newest frame, which then floats on the vision alone
  /// (docs/estimator.md, "Standstill").
  bool keep_imu_chain = false;
  /// A gap in the images (roft's addition; docs/robustness.md has the measurements): when the newest
  /// frame follows the previous window frame by more than vision_gap_s (a blackout the tracker held,
  /// dropped frames), the tracks it carries across the gap are checked after the solve. If the IMU
  /// factor over the gap has r^T r above max_gap_imu_chi2 (chi^2 with 15 degrees of freedom: 37.7 is its
  /// 99.9 % quantile), or the tracks' median reprojection error in the newest frame is above
  /// max_gap_track_px (px at focal_length: the IMU won the solve and the tracks disagree with it), the
  /// tracks are restarted in the newest frame (FeatureManager::restart_tracks_at), the values before the
  /// solve restored, the frame solved again on the IMU alone over the gap, and a VisionGap event says so.
  /// After a gap, fewer than min_tracked tracked features is not a failure (the IMU carried the state;
  /// vision re-attaches from this frame: VINS-Mono resets there, and its re-initialization needs
  /// motion), and the jump checks compare the frame with its IMU prediction, not with the frame before
  /// the gap. 0 disables all three (VINS-Mono).
  double vision_gap_s = 0.5;
  double max_gap_imu_chi2 = 37.7;
  double max_gap_track_px = 10.0;  ///< between right tracks' 6.7 px and wrong ones' 12.6-203 px, measured
  bool marginalize = true;            ///< false: frames leave the window without a prior (a baseline for tests)
  std::int64_t init_attempt_spacing_ns = 100'000'000;  ///< the next initialization attempt only after more than this (VINS-Mono: 0.1 s)
  /// true (VINS-Mono): the visual-inertial alignment runs over every frame after the last marginalized
  /// oldest frame (VINS-Mono's all_image_frame: the window's frames and those dropped from it as
  /// non-keyframes, localized by PnP against the SfM points); false (the default): over the N + 1 window
  /// frames only. Measured
  /// (docs/estimator.md): the same ATE on real MH_01 and on the rendered sequences within a few %, but
  /// with 1 px noise the scale from frames 50 ms apart is diluted (second differences of noisy PnP
  /// positions against the IMU's accelerations): init scale errors +0.7..+16 % vs -5.3..+1.9 %.
  bool init_all_frames = false;
  /// At most this many frames kept for the initialization (init_all_frames): beyond, the oldest frame
  /// outside the window is dropped if it is older than the window, else merged into the next (its
  /// preintegration appended), so that a long standstill before the initialization does not grow the
  /// set without bound (VINS-Mono's does).
  int max_init_frames = 200;
  /// Eigen's threads during add_frame (set, then restored; <= 0: the caller's setting). 1: Eigen's
  /// OpenMP threads spin-wait on a loaded machine (docs/estimator.md, "Time per update").
  int eigen_threads = 1;
  SfmParams sfm;
  AlignmentParams alignment;
  FeatureManagerOptions features;     ///< focal_length / keyframe_parallax are taken from above
};

/// The estimate of one frame: the body in W at the frame's time.
struct State {
  std::int64_t t_ns = 0;  ///< the frame's timestamp (camera clock), ns
  Eigen::Vector3d p_w_b = Eigen::Vector3d::Zero();             ///< m
  Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();   ///< body to W
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();               ///< m/s, in W
  Eigen::Vector3d ba = Eigen::Vector3d::Zero();                ///< m/s²
  Eigen::Vector3d bg = Eigen::Vector3d::Zero();                ///< rad/s
};

struct Event {
  /// VisionGap: a frame after a gap in the images whose tracks across it the IMU contradicted; they were
  /// restarted (EstimatorParams::vision_gap_s).
  enum class Kind { InitFailed, Initialized, Reset, FrameDropped, VisionGap };
  std::int64_t t_ns = 0;  ///< the frame's timestamp
  Kind kind = Kind::InitFailed;
  std::string what;
};

/// Timing and size of the last solve, for logs and benchmarks.
struct SolveStats {
  double solve_ms = 0, marginalization_ms = 0;
  int features = 0, residual_blocks = 0, iterations = 0;
  bool has_prior = false;
  /// Reprojection errors after the solve, px at EstimatorParams::focal_length (median and 90th
  /// percentile over all projection residuals; 0 when there are none). Pixel-level tracks give about
  /// their noise here; several px means the tracks and the IMU disagree (bad tracks or a diverging state).
  double reprojection_median_px = 0, reprojection_p90_px = 0;
  /// IMU factors after the solve: the largest and the mean squared whitened residual (r^T r over the 15
  /// components; about 15 when the noise densities describe the IMU, less with VINS-Mono's inflated ones).
  double imu_chi2_max = 0, imu_chi2_mean = 0;
  /// The window's IMU factors in this solve, and its longest preintegration between consecutive frames, s
  /// (with or without a factor: longer than max_imu_factor_dt means a frame without one, see keep_imu_chain).
  int imu_factors = 0;
  double imu_span_max_s = 0;
  /// Median depth of the solved features in their anchor cameras, m (0 when there are none): the
  /// scene's metric size as the window sees it (a scale gone wrong shows here, but not always clearly:
  /// docs/estimator.md, failure detection).
  double depth_median_m = 0;
  /// The newest frame's features with >= long_track_length observations (FeatureManager::last_decision(),
  /// KeyframeDecision::long_tracks): few means the newest frame is held by short tracks and the IMU.
  int newest_long_tracks = 0;
  // The prior formed after this solve (prior_dim 0: none formed): tangent size, rank above eps, and the
  // extreme eigenvalues of its information H* before the clamp (PSD up to round-off is expected).
  int prior_dim = 0, prior_rank = 0;
  double prior_min_eigenvalue = 0, prior_max_eigenvalue = 0;
};

}  // namespace roft::estimator
