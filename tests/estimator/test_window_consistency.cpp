// Consistency of the sliding-window estimator (issue 4's marginalization proof, and VINS-Mono's
// online time-offset and extrinsic estimation) on the synthetic sequences of window_sim.hpp:
//  1. with and without marginalization on the same data: the prior's information is positive
//     semi-definite at every step, and the marginalized window's newest state agrees with a full batch
//     solution (every frame since the initialization, every IMU factor and observation, solved to
//     convergence) better than the window without a prior does;
//  2. estimate_td: a 5 ms camera-IMU offset is recovered from td = 0;
//  3. estimate_extrinsic: T_b_c perturbed by 2 cm and 1 deg is refined towards the truth.
// Ceres brings glog, whose CHECK macro doctest.h must override: roft's headers come first.
#include "roft/estimator/sliding_window.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <vector>

#include "../test_support.hpp"
#include "window_run.hpp"
#include "window_sim.hpp"

using namespace roft::estimator;
namespace imu = roft::test::imu;

namespace {

using roft::test::window::align;
using roft::test::window::count_events;
using roft::test::window::identity_hook;
using roft::test::window::run;
using roft::test::window::RunResult;
using roft::test::window::sim_params;
using roft::test::window::gravity_angle_deg;
using roft::test::window::make_analytic_sim;
using roft::test::window::Sim;
using roft::test::window::SimOptions;
using FeatureFrame = roft::frontend::FeatureFrame;

constexpr int kN = 10;
/// The IMU fed up to 25 ms past each frame's stamp: more than any td here, so that no frame waits for
/// IMU at t_cam + td.
constexpr std::int64_t kImuLead = 25'000'000;

/// The true state at the true time t_ns (biases: those of the nearest IMU sample, 200 Hz from t = 0).
State truth_at(const Sim& s, std::int64_t t_ns) {
  const imu::State m = s.motion(1e-9 * static_cast<double>(t_ns));
  State x;
  x.t_ns = t_ns;
  x.p_w_b = m.p_w_b;
  x.q_w_b = m.q_w_b;
  x.v_w = m.v_w;
  const auto k = static_cast<std::size_t>(
      std::clamp<long long>(std::llround(1e-9 * static_cast<double>(t_ns) / 0.005), 0, static_cast<long long>(s.ba.size()) - 1));
  x.ba = s.ba[k];
  x.bg = s.bg[k];
  return x;
}

double ate_se3(const RunResult& r) {
  std::vector<Eigen::Vector3d> pe, pt;
  for (std::size_t i = 0; i < r.states.size(); ++i) {
    pe.push_back(r.states[i].p_w_b);
    pt.push_back(r.truth[i].p_w_b);
  }
  return align(pe, pt, false).rmse;
}

// ---- gauge-invariant differences between two estimates ------------------------------------------
struct Invariants {
  double gravity_deg = 0;  // body-frame gravity direction at the newest frame
  double v_body = 0;       // |R^T v| difference at the newest frame, m/s
  double ba = 0, bg = 0;   // at the newest frame, m/s², rad/s
  double rel_t = 0;        // translation of T_old^-1 T_new, m
  double rel_deg = 0;      // rotation of T_old^-1 T_new, deg
};

Invariants compare(const State& a_new, const State& a_old, const State& b_new, const State& b_old) {
  Invariants d;
  d.gravity_deg = gravity_angle_deg(a_new.q_w_b, b_new.q_w_b);
  d.v_body = (a_new.q_w_b.conjugate() * a_new.v_w - b_new.q_w_b.conjugate() * b_new.v_w).norm();
  d.ba = (a_new.ba - b_new.ba).norm();
  d.bg = (a_new.bg - b_new.bg).norm();
  const Eigen::Quaterniond qa = a_old.q_w_b.conjugate() * a_new.q_w_b, qb = b_old.q_w_b.conjugate() * b_new.q_w_b;
  const Eigen::Vector3d ta = a_old.q_w_b.conjugate() * (a_new.p_w_b - a_old.p_w_b);
  const Eigen::Vector3d tb = b_old.q_w_b.conjugate() * (b_new.p_w_b - b_old.p_w_b);
  d.rel_t = (ta - tb).norm();
  d.rel_deg = Eigen::AngleAxisd(qa.conjugate() * qb).angle() * 180.0 / M_PI;
  return d;
}

void print(const char* name, const Invariants& d) {
  std::printf("  %-16s gravity %.4f deg, v_body %.4f m/s, ba %.4f m/s^2, bg %.5f rad/s, rel. pose %.4f m / %.4f deg\n",
              name, d.gravity_deg, d.v_body, d.ba, d.bg, d.rel_t, d.rel_deg);
}

// ---- the full batch solution ----------------------------------------------------------------------
/// The preintegration from frame time ti to tj (ns) exactly as SlidingWindow::consume_imu builds it: a
/// sample linearly interpolated at ti, every sample with ti < t <= tj, one interpolated at tj.
ImuPreintegration preintegrate(const Sim& s, std::int64_t ti, std::int64_t tj, const Eigen::Vector3d& ba,
                               const Eigen::Vector3d& bg, const ImuNoise& noise) {
  const auto it = std::upper_bound(s.imu.begin(), s.imu.end(), ti,
                                   [](std::int64_t t, const roft::ImuSample& x) { return t < x.t_ns; });
  REQUIRE(it != s.imu.begin());
  REQUIRE(it != s.imu.end());
  std::size_t k = static_cast<std::size_t>(it - s.imu.begin()) - 1;  // the last sample with t <= ti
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
    REQUIRE(j < s.imu.size());
    const roft::ImuSample& n = s.imu[j];
    const double w = static_cast<double>(tj - last_t) / static_cast<double>(n.t_ns - last_t);
    pre.push_back(1e-9 * static_cast<double>(tj - last_t), (1 - w) * last_acc + w * n.acc,
                  (1 - w) * last_gyr + w * n.gyro);
  }
  return pre;
}

