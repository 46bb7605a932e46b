// tracker_eval — the feature tracker's proof on real EuRoC data, RAFT vs KLT side by side.
//
//   tracker_eval [EUROC_DIR] [--sections seq,stereo,temporal] [--stereo-pairs N] [--frames N]
//                [--v1-01 DIR] [--mh-01 DIR] [--raft-scale S] [--raft-iters N]
//
// EUROC_DIR holds V1_01_mini/ and MH_01_10s/ (default: the project's committed tests/data/euroc: 40
// frames of V1_01 with 20 of cam1, 200 frames of MH_01); --v1-01 and --mh-01 name other folders (a
// full EuRoC sequence, for instance; ctest runs a quick version).
//   seq       both trackers end to end on V1_01: tracks alive per frame, mean track length, ms/frame.
//   stereo    cam0 -> cam1 correspondences at GFTT corners of cam0 must satisfy the calibrated
//             stereo epipolar constraint: median Sampson distance (undistorted pixels), the share
//             kept and the share under 1 px, with cam1's brightness scaled (x0.4, x2.5) or
//             gamma-changed (0.5, 2.0). RAFT-small at full resolution, 12 iterations; KLT with CLAHE
//             (VINS-Mono's EuRoC setting).
//   temporal  both trackers on MH_01's moving camera: consecutive-frame correspondences against the
//             epipolar geometry of the ground-truth relative pose (pairs with >= 1 cm baseline),
//             then the same with brightness jumps every second (gain 1, 0.45, 1, 2.2, ...): the share
//             of the features before a jump still tracked after it with under 1 px Sampson distance.
// Settings of each tracker are printed with its results. Deterministic for a thread count.
#include <omp.h>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>
#include <string>

#include "../examples/common/cli.hpp"
#include "roft/eval/epipolar.hpp"
#include "roft/eval/interpolate_pose.hpp"
#include "roft/frontend.hpp"
#include "roft/io/calibration.hpp"
#include "roft/io/euroc.hpp"
#include "roft/raft/model.hpp"

using namespace roft;
using Camera = camera::PinholeRadtan<double>;
using Clock = std::chrono::steady_clock;

