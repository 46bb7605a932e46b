// DIAGNOSTIC (issue 4's scale drift), not a test: runs the sliding window and/or a full batch on the
// MH_05 synthetic sequence of test_sliding_window.cpp and prints ATE and the Sim3 scale.
// Parameters from the environment: SEED (22), DUR (60), PX (1.0), IMU (1: EuRoC noise, 0: perfect),
// NOB0 (1: no initial IMU biases), MODE (window | batch | windows), HUBER (1), KALIBR (IMU weighting, 0),
// ITERS (8), KFP (keyframe parallax, 10), FALLBACK (init depth, 1), MARG (1), ALLF (init_all_frames, 1).
// MODE=init: the first initialization only, seeds SEED..SEED1,
// STRIDE (every n-th frame); DUR 8 by default.
//   window: the SlidingWindow over the run; ATE, Sim3 scale (est/truth, also per quarter) of the newest
//     states and of the oldest (smoothed) ones, and per 5 s the window's log-scale vs its features' depth bias.
//   batch: every frame B0..B1 s (STRIDE: every n-th), every track (MAXLEN: split into chunks), IMU factors
//     between consecutive frames, from the truth, to convergence; MLE=1: world points with a residual in
//     every observation (anchor included), ANCHOR=1: anchor in the track's middle; BIMU=0: no IMU.
//   windows: many short batches (WLEN s every WSTEP s, SOLV=1: the window's solvable rule): one window's bias.
// Build: the diag_scale target (tests/CMakeLists.txt); run e.g. SEED=21 IMU=0 OMP_NUM_THREADS=1 ./diag_scale
// Ceres brings glog, whose CHECK macro doctest.h must override: roft's headers come first.
#include "roft/estimator/sliding_window.hpp"
#include "roft/io/euroc.hpp"
#include "roft/sim/imu_synthesizer.hpp"
#include "roft/sim/trajectory.hpp"

#include <doctest/doctest.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>

#include "../test_support.hpp"
#include "mh05_sim.hpp"
#include "window_run.hpp"
#include "window_sim.hpp"

using namespace roft::estimator;
namespace imu = roft::test::imu;
using roft::test::window::align;
using roft::test::window::Sim;
using roft::test::window::SimOptions;

