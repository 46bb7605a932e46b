// roft/sim/sequence.hpp — generates a whole sequence from a scenario and a trajectory: the IMU,
// the room, the rendered frames and the ground truth, written in the EuRoC/ASL layout
// (roft/sim/asl_writer.hpp).
//
// Timeline: the trajectory (played at the scenario's time_scale) is cut to [t_a, t_b] =
// [start_s, start_s + duration_s] (trajectory seconds; duration < 0: to the end). Frames are
// stamped t_k = t_a + k / rate_hz on the camera clock and show the scene at IMU-clock time
// t_k + td (t_imu = t_cam + td), for all k with t_k + td in [t_a, t_b] (a motion-blurred
// exposure reaching past the trajectory's ends is clamped to them); the IMU and
// the ground truth (the IMU's truth rows: pose, velocity and the biases the readings carry, at the
// IMU rate) cover [t_a, t_b]. Stamps are t0_ns + round(t · 1e9). Lighting times count from the
// first frame. Seeds: the IMU noise uses seed, the image noise seed + 1, the room scene.seed +
// 1000 · seed (the room is built around the whole trajectory, so a window shows the same room as
// the full sequence), so `--seed` changes everything and a seed reproduces everything (for a fixed
// thread count the images are identical anyway; they do not depend on it).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <chrono>
#include <cmath>
#include <functional>
#include <string>

#include "roft/camera/pinhole_radtan.hpp"
#include "roft/core/error.hpp"
#include "roft/io/calibration.hpp"
#include "roft/sim/asl_writer.hpp"
#include "roft/sim/imu_synthesizer.hpp"
#include "roft/sim/renderer.hpp"
#include "roft/sim/scenario.hpp"
#include "roft/sim/scene.hpp"
#include "roft/sim/trajectory.hpp"

