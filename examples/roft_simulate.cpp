// roft_simulate — generates a visual-inertial sequence (rendered images, IMU, ground truth) in the
// EuRoC/ASL layout from a scenario and a trajectory.
//
//   roft_simulate --preset NAME|--scenario FILE --trajectory GT.csv|--random SEED --out DIR [options]
//
// Exit status: 0 ok, 1 runtime error (bad scenario, trajectory or output folder), 2 bad usage.
#include <omp.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "common/cli.hpp"
#include "common/progress.hpp"
#include "roft/io/euroc.hpp"
#include "roft/sim.hpp"

namespace {

const char* kUsage =
    "usage: roft_simulate --preset NAME|--scenario FILE --trajectory GT.csv|--random SEED --out DIR [options]\n"
    "\n"
    "Renders a sequence (cam0 752x480 8-bit, imu0 200 Hz, state_groundtruth_estimate0) in the EuRoC/ASL layout.\n"
    "  --preset NAME            normal, textureless, lighting, dark or aggressive (" ROFT_SCENARIOS_DIR "/NAME.json)\n"
    "  --scenario FILE          a scenario JSON file (docs/simulator.md)\n"
    "  --trajectory F           body ground truth: EuRoC/ASL CSV (17 or 8 columns) or TUM (t x y z qx qy qz qw)\n"
    "  --random SEED            a smooth random trajectory instead (the scenario's trajectory.random)\n"
    "  --out DIR                output folder (DIR/mav0/...)\n"
    "  --start S                start S seconds into the trajectory (ground-truth seconds; default 0)\n"
    "  --duration S             seconds of output to generate (default: to the end; 60 with --random)\n"
    "  --seed N                 noise and room seed (default 1)\n"
    "  --noise on|off           off: exact IMU (no noise, no bias walk) and noise-free images (default on)\n"
    "  --depth on|off           also write depth0/ (16-bit millimetres, z in cam0) (default off)\n"
    "  --closed-loop            with --random: end where it starts\n"
    "  --threads N              OpenMP threads (default: OMP_NUM_THREADS or all cores)\n"
    "  --help                   this text\n";

struct Args {
  std::string preset, scenario, trajectory, out;
  long long random_seed = -1;
  double start = 0, duration = -1;
  unsigned long long seed = 1;
  bool noise = true, depth = false, closed_loop = false;
  int threads = 0;
};

const roft::examples::Cli cli("roft_simulate", kUsage);

Args parse(int argc, char** argv) {
  Args a;
  cli.parse(argc, argv, [&](const std::string& s, const auto& value) {
    if (s == "--preset") {
      a.preset = value();
      if (a.preset != "normal" && a.preset != "textureless" && a.preset != "lighting" && a.preset != "dark" &&
          a.preset != "aggressive")
        cli.usage_error("--preset expects normal, textureless, lighting, dark or aggressive, got '" + a.preset + "'");
    } else if (s == "--scenario") {
      a.scenario = value();
    } else if (s == "--trajectory") {
      a.trajectory = value();
    } else if (s == "--random") {
      a.random_seed = cli.number<long long>(s, value(), 0, 1LL << 53, "a seed, an integer >= 0");
    } else if (s == "--out") {
      a.out = value();
    } else if (s == "--start") {
      a.start = cli.number<double>(s, value(), 0.0, 1e7, "a time >= 0 in seconds");
    } else if (s == "--duration") {
      a.duration = cli.number<double>(s, value(), 1e-3, 1e7, "a duration > 0 in seconds");
    } else if (s == "--seed") {
      a.seed = cli.number<unsigned long long>(s, value(), 0ULL, 1ULL << 53, "a seed, an integer >= 0");
    } else if (s == "--noise") {
      a.noise = cli.onoff(s, value());
    } else if (s == "--depth") {
      a.depth = cli.onoff(s, value());
    } else if (s == "--closed-loop") {
      a.closed_loop = true;
    } else if (s == "--threads") {
      a.threads = cli.number<int>(s, value(), 1, 1024, "an integer >= 1");
    } else {
      cli.usage_error("unknown argument " + s);
    }
  });
  if (a.preset.empty() == a.scenario.empty()) cli.usage_error("give one of --preset NAME or --scenario FILE");
  if (a.trajectory.empty() == (a.random_seed < 0)) cli.usage_error("give one of --trajectory FILE or --random SEED");
  if (a.out.empty()) cli.usage_error("--out DIR is required");
  if (a.closed_loop && a.random_seed < 0) cli.usage_error("--closed-loop needs --random");
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  const Args a = parse(argc, argv);
  try {
    if (a.threads > 0) omp_set_num_threads(a.threads);
    const std::string file = a.scenario.empty() ? std::string(ROFT_SCENARIOS_DIR) + "/" + a.preset + ".json" : a.scenario;
    const roft::sim::Scenario sc = roft::sim::read_scenario(file);
    roft::sim::Trajectory traj;
    roft::sim::SequenceOptions opt;
    opt.start_s = a.start;
    opt.duration_s = a.duration;
    if (a.random_seed >= 0) {
      roft::sim::RandomParams rp = sc.random;
      rp.duration_s = (a.duration > 0 ? a.duration : 60.0) + a.start;
      rp.closed_loop = a.closed_loop;
      rp.R_b_c = roft::sim::scenario_calibration(sc).T_b_c->topLeftCorner<3, 3>();  // level camera
      traj = roft::sim::Trajectory::random(rp, static_cast<std::uint64_t>(a.random_seed));
      // A random trajectory is made at its final speed: time_scale applies to ground truth only.
      traj = traj.time_scaled(1.0 / sc.time_scale);
      std::printf("random trajectory (seed %lld): %.1f s\n", a.random_seed, rp.duration_s);
    } else {
      const bool tum = std::filesystem::path(a.trajectory).extension() != ".csv";
      std::vector<roft::StampedPose> poses;
      if (tum) {
        poses = roft::io::read_tum_trajectory(a.trajectory);
      } else {
        for (const auto& g : roft::io::read_euroc_groundtruth_csv(a.trajectory)) poses.push_back({g.t_ns, g.p_w_b, g.q_w_b});
      }
      roft::sim::FitReport fr;
      try {
        traj = roft::sim::Trajectory::fit(poses, sc.fit, &fr);
      } catch (const roft::Error& e) {
        throw roft::Error(a.trajectory + ": " + e.what());
      }
      opt.start_s = a.start / sc.time_scale;  // --start counts in the ground truth's seconds
      std::printf("trajectory %s: %zu poses, %.1f s; spline fit (knots %.3f s) RMS residual %.2f mm, %.3f mrad\n",
                  a.trajectory.c_str(), fr.samples, traj.t_end(), sc.fit.knot_dt_s, fr.rms_position_m * 1e3,
                  fr.rms_rotation_rad * 1e3);
    }
    opt.seed = a.seed;
    opt.noise = a.noise;
    opt.depth = a.depth;
    std::unique_ptr<roft::examples::ProgressBar> pb;
    opt.progress = [&](int done, int total) {
      if (!pb) pb = std::make_unique<roft::examples::ProgressBar>("rendering " + sc.name, total);
      pb->tick(done);
    };
    const roft::sim::SequenceReport rep = roft::sim::generate_sequence(sc, traj, opt, a.out);
    std::printf("%s: %d frames, %zu IMU samples, %.1f-%.1f s; room %.1f x %.1f x %.1f m, %d boxes; rendering %.2f frames/s "
                "(%d threads)\n",
                a.out.c_str(), rep.frames, rep.imu_samples, rep.t_begin_s, rep.t_end_s, rep.room_hi.x() - rep.room_lo.x(),
                rep.room_hi.y() - rep.room_lo.y(), rep.room_hi.z() - rep.room_lo.z(), rep.boxes,
                rep.frames_per_second(), omp_get_max_threads());
  } catch (const std::exception& e) {
    std::cerr << "roft_simulate: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