namespace {

double envd(const char* k, double d) {
  const char* v = std::getenv(k);
  return v && *v ? std::atof(v) : d;
}
std::string envs(const char* k, const char* d) {
  const char* v = std::getenv(k);
  return v && *v ? std::string(v) : std::string(d);
}

Sim make_mh05(double duration, unsigned seed, double px, bool imu_noise) {
  SimOptions o = roft::test::window::mh05_options(duration, seed);
  o.pixel_noise = px;
  o.imu_noise = imu_noise;
  if (envd("NOB0", 0)) o.ba0.setZero(), o.bg0.setZero();
  o.ba0 *= envd("BA0X", 1.0);
  return roft::test::window::make_mh05_sim(o).sim;
}

EstimatorParams params_for(const Sim& s) {
  EstimatorParams p = roft::test::window::sim_params(s);
  if (envd("KALIBR", 0)) p.noise = ImuNoise::euroc_kalibr();
  if (!envd("HUBER", 1)) p.loss_scale = 1e9;
  p.max_num_iterations = static_cast<int>(envd("ITERS", 8));
  p.keyframe_parallax = envd("KFP", 10.0);
  p.features.fallback_to_init_depth = envd("FALLBACK", 1) != 0;
  p.marginalize = envd("MARG", 1) != 0;
  p.init_all_frames = envd("ALLF", 1) != 0;
  return p;
}

/// |est| / |truth| (Sim3 scale of est onto truth inverted) and the SE3 ATE.
double g_last_scale = 0, g_last_ate = 0;
bool g_quiet = false;
void report(const char* name, const std::vector<Eigen::Vector3d>& pe, const std::vector<Eigen::Vector3d>& pt) {
  const auto a3 = align(pe, pt, false);
  const auto a7 = align(pt, pe, true);  // est ≈ s R truth + t: s = est size / truth size
  g_last_scale = a7.s;
  g_last_ate = a3.rmse;
  if (g_quiet) return;
  double le = 0, lt = 0;
  for (std::size_t i = 1; i < pe.size(); ++i) le += (pe[i] - pe[i - 1]).norm(), lt += (pt[i] - pt[i - 1]).norm();
  // Scale over quarters of the run.
  std::printf("[%s] n %zu ATE(SE3) %.4f m, scale(est/truth, Sim3) %.4f, path ratio %.4f, quarters:", name, pe.size(),
              a3.rmse, a7.s, le / lt);
  const std::size_t q = pe.size() / 4;
  for (int k = 0; k < 4; ++k) {
    std::vector<Eigen::Vector3d> a(pe.begin() + k * q, pe.begin() + (k + 1) * q), b(pt.begin() + k * q, pt.begin() + (k + 1) * q);
    std::printf(" %.4f", align(b, a, true).s);
  }
  std::printf("\n");
}

State truth_at(const Sim& s, std::int64_t t_ns) {
  const imu::State m = s.motion(1e-9 * static_cast<double>(t_ns));
  State x;
  x.t_ns = t_ns;
  x.p_w_b = m.p_w_b;
  x.q_w_b = m.q_w_b;
  x.v_w = m.v_w;
  const auto k = static_cast<std::size_t>(std::clamp<long long>(std::llround(1e-9 * static_cast<double>(t_ns) / 0.005), 0,
                                                                static_cast<long long>(s.ba.size()) - 1));
  x.ba = s.ba[k];
  x.bg = s.bg[k];
  return x;
}

ImuPreintegration preintegrate(const Sim& s, std::int64_t ti, std::int64_t tj, const Eigen::Vector3d& ba,
                               const Eigen::Vector3d& bg, const ImuNoise& noise) {
  const auto it = std::upper_bound(s.imu.begin(), s.imu.end(), ti,
                                   [](std::int64_t t, const roft::ImuSample& x) { return t < x.t_ns; });
  std::size_t k = static_cast<std::size_t>(it - s.imu.begin()) - 1;
  std::int64_t last_t = s.imu[k].t_ns;
  Eigen::Vector3d last_acc = s.imu[k].acc, last_gyr = s.imu[k].gyro;
  if (last_t < ti) {
    const roft::ImuSample& n = s.imu[k + 1];
    const double w = static_cast<double>(ti - last_t) / static_cast<double>(n.t_ns - last_t);
    last_acc = (1 - w) * last_acc + w * n.acc;
    last_gyr = (1 - w) * last_gyr + w * n.gyro;
    last_t = ti;
  }
  ImuPreintegration pre(last_acc, last_gyr, ba, bg, noise);
  std::size_t j = k + 1;
  for (; j < s.imu.size() && s.imu[j].t_ns <= tj; ++j) {
    pre.push_back(1e-9 * static_cast<double>(s.imu[j].t_ns - last_t), s.imu[j].acc, s.imu[j].gyro);
    last_t = s.imu[j].t_ns;
    last_acc = s.imu[j].acc;
    last_gyr = s.imu[j].gyro;
  }
  if (last_t < tj) {
    const roft::ImuSample& n = s.imu[j];
    const double w = static_cast<double>(tj - last_t) / static_cast<double>(n.t_ns - last_t);
    pre.push_back(1e-9 * static_cast<double>(tj - last_t), (1 - w) * last_acc + w * n.acc, (1 - w) * last_gyr + w * n.gyro);
  }
  return pre;
}

struct GaugeFix {
  Eigen::Vector3d p0;
  double yaw0 = 0;
  template <class T>
  bool operator()(const T* x, T* r) const {
    const double w = 1e3;
    for (int i = 0; i < 3; ++i) r[i] = T(w) * (x[i] - T(p0[i]));
    const T yaw = atan2(T(2) * (x[6] * x[5] + x[3] * x[4]), T(1) - T(2) * (x[4] * x[4] + x[5] * x[5]));
    r[3] = T(w) * (yaw - T(yaw0));
    return true;
  }
};

/// Reprojection of a world point into camera j (the MLE model): residual on the normalized plane.
struct WorldPointResidual {
  Eigen::Vector3d pt;
  Eigen::Isometry3d T_b_c;
  template <class T>
  bool operator()(const T* pose, const T* X, T* r) const {
    using V3 = Eigen::Matrix<T, 3, 1>;
    const Eigen::Map<const V3> p(pose), Xw(X);
    const Eigen::Map<const Eigen::Quaternion<T>> q(pose + 3);
    const V3 Pb = q.conjugate() * (Xw - p);
    const V3 Pc = T_b_c.linear().transpose().cast<T>() * (Pb - T_b_c.translation().cast<T>());
    r[0] = T(kProjectionSqrtInfo) * (Pc.x() / Pc.z() - T(pt.x()));
    r[1] = T(kProjectionSqrtInfo) * (Pc.y() / Pc.z() - T(pt.y()));
    return true;
  }
};

void batch(const Sim& s, double t0, double t1) {
  const EstimatorParams prm = params_for(s);
  const bool mle = envd("MLE", 0) != 0;
  const int anchor_mode = static_cast<int>(envd("ANCHOR", 0));  // 0 first obs
  std::size_t f0 = 0, f1 = 0;
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    const double t = 1e-9 * static_cast<double>(s.frames[i].timestamp_ns);
    if (t < t0) f0 = i + 1;
    if (t <= t1) f1 = i;
  }
  const int stride = static_cast<int>(envd("STRIDE", 1));
  const int F = static_cast<int>((f1 - f0) / static_cast<std::size_t>(stride) + 1);
  ImuNoise noise = prm.noise;
  noise.g_norm = prm.g_norm;
  const Eigen::Vector3d g_w = noise.gravity_w();
  std::vector<std::array<double, 7>> pose(static_cast<std::size_t>(F));
  std::vector<std::array<double, 9>> sb(static_cast<std::size_t>(F));
  std::vector<std::int64_t> t(static_cast<std::size_t>(F));
  for (int b = 0; b < F; ++b) {
    const auto bi = static_cast<std::size_t>(b);
    t[bi] = s.frames[f0 + bi * static_cast<std::size_t>(stride)].timestamp_ns;
    const State x = truth_at(s, t[bi]);
    Eigen::Map<Eigen::Vector3d>(pose[bi].data()) = x.p_w_b;
    Eigen::Map<Eigen::Quaterniond>(pose[bi].data() + 3) = x.q_w_b.normalized();
    Eigen::Map<Eigen::Vector3d>(sb[bi].data()) = x.v_w;
    Eigen::Map<Eigen::Vector3d>(sb[bi].data() + 3) = x.ba;
    Eigen::Map<Eigen::Vector3d>(sb[bi].data() + 6) = x.bg;
  }
  double ex[7];
  Eigen::Map<Eigen::Vector3d>{ex} = prm.T_b_c.translation();
  Eigen::Map<Eigen::Quaterniond>(ex + 3) = Eigen::Quaterniond(prm.T_b_c.linear()).normalized();
  double td[1] = {0.0};
  struct Obs {
    int b;
    Eigen::Vector3d pt;
  };
  std::map<int, std::vector<Obs>> all;
  for (int b = 0; b < F; ++b)
    for (const auto& ob : s.frames[f0 + static_cast<std::size_t>(b * stride)].features) all[ob.id].push_back({b, ob.xyz1 / ob.xyz1.z()});
  const int max_len = static_cast<int>(envd("MAXLEN", 1e9));
  std::vector<std::pair<int, std::vector<Obs>>> tracks;
  for (auto& [id, obs] : all) {
    // optionally split long tracks into chunks of max_len observations (window-like)
    for (std::size_t a = 0; a < obs.size(); a += static_cast<std::size_t>(max_len)) {
      std::vector<Obs> c(obs.begin() + static_cast<long>(a), obs.begin() + static_cast<long>(std::min(obs.size(), a + static_cast<std::size_t>(max_len))));
      if (c.size() >= 2 && (!envd("SOLV", 0) || c.front().b <= F - 4)) tracks.emplace_back(id, std::move(c));
    }
  }
  std::vector<double> inv(tracks.size());
  std::vector<std::array<double, 3>> Xw(tracks.size());
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    const auto& [id, obs] = tracks[i];
    const std::size_t b0 = static_cast<std::size_t>(obs[anchor_mode == 1 ? obs.size() / 2 : 0].b);
    const Eigen::Vector3d P_w = s.points[s.track_point[static_cast<std::size_t>(id)]];
    Eigen::Map<Eigen::Vector3d>(Xw[i].data()) = P_w;
    const Eigen::Quaterniond q(Eigen::Map<const Eigen::Quaterniond>(pose[b0].data() + 3));
    const Eigen::Vector3d P_b = q.conjugate() * (P_w - Eigen::Map<const Eigen::Vector3d>(pose[b0].data()));
    inv[i] = 1.0 / (prm.T_b_c.inverse() * P_b).z();
  }
  std::vector<ImuPreintegration> pre;
  for (int b = 1; b < F; ++b) {
    const auto bi = static_cast<std::size_t>(b);
    pre.push_back(preintegrate(s, t[bi - 1], t[bi], Eigen::Map<const Eigen::Vector3d>(sb[bi - 1].data() + 3),
                               Eigen::Map<const Eigen::Vector3d>(sb[bi - 1].data() + 6), noise));
  }
  PoseManifold manifold;
  ceres::HuberLoss huber(prm.loss_scale);
  const Eigen::Vector3d p0 = Eigen::Map<const Eigen::Vector3d>(pose[0].data());
  const Eigen::Matrix3d R0 = Eigen::Map<const Eigen::Quaterniond>(pose[0].data() + 3).toRotationMatrix();
  const double yaw0 = std::atan2(R0(1, 0), R0(0, 0));
  const bool use_imu = envd("BIMU", 1) != 0;
  for (int round = 0; round < 3; ++round) {
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    for (int b = 0; b < F; ++b) {
      problem.AddParameterBlock(pose[static_cast<std::size_t>(b)].data(), 7, &manifold);
      problem.AddParameterBlock(sb[static_cast<std::size_t>(b)].data(), 9);
    }
    problem.AddParameterBlock(ex, 7, &manifold);
    problem.SetParameterBlockConstant(ex);
    problem.AddParameterBlock(td, 1);
    problem.SetParameterBlockConstant(td);
    if (use_imu)
      for (int b = 1; b < F; ++b) {
        const auto bi = static_cast<std::size_t>(b);
        problem.AddResidualBlock(new ImuFactor(pre[bi - 1], g_w), nullptr, pose[bi - 1].data(), sb[bi - 1].data(),
                                 pose[bi].data(), sb[bi].data());
      }
    long nproj = 0;
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      const std::vector<Obs>& obs = tracks[i].second;
      if (mle) {
        for (const Obs& o : obs) {
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<WorldPointResidual, 2, 7, 3>(
                                       new WorldPointResidual{o.pt, prm.T_b_c}),
                                   &huber, pose[static_cast<std::size_t>(o.b)].data(), Xw[i].data());
          ++nproj;
        }
      } else {
        const std::size_t a = anchor_mode == 1 ? obs.size() / 2 : 0;
        const Obs& o0 = obs[a];
        for (std::size_t j = 0; j < obs.size(); ++j) {
          if (j == a) continue;
          problem.AddResidualBlock(new ProjectionTdFactor(o0.pt, obs[j].pt, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), 0.0, 0.0),
                                   &huber, pose[static_cast<std::size_t>(o0.b)].data(),
                                   pose[static_cast<std::size_t>(obs[j].b)].data(), ex, &inv[i], td);
          ++nproj;
        }
      }
    }
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<GaugeFix, 4, 7>(new GaugeFix{p0, yaw0}), nullptr, pose[0].data());
    if (!use_imu) {  // scale gauge: fix the last position's distance... fix frame 1's position
      problem.SetParameterBlockConstant(pose[static_cast<std::size_t>(F - 1)].data());
      problem.SetParameterBlockConstant(pose[0].data());
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::SPARSE_SCHUR;
    so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    so.max_num_iterations = 50;
    so.function_tolerance = 1e-10;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (!g_quiet) std::printf("batch round %d: %d frames, %zu tracks, %ld proj, cost %.1f -> %.1f, %zu it, %s\n", round, F,
                tracks.size(), nproj, summary.initial_cost, summary.final_cost, summary.iterations.size(),
                summary.termination_type == ceres::CONVERGENCE ? "converged" : "not converged");
    for (auto& p : pose) Eigen::Map<Eigen::Quaterniond>(p.data() + 3).normalize();
    bool moved = false;
    for (int b = 1; b < F; ++b) {
      const auto bi = static_cast<std::size_t>(b);
      const Eigen::Map<const Eigen::Vector3d> ba(sb[bi - 1].data() + 3), bg(sb[bi - 1].data() + 6);
      if (pre[bi - 1].bias_moved_far(ba, bg)) {
        pre[bi - 1].repropagate(ba, bg);
        moved = true;
      }
    }
    if (!moved) break;
  }
  std::vector<Eigen::Vector3d> pe, pt;
  for (int b = 0; b < F; ++b) {
    pe.push_back(Eigen::Map<const Eigen::Vector3d>(pose[static_cast<std::size_t>(b)].data()));
    pt.push_back(truth_at(s, t[static_cast<std::size_t>(b)]).p_w_b);
  }
  report(mle ? "batch MLE" : "batch anchor", pe, pt);
  // depth bias: mean of (est inv / true inv - 1) over tracks
  if (!mle && !g_quiet) {
    double sum = 0, sumlog = 0;
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      const auto& [id, obs] = tracks[i];
      const std::size_t b0 = static_cast<std::size_t>(obs[anchor_mode == 1 ? obs.size() / 2 : 0].b);
      const Eigen::Vector3d P_w = s.points[s.track_point[static_cast<std::size_t>(id)]];
      const State x = truth_at(s, t[b0]);
      const double z = (s.T_b_c.inverse() * (x.q_w_b.conjugate() * (P_w - x.p_w_b))).z();
      sum += inv[i] * z - 1;
      sumlog += std::log(inv[i] * z);
    }
    std::printf("  mean (inv_est/inv_true - 1) = %.4f, mean log = %.4f\n", sum / tracks.size(), sumlog / tracks.size());
  }
}