namespace roft::sim {

/// EuRoC MAV cam0 (MT9M034, 752x480, radial-tangential) with its T_BS (camera in the body/IMU
/// frame), as in the dataset's mav0/cam0/sensor.yaml.
inline io::CameraCalibration<camera::PinholeRadtan<double>> euroc_cam0_calibration() {
  Eigen::Matrix4d T;
  T << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975, 0.999557249008, 0.0149672133247,
      0.025715529948, -0.064676986768, -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949, 0, 0, 0, 1;
  return {camera::PinholeRadtan<double>(752, 480, 458.654, 457.296, 367.215, 248.375, -0.28340811, 0.07395907,
                                        0.00019359, 1.76187114e-05),
          T, 20.0, std::nullopt, "EuRoC cam0 (built in)"};
}

/// The scenario's camera: its sensor_yaml or uma_vi_config, else EuRoC cam0 (always with T_b_c).
inline io::CameraCalibration<camera::PinholeRadtan<double>> scenario_calibration(const Scenario& s) {
  auto c = s.calibration ? *s.calibration : euroc_cam0_calibration();
  require(c.T_b_c.has_value(), c.source + ": no T_BS (the camera's pose in the body frame)");
  return c;
}

/// What to generate (see the header's top).
struct SequenceOptions {
  double start_s = 0.0;     ///< t_a [s, trajectory time]
  double duration_s = -1;   ///< < 0: to the end
  std::uint64_t seed = 1;
  bool noise = true;        ///< false: exact IMU (no white noise, no bias walk) and noise-free images
  bool depth = false;       ///< also write depth0/
  std::function<void(int done, int total)> progress;  ///< called before the first frame (0) and after each
};

/// What was generated.
struct SequenceReport {
  int frames = 0;
  std::size_t imu_samples = 0;
  double t_begin_s = 0, t_end_s = 0;   ///< the window [s, trajectory time]
  double render_seconds = 0;           ///< wall time of rendering (and writing) the frames
  Eigen::Vector3d room_lo = Eigen::Vector3d::Zero(), room_hi = Eigen::Vector3d::Zero();
  int boxes = 0;
  double frames_per_second() const { return render_seconds > 0 ? frames / render_seconds : 0.0; }
};

/// Generates the sequence of `scenario` along `trajectory` into out_dir (EuRoC/ASL layout).
inline SequenceReport generate_sequence(const Scenario& scenario, const Trajectory& trajectory,
                                        const SequenceOptions& opt, const std::string& out_dir) {
  using Camera = camera::PinholeRadtan<double>;
  const io::CameraCalibration<Camera> calib = scenario_calibration(scenario);
  const Eigen::Isometry3d T_b_c(*calib.T_b_c);
  const Trajectory traj = trajectory.time_scaled(scenario.time_scale);
  const double t_a = opt.start_s;
  const double t_b = opt.duration_s < 0 ? traj.t_end() : std::min(traj.t_end(), opt.start_s + opt.duration_s);
  require(t_a >= 0 && t_a < t_b, "generate_sequence: the window [" + std::to_string(t_a) + ", " + std::to_string(t_b) +
                                     "] s is empty or outside the trajectory [0, " + std::to_string(traj.t_end()) +
                                     "] s (after time_scale " + std::to_string(scenario.time_scale) + ")");
  SequenceReport rep;
  rep.t_begin_s = t_a, rep.t_end_s = t_b;

  // IMU and ground truth.
  ImuSynthParams ip = scenario.imu;
  ip.seed = opt.seed;
  ip.white_noise = ip.bias_walk = opt.noise;
  ip.t_begin_s = t_a;
  ip.t_end_s = t_b;
  const ImuSequence imu = synthesize_imu(traj, ip);
  rep.imu_samples = imu.samples.size();

  // The room around the camera's path.
  SceneParams sp = scenario.scene;
  sp.seed = scenario.scene.seed + 1000 * opt.seed;
  // The room contains the whole trajectory, so every window of it shows the same room.
  const Scene scene = build_scene(sample_positions(traj, traj.t_begin(), traj.t_end(), T_b_c), sp);
  rep.room_lo = scene.lo, rep.room_hi = scene.hi, rep.boxes = static_cast<int>(scene.boxes.size());

  RenderParams rp = scenario.render;
  rp.noise = opt.noise;
  rp.seed = opt.seed + 1;
  const Renderer<Camera> renderer(calib.camera, T_b_c, rp);

  AslWriter w(out_dir, opt.depth);
  w.write_camera_yaml(calib.camera, *calib.T_b_c, scenario.camera_rate_hz, "roft simulated cam0 (" + scenario.name + ")");
  w.write_imu_yaml(ip.noise, ip.rate_hz);
  w.write_imu(imu.samples);
  w.write_groundtruth(imu.truth);
  nlohmann::json info = {{"scenario", scenario.json},
                         {"scenario_file", scenario.source},
                         {"start_s", t_a},
                         {"end_s", t_b},
                         {"seed", opt.seed},
                         {"noise", opt.noise},
                         {"t0_ns", traj.t0_ns()},
                         {"room_lo_m", {scene.lo.x(), scene.lo.y(), scene.lo.z()}},
                         {"room_hi_m", {scene.hi.x(), scene.hi.y(), scene.hi.z()}}};
  w.write_file("sim.json", info.dump(2) + "\n");

  const double r = scenario.camera_rate_hz;
  const int first = std::max(0, static_cast<int>(std::ceil(-scenario.td_s * r - 1e-9)));
  const int last = static_cast<int>(std::floor((t_b - t_a - scenario.td_s) * r + 1e-9));
  const int n = last - first + 1;
  const int total = last + 1;
  require(n >= 1, "generate_sequence: the window [" + std::to_string(t_a) + ", " + std::to_string(t_b) +
                      "] s holds no frame at " + std::to_string(r) + " Hz");
  if (opt.progress) opt.progress(0, n);
  const auto c0 = std::chrono::steady_clock::now();
  for (int k = first; k < total; ++k) {
    const double t_cam = t_a + k / scenario.camera_rate_hz;
    const RenderedFrame f =
        renderer.render(scene, traj, scenario.lighting, t_cam + scenario.td_s, t_cam - t_a, static_cast<std::uint64_t>(k), opt.depth);
    const int64_t stamp = traj.stamp_ns(t_cam);
    w.add_image(stamp, f.image);
    if (opt.depth) w.add_depth(stamp, f.depth);
    ++rep.frames;
    if (opt.progress) opt.progress(rep.frames, n);
  }
  rep.render_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
  w.finish();
  return rep;
}

}  // namespace roft::sim