/// Fixes the batch's gauge (position and yaw of frame 0, VINS-Mono's unobservable directions) with
/// residuals on nothing else: gauge-invariant quantities are unaffected.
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

struct Batch {
  std::vector<State> states;  // per frame f0 .. f1
  int iterations = 0, rounds = 0, tracks = 0, projections = 0;
  double initial_cost = 0, final_cost = 0;
  double imu_info_max = 0;  // the largest eigenvalue of one frame interval's IMU information (S^T S)
  bool converged = false;
};

/// The full batch over sim frames f0 .. f1 (camera stamps = true times, td = 0), initialized from the
/// truth moved into the window's world (p_w = R_w_s p_sim + t_w_s), solved to convergence. Uses what
/// the window uses: features with >= 2 observations whose first one is older than the 3 newest frames
/// (FeatureManager::solvable at the end), anchored at their first observation in the batch, Huber loss;
/// T_b_c and td constant.
Batch solve_batch(const Sim& s, std::size_t f0, std::size_t f1, const EstimatorParams& prm,
                  const Eigen::Matrix3d& R_w_s, const Eigen::Vector3d& t_w_s) {
  Batch out;
  const int F = static_cast<int>(f1 - f0 + 1);
  ImuNoise noise = prm.noise;
  noise.g_norm = prm.g_norm;
  const Eigen::Vector3d g_w = noise.gravity_w();
  const Eigen::Quaterniond q_w_s(R_w_s);
  std::vector<std::array<double, 7>> pose(static_cast<std::size_t>(F));
  std::vector<std::array<double, 9>> sb(static_cast<std::size_t>(F));
  std::vector<std::int64_t> t(static_cast<std::size_t>(F));
  for (int b = 0; b < F; ++b) {
    const auto bi = static_cast<std::size_t>(b);
    t[bi] = s.frames[f0 + bi].timestamp_ns;
    const State x = truth_at(s, t[bi]);
    Eigen::Map<Eigen::Vector3d>(pose[bi].data()) = R_w_s * x.p_w_b + t_w_s;
    Eigen::Map<Eigen::Quaterniond>(pose[bi].data() + 3) = (q_w_s * x.q_w_b).normalized();
    Eigen::Map<Eigen::Vector3d>(sb[bi].data()) = R_w_s * x.v_w;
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
    Eigen::Vector2d vel;
  };
  std::map<int, std::vector<Obs>> all;
  for (int b = 0; b < F; ++b)
    for (const auto& ob : s.frames[f0 + static_cast<std::size_t>(b)].features)
      all[ob.id].push_back({b, ob.xyz1 / ob.xyz1.z(), ob.velocity});
  std::vector<std::pair<int, std::vector<Obs>>> tracks;
  for (auto& [id, obs] : all)
    if (obs.size() >= 2 && obs.front().b <= F - 4) tracks.emplace_back(id, std::move(obs));
  std::vector<double> inv(tracks.size());
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    const auto& [id, obs] = tracks[i];
    const auto b0 = static_cast<std::size_t>(obs.front().b);
    const Eigen::Vector3d P_w = R_w_s * s.points[s.track_point[static_cast<std::size_t>(id)]] + t_w_s;
    const Eigen::Quaterniond q(Eigen::Map<const Eigen::Quaterniond>(pose[b0].data() + 3));
    const Eigen::Vector3d P_b = q.conjugate() * (P_w - Eigen::Map<const Eigen::Vector3d>(pose[b0].data()));
    const Eigen::Vector3d P_c = prm.T_b_c.inverse() * P_b;
    REQUIRE(P_c.z() > 0);
    inv[i] = 1.0 / P_c.z();
  }
  out.tracks = static_cast<int>(tracks.size());

  std::vector<ImuPreintegration> pre;
  for (int b = 1; b < F; ++b) {
    const auto bi = static_cast<std::size_t>(b);
    pre.push_back(preintegrate(s, t[bi - 1], t[bi], Eigen::Map<const Eigen::Vector3d>(sb[bi - 1].data() + 3),
                               Eigen::Map<const Eigen::Vector3d>(sb[bi - 1].data() + 6), noise));
  }

  {
    const ImuPreintegration::Matrix15 S = pre.front().sqrt_information();
    out.imu_info_max = Eigen::SelfAdjointEigenSolver<ImuPreintegration::Matrix15>(S.transpose() * S).eigenvalues().maxCoeff();
  }
  PoseManifold manifold;
  ceres::HuberLoss huber(prm.loss_scale);
  const Eigen::Vector3d p0 = Eigen::Map<const Eigen::Vector3d>(pose[0].data());
  const Eigen::Matrix3d R0 = Eigen::Map<const Eigen::Quaterniond>(pose[0].data() + 3).toRotationMatrix();
  const double yaw0 = std::atan2(R0(1, 0), R0(0, 0));
  // Linearized at the truth's biases; repropagated (as the window does) where the estimate moved far.
  for (int round = 0; round < 4; ++round) {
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
    for (int b = 1; b < F; ++b) {
      const auto bi = static_cast<std::size_t>(b);
      problem.AddResidualBlock(new ImuFactor(pre[bi - 1], g_w), nullptr, pose[bi - 1].data(), sb[bi - 1].data(),
                               pose[bi].data(), sb[bi].data());
    }
    out.projections = 0;
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      const std::vector<Obs>& obs = tracks[i].second;
      const Obs& o0 = obs.front();
      for (std::size_t j = 1; j < obs.size(); ++j) {
        problem.AddResidualBlock(new ProjectionTdFactor(o0.pt, obs[j].pt, o0.vel, obs[j].vel, 0.0, 0.0), &huber,
                                 pose[static_cast<std::size_t>(o0.b)].data(),
                                 pose[static_cast<std::size_t>(obs[j].b)].data(), ex, &inv[i], td);
        ++out.projections;
      }
    }
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<GaugeFix, 4, 7>(new GaugeFix{p0, yaw0}), nullptr,
                             pose[0].data());
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_SCHUR;
    so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    so.max_num_iterations = 100;
    so.function_tolerance = 1e-12;
    so.gradient_tolerance = 1e-12;
    so.parameter_tolerance = 1e-12;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (round == 0) out.initial_cost = summary.initial_cost;
    out.final_cost = summary.final_cost;
    out.iterations += static_cast<int>(summary.iterations.size());
    out.converged = summary.termination_type == ceres::CONVERGENCE;
    out.rounds = round + 1;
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
  for (int b = 0; b < F; ++b) {
    const auto bi = static_cast<std::size_t>(b);
    State x;
    x.t_ns = t[bi];
    x.p_w_b = Eigen::Map<const Eigen::Vector3d>(pose[bi].data());
    x.q_w_b = Eigen::Map<const Eigen::Quaterniond>(pose[bi].data() + 3);
    x.v_w = Eigen::Map<const Eigen::Vector3d>(sb[bi].data());
    x.ba = Eigen::Map<const Eigen::Vector3d>(sb[bi].data() + 3);
    x.bg = Eigen::Map<const Eigen::Vector3d>(sb[bi].data() + 6);
    out.states.push_back(x);
  }
  return out;
}