template <int W>
void window(const Sim& s) {
  SlidingWindow<W> est(params_for(s));
  std::vector<Eigen::Vector3d> pe, pt;
  std::size_t next = 0;
  int resets = 0;
  std::map<std::int64_t, Eigen::Vector3d> smoothed;
  std::map<int, std::array<double, 6>> segs;
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    const auto& fr = s.frames[i];
    roft::test::window::feed_imu(est, s, next, fr.timestamp_ns);
    const std::optional<State> st = est.add_frame(fr);
    if (st) {
      pe.push_back(st->p_w_b);
      pt.push_back(s.motion(1e-9 * static_cast<double>(st->t_ns)).p_w_b);
      smoothed[est.state(0).t_ns] = est.state(0).p_w_b;
      // Window scale (Sim3 of the window's frames onto the truth) and the depth bias of its features.
      std::vector<Eigen::Vector3d> we, wt;
      for (int k = 0; k < W; ++k) {
        we.push_back(est.state(k).p_w_b);
        wt.push_back(s.motion(1e-9 * static_cast<double>(est.state(k).t_ns)).p_w_b);
      }
      const double ws = align(wt, we, true).s;
      double sl = 0, sinv = 0;
      int nf = 0;
      for (const auto& [id, tr] : est.features().tracks()) {
        if (!FeatureManager<W>::solvable(tr) || !tr.has_depth()) continue;
        // the anchor after the slide: start_frame indexes the new window
        const imu::State x = s.motion(1e-9 * static_cast<double>(est.state(tr.start_frame).t_ns));
        const Eigen::Vector3d P_w = s.points[s.track_point[static_cast<std::size_t>(id)]];
        const double zt = (s.T_b_c.inverse() * (x.q_w_b.conjugate() * (P_w - x.p_w_b))).z();
        sl += std::log(tr.depth / zt);
        sinv += zt / tr.depth - 1;
        ++nf;
      }
      const double tt = 1e-9 * static_cast<double>(st->t_ns);
      const int seg = static_cast<int>(tt / 5);
      auto& a = segs[seg];
      a[0] += std::log(ws);
      a[1] += nf ? sl / nf : 0;
      a[2] += nf ? sinv / nf : 0;
      a[3] += 1;
      a[4] += nf;
      a[5] += est.last_solve().prior_dim > 0 ? 1 : 0;
    }
  }
  for (const auto& [seg, a] : segs)
    std::printf("  seg %2d-%2d s: window log-scale %+.4f, features: mean log(z_est/z_true) %+.4f, mean (inv_est/inv_true-1) %+.4f, %.0f features/solve, %.0f solves, %.0f keyframe solves\n",
                seg * 5, seg * 5 + 5, a[0] / a[3], a[1] / a[3], a[2] / a[3], a[4] / a[3], a[3], a[5]);
  {
    std::vector<Eigen::Vector3d> a, b;
    for (const auto& [t, p] : smoothed) a.push_back(p), b.push_back(s.motion(1e-9 * static_cast<double>(t)).p_w_b);
    report("window oldest", a, b);
  }
  for (const Event& e : est.events()) resets += e.kind == Event::Kind::Reset;
  std::printf("resets %d\n", resets);
  report("window", pe, pt);
}

