// estimator_real — the sliding-window estimator on real EuRoC data, against ground truth.
//
//   estimator_real SEQUENCE_DIR [--config examples/config/euroc_mono_imu.yaml] [--flow klt|raft]
//                  [--frames N] [--out trajectory.tum] [--reanchor depth|point] [--init-frames window|all]
// --reanchor: what a feature keeps when its anchor frame is marginalized (FeatureManagerOptions::reanchor):
// only its depth (VINS-Mono's removeBackShiftDepth, the default) or its estimated point.
// --init-frames: the frames the initialization's visual-inertial alignment runs over
// (EstimatorParams::init_all_frames): the window's (default) or every frame since its oldest (VINS-Mono).
//
// SEQUENCE_DIR is an EuRoC/ASL folder with ground truth (the bundled tests/data/euroc/MH_01_10s:
// 10 s of hand-held excitation; the 30 s MH_01 window of docs/estimator.md adds 15 s standing still).
// Runs FeatureTracker (KLT + CLAHE + F-RANSAC by default, VINS-Mono's front end; or RAFT-small at
// scale 0.5, 6 iterations, KD-tree rejector: the paper's; pipeline::with_tracker) into SlidingWindow<10>
// through pipeline::Odometry (every frame published, no rate control), then reports:
//   initialization: when, and the events before it;
//   ATE: RMSE of positions after SE3 Umeyama alignment (eval::umeyama, evo's `evo_ape tum GT EST -a`), and the
//        Sim3 scale (`-as`) as a check of the metric scale;
//   gravity: the angle between the estimated and true gravity directions in the body frame;
//   standstill: the spread of the estimated positions over the last 10 s (camera standing still);
//   the estimator update per frame (add_frame: triangulation, solve, marginalization; mean / max).
// Ground truth: groundtruth.tum beside mav0, or mav0/state_groundtruth_estimate0.
#include <omp.h>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "../examples/common/cli.hpp"
#include "../examples/common/logging.hpp"
#include "../examples/common/progress.hpp"
#include "roft/estimator/params_from_config.hpp"
#include "roft/estimator/sliding_window.hpp"
#include "roft/eval/alignment.hpp"
#include "roft/eval/interpolate_pose.hpp"
#include "roft/frontend.hpp"
#include "roft/io/calibration.hpp"
#include "roft/io/euroc.hpp"
#include "roft/io/vins_config.hpp"
#include "roft/pipeline/odometry.hpp"
#include "roft/pipeline/tracker_choice.hpp"
#include "roft/raft/model.hpp"

using namespace roft;
using Camera = camera::PinholeRadtan<double>;

