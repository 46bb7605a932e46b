// roft_vio — the whole odometry (ROFT-VINS): the feature tracker (RAFT or KLT) into VINS-Mono's
// sliding-window estimator, over an EuRoC/ASL folder, with the evaluation when ground truth exists.
//
//   roft_vio [--dataset DIR] [--config FILE] [--tracker raft|klt] [--out DIR] [--frames N]
//            [--publish-hz HZ] [--scale S] [--iters N] [--weights FILE] [--refine off|on|drop|anchor|anchor-drop]
//            [--refine-smooth S] [--refine-noise on|off] [--refine-window H] [--refine-inside F] [--refine-max-drop F] [--refine-max-flat N] [--refine-veto-anchor keep|renew]
//            [--rejector kdtree|fransac|both] [--hold-contrast DN] [--features] [--reanchor depth|point]
//            [--init-frames window|all] [--replay FEATURES_CSV] [--bad-rows error|skip] [--unsorted error|sort]
//            [--vision-gap S] [--track all|published] [--realtime] [--realtime-speed F]
//
// Defaults: the bundled real EuRoC MH_01 excerpt (tests/data/euroc/MH_01_10s: 10 s of hand-held
// excitation at 20 Hz), examples/config/euroc_mono_imu.yaml, the RAFT tracker (RAFT-small at scale
// 0.5, 6 iterations, anchored refinement dropping what neither alignment accepts, KD-tree then
// F-RANSAC rejection, frames without information held; the paper's tracker is --refine off --rejector kdtree
// --hold-contrast 0), out = roft_vio_out. The KLT tracker is VINS-Mono's front end
// (CLAHE as the config's `equalize`, 21x21 pyramidal KLT, fundamental-matrix RANSAC at F_threshold).
// --publish-hz: frames per second handed to the estimator (default: the config's `freq`; 0: all).
// --track published: RAFT tracks only the images handed to the estimator (pipeline::OdometryParams::
// track_every_image; docs/frontend.md section 14). --realtime: the images come at their timestamps and a
// stale one (its successor has arrived) is dropped, counted in metrics.json's realtime_dropped;
// --realtime-speed F plays that clock F times as fast (0.2: a camera five times slower, or this machine five
// times faster; the sanitized test build uses it).
// --refine on|drop: RAFT's points refined on the full-resolution images (flow::RefinedFlow, roft's
// addition to the paper's tracker); anchor: also aligned against each track's first patch, so that
// the frame-to-frame errors do not accumulate (flow::AnchoredFlow); anchor-drop (the default): a
// point that neither alignment accepts is lost. --rejector: the KD-tree motion test (the paper's),
// VINS-Mono's fundamental-matrix RANSAC, or both in sequence (the default); docs/frontend.md section 6.
// --hold-contrast DN: a frame whose contrast above its noise is below DN grey levels is held (no flow,
// no feature; the next frame is tracked from the last one not held; frontend::TrackerParams::
// hold_contrast_dn): default 2 for RAFT (less than a bit of the scene left, as with the lights off),
// 0 (off) for KLT, as VINS-Mono; docs/frontend.md section 10. A frame without features never reaches the estimator
// (pipeline::Odometry). --features: also write every frame's feature message.
// --reanchor: what a feature keeps when its anchor frame is marginalized (estimator::FeatureManagerOptions::
// reanchor): its depth on the next frame's ray (VINS-Mono, the default) or its estimated point.
// --init-frames: the frames the initialization's visual-inertial alignment runs over
// (estimator::EstimatorParams::init_all_frames): the window's (default) or all since its oldest (VINS-Mono).
// --replay: no tracker; each image's feature message is read from a features.csv an earlier run wrote
// (--features), so that estimator settings can be compared on the same tracks in seconds (the images
// are read and checked, not tracked; every timestamp in the file must be one of the dataset's images).
//
// The stream is replayed as a robot would see it: IMU samples and images merged by timestamp (the
// IMU up to an image's time first), fed to pipeline::Odometry.
//
// Writes, in --out:
//   trajectory.tum      t x y z qx qy qz qw (t in s; evo_ape tum GT trajectory.tum -a), written pose by
//                       pose as the estimator produces them, flushed: a run killed at any point leaves
//                       every pose so far (the other files are written at the end, each atomically:
//                       a temporary file, then renamed)
//   trajectory.csv      EuRoC state layout: t [ns], p, q (w x y z), v, b_w, b_a
//   frames.csv          per image: t [ns], features, published, estimated, track_ms, estimate_ms,
//                       solve_features (features with a depth in the solve; -1 when none ran),
//                       solve_reprojection_px (median reprojection error after it, px at focal 460),
//                       solve_imu_chi2 (largest IMU-factor r^T r after it),
//                       solve_depth_m (median depth of the solved features after it, m),
//                       solve_long_tracks (the frame's features with >= 4 observations in the window),
//                       held (1: the tracker held the frame, --hold-contrast),
//                       tracked (0: the tracker skipped it, --track published)
//   events.txt          initialization attempts, resets, dropped frames, vision gaps (tracks across a gap
//                       in the images that the IMU contradicted, restarted: docs/robustness.md)
//   features.csv        with --features: timestamp_ns,id,u,v,x,y,vx,vy,track_count per feature per frame
//   with ground truth:  metrics.json (ATE SE3 and RPE delta 1 frame, evo's definitions),
//                       trajectory_xy.png (top view, ours green / KLT purple), ate_over_time.png
// Faults in the data (docs/robustness.md): an image file that cannot be decoded is skipped with a
// warning (counted: "unreadable" in the summary, unreadable_images in metrics.json) and the tracker
// goes on from the last image it had; the readers' policies (roft/io/euroc.hpp) handle rows: a
// missing image file or a duplicated timestamp is skipped with a warning, a timestamp out of order
// or a malformed row (a non-finite value, a field that is not a number) is an error naming the file
// and line, unless --unsorted sort (rows sorted, a warning each) or --bad-rows skip (the row dropped,
// a warning each; the IMU gap it leaves is integrated over like any other).
// SIGINT or SIGTERM: the run stops after the frame in progress and writes every file for what it
// processed (metrics.json: "interrupted": "SIGINT", "images": how many it got to, unreadable ones
// included); a second SIGINT (SIGTERM) ends it at once. A signal after the last image stops nothing.
// trajectory.tum and features.csv are flushed frame by frame, the rest written at the end.
// Exit status: 0 done, 1 failed (bad data, the estimator never initialized), 2 bad usage,
// 130 / 143 stopped by SIGINT / SIGTERM (outputs written).
#include <omp.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/cli.hpp"
#include "common/features_csv.hpp"
#include "common/hold_option.hpp"
#include "common/logging.hpp"
#include "common/progress.hpp"
#include "common/refine_options.hpp"
#include "common/stop_signal.hpp"
#include "common/warnings.hpp"
#include "roft/estimator/params_from_config.hpp"
#include "roft/estimator/sliding_window.hpp"
#include "roft/eval/evaluate.hpp"
#include "roft/eval/plot.hpp"
#include "roft/frontend.hpp"
#include "roft/io/euroc.hpp"
#include "roft/io/vins_config.hpp"
#include "roft/pipeline/odometry.hpp"
#include "roft/pipeline/tracker_choice.hpp"
#include "roft/raft/model.hpp"