/// MODE=init: the first initialization only (ALLF: EstimatorParams::init_all_frames, 1), seeds SEED..SEED1:
/// the alignment's scale error (Sim3 of its body positions onto the truth) and gravity error (body frame 0).
void init_only(unsigned seed0, unsigned seed1, double dur) {
  for (unsigned seed = seed0; seed <= seed1; ++seed) {
    const Sim s = make_mh05(dur, seed, envd("PX", 1.0), envd("IMU", 1) != 0);
    SlidingWindow<10> est(params_for(s));
    std::size_t next = 0, i = 0;
    const std::size_t stride = static_cast<std::size_t>(envd("STRIDE", 1));  // 2: 10 Hz frames
    for (const auto& fr : s.frames) {
      if (i++ % stride != 0) continue;
      roft::test::window::feed_imu(est, s, next, fr.timestamp_ns + 25'000'000);
      est.add_frame(fr);
      if (est.initialized()) break;
    }
    if (!est.initialized()) {
      std::printf("seed %u: not initialized\n", seed);
      continue;
    }
    const AlignmentResult& ar = est.last_alignment();
    const auto& t = est.last_alignment_frames();
    const roft::test::window::InitQuality q = roft::test::window::init_quality(est, s);
    const double serr = q.scale_err, g_deg = q.gravity_deg;
    std::printf("seed %u: init at %.2f s over %zu frames (%.2f s), scale %.4f (Sim3 %.2f %%, relative std %.2f %%, "
                "residual rms %.4f), gravity %.3f deg, bg err %.4f rad/s\n",
                seed, 1e-9 * static_cast<double>(t.back() - s.frames.front().timestamp_ns), t.size(),
                1e-9 * static_cast<double>(t.back() - t[0]), ar.scale, 100 * serr, 100 * ar.scale_rel_std,
                ar.residual_rms, g_deg, (ar.bg - truth_at(s, t[0]).bg).norm());
    const roft::test::window::InitQuality w = roft::test::window::window_quality(est, s);
    std::printf("seed %u: after the first optimization (window of %d): Sim3 %.2f %%, shape RMSE %.4f m, gravity %.3f deg\n",
                seed, est.frame_count(), 100 * w.scale_err, w.shape_rmse, w.gravity_deg);
  }
}

}  // namespace