namespace {

const std::string kWeights = ROFT_WEIGHTS_DIR "/raft-small.safetensors";

struct Options {
  std::string root, v101, mh01;  // V1_01 and MH_01 folders (default: under root)
  std::set<std::string> sections{"seq", "stereo", "temporal"};
  int stereo_pairs = 1 << 30, frames = 300;
  float raft_scale = 0.5f;
  int raft_iters = 6;
};

cv::Mat load_gray(const std::string& path) {
  cv::Mat m = cv::imread(path, cv::IMREAD_GRAYSCALE);
  require(!m.empty(), path + ": cannot read image");
  return m;
}

/// Brightness change: gain (saturating) or gamma on [0, 1].
cv::Mat photometric(const cv::Mat& img, double gain, double gamma = 1.0) {
  cv::Mat lut(1, 256, CV_8U);
  for (int i = 0; i < 256; ++i)
    lut.at<std::uint8_t>(i) = cv::saturate_cast<std::uint8_t>(255.0 * std::pow(i / 255.0, gamma) * gain);
  cv::Mat out;
  cv::LUT(img, lut, out);
  return out;
}

Eigen::Matrix3d K_of(const Camera& c) { return eval::pinhole_matrix(c.fx(), c.fy(), c.cx(), c.cy()); }

/// The undistorted pixel of a raw pixel (the pinhole K of the same camera).
bool undistorted_px(const Camera& c, const Eigen::Vector2d& uv, Eigen::Vector2d& out) {
  Eigen::Vector3d xyz1;
  if (!c.unproject(uv, xyz1)) return false;
  out = (K_of(c) * xyz1).hnormalized();
  return true;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

Eigen::Isometry3d pose(const Eigen::Matrix4d& T) { return Eigen::Isometry3d(T); }

// ---- the two trackers under test, as the paper compares them ---------------------------------

using RaftTracker = frontend::FeatureTracker<flow::RaftFlow<raft::RaftSmall>, frontend::KdTreeMotionRejector,
                                             frontend::GfttDetector, Camera>;
using KltTracker = frontend::FeatureTracker<flow::KltFlow, frontend::FundamentalRansacRejector,
                                            frontend::GfttDetector, Camera>;

RaftTracker make_raft(const Options& o, const Camera& cam) {
  raft::VideoOptions v;
  v.scale = o.raft_scale;
  v.iters = o.raft_iters;
  return RaftTracker(flow::RaftFlow<raft::RaftSmall>(kWeights, v), {}, {}, cam);
}
KltTracker make_klt(const Camera& cam) {
  frontend::TrackerParams p;
  p.equalize = true;
  return KltTracker(flow::KltFlow{}, {}, {}, cam, p);
}

// ---- seq ---------------------------------------------------------------------------------------

template <class Tracker>
void sequence_stats(const char* name, Tracker tracker, const io::CameraStream& s) {
  std::map<int, int> len;
  long alive = 0;
  double secs = 0;
  for (const auto& e : s.images) {
    const cv::Mat img = load_gray(e.path);
    const auto t0 = Clock::now();
    const auto f = tracker.track(e.t_ns, img);
    secs += std::chrono::duration<double>(Clock::now() - t0).count();
    alive += static_cast<long>(f.features.size());
    for (const auto& o : f.features) len[o.id] = o.track_count;
  }
  double sum = 0;
  for (auto& [id, l] : len) sum += l;
  const double n = static_cast<double>(s.images.size());
  std::printf("| %s | %zu | %.1f | %.2f | %zu | %.1f |\n", name, s.images.size(), alive / n, sum / len.size(), len.size(),
              1e3 * secs / n);
}

void section_seq(const Options& o) {
  const auto ds = io::read_euroc(o.v101, [] {
    io::ReadPolicy p;
    p.on_warning = [](const std::string&) {};  // cam1's missing images: expected here
    return p;
  }());
  const Camera cam = io::read_euroc_sensor_yaml<Camera>(ds.cameras[0].sensor_yaml).camera;
  std::printf("\n### V1_01 cam0, %zu frames, %d threads\n\n", ds.cameras[0].images.size(), omp_get_max_threads());
  std::printf("| tracker | frames | tracks alive per frame | mean track length (frames) | tracks | ms per frame |\n");
  std::printf("|---|---|---|---|---|---|\n");
  char name[160];
  std::snprintf(name, sizeof name, "RAFT-small scale %.2g, %d it, KD-tree rejector", o.raft_scale, o.raft_iters);
  sequence_stats(name, make_raft(o, cam), ds.cameras[0]);
  sequence_stats("KLT 21x21, 3 levels, CLAHE, F-RANSAC rejector", make_klt(cam), ds.cameras[0]);
}

// ---- stereo ------------------------------------------------------------------------------------

struct StereoAcc {
  std::vector<double> err;
  long queried = 0, kept = 0, good = 0;
  double secs = 0;
};

void section_stereo(const Options& o) {
  const auto ds = io::read_euroc(o.v101, [] {
    io::ReadPolicy p;
    p.on_warning = [](const std::string&) {};
    return p;
  }());
  const auto* c1s = ds.camera("cam1");
  require(c1s != nullptr, ds.root + ": no cam1 for the stereo test");
  const auto cal0 = io::read_euroc_sensor_yaml<Camera>(ds.cameras[0].sensor_yaml);
  const auto cal1 = io::read_euroc_sensor_yaml<Camera>(c1s->sensor_yaml);
  const Eigen::Isometry3d T_c1_c0 = pose(*cal1.T_b_c).inverse() * pose(*cal0.T_b_c);
  const Eigen::Matrix3d F =
      eval::fundamental(eval::essential(T_c1_c0.rotation(), T_c1_c0.translation()), K_of(cal0.camera), K_of(cal1.camera));
  std::map<std::int64_t, std::string> cam0;
  for (const auto& e : ds.cameras[0].images) cam0[e.t_ns] = e.path;
  std::vector<std::pair<std::string, std::string>> pairs;
  for (const auto& e : c1s->images)
    if (cam0.count(e.t_ns) && static_cast<int>(pairs.size()) < o.stereo_pairs) pairs.emplace_back(cam0[e.t_ns], e.path);
  struct Variant {
    const char* name;
    double gain, gamma;
  };
  const Variant variants[] = {{"as recorded", 1, 1}, {"cam1 x0.4", 0.4, 1}, {"cam1 x2.5", 2.5, 1},
                              {"cam1 gamma 0.5", 1, 0.5}, {"cam1 gamma 2", 1, 2.0}};
  raft::VideoOptions v;  // full resolution, 12 iterations; each pair from cold
  v.warm_start = false;
  flow::RaftFlow<raft::RaftSmall> raft(kWeights, v);
  flow::KltFlow klt;
  auto clahe = cv::createCLAHE(3.0, cv::Size(8, 8));
  std::printf("\n### Stereo epipolar test: V1_01 cam0 -> cam1, %zu pairs, GFTT corners of cam0 (150, 30 px)\n\n",
              pairs.size());
  std::printf("| cam1 | tracker | correspondences | kept | median Sampson (px) | under 1 px (of all) | ms per pair |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const auto& var : variants) {
    StereoAcc acc[2];
    for (const auto& [p0, p1] : pairs) {
      const cv::Mat a = load_gray(p0), b = photometric(load_gray(p1), var.gain, var.gamma);
      std::vector<cv::Point2f> corners;
      cv::goodFeaturesToTrack(a, corners, 150, 0.01, 30);
      std::vector<Eigen::Vector2f> q, out(corners.size());
      for (auto c : corners) q.emplace_back(c.x, c.y);
      std::vector<std::uint8_t> ok(q.size());
      for (int which = 0; which < 2; ++which) {
        const auto t0 = Clock::now();
        if (which == 0) {
          raft.reset(a);
          raft.track(b, q, out, ok);
        } else {
          cv::Mat ea, eb;
          clahe->apply(a, ea);
          clahe->apply(b, eb);
          klt.reset(ea);
          klt.track(eb, q, out, ok);
        }
        StereoAcc& s = acc[which];
        s.secs += std::chrono::duration<double>(Clock::now() - t0).count();
        for (std::size_t i = 0; i < q.size(); ++i) {
          ++s.queried;
          const Eigen::Vector2d u0 = q[i].cast<double>(), u1 = (q[i] + out[i]).cast<double>();
          Eigen::Vector2d x0, x1;
          if (!ok[i] || !cal1.camera.in_image(u1)) continue;
          if (!undistorted_px(cal0.camera, u0, x0) || !undistorted_px(cal1.camera, u1, x1)) continue;
          ++s.kept;
          const double e = eval::sampson_distance(F, x0, x1);
          s.err.push_back(e);
          s.good += e < 1.0;
        }
      }
    }
    const char* names[2] = {"RAFT-small 12 it", "KLT + CLAHE"};
    for (int w = 0; w < 2; ++w)
      std::printf("| %s | %s | %ld | %.1f %% | %.3f | %.1f %% | %.1f |\n", var.name, names[w], acc[w].queried,
                  100.0 * acc[w].kept / acc[w].queried, median(acc[w].err), 100.0 * acc[w].good / acc[w].queried,
                  1e3 * acc[w].secs / pairs.size());
  }
}

// ---- temporal ----------------------------------------------------------------------------------

struct TemporalAcc {
  std::vector<double> err;
  long pairs = 0, matched = 0, good = 0;
  long jump_before = 0, jump_kept_good = 0, jumps = 0;
  double secs = 0;
};

template <class Tracker>
TemporalAcc temporal_run(Tracker tracker, const io::EurocDataset& ds, const Camera& cam, const Eigen::Isometry3d& T_b_c,
                         int frames, bool jumps) {
  const Eigen::Matrix3d K = K_of(cam);
  TemporalAcc acc;
  frontend::FeatureFrame prev;
  Eigen::Isometry3d T_w_c_prev;
  bool prev_pose = false;
  const double gains[4] = {1.0, 0.45, 1.0, 2.2};
  int prev_phase = 0;
  const int n = std::min<int>(frames, static_cast<int>(ds.cameras[0].images.size()));
  require(n > 0, "temporal: no frames to track");
  const std::int64_t t_first = ds.cameras[0].images[0].t_ns;
  for (int k = 0; k < n; ++k) {
    const auto& e = ds.cameras[0].images[static_cast<std::size_t>(k)];
    const int phase = static_cast<int>((e.t_ns - t_first) / 1'000'000'000) % 4;
    cv::Mat img = load_gray(e.path);
    if (jumps) img = photometric(img, gains[phase]);
    const auto t0 = Clock::now();
    frontend::FeatureFrame f = tracker.track(e.t_ns, img);
    acc.secs += std::chrono::duration<double>(Clock::now() - t0).count();
    const auto T_w_b = eval::interpolate_pose(ds.groundtruth, e.t_ns, 50'000'000);
    const bool have_pose = T_w_b.has_value();
    const Eigen::Isometry3d T_w_c = T_w_b.value_or(Eigen::Isometry3d::Identity()) * T_b_c;
    if (k > 0 && have_pose && prev_pose) {
      const Eigen::Isometry3d T_c1_c0 = T_w_c.inverse() * T_w_c_prev;
      if (T_c1_c0.translation().norm() >= 0.01) {
        const Eigen::Matrix3d F = eval::fundamental(eval::essential(T_c1_c0.rotation(), T_c1_c0.translation()), K, K);
        std::map<int, Eigen::Vector2d> before;
        for (const auto& o : prev.features) before[o.id] = (K * o.xyz1).hnormalized();
        ++acc.pairs;
        const bool jump = jumps && phase != prev_phase;
        long kept_good = 0;
        for (const auto& o : f.features) {
          auto it = before.find(o.id);
          if (it == before.end()) continue;
          const double err = eval::sampson_distance(F, it->second, (K * o.xyz1).hnormalized());
          ++acc.matched;
          acc.err.push_back(err);
          acc.good += err < 1.0;
          kept_good += err < 1.0;
        }
        if (jump) {
          ++acc.jumps;
          acc.jump_before += static_cast<long>(prev.features.size());
          acc.jump_kept_good += kept_good;
        }
      }
    }
    prev = std::move(f);
    T_w_c_prev = T_w_c;
    prev_pose = have_pose;
    prev_phase = phase;
  }
  return acc;
}

void section_temporal(const Options& o) {
  const std::string dir = o.mh01;
  if (!std::filesystem::exists(dir)) {
    std::printf("\n(temporal: %s not found, skipped)\n", dir.c_str());
    return;
  }
  const auto ds = io::read_euroc(dir);
  require(!ds.groundtruth.empty(), dir + ": no ground truth");
  const auto cal = io::read_euroc_sensor_yaml<Camera>(ds.cameras[0].sensor_yaml);
  const Eigen::Isometry3d T_b_c = pose(*cal.T_b_c);
  const int n = std::min<int>(o.frames, static_cast<int>(ds.cameras[0].images.size()));
  std::printf("\n### Temporal epipolar test: MH_01 cam0, first %d frames (moving), consecutive pairs with >= 1 cm "
              "baseline, ground-truth relative poses\n\n",
              n);
  std::printf("| sequence | tracker | pairs | correspondences | median Sampson (px) | under 1 px | jumps | kept across a "
              "jump with < 1 px | ms per frame |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  char raft_name[128];
  std::snprintf(raft_name, sizeof raft_name, "RAFT-small scale %.2g, %d it, KD-tree", o.raft_scale, o.raft_iters);
  for (bool jumps : {false, true}) {
    const TemporalAcc r = temporal_run(make_raft(o, cal.camera), ds, cal.camera, T_b_c, n, jumps);
    const TemporalAcc k = temporal_run(make_klt(cal.camera), ds, cal.camera, T_b_c, n, jumps);
    for (auto [name, a] : {std::pair<const char*, const TemporalAcc*>{raft_name, &r}, {"KLT + CLAHE, F-RANSAC", &k}}) {
      char jump_cell[64] = "-";
      if (jumps)
        std::snprintf(jump_cell, sizeof jump_cell, "%.1f %%", a->jump_before ? 100.0 * a->jump_kept_good / a->jump_before : 0.0);
      std::printf("| %s | %s | %ld | %ld | %.3f | %.1f %% | %ld | %s | %.1f |\n",
                  jumps ? "gain jumps every 1 s (x1, x0.45, x1, x2.2)" : "as recorded", name, a->pairs, a->matched,
                  median(a->err), a->matched ? 100.0 * a->good / a->matched : 0.0, a->jumps, jump_cell,
                  1e3 * a->secs / n);
    }
  }
}

}  // namespace

const char* kUsage =
    "usage: tracker_eval [EUROC_DIR] [--sections seq,stereo,temporal] [--stereo-pairs N] [--frames N]\n"
    "                    [--v1-01 DIR] [--mh-01 DIR] [--raft-scale S] [--raft-iters N]\n";

int main(int argc, char** argv) {
  const roft::examples::Cli cli("tracker_eval", kUsage);
  Options o;
  std::vector<std::string> pos;
  cli.parse(argc, argv, [&](const std::string& s, const auto& value) {
    if (s == "--sections") {
      o.sections.clear();
      std::string v = value();
      for (std::size_t p = 0; p <= v.size();) {
        const std::size_t q = std::min(v.find(',', p), v.size());
        const std::string sec = v.substr(p, q - p);
        if (sec != "seq" && sec != "stereo" && sec != "temporal")
          cli.usage_error("unknown section '" + sec + "' (expected seq, stereo, temporal)");
        o.sections.insert(sec);
        p = q + 1;
      }
    } else if (s == "--v1-01") {
      o.v101 = value();
    } else if (s == "--mh-01") {
      o.mh01 = value();
    } else if (s == "--stereo-pairs") {
      o.stereo_pairs = cli.integer(s, value(), 1);
    } else if (s == "--frames") {
      o.frames = cli.integer(s, value(), 1);
    } else if (s == "--raft-scale") {
      o.raft_scale = cli.number<float>(s, value(), 1e-3f, 1.0f, "a number in (0, 1]");
    } else if (s == "--raft-iters") {
      o.raft_iters = cli.integer(s, value(), 1);
    } else {
      pos.push_back(s);
    }
  });
  if (pos.size() > 1) cli.usage_error("expected at most one EuRoC folder, got " + std::to_string(pos.size()) + " arguments");
  o.root = pos.empty() ? std::string(ROFT_DATA_DIR "/euroc") : pos[0];
  if (o.v101.empty()) o.v101 = o.root + "/V1_01_mini";
  if (o.mh01.empty()) o.mh01 = o.root + "/MH_01_10s";
  try {
    if (o.sections.count("seq")) section_seq(o);
    if (o.sections.count("stereo")) section_stereo(o);
    if (o.sections.count("temporal")) section_temporal(o);
  } catch (const std::exception& e) {
    std::cerr << "tracker_eval: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
