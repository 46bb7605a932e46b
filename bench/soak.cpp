// bench/soak.cpp — a long generated stream through pipeline::Odometry, the memory and the drift measured
// as it runs (docs/robustness.md section 6; issue 22's soak).
//
// The stream: a closed-loop random trajectory (sim::Trajectory::random, closed_loop: it ends where and
// as it starts) of --lap-s seconds, played lap after lap for --minutes of stream time, in the room and
// with the camera, IMU and rendering of --scenario (default: the normal preset). Every lap's frames are
// rendered once, noise-free (sim::Renderer's radiance, cached as raw floats under --cache), and every
// frame of the stream gets its own sensor noise (Renderer::expose with the stream's frame index); every
// lap gets its own IMU noise and the bias random walk goes on from the lap before. So the stream never
// repeats, and its truth is the lap's spline at the time within the lap.
//
// The system: --tracker klt or raft, composed as roft_vio composes them by default (KLT with F-RANSAC;
// RAFT-small at scale 0.5, 6 iterations, anchored refinement with drop, KD-tree + F-RANSAC rejectors,
// hold at 2 DN), the VINS config's estimator at its freq, pipeline::Odometry between them. The driver
// takes the states and records as they come and keeps none (each pose is appended to a file), so what
// grows is the library's.
//
// Output (--out): soak.csv, a row per minute of stream (and at each --report minute): wall time, frames, poses, resets, RSS now and
// peak (VmRSS, VmHWM of /proc/self/status), mean tracking and estimator ms, the drift: the median
// distance between the estimate at each point of this lap and at the same point of the first whole lap
// after initialization (the truth is the same there: the loop closes), position [m] and rotation [deg],
// and the error of the estimated biases at the minute's last state (|ba - true| m/s², |bg - true| rad/s);
// trajectory.tum (estimate), groundtruth.tum (truth at the same times), summary.json; the lines printed
// at the --report minutes (default 5,15,30) and the ATE (SE(3)-aligned, the evo way) over the whole run
// and over each 5-minute segment.
#include <omp.h>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../examples/common/cli.hpp"
#include "../examples/common/logging.hpp"
#include "roft/estimator/params_from_config.hpp"
#include "roft/estimator/sliding_window.hpp"
#include "roft/eval/evaluate.hpp"
#include "roft/eval/trajectory_file.hpp"
#include "roft/frontend.hpp"
#include "roft/io/euroc.hpp"
#include "roft/io/vins_config.hpp"
#include "roft/pipeline/odometry.hpp"
#include "roft/pipeline/tracker_choice.hpp"
#include "roft/raft/model.hpp"
#include "roft/sim/imu_synthesizer.hpp"
#include "roft/sim/renderer.hpp"
#include "roft/sim/scenario.hpp"
#include "roft/sim/sequence.hpp"

namespace fs = std::filesystem;
using namespace roft;
using Camera = camera::PinholeRadtan<double>;