TEST_CASE("diag: scale") {
  if (envs("MODE", "window") == "init") {
    init_only(static_cast<unsigned>(envd("SEED", 21)), static_cast<unsigned>(envd("SEED1", envd("SEED", 21))), envd("DUR", 8));
    return;
  }
  const unsigned seed = static_cast<unsigned>(envd("SEED", 22));
  const double dur = envd("DUR", 60);
  const Sim s = make_mh05(dur, seed, envd("PX", 1.0), envd("IMU", 1) != 0);
  std::printf("seed %u dur %.0f px %.2f imu %d\n", seed, dur, envd("PX", 1.0), static_cast<int>(envd("IMU", 1)));
  const std::string mode = envs("MODE", "window");
  if (mode == "window") {
    const int w = static_cast<int>(envd("WIN", 10));
    if (w == 10) window<10>(s);
    if (w == 15) window<15>(s);
    if (w == 20) window<20>(s);
  }
  if (mode == "batch") batch(s, envd("B0", 5), envd("B1", 25));
  if (mode == "windows") {  // many short batches from the truth: the bias of one window's solution
    g_quiet = true;
    const double len = envd("WLEN", 1.5);
    double sum = 0, sum2 = 0, sumlog = 0;
    int n = 0;
    for (double t0 = envd("B0", 5); t0 + len < dur - 0.5; t0 += envd("WSTEP", 0.5)) {
      batch(s, t0, t0 + len);
      sum += g_last_scale;
      sum2 += g_last_scale * g_last_scale;
      sumlog += std::log(g_last_scale);
      ++n;
    }
    const double m = sum / n;
    std::printf("[windows] n %d mean scale %.5f (std %.5f, stderr %.5f), mean log %.5f\n", n, m,
                std::sqrt(sum2 / n - m * m), std::sqrt((sum2 / n - m * m) / n), sumlog / n);
  }
}