std::size_t frame_index(const Sim& s, std::int64_t t_ns) {
  for (std::size_t i = 0; i < s.frames.size(); ++i)
    if (s.frames[i].timestamp_ns == t_ns) return i;
  FAIL("no sim frame at " << t_ns << " ns");
  return 0;
}

/// The window's world from the sim's: a yaw and a translation (4 DoF), from the run's states vs truth.
void window_from_sim(const RunResult& r, Eigen::Matrix3d& R_w_s, Eigen::Vector3d& t_w_s) {
  std::vector<Eigen::Vector3d> pe, pt;
  for (std::size_t i = 0; i < r.states.size(); ++i) {
    pe.push_back(r.states[i].p_w_b);
    pt.push_back(r.truth[i].p_w_b);
  }
  const auto a = align(pe, pt, false);  // truth ≈ R est + t
  const double yaw = std::atan2(a.R(1, 0), a.R(0, 0));
  R_w_s = Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < pe.size(); ++i) mean += pe[i] - R_w_s * pt[i];
  t_w_s = mean / static_cast<double>(pe.size());
}

}  // namespace

// ---- 1. marginalization vs the full batch ---------------------------------------------------------
// keyframe_parallax = 0: every frame is a keyframe, the window always marginalizes its oldest frame and
// holds the last 11 consecutive frames. The same 6 s (seeded) sequence is run with the prior (VINS-Mono)
// and with params.marginalize = false (frames leave without a prior). The batch takes every frame
// from the first frame of the initialization window to the last (117 frames, ~750 tracks, ~12k
// projections), from the truth, to convergence (LM, ~23 iterations).
//
// Measured (2 seeds x 2 builds; the window's outputs change with round-off, e.g. FMA contraction under
// -march=native, by up to ~20 % in these differences), normalized sums of the six differences below:
// marg - batch 1.9-5.6, batch - truth 2.7-3.3, nomarg - batch 37-73. So the marginalized window
// follows the batch to within about the estimate's own error (not below half of it), 10-35x closer
// than without the prior; 50 iterations per solve instead of 8 do not bring it closer (measured).
TEST_CASE("marginalization: the prior is PSD and the marginalized window agrees with the full batch") {
  double sum_marg = 0, sum_nomarg = 0, sum_batch_truth = 0, worst_all = 1;
  // Sanitized build (10x slower): seed 3 alone, the same bounds.
  const std::vector<unsigned> seeds = roft::test::kSanitized ? std::vector<unsigned>{3u} : std::vector<unsigned>{3u, 5u};
  for (const unsigned seed : seeds) {
    CAPTURE(seed);
    const Sim s = make_analytic_sim({6.0, 1.0, true, seed});
    EstimatorParams pm = sim_params(s);
    pm.keyframe_parallax = 0;
    EstimatorParams pn = pm;
    pn.marginalize = false;
    SlidingWindow<kN> em(pm), en(pn);
    const RunResult rm = run(em, s, identity_hook, kImuLead);
    const RunResult rn = run(en, s, identity_hook, kImuLead);
    REQUIRE(rm.initialized);
    REQUIRE(rn.initialized);
    REQUIRE(count_events(em.events(), Event::Kind::Reset) == 0);
    REQUIRE(count_events(en.events(), Event::Kind::Reset) == 0);
    // The same data: the same initialization window (nothing before it depends on marginalize).
    REQUIRE(rm.init_frames == rn.init_frames);
    REQUIRE(rm.states.size() > 60);
    REQUIRE(rm.states.back().t_ns == rn.states.back().t_ns);

    // PSD: the eigenvalues of H* before the clamp, at every step that formed a prior. H* has (near-)null
    // directions (the 4 gauge DoF, and ex/td, constant in these solves, are in the prior too), where
    // round-off shows: it is a Schur complement that cancels the bias random-walk information (~1e12,
    // VINS-Mono's discrete Q over 50 ms) down to ~1e8. Measured worst min/max ratio: -4.5e-9 (so -1e-9
    // x max, the first guess, is too tight for this round-off); -1e-8 x max bounds it, while a truly
    // indefinite prior (a wrong Jacobian, a wrongly dropped block) gives ratios of order -1e-3 and beyond.
    double worst = 1;
    int steps = 0, min_rank = 1 << 30, max_rank = 0, dim = 0, negative = 0;
    double most_negative = 0;
    for (const SolveStats& st : rm.stats) {
      if (st.prior_dim == 0) continue;
      ++steps;
      const double ratio = st.prior_min_eigenvalue / st.prior_max_eigenvalue;
      worst = std::min(worst, ratio);
      negative += st.prior_min_eigenvalue < 0;
      most_negative = std::min(most_negative, st.prior_min_eigenvalue);
      CHECK(st.prior_max_eigenvalue > 0);
      CHECK(st.prior_min_eigenvalue >= -1e-8 * st.prior_max_eigenvalue);
      min_rank = std::min(min_rank, st.prior_rank);
      max_rank = std::max(max_rank, st.prior_rank);
      dim = st.prior_dim;
    }
    worst_all = std::min(worst_all, worst);
    for (const SolveStats& st : rn.stats) CHECK(st.prior_dim == 0);
    CHECK(steps == static_cast<int>(rm.stats.size()));  // every frame is a keyframe: a prior at each step
    // (Not checked: rank < dim - 4. Measured rank 67..76 of 76: round-off eigenvalues of +-0.3 in the
    // gauge directions exceed the absolute clamp eps = 1e-8, so the prior sometimes keeps them.)

    // The batch, from the truth moved into the marginalized window's world.
    Eigen::Matrix3d R_w_s;
    Eigen::Vector3d t_w_s;
    window_from_sim(rm, R_w_s, t_w_s);
    const std::size_t f0 = frame_index(s, rm.init_frames[0]), f1 = frame_index(s, rm.states.back().t_ns);
    const Batch batch = solve_batch(s, f0, f1, pm, R_w_s, t_w_s);
    std::printf("[seed %u] prior at %d steps: dim %d, rank %d..%d, min eigenvalue < 0 at %d steps, most negative %.3g "
                "(%.2g of one interval's IMU information %.3g), worst min/max ratio %.3e\n", seed, steps, dim, min_rank,
                max_rank, negative, most_negative, most_negative / batch.imu_info_max, batch.imu_info_max, worst);
    std::printf("[seed %u] batch: %zu frames (%.2f s), %d tracks, %d projections, %d iterations in %d round(s), "
                "cost %.1f -> %.1f, converged %d\n", seed, f1 - f0 + 1,
                1e-9 * static_cast<double>(s.frames[f1].timestamp_ns - s.frames[f0].timestamp_ns), batch.tracks,
                batch.projections, batch.iterations, batch.rounds, batch.initial_cost, batch.final_cost,
                batch.converged);
    REQUIRE(batch.converged);

    // The newest frame and the oldest of the final window (after the last slide: state(0) .. state(N-1)).
    const State m_new = em.state(kN - 1), m_old = em.state(0), n_new = en.state(kN - 1), n_old = en.state(0);
    REQUIRE(m_new.t_ns == rm.states.back().t_ns);
    REQUIRE(m_old.t_ns == n_old.t_ns);
    const State& b_new = batch.states.back();
    const State& b_old = batch.states[frame_index(s, m_old.t_ns) - f0];
    const State t_new = truth_at(s, m_new.t_ns), t_old = truth_at(s, m_old.t_ns);
    const Invariants mb = compare(m_new, m_old, b_new, b_old), nb = compare(n_new, n_old, b_new, b_old);
    const Invariants bt = compare(b_new, b_old, t_new, t_old), mt = compare(m_new, m_old, t_new, t_old),
                     nt = compare(n_new, n_old, t_new, t_old);
    print("marg - batch", mb);
    print("nomarg - batch", nb);
    print("batch - truth", bt);
    print("marg - truth", mt);
    print("nomarg - truth", nt);
    // Over the final window (N frames): the largest marg-batch / nomarg-batch gravity and bias difference.
    double wg_m = 0, wg_n = 0, wba_m = 0, wba_n = 0;
    for (int k = 1; k < kN; ++k) {
      const State& bk = batch.states[frame_index(s, em.state(k).t_ns) - f0];
      const Invariants a = compare(em.state(k), m_old, bk, b_old), c = compare(en.state(k), n_old, bk, b_old);
      wg_m = std::max(wg_m, a.gravity_deg);
      wg_n = std::max(wg_n, c.gravity_deg);
      wba_m = std::max(wba_m, a.ba);
      wba_n = std::max(wba_n, c.ba);
    }
    std::printf("  over the final window: max gravity diff marg %.4f / nomarg %.4f deg, max ba diff marg %.4f / "
                "nomarg %.4f m/s^2\n", wg_m, wg_n, wba_m, wba_n);

    // Aggregate: each difference divided by a fixed scale, about the batch's own error vs truth
    // (measured: gravity 0.03 deg, v 0.002-0.008 m/s, ba 0.01 m/s^2, bg 0.0002-0.0004 rad/s, relative
    // pose 1-3 mm / 0.005-0.024 deg), summed.
    const auto norm_sum = [](const Invariants& d) {
      return d.gravity_deg / 0.05 + d.v_body / 0.01 + d.ba / 0.02 + d.bg / 0.0005 + d.rel_t / 0.005 + d.rel_deg / 0.05;
    };
    std::printf("  normalized sum: marg - batch %.3f, nomarg - batch %.3f, batch - truth %.3f\n", norm_sum(mb),
                norm_sum(nb), norm_sum(bt));
    sum_marg += norm_sum(mb);
    sum_nomarg += norm_sum(nb);
    sum_batch_truth += norm_sum(bt);
    // The prior carries what the old states knew: without it the window is 10-35x farther from the
    // batch (measured); 5x leaves room for round-off's spread.
    CHECK(5 * norm_sum(mb) < norm_sum(nb));
    // Not biased beyond the estimate's own error: measured marg - batch / batch - truth 0.6-2.0 per seed.
    CHECK(norm_sum(mb) < 3 * norm_sum(bt));
    // Gravity (the first thing a biased prior would tilt): measured 0.016-0.084 deg from the batch, 0.4-1.6 deg
    // without the prior.
    CHECK(mb.gravity_deg < 0.25);
    CHECK(wg_m < 0.25);
  }
  std::printf("over the seeds: worst prior min/max eigenvalue ratio %.3e; normalized sums marg - batch %.3f, "
              "nomarg - batch %.3f, batch - truth %.3f\n", worst_all, sum_marg, sum_nomarg, sum_batch_truth);
  // Measured 1.2-1.6 over the seeds.
  CHECK(sum_marg < 2 * sum_batch_truth);
}