namespace {

const char* kUsage =
    "usage: soak [options]\n"
    "  --tracker T      klt (default) or raft, composed as roft_vio's defaults\n"
    "  --minutes M      stream time in minutes (default 30)\n"
    "  --lap-s S        the closed loop's duration in seconds (default 60)\n"
    "  --scenario F     scenario JSON (default examples/scenarios/normal.json; its trajectory.random sets the\n"
    "                   loop's speed, rates and box)\n"
    "  --seed N         trajectory, room and noise seed (default 1)\n"
    "  --report LIST    stream minutes to print memory at (default 5,15,30)\n"
    "  --config F       VINS config (default examples/config/euroc_mono_imu.yaml)\n"
    "  --weights F      RAFT-small weights (default weights/raft-small.safetensors)\n"
    "  --cache DIR      the lap's rendered radiance (default OUT/lap_cache; reused when it matches)\n"
    "  --out DIR        output folder (default soak_out)\n";

struct Options {
  std::string tracker = "klt";
  double minutes = 30, lap_s = 60;
  std::string scenario = ROFT_SOURCE_DIR "/examples/scenarios/normal.json";
  std::string config = ROFT_SOURCE_DIR "/examples/config/euroc_mono_imu.yaml";
  std::string weights = ROFT_SOURCE_DIR "/weights/raft-small.safetensors";
  std::uint64_t seed = 1;
  std::vector<double> report{5, 15, 30};
  std::string cache, out = "soak_out";
};

/// A /proc/self/status field in MB (VmRSS: resident now; VmHWM: the peak so far).
double status_mb(const char* field) {
  std::ifstream f("/proc/self/status");
  std::string line;
  const std::string key = std::string(field) + ":";
  while (std::getline(f, line))
    if (line.rfind(key, 0) == 0) return std::stod(line.substr(key.size())) / 1024.0;  // "  123456 kB"
  throw Error(std::string("/proc/self/status: no ") + field + " line");
}

double median(std::vector<double> v) {
  if (v.empty()) return -1;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

/// The lap's radiance, rendered once per frame into DIR/<k>.f32 (raw CV_32FC1 rows), with DIR/lap.json
/// naming what was rendered; a cache that names something else is rendered again.
class LapCache {
 public:
  LapCache(std::string dir, const nlohmann::json& key, int w, int h) : dir_(std::move(dir)), w_(w), h_(h) {
    fs::create_directories(dir_);
    std::ifstream in(dir_ + "/lap.json");
    if (in) {
      nlohmann::json have;
      try {
        in >> have;
      } catch (const nlohmann::json::exception&) {
      }
      complete_ = have == key;
    }
    key_ = key;
  }
  bool complete() const { return complete_; }
  void put(int k, const cv::Mat& radiance) {
    std::ofstream f(path(k), std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(radiance.ptr<float>(0)), static_cast<std::streamsize>(bytes()));
    require(f.good(), path(k) + ": write failed");
  }
  void finish() {
    std::ofstream f(dir_ + "/lap.json", std::ios::trunc);
    f << key_.dump(2) << "\n";
    require(f.good(), dir_ + "/lap.json: write failed");
    complete_ = true;
  }
  /// Frame k's radiance into `out` (allocated once).
  void get(int k, cv::Mat& out) const {
    out.create(h_, w_, CV_32FC1);
    std::ifstream f(path(k), std::ios::binary);
    f.read(reinterpret_cast<char*>(out.ptr<float>(0)), static_cast<std::streamsize>(bytes()));
    require(f.gcount() == static_cast<std::streamsize>(bytes()), path(k) + ": expected " + std::to_string(bytes()) +
                                                                      " bytes of radiance (a damaged cache: remove it)");
  }

 private:
  std::string path(int k) const { return dir_ + "/" + std::to_string(k) + ".f32"; }
  std::size_t bytes() const { return static_cast<std::size_t>(w_) * h_ * sizeof(float); }
  std::string dir_;
  nlohmann::json key_;
  int w_, h_;
  bool complete_ = false;
};

/// The stream's IMU, lap by lap: each lap's own noise (seed), the biases going on from the lap before.
class LapImu {
 public:
  LapImu(const sim::Trajectory& lap, sim::ImuSynthParams p, std::int64_t lap_ns, std::uint64_t seed)
      : lap_(lap), p_(std::move(p)), lap_ns_(lap_ns), seed_(seed) {
    last_.ba = p_.ba0, last_.bg = p_.bg0;
    next_lap();
  }
  /// The next sample of the stream.
  const ImuSample& peek() {
    if (i_ == samples_.size()) next_lap();
    return samples_[i_];
  }
  void pop() { last_ = truth_[i_++]; }
  /// The true biases of the last sample popped.
  const Eigen::Vector3d& last_ba() const { return last_.ba; }
  const Eigen::Vector3d& last_bg() const { return last_.bg; }

 private:
  struct Biases {
    Eigen::Vector3d ba, bg;
  };
  void next_lap() {
    sim::ImuSynthParams p = p_;
    p.seed = seed_ * 1000003ull + static_cast<std::uint64_t>(lap_index_);
    p.t_begin_s = 0;
    p.t_end_s = lap_.t_end();
    if (!truth_.empty()) p.ba0 = truth_.back().ba, p.bg0 = truth_.back().bg;  // the walk goes on
    sim::ImuSequence s = sim::synthesize_imu(lap_, p);
    samples_.clear();
    truth_.clear();
    const std::int64_t offset = lap_index_ * lap_ns_;
    for (std::size_t j = 0; j < s.samples.size() && s.samples[j].t_ns - lap_.t0_ns() < lap_ns_; ++j) {
      // (the loop's end, t = lap_ns, is the next lap's start)
      samples_.push_back(s.samples[j]);
      samples_.back().t_ns += offset;
      truth_.push_back({s.truth[j].ba, s.truth[j].bg});
    }
    require(!samples_.empty(), "soak: a lap without IMU samples");
    i_ = 0;
    ++lap_index_;
  }
  const sim::Trajectory& lap_;
  sim::ImuSynthParams p_;
  std::int64_t lap_ns_;
  std::uint64_t seed_;
  std::int64_t lap_index_ = 0;
  std::vector<ImuSample> samples_;
  std::vector<Biases> truth_;  // per sample: its true biases
  Biases last_;                // the last sample popped's (before any: the initial biases)
  std::size_t i_ = 0;
};

struct MinuteStats {
  double track_ms = 0, estimate_ms = 0;
  int tracked = 0, published = 0;
  std::vector<double> drift_m, drift_deg;  // this minute's states against the reference lap
  double ba_err = -1, bg_err = -1;         // |estimated - true| bias of the minute's last state
};

template <class Tracker>
int run(Tracker& tracker, const Options& o, const io::VinsConfig& cfg, const sim::Scenario& scen,
        const sim::Trajectory& lap, const sim::Renderer<Camera>& renderer, const LapCache& cache, int per_lap) {
  estimator::EstimatorParams params = estimator::params_from_config(cfg);
  estimator::SlidingWindow<10> est(params);
  pipeline::OdometryParams op;
  op.publish_hz = cfg.freq;
  pipeline::Odometry odo(tracker, est, op);

  const double rate = scen.camera_rate_hz;
  const std::int64_t lap_ns = std::llround(o.lap_s * 1e9), t0 = lap.t0_ns();
  const long total = std::lround(o.minutes * 60.0 * rate);
  LapImu imu(lap, scen.imu, lap_ns, o.seed);
  io::TumTrajectoryStream tum(o.out + "/trajectory.tum"), truth(o.out + "/groundtruth.tum");
  std::ofstream csv(o.out + "/soak.csv");
  require(csv.good(), o.out + "/soak.csv: cannot write");
  csv << "stream_min,wall_s,frames,poses,resets,rss_mb,peak_rss_mb,track_ms,estimate_ms,drift_m,drift_deg,ba_err_m_s2,bg_err_rad_s\n";

  // The reference lap: the first whole lap after the first state (the estimator initialized before it); its
  // estimate at each point of the loop, which every later lap's estimate at the same point is compared with.
  std::vector<std::optional<Eigen::Isometry3d>> ref(static_cast<std::size_t>(per_lap));
  long ref_lap = -1;
  std::size_t poses = 0;
  int resets_seen = 0;
  MinuteStats minute;
  std::vector<nlohmann::json> reports;
  std::size_t next_report = 0;
  const auto wall0 = std::chrono::steady_clock::now();
  cv::Mat radiance;
  auto wall = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count(); };
  auto count_resets = [&] {
    int n = 0;
    for (const auto& e : est.events()) n += e.kind == estimator::Event::Kind::Reset;
    return n;
  };
  auto take = [&] {
    for (const auto& s : odo.take_states()) {
      minute.ba_err = (s.ba - imu.last_ba()).norm();  // the IMU fed is at most one frame ahead of the state
      minute.bg_err = (s.bg - imu.last_bg()).norm();
      const std::int64_t since = s.t_ns - t0;
      const long lap_of = static_cast<long>(since / lap_ns);
      const int k = static_cast<int>(std::llround(1e-9 * static_cast<double>(since % lap_ns) * rate)) % per_lap;
      tum.append({s.t_ns, s.p_w_b, s.q_w_b});
      const Eigen::Isometry3d T_w_b = lap.at(1e-9 * static_cast<double>(since % lap_ns)).T_w_b;
      truth.append({s.t_ns, T_w_b.translation(), Eigen::Quaterniond(T_w_b.linear())});
      ++poses;
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = s.q_w_b.toRotationMatrix();
      T.translation() = s.p_w_b;
      if (ref_lap < 0) ref_lap = lap_of + 1;
      if (lap_of < ref_lap) continue;
      auto& r = ref[static_cast<std::size_t>(k)];
      if (lap_of == ref_lap) {
        r = T;
      } else if (r) {
        minute.drift_m.push_back((T.translation() - r->translation()).norm());
        minute.drift_deg.push_back(Eigen::AngleAxisd(r->linear().transpose() * T.linear()).angle() * 180.0 / M_PI);
      }
    }
    for (const auto& rec : odo.take_records()) {
      minute.track_ms += rec.track_ms, minute.tracked += rec.tracked;
      minute.estimate_ms += rec.estimate_ms, minute.published += rec.published;
    }
  };

  std::printf("soak: %s tracker, %.1f min of stream (%ld frames at %.0f Hz, %d per %.0f s lap), scenario %s, seed %llu\n",
              o.tracker.c_str(), o.minutes, total, rate, per_lap, o.lap_s, scen.name.c_str(),
              static_cast<unsigned long long>(o.seed));
  std::fflush(stdout);
  const long per_minute = std::lround(60.0 * rate);
  std::vector<long> report_frames;  // the frame count at each --report minute
  for (const double m : o.report) report_frames.push_back(std::lround(m * 60.0 * rate));
  std::int64_t t_last = t0;
  for (long g = 0; g < total; ++g) {
    const long lap_of = g / per_lap;
    const int k = static_cast<int>(g % per_lap);
    const std::int64_t t_ns = t0 + lap_of * lap_ns + std::llround(k / rate * 1e9);
    t_last = t_ns;
    while (imu.peek().t_ns <= t_ns) {
      odo.add_imu(imu.peek());
      imu.pop();
    }
    cache.get(k, radiance);
    odo.add_image(t_ns, renderer.expose(radiance, static_cast<std::uint64_t>(g)));
    take();
    const bool report_due = next_report < report_frames.size() && g + 1 >= report_frames[next_report];
    if ((g + 1) % per_minute == 0 || g + 1 == total || report_due) {
      const double stream_min = static_cast<double>(g + 1) / (60.0 * rate);
      const double rss = status_mb("VmRSS"), hwm = status_mb("VmHWM");
      resets_seen = count_resets();
      const double dm = median(minute.drift_m), dd = median(minute.drift_deg);
      const double track_ms = minute.track_ms / std::max(minute.tracked, 1);
      const double estimate_ms = minute.estimate_ms / std::max(minute.published, 1);
      char row[320];
      std::snprintf(row, sizeof row, "%.3f,%.1f,%ld,%zu,%d,%.1f,%.1f,%.2f,%.2f,%.4f,%.3f,%.4f,%.5f\n", stream_min, wall(), g + 1,
                    poses, resets_seen, rss, hwm, track_ms, estimate_ms, dm, dd, minute.ba_err, minute.bg_err);
      csv << row;
      csv.flush();
      while (next_report < report_frames.size() && g + 1 >= report_frames[next_report]) {
        std::printf("soak: %6.2f min of stream in %6.1f s: RSS %.1f MB, peak %.1f MB; %zu poses, %d reset(s); "
                    "tracking %.1f ms, estimator %.1f ms per published frame; drift from the reference lap %.3f m, %.2f deg\n",
                    stream_min, wall(), rss, hwm, poses, resets_seen, track_ms, estimate_ms, dm, dd);
        std::fflush(stdout);
        reports.push_back({{"stream_min", o.report[next_report]}, {"wall_s", wall()}, {"rss_mb", rss},
                           {"peak_rss_mb", hwm}, {"poses", poses}, {"resets", resets_seen}, {"drift_m", dm},
                           {"drift_deg", dd}});
        ++next_report;
      }
      minute = MinuteStats{};
    }
  }
  // The IMU just past the last frame, then whatever still waits.
  while (imu.peek().t_ns <= t_last + 50'000'000) {
    odo.add_imu(imu.peek());
    imu.pop();
  }
  odo.finish();
  take();
  const double wall_s = wall();
  resets_seen = count_resets();
  int inits = 0;
  for (const auto& e : est.events()) inits += e.kind == estimator::Event::Kind::Initialized;

  // ATE: the whole run, and each 5-minute segment aligned on its own.
  const auto est_traj = eval::read_trajectory(o.out + "/trajectory.tum").poses;
  const auto ref_traj = eval::read_trajectory(o.out + "/groundtruth.tum").poses;
  nlohmann::json summary = {{"tracker", o.tracker}, {"minutes", o.minutes}, {"lap_s", o.lap_s},
                            {"scenario", scen.name}, {"seed", o.seed}, {"frames", total},
                            {"poses", poses}, {"initializations", inits}, {"resets", resets_seen},
                            {"wall_s", wall_s}, {"peak_rss_mb", status_mb("VmHWM")}, {"reports", reports},
                            {"threads", omp_get_max_threads()}};
  if (est_traj.size() >= 3) {
    const eval::EvalResult all = eval::evaluate(ref_traj, est_traj);
    summary["ate_rmse_m"] = all.ate.stats.rmse;
    std::printf("soak: ATE over the whole run (SE(3)-aligned): RMSE %.4f m, max %.4f m over %zu poses\n",
                all.ate.stats.rmse, all.ate.stats.max, all.ate.stats.count);
    nlohmann::json seg = nlohmann::json::array();
    const std::int64_t seg_ns = 300'000'000'000LL;
    for (std::int64_t a = t0; a < t0 + static_cast<std::int64_t>(o.minutes * 60e9); a += seg_ns) {
      std::vector<StampedPose> e, r;
      for (std::size_t i = 0; i < est_traj.size(); ++i)
        if (est_traj[i].t_ns >= a && est_traj[i].t_ns < a + seg_ns) e.push_back(est_traj[i]), r.push_back(ref_traj[i]);
      if (e.size() < 3) continue;
      const eval::EvalResult s = eval::evaluate(r, e);
      seg.push_back({{"from_min", 1e-9 * static_cast<double>(a - t0) / 60.0}, {"ate_rmse_m", s.ate.stats.rmse},
                     {"poses", e.size()}});
      std::printf("soak:   minutes %4.0f-%-4.0f ATE RMSE %.4f m (%zu poses)\n", 1e-9 * static_cast<double>(a - t0) / 60.0,
                  std::min(o.minutes, 1e-9 * static_cast<double>(a - t0 + seg_ns) / 60.0), s.ate.stats.rmse, e.size());
    }
    summary["ate_segments"] = seg;
  }
  std::ofstream(o.out + "/summary.json") << summary.dump(2) << "\n";
  std::printf("soak: %ld frames in %.1f s (%.1f frames/s); %zu poses, %d initialization(s), %d reset(s); peak RSS %.1f MB\n",
              total, wall_s, static_cast<double>(total) / wall_s, poses, inits, resets_seen, status_mb("VmHWM"));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  examples::init_logging(argv[0]);  // as roft_vio: Ceres' expected failed steps of the initialization are not printed
  examples::Cli cli("soak", kUsage);
  Options o;
  cli.parse(argc, argv, [&](const std::string& a, const auto& value) {
    if (a == "--tracker") o.tracker = cli.choice<std::string>(a, value(), {{"klt", "klt"}, {"raft", "raft"}});
    else if (a == "--minutes") o.minutes = cli.number<double>(a, value(), 0.01, 1e4, "minutes in [0.01, 10000]");
    else if (a == "--lap-s") o.lap_s = cli.number<double>(a, value(), 1, 3600, "seconds in [1, 3600]");
    else if (a == "--scenario") o.scenario = value();
    else if (a == "--seed") o.seed = static_cast<std::uint64_t>(cli.number<double>(a, value(), 0, 1e15, "an integer >= 0"));
    else if (a == "--report") {
      o.report.clear();
      std::stringstream ss(value());
      std::string x;
      while (std::getline(ss, x, ',')) o.report.push_back(cli.number<double>("--report", x, 0, 1e4, "minutes"));
      std::sort(o.report.begin(), o.report.end());
    } else if (a == "--config") o.config = value();
    else if (a == "--weights") o.weights = value();
    else if (a == "--cache") o.cache = value();
    else if (a == "--out") o.out = value();
    else cli.usage_error("unknown option '" + a + "'");
  });
  try {
    const sim::Scenario scen = sim::read_scenario(o.scenario);
    const double per_lap_d = o.lap_s * scen.camera_rate_hz;
    require(std::abs(per_lap_d - std::round(per_lap_d)) < 1e-9 && std::abs(o.lap_s * scen.imu.rate_hz - std::round(o.lap_s * scen.imu.rate_hz)) < 1e-9,
            "soak: --lap-s " + std::to_string(o.lap_s) + " must hold a whole number of camera and IMU periods (" +
                o.scenario + ": " + std::to_string(scen.camera_rate_hz) + " Hz, " + std::to_string(scen.imu.rate_hz) + " Hz)");
    require(scen.td_s == 0 && scen.time_scale == 1.0, o.scenario + ": the soak plays the loop as it is (td_s 0, time_scale 1)");
    const int per_lap = static_cast<int>(std::lround(per_lap_d));
    const io::VinsConfig cfg = io::read_vins_config(o.config);
    const Camera cam = cfg.camera<Camera>();
    fs::create_directories(o.out);

    // The loop, its room and its renderer.
    sim::RandomParams rp = scen.random;
    rp.duration_s = o.lap_s;
    rp.closed_loop = true;
    const sim::Trajectory lap = sim::Trajectory::random(rp, o.seed);
    const auto calib = sim::scenario_calibration(scen);
    const Eigen::Isometry3d T_b_c(*calib.T_b_c);
    sim::SceneParams sp = scen.scene;
    sp.seed = scen.scene.seed + 1000 * o.seed;
    const sim::Scene scene = sim::build_scene(sim::sample_positions(lap, lap.t_begin(), lap.t_end(), T_b_c), sp);
    sim::RenderParams rparams = scen.render;
    rparams.seed = o.seed + 1;
    const sim::Renderer<Camera> renderer(calib.camera, T_b_c, rparams);
    const nlohmann::json key = {{"scenario", scen.json}, {"seed", o.seed}, {"lap_s", o.lap_s}, {"frames", per_lap}};
    LapCache cache(o.cache.empty() ? o.out + "/lap_cache" : o.cache, key, calib.camera.width(), calib.camera.height());
    if (!cache.complete()) {
      const auto c0 = std::chrono::steady_clock::now();
      for (int k = 0; k < per_lap; ++k)
        cache.put(k, renderer.render(scene, lap, scen.lighting, k / scen.camera_rate_hz, k / scen.camera_rate_hz,
                                     static_cast<std::uint64_t>(k)).radiance);
      cache.finish();
      std::printf("soak: rendered the %d frames of the lap in %.1f s\n", per_lap,
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count());
    }

    // roft_vio's default trackers (pipeline::TrackerChoice's defaults: RAFT-small at scale 0.5, 6
    // iterations, anchored refinement with drop, KD-tree + F-RANSAC; or VINS-Mono's KLT).
    pipeline::TrackerChoice choice = o.tracker == "klt" ? pipeline::TrackerChoice::klt() : pipeline::TrackerChoice{};
    choice.weights = o.weights;
    int rc = 0;
    pipeline::with_tracker(cfg, cam, choice, [&](auto& t) { rc = run(t, o, cfg, scen, lap, renderer, cache, per_lap); });
    return rc;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "soak: %s\n", e.what());
    return 1;
  }
}