using namespace roft;
using Camera = camera::PinholeRadtan<double>;
namespace fs = std::filesystem;

namespace {

const char* kUsage =
    "usage: roft_vio [--dataset DIR] [--config FILE] [--tracker raft|klt] [--out DIR] [--frames N]\n"
    "                [--publish-hz HZ] [--scale S] [--iters N] [--weights FILE] [--refine on|off|drop|anchor|anchor-drop]\n"
    "                [--refine-smooth S] [--refine-noise on|off] [--refine-window H] [--refine-inside F] [--refine-max-drop F] [--refine-max-flat N] [--refine-veto-anchor keep|renew]\n"
    "                [--rejector kdtree|fransac|both] [--hold-contrast DN] [--features]\n"
    "                [--reanchor depth|point] [--init-frames window|all] [--replay FEATURES_CSV]\n"
    "                [--bad-rows error|skip] [--unsorted error|sort] [--vision-gap S]\n"
    "                [--track all|published] [--realtime] [--realtime-speed F]\n"
    "  --dataset DIR     EuRoC/ASL folder (DIR/mav0/cam0, imu0; ground truth optional)\n"
    "                    default: the bundled EuRoC MH_01 excerpt (" ROFT_DEFAULT_DATASET ")\n"
    "  --config FILE     VINS-Mono / VINS-Fusion YAML (default " ROFT_DEFAULT_CONFIG ")\n"
    "  --tracker T       raft (default) or klt\n"
    "  --out DIR         output folder (default roft_vio_out)\n"
    "  --frames N        only the first N images\n"
    "  --publish-hz HZ   frames per second given to the estimator (default: the config's freq; 0: all)\n"
    "  --scale S, --iters N, --weights FILE   RAFT: input scale (0.5), GRU iterations (6), checkpoint\n"
    "RAFT's refinement (docs/frontend.md; roft's addition to the paper's tracker):\n"
    ROFT_REFINE_USAGE
    "  --rejector R      RAFT's outlier rejector: kdtree (the paper's), fransac (VINS-Mono's fundamental-\n"
    "                    matrix RANSAC at the config's F_threshold) or both (default: KD-tree, then F-RANSAC)\n"
    "                    (the paper's RAFT tracker: --refine off --rejector kdtree --hold-contrast 0)\n"
    "  --hold-contrast DN  hold a frame whose contrast above its noise is below DN grey levels: no flow,\n"
    "                    no features, tracked on from the last frame not held (default: 2 for raft,\n"
    "                    less than a bit of the scene left; 0, off, for klt as in VINS-Mono)\n"
    "  --features        also write DIR/features.csv (every frame's feature message)\n"
    "  --reanchor R      depth (default, VINS-Mono) or point: what a feature keeps when its anchor frame\n"
    "                    is marginalized (docs/estimator.md)\n"
    "  --init-frames F   window (default) or all (VINS-Mono): the frames the initialization aligns\n"
    "  --replay FILE     no tracker: the feature messages of FILE (a features.csv written by --features)\n"
    "  --bad-rows P      a malformed row of the dataset's CSVs (non-finite value, not a number, wrong field\n"
    "                    count): error (default, naming file and line) or skip (dropped with a warning)\n"
    "  --unsorted P      a row whose timestamp is before the previous row's: error (default) or sort\n"
    "  --vision-gap S    after more than S s without a frame, tracks across the gap that the IMU contradicts\n"
    "                    are restarted (default 0.5; 0: never checked, VINS-Mono; docs/robustness.md)\n"
    "  --track T         the images the tracker runs on: all (default; VINS-Mono: KLT needs small motion) or\n"
    "                    published (RAFT only: those handed to the estimator, --publish-hz; the flow spans the\n"
    "                    skipped ones, half the tracking per image; docs/frontend.md section 14)\n"
    "  --realtime        live: images are given at their timestamps (the first at the start), and an image\n"
    "                    whose successor has already arrived when it would be read is dropped, as a camera\n"
    "                    driver's one-image queue drops it (counted; the IMU is never dropped). Results then\n"
    "                    depend on the machine and its load; without it (offline) every image is processed\n"
    "  --realtime-speed F with --realtime: the stream's clock runs F times as fast (default 1; 0.2 gives each\n"
    "                    image five times as long, as a five times faster machine would have)\n";

struct Options {
  std::string dataset = ROFT_DEFAULT_DATASET, config = ROFT_DEFAULT_CONFIG, tracker = "raft", out = "roft_vio_out";
  std::string weights = ROFT_DEFAULT_WEIGHTS;
  std::string replay;  // features.csv to replay instead of tracking
  int frames = 1 << 30;
  double publish_hz = -1;  // < 0: the config's freq
  float scale = 0.5f;
  int iters = 6;
  examples::RefineOptions refine;      // RAFT's refinement (--refine, --refine-*)
  std::string rejector = "both";       // RAFT's: kdtree, fransac or both
  examples::HoldOption hold;           // --hold-contrast (resolved to the tracker's default after parsing)
  double hold_contrast_dn = 0;         // what the tracker uses
  bool features = false;
  estimator::FeatureManagerOptions::Reanchor reanchor = estimator::FeatureManagerOptions{}.reanchor;
  bool init_all_frames = estimator::EstimatorParams{}.init_all_frames;
  io::OnMalformed bad_rows = io::OnMalformed::error;
  io::OnUnsorted unsorted = io::OnUnsorted::error;
  double vision_gap_s = estimator::EstimatorParams{}.vision_gap_s;
  bool track_published = false;  // --track published: only the images handed to the estimator are tracked
  bool realtime = false;   // --realtime: images at their timestamps, stale ones dropped
  double realtime_speed = 1;  // --realtime-speed: the stream's clock runs this many times as fast
};

/// The tracker, with each frame's feature message optionally appended to a CSV (roft_track's format).
template <class Tracker>
struct RecordingTracker {
  Tracker& tracker;
  std::ofstream* csv = nullptr;
  std::vector<std::uint8_t> held;  // per frame: the tracker held it (TrackerParams::hold_contrast_dn)
  frontend::FeatureFrame track(std::int64_t t_ns, const cv::Mat& img) {
    frontend::FeatureFrame f = tracker.track(t_ns, img);
    if constexpr (requires { tracker.stats().held; }) held.push_back(tracker.stats().held);
    else held.push_back(0);
    if (csv) {
      examples::write_feature_rows(*csv, t_ns, f);
      csv->flush();  // a run stopped at any point keeps every frame's features so far
    }
    return f;
  }
};

/// Hands out the feature messages recorded in a features.csv (the image is not looked at).
struct ReplayTracker {
  std::map<std::int64_t, frontend::FeatureFrame> frames;
  frontend::FeatureFrame track(std::int64_t t_ns, const cv::Mat&) {
    const auto it = frames.find(t_ns);
    if (it != frames.end()) return it->second;
    frontend::FeatureFrame empty;  // no row: the tracker had no feature in this frame
    empty.timestamp_ns = t_ns;
    return empty;
  }
};

struct Result {
  std::vector<estimator::State> states;
  std::vector<estimator::Event> events;
  std::vector<pipeline::FrameRecord> records;
  std::vector<std::uint8_t> held;  // per record
  std::vector<std::string> unreadable;  // warnings: images that could not be decoded, skipped
  int images = 0;                       // images read (of --frames, unreadable ones included)
  int realtime_dropped = 0;             // --realtime: images dropped because the next had arrived
  bool interrupted = false;             // SIGINT/SIGTERM stopped the loop before the last image
  double wall_s = 0;
};

template <class Tracker>
Result run(Tracker& raw_tracker, const io::EurocDataset& ds, const io::VinsConfig& cfg, const Options& o) {
  estimator::EstimatorParams params = estimator::params_from_config(cfg);
  params.features.reanchor = o.reanchor;
  params.init_all_frames = o.init_all_frames;
  params.vision_gap_s = o.vision_gap_s;
  estimator::SlidingWindow<10> est(params);
  pipeline::OdometryParams op;
  op.publish_hz = o.publish_hz >= 0 ? o.publish_hz : cfg.freq;
  op.track_every_image = !o.track_published;
  std::ofstream csv;
  if (o.features) {
    fs::create_directories(o.out);
    csv.open(o.out + "/features.csv");
    require(static_cast<bool>(csv), o.out + "/features.csv: cannot write");
    csv << examples::kFeaturesCsvHeader;
  }
  RecordingTracker<Tracker> tracker{raw_tracker, o.features ? &csv : nullptr, {}};
  pipeline::Odometry odo(tracker, est, op);
  const auto& images = ds.cameras[0].images;
  const int n = std::min<int>(o.frames, static_cast<int>(images.size()));
  Result r;
  // Each pose is written as it is produced, flushed: a run killed at any point leaves them all.
  fs::create_directories(o.out);
  io::TumTrajectoryStream tum(o.out + "/trajectory.tum");
  auto take_states = [&] {
    for (auto& s : odo.take_states()) {
      tum.append({s.t_ns, s.p_w_b, s.q_w_b});
      r.states.push_back(s);
    }
    for (auto& rec : odo.take_records()) r.records.push_back(rec);
  };
  examples::ProgressBar bar(std::string("roft_vio (") + o.tracker + ")", n);
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t imu = 0;
  int k = 0;
  for (; k < n && !examples::StopSignal::requested(); ++k) {
    const auto& e = images[static_cast<std::size_t>(k)];
    while (imu < ds.imu.size() && ds.imu[imu].t_ns <= e.t_ns) odo.add_imu(ds.imu[imu++]);
    if (o.realtime) {  // the stream's clock: image k arrives at (t_k - t_0) after the start
      const auto arrival = [&](int i) {
        return t0 + std::chrono::nanoseconds(std::llround(
                        static_cast<double>(images[static_cast<std::size_t>(i)].t_ns - images[0].t_ns) / o.realtime_speed));
      };
      if (std::chrono::steady_clock::now() < arrival(k)) std::this_thread::sleep_until(arrival(k));
      if (k + 1 < n && std::chrono::steady_clock::now() >= arrival(k + 1)) {  // stale: the next one is here
        ++r.realtime_dropped;
        bar.tick(k + 1);
        continue;
      }
    }
    if (!odo.tracks(e.t_ns)) {  // --track published: an image the rate control skips is not decoded
      odo.add_image(e.t_ns, cv::Mat());
      take_states();
      bar.tick(k + 1);
      continue;
    }
    const cv::Mat img = cv::imread(e.path, cv::IMREAD_GRAYSCALE);
    if (img.empty()) {  // a corrupt or truncated file: skipped, as a camera's dropped frame
      r.unreadable.push_back(e.path + ": cannot decode the image (corrupt or not an image file); frame skipped");
      bar.tick(k + 1);
      continue;
    }
    require(img.cols == cfg.image_width && img.rows == cfg.image_height,
            e.path + ": image is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) + ", the config " +
                cfg.camera_path + " says " + std::to_string(cfg.image_width) + "x" + std::to_string(cfg.image_height));
    odo.add_image(e.t_ns, img);
    take_states();
    bar.tick(k + 1);
  }
  r.images = k;
  r.interrupted = k < n;
  // The IMU just after the last image lets the estimator process it; then whatever still waits.
  const std::int64_t t_last = k > 0 ? images[static_cast<std::size_t>(k - 1)].t_ns : 0;
  while (imu < ds.imu.size() && ds.imu[imu].t_ns <= t_last + 50'000'000) odo.add_imu(ds.imu[imu++]);
  odo.finish();
  take_states();
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.events = est.events();
  // held: one entry per tracked image; records: one per image read and decodable.
  std::size_t h = 0;
  for (const auto& rec : r.records) r.held.push_back(rec.tracked && h < tracker.held.size() ? tracker.held[h++] : 0);
  return r;
}

const char* kind_name(estimator::Event::Kind k) {
  switch (k) {
    case estimator::Event::Kind::InitFailed: return "init failed";
    case estimator::Event::Kind::Initialized: return "initialized";
    case estimator::Event::Kind::Reset: return "reset";
    case estimator::Event::Kind::FrameDropped: return "frame dropped";
    case estimator::Event::Kind::VisionGap: return "vision gap";
  }
  return "?";
}

void write_outputs(const Result& r, const io::EurocDataset& ds, const Options& o) {
  // trajectory.tum was written pose by pose (run()); the rest whole, each atomically (a temporary, renamed).
  fs::create_directories(o.out);
  {
    std::ostringstream f;
    f << "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z [],"
         "v_RS_R_x [m s^-1],v_RS_R_y [m s^-1],v_RS_R_z [m s^-1],b_w_RS_S_x [rad s^-1],b_w_RS_S_y [rad s^-1],"
         "b_w_RS_S_z [rad s^-1],b_a_RS_S_x [m s^-2],b_a_RS_S_y [m s^-2],b_a_RS_S_z [m s^-2]\n";
    char line[512];
    for (const auto& s : r.states) {
      std::snprintf(line, sizeof line, "%lld,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f\n",
                    static_cast<long long>(s.t_ns), s.p_w_b.x(), s.p_w_b.y(), s.p_w_b.z(), s.q_w_b.w(), s.q_w_b.x(),
                    s.q_w_b.y(), s.q_w_b.z(), s.v_w.x(), s.v_w.y(), s.v_w.z(), s.bg.x(), s.bg.y(), s.bg.z(), s.ba.x(),
                    s.ba.y(), s.ba.z());
      f << line;
    }
    io::write_file_atomically(o.out + "/trajectory.csv", f.str());
  }
  {
    std::ostringstream f;
    f << "#timestamp [ns],features,published,estimated,track_ms,estimate_ms,solve_features,solve_reprojection_px,solve_imu_chi2,solve_depth_m,solve_long_tracks,held,tracked\n";
    for (std::size_t i = 0; i < r.records.size(); ++i) {
      const auto& k = r.records[i];
      f << k.t_ns << ',' << k.features << ',' << k.published << ',' << k.estimated << ',' << k.track_ms << ','
        << k.estimate_ms << ',' << k.solve_features << ',' << k.solve_reprojection_px << ','
        << k.solve_imu_chi2 << ',' << k.solve_depth_m << ',' << k.solve_long_tracks << ',' << int(r.held[i]) << ',' << k.tracked << '\n';
    }
    io::write_file_atomically(o.out + "/frames.csv", f.str());
  }
  {
    std::ostringstream f;
    const std::int64_t t0 = ds.cameras[0].images.front().t_ns;
    for (const auto& e : r.events)
      f << e.t_ns << " (" << 1e-9 * static_cast<double>(e.t_ns - t0) << " s) " << kind_name(e.kind) << ": " << e.what
        << '\n';
    io::write_file_atomically(o.out + "/events.txt", f.str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  examples::init_logging(argv[0]);
  const examples::Cli cli("roft_vio", kUsage);
  Options o;
  cli.parse(argc, argv, [&](const std::string& s, const auto& value) {
    if (s == "--dataset") o.dataset = value();
    else if (s == "--config") o.config = value();
    else if (s == "--tracker") o.tracker = cli.choice<std::string>(s, value(), {{"raft", "raft"}, {"klt", "klt"}});
    else if (s == "--out") o.out = value();
    else if (s == "--frames") o.frames = cli.integer(s, value(), 1);
    else if (s == "--publish-hz") o.publish_hz = cli.number<double>(s, value(), 0.0, 1000.0, "a rate in Hz in [0, 1000]");
    else if (s == "--scale") o.scale = cli.number<float>(s, value(), 0.05f, 4.0f, "a scale in [0.05, 4]");
    else if (s == "--iters") o.iters = cli.integer(s, value(), 1);
    else if (s == "--weights") o.weights = value();
    else if (o.refine.parse(cli, s, value)) {}
    else if (s == "--rejector")
      o.rejector = cli.choice<std::string>(s, value(), {{"kdtree", "kdtree"}, {"fransac", "fransac"}, {"both", "both"}});
    else if (s == "--features") o.features = true;
    else if (o.hold.parse(cli, s, value)) {}
    else if (s == "--reanchor") {
      using R = estimator::FeatureManagerOptions::Reanchor;
      o.reanchor = cli.choice<R>(s, value(), {{"depth", R::KeepDepth}, {"point", R::KeepPoint}});
    } else if (s == "--replay") o.replay = value();
    else if (s == "--bad-rows")
      o.bad_rows = cli.choice<io::OnMalformed>(s, value(), {{"error", io::OnMalformed::error}, {"skip", io::OnMalformed::skip}});
    else if (s == "--unsorted")
      o.unsorted = cli.choice<io::OnUnsorted>(s, value(), {{"error", io::OnUnsorted::error}, {"sort", io::OnUnsorted::sort}});
    else if (s == "--vision-gap")
      o.vision_gap_s = cli.number<double>(s, value(), 0.0, 3600.0, "a time in s in [0, 3600] (0: off)");
    else if (s == "--realtime") o.realtime = true;
    else if (s == "--realtime-speed")
      o.realtime_speed = cli.number<double>(s, value(), 0.001, 1000.0, "a speed factor in [0.001, 1000]");
    else if (s == "--track") o.track_published = cli.choice<bool>(s, value(), {{"all", false}, {"published", true}});
    else if (s == "--init-frames") o.init_all_frames = cli.choice<bool>(s, value(), {{"window", false}, {"all", true}});
    else cli.usage_error("unknown argument " + s);
  });
  o.refine.check(cli, o.tracker == "raft" && o.replay.empty(),
                 o.replay.empty() ? "the refinement is the RAFT tracker's" : "--replay reads recorded tracks");
  if (!o.replay.empty() && o.hold.given())
    cli.usage_error("--hold-contrast has no effect: --replay reads recorded tracks");
  if (!o.replay.empty()) o.tracker = "replay", o.refine.mode = "off";
  if (o.realtime_speed != 1 && !o.realtime) cli.usage_error("--realtime-speed has no effect without --realtime");
  if (o.track_published && o.tracker != "raft")
    cli.usage_error("--track published: only the RAFT tracker's flow spans skipped images (KLT needs every image; --replay replays them)");
  o.hold_contrast_dn = o.hold.resolve(o.tracker == "raft");
  const examples::StopSignal stop;  // SIGINT/SIGTERM: stop reading, write everything so far
  try {
    io::ReadPolicy policy;
    policy.malformed = o.bad_rows;
    policy.unsorted = o.unsorted;
    std::vector<std::string> warnings;
    policy.on_warning = [&](const std::string& w) { warnings.push_back(w); };
    const io::EurocDataset ds = io::read_euroc(o.dataset, policy);
    examples::print_warnings("roft_vio", warnings);
    const io::VinsConfig cfg = io::read_vins_config(o.config);
    const Camera cam = cfg.camera<Camera>();
    const std::string refine_label = o.tracker == "raft" && o.refine.refines() ? " (" + o.refine.label() + ")" : "";
    std::printf("roft_vio: %s, %zu images, %zu IMU samples%s; config %s; tracker %s%s%s\n", ds.root.c_str(),
                ds.cameras[0].images.size(), ds.imu.size(), ds.groundtruth.empty() ? "" : ", ground truth",
                o.config.c_str(), o.tracker.c_str(), refine_label.c_str(),
                o.tracker != "raft" ? "" : o.rejector == "kdtree" ? ", KD-tree rejector"
                : o.rejector == "fransac" ? ", F-RANSAC rejector" : ", KD-tree + F-RANSAC rejectors");
    Result r;
    if (!o.replay.empty()) {
      ReplayTracker t{examples::read_feature_csv(o.replay)};
      std::set<std::int64_t> image_times;
      for (const auto& e : ds.cameras[0].images) image_times.insert(e.t_ns);
      for (const auto& [t_ns, f] : t.frames)
        require(image_times.count(t_ns) == 1, o.replay + ": timestamp " + std::to_string(t_ns) + " is not an image of " +
                                                  ds.root + " (a features file of another dataset?)");
      r = run(t, ds, cfg, o);
    } else {
      // One tracker type per (flow, refinement, rejector), composed at compile time.
      pipeline::TrackerChoice choice;
      choice.flow = o.tracker == "klt" ? pipeline::TrackerChoice::Flow::klt : pipeline::TrackerChoice::Flow::raft;
      using Rej = pipeline::TrackerChoice::Rejector;
      choice.rejector = o.rejector == "kdtree" ? Rej::kdtree : o.rejector == "fransac" ? Rej::fransac : Rej::both;
      choice.weights = o.weights;
      choice.video.scale = o.scale;
      choice.video.iters = o.iters;
      o.refine.apply(choice);
      choice.hold_contrast_dn = o.hold_contrast_dn;
      pipeline::with_tracker(cfg, cam, choice, [&](auto& t) { r = run(t, ds, cfg, o); });
    }
    write_outputs(r, ds, o);
    examples::print_warnings("roft_vio", r.unreadable);
    // A signal after the last image was read stops nothing: the run completes as if none came.
    const char* interrupted = r.interrupted ? stop.name() : "";
    const int exit_ok = r.interrupted ? 128 + stop.received() : 0;
    if (r.interrupted)
      std::printf("roft_vio: interrupted by %s after %d of %d images; the outputs cover those\n", interrupted, r.images,
                  std::min<int>(o.frames, static_cast<int>(ds.cameras[0].images.size())));
    const std::int64_t t0 = ds.cameras[0].images.front().t_ns;
    int inits = 0, resets = 0, dropped = 0, gaps = 0;
    for (const auto& e : r.events) {
      inits += e.kind == estimator::Event::Kind::Initialized;
      resets += e.kind == estimator::Event::Kind::Reset;
      dropped += e.kind == estimator::Event::Kind::FrameDropped;
      gaps += e.kind == estimator::Event::Kind::VisionGap;
      if (e.kind != estimator::Event::Kind::FrameDropped)
        std::printf("  %.2f s  %s: %s\n", 1e-9 * static_cast<double>(e.t_ns - t0), kind_name(e.kind), e.what.c_str());
    }
    double track = 0, estimate = 0;
    int published = 0, held = 0, tracked = 0;
    for (const auto& k : r.records)
      track += k.track_ms, estimate += k.estimate_ms, published += k.published, tracked += k.tracked;
    for (const std::uint8_t h : r.held) held += h;
    const double nrec = std::max<double>(1, static_cast<double>(r.records.size()));
    std::printf("roft_vio: %zu images in %.1f s (%.1f frames/s): tracking %.1f ms/frame (%d tracked, %.1f ms each), estimator %.1f ms per "
                "published frame (%d published, %d held, %zu unreadable); %zu poses, %d initialization(s), %d reset(s), %d dropped frame(s), %d vision gap(s)\n",
                r.records.size(), r.wall_s, static_cast<double>(r.records.size()) / r.wall_s, track / nrec, tracked,
                track / std::max(tracked, 1), estimate / std::max(published, 1), published, held, r.unreadable.size(),
                r.states.size(), inits, resets, dropped, gaps);
    if (o.realtime) {
      const double span = r.images > 1 ? 1e-9 * static_cast<double>(ds.cameras[0].images[static_cast<std::size_t>(r.images - 1)].t_ns -
                                                                        ds.cameras[0].images[0].t_ns)
                                       : 0.0;
      std::printf("roft_vio: --realtime: %d of %d images dropped (the next one had arrived), %.1f s of stream in %.1f s%s\n",
                  r.realtime_dropped, r.images, span, r.wall_s,
                  o.realtime_speed == 1 ? "" : (" (its clock at " + eval::format_number(o.realtime_speed) + "x)").c_str());
    }
    std::printf("roft_vio: wrote %s/{trajectory.tum, trajectory.csv, frames.csv, events.txt}\n", o.out.c_str());
    if (r.states.empty()) {
      std::fprintf(stderr, "roft_vio: the estimator never initialized (see %s/events.txt)\n", o.out.c_str());
      return r.interrupted ? exit_ok : 1;
    }
    if (!ds.groundtruth.empty()) {
      std::vector<StampedPose> gt, est;
      for (const auto& g : ds.groundtruth) gt.push_back({g.t_ns, g.p_w_b, g.q_w_b});
      for (const auto& s : r.states) est.push_back({s.t_ns, s.p_w_b, s.q_w_b});
      eval::EvalOptions eo;  // evo's defaults: nearest stamp within 0.01 s, SE3 Umeyama, RPE delta 1 frame
      const eval::EvalResult ev = eval::evaluate(gt, est, eo);
      // The Sim3 scale on the poses already matched (Umeyama's scale does not change under the SE3 fit).
      eval::AlignOptions sim3;
      sim3.mode = eval::AlignMode::sim3;
      const double sim3_scale = eval::align(ev.ref, ev.est, sim3).transform.s;
      const bool raft_refined = o.tracker == "raft" && o.refine.refines();
      nlohmann::json j = {{"tracker", o.tracker},
                          {"refine", raft_refined ? o.refine.mode : "off"},
                          {"refine_smooth_px", raft_refined ? o.refine.smooth_px : 0.0},
                          {"refine_noise", raft_refined && o.refine.noise},
                          {"refine_half_window", raft_refined ? o.refine.half_window : 0},
                          {"refine_window_noise_ref_dn", raft_refined && o.refine.noise ? o.refine.window_noise_ref_dn : 0.0},
                          {"refine_max_half_window", raft_refined && o.refine.noise && o.refine.window_noise_ref_dn > 0 ? o.refine.max_half_window : 0},
                          {"refine_min_inside_fraction", raft_refined ? o.refine.min_inside_fraction : 0.0},
                          {"refine_max_drop_fraction", raft_refined && o.refine.mode == "anchor-drop" ? o.refine.max_drop_fraction : 0.0},
                          {"refine_max_flat_frames", raft_refined && o.refine.mode == "anchor-drop" ? o.refine.max_flat_frames : -1},
                          {"refine_veto_keeps_anchor", raft_refined && o.refine.mode == "anchor-drop" && o.refine.veto_keeps_anchor},
                          {"refine_warp", raft_refined && o.refine.anchored() ? (o.refine.warp == flow::PatchWarp::affine ? "affine"
                                          : o.refine.warp == flow::PatchWarp::similarity ? "similarity" : "translation") : "none"},
                          {"refine_anchor_window", raft_refined && o.refine.anchored() && o.refine.noise && o.refine.window_noise_ref_dn > 0
                                                       ? (o.refine.anchor_grow_window ? "grown" : "fixed") : "none"},
                          {"refine_warp_min_f", raft_refined && o.refine.anchored() && o.refine.warp != flow::PatchWarp::translation
                                                    ? o.refine.warp_min_f : 0.0},
                          {"rejector", o.tracker == "raft" ? o.rejector : "fransac"},
                          {"hold_contrast_dn", o.hold_contrast_dn},
                          {"held_frames", held},
                          {"track", o.track_published ? "published" : "all"},
                          {"realtime", o.realtime},
                          {"realtime_speed", o.realtime_speed},
                          {"realtime_dropped", r.realtime_dropped},
                          {"tracked_images", tracked},
                          {"images", r.images},
                          {"unreadable_images", r.unreadable.size()},
                          {"read_warnings", warnings.size()},  // rows the readers skipped or sorted
                          {"interrupted", interrupted},
                          {"dataset", ds.root},
                          {"matched", ev.ate.errors.size()},
                          {"ate_rmse", ev.ate.stats.rmse},
                          {"ate_mean", ev.ate.stats.mean},
                          {"ate_median", ev.ate.stats.median},
                          {"ate_max", ev.ate.stats.max},
                          {"rpe_rmse", ev.rpe.stats.rmse},
                          {"rpe_mean", ev.rpe.stats.mean},
                          {"rpe_median", ev.rpe.stats.median},
                          {"rpe_max", ev.rpe.stats.max},
                          {"pairs", ev.rpe.errors.size()},
                          {"sim3_scale", sim3_scale},
                          {"initializations", inits},
                          {"resets", resets},
                          {"vision_gap_s", o.vision_gap_s},
                          {"vision_gaps", gaps},
                          {"frames_per_second", static_cast<double>(r.records.size()) / r.wall_s},
                          {"track_ms", track / nrec},  // per image read
                          {"track_ms_per_tracked", track / std::max(tracked, 1)},
                          {"estimate_ms", estimate / std::max(published, 1)}};
      io::write_file_atomically(o.out + "/metrics.json", j.dump(2) + "\n");
      std::printf("roft_vio: against %s: ATE (SE3) rmse %.4f m, mean %.4f, median %.4f, max %.4f over %zu poses; "
                  "RPE (1 frame) rmse %.4f m over %zu pairs; Sim3 scale %.4f\n",
                  ds.groundtruth_path.c_str(), ev.ate.stats.rmse, ev.ate.stats.mean, ev.ate.stats.median,
                  ev.ate.stats.max, ev.ate.errors.size(), ev.rpe.stats.rmse, ev.rpe.errors.size(), sim3_scale);
      const eval::plot::Color c = o.tracker == "raft" ? eval::plot::colors::ours : eval::plot::colors::klt;
      const std::string label = o.tracker == "raft" ? "ROFT (RAFT tracker)" : "KLT tracker";
      eval::plot::FigureOptions fo;
      fo.title = "trajectory (top view), SE3-aligned";
      std::vector<StampedPose> gt_span;  // the ground truth over the estimate's time span
      for (const auto& g : gt)
        if (g.t_ns >= est.front().t_ns && g.t_ns <= est.back().t_ns) gt_span.push_back(g);
      eval::plot::plot_trajectories(o.out + "/trajectory_xy.png", gt_span, {{label, ev.est, c}}, fo);
      eval::plot::ErrorSeries es{label, {}, ev.ate.errors, c};
      for (auto t : ev.ate.t_ns) es.t_s.push_back(1e-9 * static_cast<double>(t - t0));
      eval::plot::FigureOptions fe;
      fe.title = "position error after SE3 alignment";
      fe.ylabel = "ATE [m]";
      eval::plot::plot_errors_over_time(o.out + "/ate_over_time.png", {es}, fe);
      std::printf("roft_vio: wrote %s/{metrics.json, trajectory_xy.png, ate_over_time.png}\n", o.out.c_str());
    }
    return exit_ok;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "roft_vio: %s\n", e.what());
    return 1;
  }
}