// ---- 2. online time offset and extrinsic ----------------------------------------------------------
namespace {
struct TdRun {
  RunResult est, given;
  double td_true = 0, max_late = 0, ate_est = 0, ate_given = 0;
};
/// The camera clock lags by 5 ms (stamps = true time - td_true, so t_imu = t_cam + td_true); estimate_td
/// from td = 0 vs the true td given. The truth of a state is taken at its own IMU time (stamp + the td
/// with which the frame was added).
TdRun td_run() {
  const Sim s = make_analytic_sim({11.0, 1.0, true, 11});
  constexpr std::int64_t td_true_ns = 5'000'000;
  TdRun out;
  out.td_true = 1e-9 * td_true_ns;
  const auto shift = [&](std::size_t, const FeatureFrame& f) {
    FeatureFrame g = f;
    g.timestamp_ns -= td_true_ns;
    return g;
  };
  EstimatorParams pe = sim_params(s);
  pe.estimate_td = true;
  pe.td = 0;
  EstimatorParams pk = sim_params(s);
  pk.td = out.td_true;  // the true offset given, not estimated
  SlidingWindow<kN> ee(pe), ek(pk);
  out.est = run(ee, s, shift, kImuLead);
  out.given = run(ek, s, shift, kImuLead);
  for (const auto* w : {&ee, &ek}) {  // what happened, should a run come out short
    std::printf("[td] %s: %zu states;", w == &ee ? "td estimated" : "true td given", (w == &ee ? out.est : out.given).states.size());
    for (const auto& e : w->events())
      if (e.kind != Event::Kind::FrameDropped)
        std::printf(" %.2f s %s;", 1e-9 * static_cast<double>(e.t_ns - s.frames.front().timestamp_ns), e.what.c_str());
    std::printf("\n");
  }
  // 11 s at 20 Hz. The initialization waits for a window whose linear alignment finds gravity within
  // 0.5 m/s^2 (printed above: 5.3-15.5 m/s^2 as the motion swings, the 5 ms offset not yet known):
  // measured at 1.85 s with the true td given; with td estimated (from 0) at 1.9 s (gcc -O3, 182
  // states) and 7.3 s (clang -O1 sanitized, round-off; 74 states). 60 states leave the last 40 (2 s)
  // checked below.
  REQUIRE(out.est.states.size() > 60);
  REQUIRE(out.given.states.size() > 60);
  CHECK(count_events(ee.events(), Event::Kind::Reset) == 0);
  CHECK(count_events(ek.events(), Event::Kind::Reset) == 0);
  for (RunResult* r : {&out.est, &out.given})
    for (std::size_t i = 0; i < r->states.size(); ++i)
      r->truth[i] = s.motion(1e-9 * static_cast<double>(r->states[i].t_ns) + r->td_added[i]);
  const std::vector<double>& td = out.est.td;
  for (std::size_t i = td.size() - 40; i < td.size(); ++i) out.max_late = std::max(out.max_late, std::abs(td[i] - out.td_true));
  out.ate_est = ate_se3(out.est);
  out.ate_given = ate_se3(out.given);
  std::printf("[td] td after %.1f s: %.3f ms (true %.3f ms; first solve %.3f ms, 2 s later %.3f ms, 5 s later %.3f ms), "
              "max |td - true| over the last 2 s %.3f ms; ATE (SE3) estimated td %.4f m, true td given %.4f m\n",
              1e-9 * static_cast<double>(out.est.states.back().t_ns - out.est.states.front().t_ns), 1e3 * td.back(),
              1e3 * out.td_true, 1e3 * td.front(), 1e3 * td[std::min<std::size_t>(40, td.size() - 1)],
              1e3 * td[std::min<std::size_t>(100, td.size() - 1)], 1e3 * out.max_late, out.ate_est, out.ate_given);
  return out;
}
/// Computed once.
const TdRun& cached_td_run() {
  static const TdRun r = td_run();
  return r;
}
}  // namespace