namespace {

const char* kUsage =
    "usage: estimator_real SEQUENCE_DIR [--config F] [--flow klt|raft] [--frames N] [--out trajectory.tum]\n"
    "       [--reanchor depth|point] [--init-frames window|all]\n";

struct Run {
  std::vector<estimator::State> states;
  std::vector<estimator::Event> events;
  std::vector<double> solve_ms;
  double track_ms = 0;
};

/// What the command line changes in the estimator's parameters.
struct EstimatorOptions {
  estimator::FeatureManagerOptions::Reanchor reanchor = estimator::FeatureManagerOptions{}.reanchor;
  bool init_all_frames = estimator::EstimatorParams{}.init_all_frames;
};

template <class Tracker>
Run run(Tracker& tracker, const io::EurocDataset& ds, const io::VinsConfig& cfg, int frames, const EstimatorOptions& opt) {
  estimator::EstimatorParams params = estimator::params_from_config(cfg);
  params.features.reanchor = opt.reanchor;
  params.init_all_frames = opt.init_all_frames;
  estimator::SlidingWindow<10> sw(params);
  // Every frame to the estimator (publish_hz 0: no rate control, 20 Hz), as before the driver was
  // pipeline::Odometry; the stream in timestamp order (an IMU sample before an image of the same time).
  pipeline::Odometry odometry(tracker, sw, pipeline::OdometryParams{/*publish_hz=*/0.0});
  Run r;
  std::size_t imu_next = 0;
  const auto& images = ds.cameras[0].images;
  const int n = std::min<int>(frames, static_cast<int>(images.size()));
  examples::ProgressBar bar("tracking + estimation", n);
  auto take = [&] {
    for (auto& s : odometry.take_states()) r.states.push_back(s);
    for (const auto& rec : odometry.take_records()) {
      r.track_ms += rec.track_ms;
      if (rec.estimated) r.solve_ms.push_back(rec.estimate_ms);
    }
  };
  for (int k = 0; k < n; ++k) {
    const auto& e = images[static_cast<std::size_t>(k)];
    while (imu_next < ds.imu.size() && ds.imu[imu_next].t_ns <= e.t_ns) odometry.add_imu(ds.imu[imu_next++]);
    const cv::Mat img = cv::imread(e.path, cv::IMREAD_GRAYSCALE);
    require(!img.empty(), e.path + ": cannot read image");
    odometry.add_image(e.t_ns, img);
    take();
    bar.tick(k + 1);
  }
  // The IMU past the last image, so that its frame is processed (the estimator interpolates at it).
  const std::int64_t t_last = images[static_cast<std::size_t>(n - 1)].t_ns;
  while (imu_next < ds.imu.size() && ds.imu[imu_next].t_ns <= t_last + 10'000'000) odometry.add_imu(ds.imu[imu_next++]);
  odometry.finish();
  take();
  r.events = sw.events();
  r.track_ms /= n;
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  examples::init_logging(argv[0]);
  const examples::Cli cli("estimator_real", kUsage);
  std::string dir, config = ROFT_SOURCE_DIR "/examples/config/euroc_mono_imu.yaml", flow = "klt", out;
  int frames = 1 << 30;
  EstimatorOptions opt;
  cli.parse(argc, argv, [&](const std::string& s, const auto& value) {
    if (s == "--config") config = value();
    else if (s == "--flow") flow = cli.choice<std::string>(s, value(), {{"klt", "klt"}, {"raft", "raft"}});
    else if (s == "--frames") frames = cli.integer(s, value(), 1);
    else if (s == "--out") out = value();
    else if (s == "--reanchor") {
      using R = estimator::FeatureManagerOptions::Reanchor;
      opt.reanchor = cli.choice<R>(s, value(), {{"depth", R::KeepDepth}, {"point", R::KeepPoint}});
    } else if (s == "--init-frames") opt.init_all_frames = cli.choice<bool>(s, value(), {{"window", false}, {"all", true}});
    else if (s.rfind("--", 0) == 0) cli.usage_error("unknown option " + s);
    else if (dir.empty()) dir = s;
    else cli.usage_error("one sequence folder expected");
  });
  if (dir.empty()) cli.usage_error("no sequence folder");
  try {
    const io::EurocDataset ds = io::read_euroc(dir, [] {
      io::ReadPolicy p;
      p.on_warning = [](const std::string&) {};
      return p;
    }());
    require(!ds.groundtruth.empty(), dir + ": no ground truth");
    const io::VinsConfig cfg = io::read_vins_config(config);
    const Camera cam = cfg.camera<Camera>();
    // KLT: VINS-Mono's front end; RAFT: the paper's tracker (RAFT-small at scale 0.5, 6 iterations,
    // KD-tree rejector, no refinement).
    const pipeline::TrackerChoice choice = flow == "klt" ? pipeline::TrackerChoice::klt()
                                                         : pipeline::TrackerChoice::paper_raft(ROFT_SOURCE_DIR "/weights/raft-small.safetensors");
    Run r;
    pipeline::with_tracker(cfg, cam, choice, [&](auto& t) { r = run(t, ds, cfg, frames, opt); });
    for (const auto& e : r.events) {
      const char* kind[] = {"init failed", "initialized", "reset", "frame dropped"};
      std::printf("  event at %.3f s: %s: %s\n", 1e-9 * double(e.t_ns - ds.cameras[0].images[0].t_ns),
                  kind[static_cast<int>(e.kind)], e.what.c_str());
    }
    require(!r.states.empty(), "the estimator never initialized");
    // Associate and align.
    std::vector<Eigen::Vector3d> est, ref;
    std::vector<std::size_t> idx;
    double g_err_max = 0;
    for (std::size_t i = 0; i < r.states.size(); ++i) {
      const auto T = eval::interpolate_pose(ds.groundtruth, r.states[i].t_ns, 20'000'000);
      if (!T) continue;
      const Eigen::Vector3d p = T->translation();
      const Eigen::Quaterniond q(T->linear());
      est.push_back(r.states[i].p_w_b);
      ref.push_back(p);
      idx.push_back(i);
      // Gravity in the body frame: estimated world is gravity-aligned (z up), so is EuRoC's.
      const Eigen::Vector3d g_est = r.states[i].q_w_b.inverse() * Eigen::Vector3d::UnitZ();
      const Eigen::Vector3d g_ref = q.inverse() * Eigen::Vector3d::UnitZ();
      g_err_max = std::max(g_err_max, std::acos(std::clamp(g_est.dot(g_ref), -1.0, 1.0)) * 180 / M_PI);
    }
    const int m = static_cast<int>(est.size());
    // evo's alignment (eval::umeyama): SE3 for the ATE, Sim3 for the scale.
    const eval::Sim3 T_se3 = eval::umeyama(est, ref, false), T_sim3 = eval::umeyama(est, ref, true);
    double sq = 0;
    for (int i = 0; i < m; ++i) sq += (T_se3 * est[static_cast<std::size_t>(i)] - ref[static_cast<std::size_t>(i)]).squaredNorm();
    const double scale = T_sim3.s;
    // Standstill: the last 10 s of the sequence.
    const std::int64_t t_end = r.states.back().t_ns;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    int ns = 0;
    for (const auto& s : r.states)
      if (s.t_ns >= t_end - 10'000'000'000LL) mean += s.p_w_b, ++ns;
    mean /= std::max(ns, 1);
    double spread = 0;
    for (const auto& s : r.states)
      if (s.t_ns >= t_end - 10'000'000'000LL) spread = std::max(spread, (s.p_w_b - mean).norm());
    double sum_ms = 0, max_ms = 0;
    for (double t : r.solve_ms) sum_ms += t, max_ms = std::max(max_ms, t);
    std::printf("%s tracker, %s: %zu states (first at %.2f s), ATE (SE3) %.4f m over %d poses, Sim3 scale %.4f, "
                "gravity error max %.2f deg, standstill spread (last 10 s) %.4f m, estimator update %.1f ms mean / %.1f max, "
                "tracking %.1f ms per frame\n",
                flow.c_str(), dir.c_str(), r.states.size(),
                1e-9 * double(r.states.front().t_ns - ds.cameras[0].images[0].t_ns), std::sqrt(sq / m), m, scale,
                g_err_max, spread, sum_ms / r.solve_ms.size(), max_ms, r.track_ms);
    if (!out.empty()) {
      std::vector<StampedPose> poses;
      for (const auto& s : r.states) poses.push_back({s.t_ns, s.p_w_b, s.q_w_b});
      io::write_tum_trajectory(out, poses);
    }
  } catch (const std::exception& e) {
    std::cerr << "estimator_real: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
