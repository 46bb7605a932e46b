// roft_track — the robust feature tracker on an EuRoC/ASL (or TUM-VI) sequence.
//
//   roft_track DATASET_DIR [--flow raft|klt] [--out DIR] [options]
//
// Writes DIR/features.csv (the feature message, one row per feature per frame:
// timestamp_ns,id,u,v,x,y,vx,vy,track_count) and DIR/tracks/<timestamp>.png, the tracking images
// coloured by track length (blue = new, red = 20 frames or more). Prints tracks alive per frame,
// mean track length and the time per frame. Exit status: 0 ok, 1 runtime error, 2 bad usage.
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "common/cli.hpp"
#include "common/features_csv.hpp"
#include "common/hold_option.hpp"
#include "common/progress.hpp"
#include "common/refine_options.hpp"
#include "common/warnings.hpp"
#include "roft/frontend.hpp"
#include "roft/io/calibration.hpp"
#include "roft/io/euroc.hpp"
#include "roft/io/safetensors.hpp"
#include "roft/raft/model.hpp"

namespace {

const char* kUsage =
    "usage: roft_track DATASET_DIR [--flow raft|klt] [--out DIR] [options]\n"
    "\n"
    "Tracks features through DATASET_DIR (EuRoC/ASL layout: DATASET_DIR/mav0/cam0/data.csv, ...).\n"
    "  --flow raft|klt          flow backend: roft's CPU RAFT (default) or OpenCV's pyramidal KLT\n"
    "  --out DIR                output folder (default track_out): features.csv, tracks/*.png\n"
    "  --camera NAME            camera folder under mav0 (default cam0); calibration from its sensor.yaml\n"
    "  --rejector R             both (KD-tree then F-RANSAC; default with raft, as roft_vio), kdtree (the paper's),\n"
    "                           fransac (default with klt), none\n"
    "  --weights F              RAFT weights (default: the bundled RAFT-small, " ROFT_DEFAULT_WEIGHTS ")\n"
    "  --scale S                RAFT input scale in (0, 1] (default 0.5)\n"
    "  --iters N                RAFT refinement iterations per frame (default 6)\n"
    "  --max-cnt N              features per frame (default 150)\n"
    "  --min-dist D             minimum feature distance, pixels (default 30)\n"
    "  --equalize on|off        CLAHE before tracking (default: on with klt, off with raft)\n"
    "  --fb on|off              KLT forward-backward check (default off)\n"
    "  --hold-contrast DN       hold frames whose contrast above the noise is below DN grey levels (no flow,\n"
    "                           no features; default 2 with raft, 0 = off with klt; docs/frontend.md)\n"
    "The refinement of the flow's points (default: anchor-drop with raft, off with klt; docs/frontend.md):\n"
    ROFT_REFINE_USAGE
    "  --frames N               stop after N frames (default: all)\n"
    "  --no-images              do not write the tracking images\n"
    "  --threads N              OpenMP threads (default: OMP_NUM_THREADS or all cores)\n"
    "  --help                   this text\n";

struct Args {
  std::string dataset, flow = "raft", out = "track_out", camera = "cam0", rejector, weights = ROFT_DEFAULT_WEIGHTS;
  float scale = 0.5f;
  int iters = 6, max_cnt = 150, frames = -1, threads = 0;
  double min_dist = 30;
  int equalize = -1;  // -1: by backend
  roft::examples::HoldOption hold;  // --hold-contrast
  double hold_contrast_dn = 0;      // resolved by backend (raft 2, klt 0)
  bool fb = false, images = true;
  roft::examples::RefineOptions refine;  // --refine, --refine-*
  bool refine_given = false;             // --refine given (else: by backend)
};

const roft::examples::Cli cli("roft_track", kUsage);

Args parse(int argc, char** argv) {
  Args a;
  std::vector<std::string> pos;
  cli.parse(argc, argv, [&](const std::string& s, const auto& value) {
    if (s == "--flow") {
      a.flow = value();
      if (a.flow != "raft" && a.flow != "klt") cli.usage_error("--flow expects raft or klt, got '" + a.flow + "'");
    } else if (s == "--out") {
      a.out = value();
    } else if (s == "--camera") {
      a.camera = value();
    } else if (s == "--rejector") {
      a.rejector = value();
      if (a.rejector != "kdtree" && a.rejector != "fransac" && a.rejector != "both" && a.rejector != "none")
        cli.usage_error("--rejector expects kdtree, fransac, both or none, got '" + a.rejector + "'");
    } else if (s == "--weights") {
      a.weights = value();
    } else if (s == "--scale") {
      a.scale = cli.number<float>(s, value(), 1e-3f, 1.0f, "a number in (0, 1]");
    } else if (s == "--iters") {
      a.iters = cli.number<int>(s, value(), 1, 1000, "an integer >= 1");
    } else if (s == "--max-cnt") {
      a.max_cnt = cli.number<int>(s, value(), 1, 100000, "an integer >= 1");
    } else if (s == "--min-dist") {
      a.min_dist = cli.number<double>(s, value(), 0.0, 1e4, "a distance >= 0 in pixels");
    } else if (s == "--equalize") {
      a.equalize = cli.onoff(s, value());
    } else if (s == "--fb") {
      a.fb = cli.onoff(s, value());
    } else if (a.hold.parse(cli, s, value)) {
    } else if (a.refine.parse(cli, s, value)) {
      a.refine_given = a.refine_given || s == "--refine";
    } else if (s == "--frames") {
      a.frames = cli.number<int>(s, value(), 1, 1 << 30, "an integer >= 1");
    } else if (s == "--no-images") {
      a.images = false;
    } else if (s == "--threads") {
      a.threads = cli.number<int>(s, value(), 1, 1024, "an integer >= 1");
    } else if (s.rfind("--", 0) == 0) {
      cli.usage_error("unknown option " + s);
    } else {
      pos.push_back(s);
    }
  });
  if (pos.size() != 1) cli.usage_error("expected one dataset folder, got " + std::to_string(pos.size()) + " arguments");
  a.dataset = pos[0];
  if (a.rejector.empty()) a.rejector = a.flow == "raft" ? "both" : "fransac";
  if (!a.refine_given) a.refine.mode = a.flow == "raft" ? "anchor-drop" : "off";
  a.refine.check(cli, true, "");
  if (a.equalize < 0) a.equalize = a.flow == "klt";
  a.hold_contrast_dn = a.hold.resolve(a.flow == "raft");
  return a;
}

/// Runs one tracker over the stream and writes the outputs.
template <class Tracker>
void run(Tracker& tracker, const roft::io::CameraStream& stream, const Args& a, const std::string& label) {
  namespace fs = std::filesystem;
  fs::create_directories(a.out);
  if (a.images) fs::create_directories(fs::path(a.out) / "tracks");
  const std::string csv_path = (fs::path(a.out) / "features.csv").string();
  std::ofstream csv(csv_path);
  if (!csv) throw roft::Error(csv_path + ": cannot open for writing");
  csv << roft::examples::kFeaturesCsvHeader;
  const int n = a.frames > 0 ? std::min<int>(a.frames, static_cast<int>(stream.images.size()))
                             : static_cast<int>(stream.images.size());
  roft::examples::ProgressBar bar(label, n);
  double track_secs = 0;
  long alive_sum = 0;
  std::map<int, int> track_len;  // id -> frames seen
  roft::frontend::FeatureFrame prev;
  roft::frontend::TrackerStats lost{};  // summed over the frames
  int held = 0;                         // frames held (--hold-contrast)
  roft::flow::RefineStats refine{};     // with --refine: the refinement's outcomes, summed
  roft::flow::AnchorStats anchor{};     // with --refine anchor / anchor-drop: the anchor's, summed
  for (int k = 0; k < n; ++k) {
    const auto& e = stream.images[static_cast<std::size_t>(k)];
    const cv::Mat img = cv::imread(e.path, cv::IMREAD_GRAYSCALE);
    if (img.empty()) throw roft::Error(e.path + ": cannot decode image");
    const auto t0 = std::chrono::steady_clock::now();
    roft::frontend::FeatureFrame f = tracker.track(e.t_ns, img);
    track_secs += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    alive_sum += static_cast<long>(f.features.size());
    const auto& st = tracker.stats();
    lost.lost_by_flow += st.lost_by_flow;
    lost.left_image += st.left_image;
    lost.not_undistorted += st.not_undistorted;
    lost.rejected += st.rejected;
    lost.too_close += st.too_close;
    lost.outside_mask += st.outside_mask;
    lost.detected += st.detected;
    held += st.held;
    if constexpr (requires { tracker.flow().last_stats(); }) {
      const roft::flow::RefineStats& rs = tracker.flow().last_stats();
      refine.mean_correction_px += rs.mean_correction_px * rs.refined;
      refine.refined += rs.refined, refine.not_tracked += rs.not_tracked, refine.outside += rs.outside;
      refine.flat += rs.flat, refine.diverged += rs.diverged, refine.moved_too_far += rs.moved_too_far;
      refine.low_correlation += rs.low_correlation;
    }
    if constexpr (requires { tracker.flow().anchor_stats(); }) {
      const roft::flow::AnchorStats& as = tracker.flow().anchor_stats();
      anchor.anchored += as.anchored, anchor.reanchored += as.reanchored, anchor.started += as.started;
      anchor.warped += as.warped;
      anchor.dropped += as.dropped, anchor.drop_vetoed += as.drop_vetoed;
      anchor.flat_dropped += as.flat_dropped, anchor.flat_vetoed += as.flat_vetoed;
    }
    for (const auto& o : f.features) track_len[o.id] = o.track_count;
    roft::examples::write_feature_rows(csv, e.t_ns, f);
    if (a.images) {
      const std::string png = (fs::path(a.out) / "tracks" / (std::to_string(e.t_ns) + ".png")).string();
      if (!cv::imwrite(png, roft::frontend::draw_tracks(img, f, k ? &prev : nullptr)))
        throw roft::Error(png + ": cannot write PNG");
    }
    if (!st.held) prev = std::move(f);  // a held frame's successor continues the last frame tracked
    bar.tick(k + 1);
  }
  if (!csv) throw roft::Error(csv_path + ": write failed");
  double len_sum = 0;
  for (const auto& [id, len] : track_len) len_sum += len;
  std::printf("%s: %d frames, %.1f tracks alive per frame, mean track length %.2f frames (%zu tracks), %.1f ms per frame "
              "(%d threads) -> %s\n",
              label.c_str(), n, n ? double(alive_sum) / n : 0.0, track_len.empty() ? 0.0 : len_sum / track_len.size(),
              track_len.size(), n ? 1e3 * track_secs / n : 0.0, omp_get_max_threads(), csv_path.c_str());
  std::printf("  features ended: %d lost by the flow, %d left the image, %d not undistortable, %d rejected, %d too close to "
              "a longer track, %d outside the mask; %d detected; %d frame(s) held (--hold-contrast %g)\n",
              lost.lost_by_flow, lost.left_image, lost.not_undistorted, lost.rejected, lost.too_close, lost.outside_mask,
              lost.detected, held, a.hold_contrast_dn);
  if constexpr (requires { tracker.flow().last_stats(); })
    std::printf("  refinement (frame to frame): %d refined (mean correction %.3f px); not refined: %d outside, %d flat "
                "(the flow's estimate kept), %d diverged, %d moved too far, %d low correlation (kept, or lost with drop)\n",
                refine.refined, refine.refined ? refine.mean_correction_px / refine.refined : 0.0, refine.outside, refine.flat,
                refine.diverged, refine.moved_too_far, refine.low_correlation);
  if constexpr (requires { tracker.flow().anchor_stats(); })
    std::printf("  anchor: %d corrected against their first patch (%d with the warp updated), %d re-anchored, %d started; "
                "%d lost (no alignment accepted them), %d kept by the veto; %d lost flat (too long without texture), %d of "
                "them kept by the veto\n",
                anchor.anchored, anchor.warped, anchor.reanchored, anchor.started, anchor.dropped, anchor.drop_vetoed,
                anchor.flat_dropped, anchor.flat_vetoed);
}

template <class Camera, class Flow>
void with_rejector_on(Flow flow, const Camera& cam, const roft::io::CameraStream& stream, const Args& a,
                      const std::string& label) {
  using namespace roft::frontend;
  TrackerParams p;
  p.max_cnt = a.max_cnt;
  p.min_dist = a.min_dist;
  p.equalize = a.equalize != 0;
  p.hold_contrast_dn = a.hold_contrast_dn;
  auto go = [&](auto rejector) {
    FeatureTracker<Flow, decltype(rejector), GfttDetector, Camera> t(std::move(flow), std::move(rejector), GfttDetector{},
                                                                     cam, p);
    run(t, stream, a, label + ", rejector " + a.rejector);
  };
  if (a.rejector == "kdtree") go(KdTreeMotionRejector{});
  else if (a.rejector == "fransac") go(FundamentalRansacRejector{});
  else if (a.rejector == "both") go(Both<KdTreeMotionRejector, FundamentalRansacRejector>{});
  else go(NoRejection{});
}

/// With --refine, the flow is wrapped in RefinedFlow or AnchoredFlow (photometric sub-pixel refinement).
template <class Camera, class Flow>
void with_rejector(Flow flow, const Camera& cam, const roft::io::CameraStream& stream, const Args& a, const std::string& label) {
  const std::string l = label + (a.refine.refines() ? ", " + a.refine.label() : "");
  a.refine.with_flow(std::move(flow), [&](auto wrapped) { with_rejector_on(std::move(wrapped), cam, stream, a, l); });
}

template <class Camera>
void with_flow(const Camera& cam, const roft::io::CameraStream& stream, const Args& a) {
  if (a.flow == "klt") {
    roft::flow::KltParams kp;
    kp.forward_backward = a.fb;
    with_rejector(roft::flow::KltFlow(kp), cam, stream, a, std::string("KLT") + (a.fb ? " (forward-backward)" : ""));
    return;
  }
  roft::raft::VideoOptions vo;
  vo.scale = a.scale;
  vo.iters = a.iters;
  const auto weights = roft::io::SafetensorsFile::read(a.weights);  // read once: metadata, then the model
  const auto& meta = weights.metadata();
  const auto it = meta.find("architecture");
  const std::string arch = it == meta.end() ? "raft-small" : it->second;
  char label[128];
  std::snprintf(label, sizeof label, "%s scale %.2g, %d iterations", arch.c_str(), a.scale, a.iters);
  if (arch == "raft-small")
    with_rejector(roft::flow::RaftFlow<roft::raft::RaftSmall>(weights, vo), cam, stream, a, label);
  else if (arch == "raft-large")
    with_rejector(roft::flow::RaftFlow<roft::raft::RaftLarge>(weights, vo), cam, stream, a, label);
  else
    throw roft::Error(a.weights + ": unknown architecture '" + arch + "' in metadata (expected raft-small or raft-large)");
}

}  // namespace

int main(int argc, char** argv) {
  const Args a = parse(argc, argv);
  try {
    if (a.threads > 0) omp_set_num_threads(a.threads);
    roft::io::ReadPolicy policy;
    std::vector<std::string> warnings;
    policy.on_warning = [&](const std::string& w) { warnings.push_back(w); };
    const roft::io::EurocDataset ds = roft::io::read_euroc(a.dataset, policy);
    roft::examples::print_warnings("roft_track", warnings);
    const roft::io::CameraStream* stream = ds.camera(a.camera);
    if (!stream) throw roft::Error(ds.root + ": no camera folder '" + a.camera + "'");
    if (stream->images.empty()) throw roft::Error(ds.root + "/" + a.camera + ": no images");
    namespace cam = roft::camera;
    if (roft::io::detect_camera_model(stream->sensor_yaml) == cam::CameraModelKind::PinholeRadtan)
      with_flow(roft::io::read_euroc_sensor_yaml<cam::PinholeRadtan<double>>(stream->sensor_yaml).camera, *stream, a);
    else
      with_flow(roft::io::read_euroc_sensor_yaml<cam::Equidistant<double>>(stream->sensor_yaml).camera, *stream, a);
  } catch (const std::exception& e) {
    std::cerr << "roft_track: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