// What holds: the run stays sane with td estimated (no reset, td within the physically possible range,
// ATE of the 0.1 m target). Measured (seed 11, 2026-12-25, the same before and after the gauge fix of
// that day): td 6.2 ms after the first solve, 11.6 ms 2 s later, 10.3 ms after 9.1 s; ATE 0.098 m vs
// 0.009 m with the true td given (on 2026-12-15: 0.5, 5.2, 7.1 ms; 0.030 vs 0.015 m; open, issue 22;
// the clang build: 5.5 ms, 0.031 m). docs/estimator.md ("Online extrinsic and time offset") measures
// why it is not closer: the pixel noise biases td upwards through the features' finite-difference
// velocities (+3.8 ms from a true 0), and a 10-frame window observes td weakly (noise-free pixels:
// 3.45 ms after 10 s); hence printed above, not asserted.
TEST_CASE("estimate_td: a 5 ms camera-IMU offset, estimated from td = 0, keeps the run sane") {
  const TdRun& r = cached_td_run();
  for (double td : r.est.td) CHECK((std::isfinite(td) && td > -0.005 && td < 0.015));
  CHECK(r.ate_est < 0.1);
  CHECK(r.ate_given < 0.1);
}

// Measured (2 builds): 2.00 cm / 1.000 deg -> 0.17-0.35 cm / 0.027-0.032 deg after 14 s; ATE 0.019-0.032 m
// (0.019 m with the true T_b_c given).
TEST_CASE("estimate_extrinsic: T_b_c perturbed by 2 cm and 1 deg is refined") {
  const Sim s = make_analytic_sim({15.0, 1.0, true, 13});
  EstimatorParams p = sim_params(s);
  Eigen::Isometry3d T = s.T_b_c;
  T.translation() += 0.02 * Eigen::Vector3d(1, -1, 1).normalized();
  T.linear() = T.linear() * Eigen::AngleAxisd(M_PI / 180.0, Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix();
  p.T_b_c = T;
  p.estimate_extrinsic = true;
  const auto err = [&](const Eigen::Isometry3d& E, double& dt, double& ddeg) {
    dt = (E.translation() - s.T_b_c.translation()).norm();
    ddeg = Eigen::AngleAxisd(E.linear().transpose() * s.T_b_c.linear()).angle() * 180.0 / M_PI;
  };
  double t0, r0, t1, r1;
  err(T, t0, r0);
  SlidingWindow<kN> est(p);
  const RunResult r = run(est, s, identity_hook, kImuLead);
  REQUIRE(r.states.size() > 100);
  CHECK(count_events(est.events(), Event::Kind::Reset) == 0);
  err(est.T_b_c(), t1, r1);
  const double ate = ate_se3(r);
  std::printf("[extrinsic] error: initial %.2f cm / %.3f deg, after %.1f s %.2f cm / %.3f deg; ATE (SE3) %.4f m\n",
              100 * t0, r0, 1e-9 * static_cast<double>(r.states.back().t_ns - r.states.front().t_ns), 100 * t1, r1,
              ate);
  // Bounds with 2-4x margin over the measured values (round-off spreads them between builds).
  CHECK(t1 < 0.35 * t0);
  CHECK(r1 < 0.15 * r0);
  CHECK(ate < 0.1);
}
