// The sliding-window estimator end to end on synthetic data: the analytic trajectory of
// imu_synthetic.hpp, IMU at 200 Hz, a camera at 20 Hz with EuRoC's cam0 intrinsics and T_BS, 300
// points in a slab above the trajectory (the EuRoC camera looks along the body z axis).
// Ceres brings glog, whose CHECK macro doctest.h must override: roft's headers come first.
#include "roft/core/internal/quantile.hpp"
#include "roft/estimator/sliding_window.hpp"
#include "roft/io/euroc.hpp"
#include "roft/sim/imu_synthesizer.hpp"
#include "roft/sim/trajectory.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cstdio>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <utility>

#include "../test_support.hpp"
#include "mh05_sim.hpp"
#include "window_run.hpp"
#include "window_sim.hpp"

using namespace roft::estimator;
namespace imu = roft::test::imu;

namespace {

using roft::test::window::Alignment;
using roft::test::window::count_events;
using roft::test::window::identity_hook;
using roft::test::window::run;
using roft::test::window::RunResult;
using roft::test::window::align;
using roft::test::window::gravity_angle_deg;
using roft::test::window::init_quality;
using roft::test::window::InitQuality;
using roft::test::window::make_analytic_sim;
using roft::test::window::Sim;
using roft::test::window::SimOptions;
using roft::test::window::sim_params;

struct Metrics {
  double init_gravity_deg = 0, init_scale_err = 0;  // of the visual-inertial alignment itself, over its window
  double init_time = -1, gravity_first_deg = 0, gravity_deg = 0, gravity_max_deg = 0, scale_err = 0, ate = 0, ate_first2s = 0;
};

Metrics evaluate(const SlidingWindow<10>& est, const Sim& s, const RunResult& r, const char* name) {
  Metrics m;
  for (const Event& e : est.events()) {
    if (e.kind == Event::Kind::Initialized) {
      m.init_time = 1e-9 * static_cast<double>(e.t_ns - s.frames.front().timestamp_ns);
      break;
    }
  }
  REQUIRE(r.states.size() > 40);
  {  // The initialization's own result over its window: gravity in body frame 0, metric positions.
    REQUIRE(est.last_alignment().ok);
    REQUIRE(est.last_alignment().p_l_b.size() == est.last_alignment_frames().size());
    const auto& t = est.last_alignment_frames();
    const InitQuality q = init_quality(est, s);
    m.init_gravity_deg = q.gravity_deg;
    m.init_scale_err = std::abs(q.scale_err);
    std::printf("[%s] initialization (alignment over its window of %.2f s): gravity error %.3f deg, scale error %.2f %%\n",
                name, 1e-9 * static_cast<double>(t.back() - t[0]), m.init_gravity_deg, 100 * m.init_scale_err);
  }
  const auto gravity_error = [&](std::size_t i) { return gravity_angle_deg(r.states[i].q_w_b, r.truth[i].q_w_b); };
  m.gravity_first_deg = gravity_error(0);
  m.gravity_deg = gravity_error(20);  // 1 s after the initialization
  for (std::size_t i = 20; i < r.states.size(); ++i) m.gravity_max_deg = std::max(m.gravity_max_deg, gravity_error(i));
  std::vector<Eigen::Vector3d> pe, pt;
  for (std::size_t i = 0; i < r.states.size(); ++i) {
    pe.push_back(r.states[i].p_w_b);
    pt.push_back(r.truth[i].p_w_b);
  }
  const std::size_t n2 = std::min<std::size_t>(pe.size(), 40);  // the first 2 s after initialization
  const Alignment early = align({pe.begin(), pe.begin() + static_cast<long>(n2)},
                                {pt.begin(), pt.begin() + static_cast<long>(n2)}, true);
  m.scale_err = std::abs(early.s - 1.0);
  m.ate_first2s = early.rmse;
  m.ate = align(pe, pt, false).rmse;
  std::printf("[%s] gravity (body-frame direction) error: %.3f deg at the first state, %.3f deg 1 s later, "
              "%.3f deg max from then on\n", name, m.gravity_first_deg, m.gravity_deg, m.gravity_max_deg);
  std::printf("[%s] init after %.2f s, gravity error %.3f deg, scale error (Sim3 over the first 2 s) %.2f %%, "
              "ATE (SE3) %.4f m over %zu states, solve+marg %.1f ms mean / %.1f ms max, events %zu\n",
              name, m.init_time, m.gravity_deg, 100 * m.scale_err, m.ate, r.states.size(), r.mean_solve_ms(),
              r.max_solve_ms(), est.events().size());
  for (const Event& e : est.events())
    if (e.kind != Event::Kind::FrameDropped) std::printf("  event %d at %.2f s: %s\n", static_cast<int>(e.kind), 1e-9 * e.t_ns, e.what.c_str());
  return m;
}

}  // namespace

TEST_CASE("sliding window: noise-free synthetic run") {
  const Sim s = make_analytic_sim({8.0, 0.0, false, 7});
  SlidingWindow<10> est(sim_params(s));
  const RunResult r = run(est, s, identity_hook);
  const Metrics m = evaluate(est, s, r, "noise-free");
  CHECK(m.init_time >= 0);
  CHECK(m.init_time < 2.0);
  CHECK(m.gravity_deg < 1.0);
  CHECK(m.scale_err < 0.05);
  CHECK(m.ate < 0.05);
  CHECK(count_events(est.events(), Event::Kind::Reset) == 0);
}

/// The fastest true speed of the simulation's motion, m/s.
double peak_speed(const Sim& s) {
  double v = 0;
  for (const auto& f : s.frames) v = std::max(v, s.motion(1e-9 * static_cast<double>(f.timestamp_ns)).v_w.norm());
  return v;
}

TEST_CASE("sliding window: EuRoC-level IMU noise and 1 px feature noise") {
  const Sim s = make_analytic_sim({20.0, 1.0, true, 11});
  EstimatorParams p = sim_params(s);
  p.max_speed = 2 * peak_speed(s);  // armed, as the committed configs arm it; must not fire on a good run
  SlidingWindow<10> est(p);
  // The solve's residual statistics (SolveStats::reprojection_*, imu_chi2_*), averaged over the run;
  // its median feature depth (SolveStats::depth_median_m) against the window's depths after the slide
  // and those against the truth (the same features, z of their true point in their anchor's true camera).
  double reproj_median = 0, reproj_p90 = 0, imu_chi2_mean = 0;
  double depth_vs_window = 0, depth_vs_truth = 0, depth_vs_truth_max = 0;  // relative: means, then a max
  int solves = 0;
  const auto median = [](std::vector<double> v) { return roft::internal::quantile(v, 0.5); };  // as SolveStats'
  const RunResult r = run(est, s, [&](std::size_t, const roft::frontend::FeatureFrame& f) {
    if (est.initialized() && est.last_solve().features > 0) {
      reproj_median += est.last_solve().reprojection_median_px;
      reproj_p90 += est.last_solve().reprojection_p90_px;
      imu_chi2_mean += est.last_solve().imu_chi2_mean;
      std::vector<double> d_est, d_true;
      for (const auto& [id, t] : est.features().tracks()) {
        if (!t.has_depth() || !FeatureManager<10>::solvable(t)) continue;
        const auto st = s.motion(1e-9 * static_cast<double>(est.state(t.start_frame).t_ns));
        Eigen::Isometry3d T_w_b = Eigen::Isometry3d::Identity();
        T_w_b.linear() = st.q_w_b.toRotationMatrix();
        T_w_b.translation() = st.p_w_b;
        d_est.push_back(t.depth);
        d_true.push_back(((T_w_b * s.T_b_c).inverse() * s.points[s.track_point[static_cast<std::size_t>(id)]]).z());
      }
      REQUIRE(d_est.size() > 20);
      depth_vs_window += std::abs(est.last_solve().depth_median_m / median(d_est) - 1);
      depth_vs_truth += std::abs(median(d_est) / median(d_true) - 1);
      depth_vs_truth_max = std::max(depth_vs_truth_max, std::abs(median(d_est) / median(d_true) - 1));
      ++solves;
    }
    return f;
  });
  depth_vs_window /= solves, depth_vs_truth /= solves;
  std::printf("[noisy] median feature depth (mean over the solves): solve vs window after the slide %.2f %%, window "
              "vs truth %.2f %% (max %.2f %%)\n", 100 * depth_vs_window, 100 * depth_vs_truth, 100 * depth_vs_truth_max);
  // Measured 1.41 % and 0.95 % (max 19.5 %, in the first solves after the initialization). The slide
  // re-anchors the oldest frame's features (their depth re-expressed on the next frame's ray) and gives the
  // newest their first depth, so solve and window differ by a little; the window's depths carry its scale
  // error (0.14 % over the first 2 s here) and 1 px of triangulation noise. Bounds at about twice the measured.
  CHECK(depth_vs_window < 0.03);
  CHECK(depth_vs_truth < 0.03);
  const Metrics m = evaluate(est, s, r, "noisy");
  REQUIRE(solves > 100);
  reproj_median /= solves, reproj_p90 /= solves, imu_chi2_mean /= solves;
  std::printf("[noisy] after the solves (mean over %d): reprojection median %.3f px, p90 %.3f px (at focal 460), "
              "IMU r^T r mean %.3f\n", solves, reproj_median, reproj_p90, imu_chi2_mean);
  // 1 px noise on both ends of each residual (the image's focal is 458, about the virtual 460): the
  // error norm of a 2-D Gaussian of sigma sqrt(2) px has median 1.67 px, less what the solve absorbs.
  CHECK(reproj_median > 0.8);
  CHECK(reproj_median < 2.0);
  CHECK(reproj_p90 > reproj_median);
  // VINS-Mono's densities are inflated over the simulated (Kalibr) ones: well below the 15 of a
  // consistent model, and not zero.
  CHECK(imu_chi2_mean > 0.0);
  CHECK(imu_chi2_mean < 15.0);
  // The window is full at 0.5 s; the attempts before the initialization (every 0.15 s) are refused by
  // the linear alignment as the motion starts (gravity 8.6-15.1 m/s^2 against 9.81, beyond the 0.5
  // accepted; once a scale with 20 % relative std), never by the SfM. Measured: initialized at 1.70 s
  // (gcc -O3), 2.90 s (clang -O1 sanitized: round-off moves each window's near-threshold alignment);
  // bound 4 s, where a wrongly refusing check would leave it uninitialized for the whole 20 s.
  CHECK(m.init_time >= 0);
  CHECK(m.init_time < 4.0);
  for (const Event& e : est.events())
    if (e.kind == Event::Kind::InitFailed) CHECK_MESSAGE(e.what.rfind("alignment: ", 0) == 0, e.what);
  CHECK(m.gravity_deg < 1.0);
  CHECK(m.scale_err < 0.05);
  CHECK(m.gravity_max_deg < 1.0);
  CHECK(m.ate < 0.1);
  CHECK(count_events(est.events(), Event::Kind::Reset) == 0);
}

// EstimatorParams::pixel_sigma whitens the reprojection residuals (sqrt_info = focal_length / sigma):
// weighed more (0.5 px), the tracks pull the states and the IMU factors take more of the error; weighed
// less (5 px), the IMU holds them. Measured on 8 s of the 1 px noisy run: IMU r^T r mean 2.310 (sigma
// 0.5) vs 0.035 (sigma 5); the reprojection median moves little (1.411 vs 1.429 px: the features' 1 px
// noise dominates it), so only the IMU's share is checked, with a factor 10 of margin. A window that
// ignored the parameter would give the same; the default is VINS-Mono's 460 / 1.5, to the bit.
TEST_CASE("sliding window: pixel_sigma weighs the reprojection residuals against the IMU") {
  CHECK(EstimatorParams{}.pixel_sigma == 1.5);
  CHECK(EstimatorParams{}.focal_length / EstimatorParams{}.pixel_sigma == roft::estimator::kProjectionSqrtInfo);
  const Sim s = make_analytic_sim({8.0, 1.0, true, 11});
  auto solve_means = [&](double sigma) {
    EstimatorParams p = sim_params(s);
    p.pixel_sigma = sigma;
    SlidingWindow<10> est(p);
    double reproj = 0, chi2 = 0;
    int solves = 0;
    run(est, s, [&](std::size_t, const roft::frontend::FeatureFrame& f) {
      if (est.initialized() && est.last_solve().features > 0) {
        reproj += est.last_solve().reprojection_median_px;
        chi2 += est.last_solve().imu_chi2_mean;
        ++solves;
      }
      return f;
    });
    REQUIRE(solves > 30);
    return std::pair{reproj / solves, chi2 / solves};
  };
  const auto [reproj_tight, chi2_tight] = solve_means(0.5);
  const auto [reproj_loose, chi2_loose] = solve_means(5.0);
  std::printf("[pixel_sigma] reprojection median %.3f px (sigma 0.5) vs %.3f (sigma 5); IMU r^T r mean %.3f vs %.3f\n",
              reproj_tight, reproj_loose, chi2_tight, chi2_loose);
  CHECK(chi2_tight > 10 * chi2_loose);
  for (const double bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    EstimatorParams p = sim_params(s);
    p.pixel_sigma = bad;
    CHECK_THROWS_WITH(SlidingWindow<10>{p}, doctest::Contains("pixel_sigma and focal_length must be > 0"));
  }
}

/// The analytic trajectory until t_stop, then slowed to rest over `brake` s (time warped: tau'(t) falls
/// from 1 to 0 as a raised cosine) and held still: a hand-held start that ends on a table.
Sim make_standstill_sim(const SimOptions& o, double t_stop, double brake) {
  const imu::Trajectory traj;
  const Eigen::Vector3d g_w(0, 0, -9.81007);
  const auto warp = [=](double t) {  // tau, tau', tau''
    if (t <= t_stop) return Eigen::Vector3d(t, 1, 0);
    const double u = std::min(t - t_stop, brake), w = M_PI / brake;
    const double tau = t_stop + 0.5 * u + 0.5 / w * std::sin(w * u);
    if (t - t_stop >= brake) return Eigen::Vector3d(tau, 0, 0);
    return Eigen::Vector3d(tau, 0.5 * (1 + std::cos(w * u)), -0.5 * w * std::sin(w * u));
  };
  const auto state = [=](double t) {
    const Eigen::Vector3d w = warp(t);
    imu::State x = traj.at(w[0]);
    x.t = t;
    x.a_w = x.a_w * w[1] * w[1] + x.v_w * w[2];
    x.v_w *= w[1];
    x.w_b *= w[1];
    return x;
  };
  return make_sim(o, state, roft::test::window::slab_points(o.seed), [=](double t) {
    const imu::State x = state(t);
    return imu::Reading{x.q_w_b.conjugate() * (x.a_w - g_w), x.w_b};
  });
}

TEST_CASE("sliding window: a standstill longer than max_imu_factor_dt keeps its IMU factors with keep_imu_chain") {
  // 8 s of motion, 1 s of braking, then 13 s still: no parallax, so every new frame replaces the
  // second newest and the IMU since the last keyframe (t ~ 9 s) piles up in one preintegration. VINS-Mono's
  // rule (keep_imu_chain false) drops its factor once it spans more than 10 s; keep_imu_chain makes that
  // frame a keyframe instead, so no interval exceeds max_imu_factor_dt and every frame keeps a factor.
  const SimOptions o{22.0, 0.5, true, 5};
  const Sim s = make_standstill_sim(o, 8.0, 1.0);
  for (const bool keep : {false, true}) {
    EstimatorParams p = sim_params(s);
    p.keep_imu_chain = keep;
    SlidingWindow<10> est(p);
    const RunResult r = run(est, s, identity_hook);
    REQUIRE(r.states.size() > 300);
    double span_max = 0;
    int fewest_factors = 10;
    for (std::size_t i = 0; i < r.stats.size(); ++i) {
      span_max = std::max(span_max, r.stats[i].imu_span_max_s);
      fewest_factors = std::min(fewest_factors, r.stats[i].imu_factors);
    }
    // The still part's drift: the newest position's motion over the last 10 s (truth: none).
    const std::size_t last = r.states.size() - 1, ten_s = last - 200;  // 20 Hz
    const double drift = (r.states[last].p_w_b - r.states[ten_s].p_w_b).norm();
    const double true_motion = (r.truth[last].p_w_b - r.truth[ten_s].p_w_b).norm();
    std::printf("[standstill, keep_imu_chain %d] longest IMU interval %.2f s, fewest IMU factors %d, drift over "
                "the last 10 s still %.4f m (truth %.1e), resets %d\n",
                keep, span_max, fewest_factors, drift, true_motion, count_events(est.events(), Event::Kind::Reset));
    CHECK(true_motion < 1e-9);
    CHECK(count_events(est.events(), Event::Kind::Reset) == 0);
    if (keep) {
      CHECK(span_max <= p.max_imu_factor_dt);
      CHECK(fewest_factors == 10);
    } else {
      CHECK(span_max > p.max_imu_factor_dt);  // VINS-Mono's rule: the chain breaks
      CHECK(fewest_factors == 9);
    }
  }
}

TEST_CASE("sliding window: a speed bound below the motion's speed resets, with the reason, and the run goes on") {
  const Sim s = make_analytic_sim({10.0, 0.0, false, 7});
  EstimatorParams p = sim_params(s);
  const double v_peak = peak_speed(s);
  p.max_speed = 0.5 * v_peak;
  SlidingWindow<10> est(p);
  const RunResult r = run(est, s, identity_hook);
  int speed_resets = 0;
  for (const Event& e : est.events()) {
    if (e.kind != Event::Kind::Reset) continue;
    CHECK_MESSAGE(e.what.find("above max_speed") != std::string::npos, e.what);
    speed_resets += e.what.find("above max_speed") != std::string::npos;
  }
  std::printf("[max_speed %.2f m/s, motion up to %.2f m/s] %d resets, %d initializations, %zu states\n", p.max_speed,
              v_peak, speed_resets, count_events(est.events(), Event::Kind::Initialized), r.states.size());
  CHECK(speed_resets >= 1);
  CHECK(count_events(est.events(), Event::Kind::Initialized) >= 2);  // it re-initializes after a reset
  for (const State& st : r.states) CHECK(st.v_w.norm() <= p.max_speed);  // no state above the bound is returned
}

TEST_CASE("sliding window: bad input") {
  const Sim s = make_analytic_sim({5.0, 0.0, false, 3});
  SUBCASE("IMU timestamps must increase strictly") {
    SlidingWindow<10> est(sim_params(s));
    est.add_imu(s.imu[5]);
    CHECK_THROWS_AS(est.add_imu(s.imu[4]), roft::Error);
    CHECK_THROWS_AS(est.add_imu(s.imu[5]), roft::Error);
    CHECK_NOTHROW(est.add_imu(s.imu[6]));
  }
  SUBCASE("a frame before any IMU is dropped") {
    SlidingWindow<10> est(sim_params(s));
    CHECK_FALSE(est.add_frame(s.frames[0]).has_value());
    REQUIRE(est.events().size() == 1);
    CHECK(est.events()[0].kind == Event::Kind::FrameDropped);
    // The run goes on from the next frames.
    const RunResult r = run(est, s, identity_hook);
    CHECK(est.initialized());
    CHECK(r.states.size() > 20);
  }
  SUBCASE("a frame without features after initialization resets, then the estimator recovers") {
    SlidingWindow<10> est(sim_params(s));
    std::size_t empty_at = 0;
    const RunResult r = run(est, s, [&](std::size_t i, const roft::frontend::FeatureFrame& f) {
      if (empty_at == 0 && est.initialized() && i > 40) {
        empty_at = i;
        return roft::frontend::FeatureFrame{f.timestamp_ns, {}};
      }
      return f;
    });
    REQUIRE(empty_at > 0);
    CHECK(count_events(est.events(), Event::Kind::Reset) == 1);
    CHECK(count_events(est.events(), Event::Kind::Initialized) == 2);
    CHECK(est.initialized());
    for (const Event& e : est.events())
      if (e.kind == Event::Kind::Reset) CHECK(e.what == "only 0 features tracked in the newest frame");
  }
}

// A gap in the images after the initialization (EstimatorParams::vision_gap_s; docs/robustness.md): the
// frames of [4 s, 4 s + gap) are not given to the estimator, the IMU is. Measured (Zen 5, seed 3, 0.5 px):
//   0.5 s, the simulator's tracks across it (right): kept, ATE 0.0061 m;
//   0.5 s, the tracks across it moved by 25 px (a wrong match the tracker then follows, as KLT's across
//     2 s on the real MH_01): their median reprojection error 12.6 px > 10, restarted, 0.0118 m
//     (unchecked 0.0671);
//   1 s: the camera turns 58 deg over it; checked against the IMU's prediction, not the frame before the
//     gap, that is no rotation jump (unchecked: a reset, 1.18 m);
//   2 s: no point stays in view, no track crosses: re-attached without a reset, 0.0066 m (unchecked, as
//     VINS-Mono: "only 0 features tracked", a reset, 0.86 m).
// Not caught: 14 of 141 tracks 25 px wrong across 1 s, which the solve absorbs in their depths (r^T r 5.0
// and 3.3): 0.0295 m against 0.0066 for right ones.
TEST_CASE("sliding window: a gap in the images, tracks across it checked against the IMU") {
  const Sim s = make_analytic_sim({10.0, 0.5, false, 3});
  struct Out {
    int gaps = 0, resets = 0;
    std::string what;
    double ate = 0;
  };
  auto go = [&](double gap_s, bool wrong_tracks, double vision_gap_s) {
    const std::int64_t gap_from = 4'000'000'000, gap_to = gap_from + static_cast<std::int64_t>(gap_s * 1e9);
    EstimatorParams p = sim_params(s);
    p.vision_gap_s = vision_gap_s;
    SlidingWindow<10> est(p);
    std::set<int> before;  // ids seen before the gap
    std::size_t next = 0;
    std::vector<Eigen::Vector3d> pe, pt;
    for (const roft::frontend::FeatureFrame& f0 : s.frames) {
      const std::int64_t t = f0.timestamp_ns - s.frames.front().timestamp_ns;
      if (t >= gap_from && t < gap_to) continue;
      roft::frontend::FeatureFrame f = f0;
      for (auto& o : f.features) {
        if (t < gap_from) before.insert(o.id);
        else if (wrong_tracks && before.count(o.id)) o.xyz1.x() += 25.0 / 460.0;
      }
      roft::test::window::feed_imu(est, s, next, f.timestamp_ns);
      if (const auto st = est.add_frame(f)) {
        pe.push_back(st->p_w_b);
        pt.push_back(s.motion(1e-9 * static_cast<double>(st->t_ns)).p_w_b);
      }
    }
    REQUIRE(est.initialized());
    REQUIRE(pe.size() > 60);
    Out o;
    o.gaps = count_events(est.events(), Event::Kind::VisionGap);
    o.resets = count_events(est.events(), Event::Kind::Reset);
    for (const Event& e : est.events())
      if (e.kind == Event::Kind::VisionGap || e.kind == Event::Kind::Reset) o.what = e.what;
    o.ate = align(pe, pt, false).rmse;
    std::printf("[vision gap] %.1f s, tracks across %s, check %s: %d vision gap event(s), %d reset(s), ATE %.4f m%s%s\n",
                gap_s, wrong_tracks ? "wrong by 25 px" : "right", vision_gap_s > 0 ? "on" : "off", o.gaps, o.resets,
                o.ate, o.what.empty() ? "" : ": ", o.what.c_str());
    return o;
  };
  SUBCASE("0.5 s: right tracks kept, wrong ones restarted") {
    const Out right = go(0.5, false, 0.5), wrong = go(0.5, true, 0.5), unchecked = go(0.5, true, 0.0);
    CHECK(right.gaps == 0);
    CHECK(right.resets == 0);
    CHECK(right.ate < 0.02);
    CHECK(wrong.gaps == 1);
    CHECK(wrong.what.find("0.55 s after the previous frame: the IMU contradicts the tracks across the gap") == 0);
    CHECK(wrong.resets == 0);
    CHECK(wrong.ate < 0.03);
    CHECK(unchecked.gaps == 0);
    CHECK(unchecked.ate > 2 * wrong.ate);
  }
  SUBCASE("1 s and 58 deg: the jump checks take the IMU's prediction") {
    const Out checked = go(1.0, false, 0.5), unchecked = go(1.0, false, 0.0);
    CHECK(checked.resets == 0);
    CHECK(checked.ate < 0.02);
    CHECK(unchecked.resets == 1);
    CHECK(unchecked.what.find("rotation jump of 58.") == 0);
  }
  SUBCASE("2 s, nothing tracked across: re-attached, no reset") {
    const Out checked = go(2.0, false, 0.5), unchecked = go(2.0, false, 0.0);
    CHECK(checked.resets == 0);
    CHECK(checked.gaps == 0);
    CHECK(checked.ate < 0.02);
    CHECK(unchecked.resets == 1);
    CHECK(unchecked.what == "only 0 features tracked in the newest frame");
  }
}

// ---- MH_05's real motion (issue 4's 60 s proof; mh05_sim.hpp) ---------------------------------
namespace {
using roft::test::window::Mh05;
using roft::test::window::mh05_options;
/// mh05_options's run of `duration` s with `pixel_noise` px.
Mh05 make_mh05_sim(double duration, unsigned seed, double pixel_noise = 1.0) {
  SimOptions o = mh05_options(duration, seed);
  o.pixel_noise = pixel_noise;
  return roft::test::window::make_mh05_sim(o);
}
}  // namespace

// Issue 4's targets here are ATE (SE3) < 0.1 m and an initialization within 5 % of scale and 1 deg of
// gravity. Measured over seeds 21-26 (docs/estimator.md): ATE 0.031-0.081 m (mean 0.055), gravity
// 0.75-0.85 deg, scale 0.8-5.3 %, no resets. (Before the features' re-anchoring kept their estimated
// points, FeatureManager::remove_oldest_shift_depth, 1 px noise expanded the trajectory by 1-2 % and
// the ATE was 0.05-0.15 m.) The ATE bound is the target; seeds 21/22 measured 0.047/0.045 m.
//
// Both re-anchoring rules (FeatureManagerOptions::reanchor) run: under this white 1 px noise KeepPoint
// meets the target; VINS-Mono's KeepDepth, the default because it is the better one with real
// trackers' errors (docs/estimator.md), measured 0.053/0.149/0.136/0.101/0.132/0.109 m on seeds 21-26
// and is held to the guard it had before (0.2 m).
//
// Sanitized build (roft::test::kSanitized, 10x slower): seed 21 over the first 30 s, the same bounds.
TEST_CASE("sliding window: 60 s of EuRoC MH_05's motion, 1 px features, EuRoC IMU noise") {
  using Reanchor = FeatureManagerOptions::Reanchor;
  const std::vector<unsigned> seeds = roft::test::kSanitized ? std::vector<unsigned>{21u} : std::vector<unsigned>{21u, 22u};
  const double duration_s = roft::test::kSanitized ? 30.0 : 60.0;
  for (const unsigned seed : seeds) {
    const Mh05 m = make_mh05_sim(duration_s, seed);
    const Sim& s = m.sim;
    for (const Reanchor rule : {Reanchor::KeepPoint, Reanchor::KeepDepth}) {
      const bool keep_point = rule == Reanchor::KeepPoint;
      CAPTURE(seed);
      CAPTURE(keep_point);
      EstimatorParams p = sim_params(s);
      p.features.reanchor = rule;
      SlidingWindow<10> est(p);
      const RunResult r = run(est, s, identity_hook);
      const Metrics mt = evaluate(est, s, r, ("MH_05 " + std::to_string(static_cast<int>(duration_s)) + " s, seed " + std::to_string(seed) +
                                              (keep_point ? ", KeepPoint" : ", KeepDepth")).c_str());
      CHECK(mt.init_time >= 0);
      CHECK(mt.init_time < 5.0);
      CHECK(mt.init_gravity_deg < 1.0);
      CHECK(mt.init_scale_err < 0.08);
      CHECK(mt.gravity_max_deg < 1.0);
      CHECK(mt.ate < (keep_point ? 0.1 : 0.2));
      CHECK(count_events(est.events(), Event::Kind::Reset) == 0);
    }
  }
}

/// Runs frames until the first initialization; false if none.
bool run_until_initialized(SlidingWindow<10>& est, const Sim& s) {
  std::size_t next = 0;
  for (const auto& fr : s.frames) {
    roft::test::window::feed_imu(est, s, next, fr.timestamp_ns);
    est.add_frame(fr);
    if (est.initialized()) return true;
  }
  return false;
}


/// RMSE (m) of window frames 0..N's positions after a Sim3 alignment onto the truth.
double window_rmse(const SlidingWindow<10>& est, const Sim& s) {
  std::vector<Eigen::Vector3d> pe, pt;
  for (int k = 0; k <= 10; ++k) {
    pe.push_back(est.state(k).p_w_b);
    pt.push_back(s.motion(1e-9 * static_cast<double>(est.state(k).t_ns)).p_w_b);
  }
  return align(pe, pt, true).rmse;
}

// VINS-Mono aligns over all_image_frame: every frame after the last marginalized oldest one, the
// non-keyframes localized by PnP (EstimatorParams::init_all_frames). With noise-free pixels (EuRoC IMU
// noise and biases) the PnP poses are exact up to the SfM's scale, so both variants must agree, and
// the aligned set must be every input frame over its span, the window's frames among them.
// Measured (seed 21, 8 s): 58 frames vs 11; scale error -3.34 % vs -3.89 % (the IMU's noise and the
// accelerometer bias the alignment ignores), gravity 0.825 vs 0.824 deg (the same bias), shape RMSE
// 6e-6 vs 4e-6 m, window states after the first solve 1.2e-4 m both; capped at 16 frames: -4.33 %.
// (With 1 px noise the PnP poses of frames 50 ms apart dilute the scale: MH_05 60 s seeds 21-26
// +8.4/+9.8/+13.5/+0.7/+16.0/+4.3 % vs the window's -5.3/+1.9/+0.8/-2.6/+1.1/-1.3 %, docs/estimator.md;
// which is why the window is the default.)
TEST_CASE("sliding window: initialization over all frames (VINS-Mono's all_image_frame) against the window's") {
  const Mh05 m = make_mh05_sim(8.0, 21, 0.0);
  const Sim& s = m.sim;
  EstimatorParams p = sim_params(s);
  p.init_all_frames = false;
  SlidingWindow<10> window_only(p);
  p.init_all_frames = true;
  SlidingWindow<10> all_frames(p);
  REQUIRE(run_until_initialized(window_only, s));
  REQUIRE(run_until_initialized(all_frames, s));
  CHECK(count_events(window_only.events(), Event::Kind::Reset) == 0);
  CHECK(count_events(all_frames.events(), Event::Kind::Reset) == 0);
  const InitQuality qw = init_quality(window_only, s), qa = init_quality(all_frames, s);
  const auto& tw = window_only.last_alignment_frames();
  const auto& t = all_frames.last_alignment_frames();
  REQUIRE(window_only.last_alignment().p_l_b.size() == tw.size());
  REQUIRE(all_frames.last_alignment().p_l_b.size() == t.size());
  const double rw = window_rmse(window_only, s), ra = window_rmse(all_frames, s);
  std::printf("[init frames] window: %zu frames, scale %+.2f %%, shape %.2e m, gravity %.3f deg, window states %.2e m; "
              "all frames: %zu frames, scale %+.2f %%, shape %.2e m, gravity %.3f deg, window states %.2e m\n", tw.size(),
              100 * qw.scale_err, qw.shape_rmse, qw.gravity_deg, rw, t.size(), 100 * qa.scale_err, qa.shape_rmse,
              qa.gravity_deg, ra);
  CHECK(tw.size() == 11);
  // The same windows until the initialization (the option changes nothing before it), the same attempt.
  REQUIRE(t.back() == tw.back());
  // Every input frame over the aligned span, in order, none left out; the window's frames among them.
  std::size_t first = 0;
  while (first < s.frames.size() && s.frames[first].timestamp_ns != t.front()) ++first;
  REQUIRE(first + t.size() <= s.frames.size());
  for (std::size_t k = 0; k < t.size(); ++k) CHECK(t[k] == s.frames[first + k].timestamp_ns);
  for (const std::int64_t tk : tw) CHECK(std::find(t.begin(), t.end(), tk) != t.end());
  CHECK(t.front() <= tw.front());
  CHECK(t.size() > 20);  // MH_05's slow start: most frames are not keyframes
  // PnP poses exact: the aligned shape is as good as the window's.
  CHECK(qa.shape_rmse < 0.001);
  CHECK(std::abs(qa.scale_err - qw.scale_err) < 0.01);
  CHECK(std::abs(qa.gravity_deg - qw.gravity_deg) < 0.1);
  CHECK(std::abs(qa.scale_err) < 0.05);
  CHECK(qa.gravity_deg < 1.0);
  // The window's states (after the first solve) took the right frames of the alignment.
  CHECK(ra < 0.01);
  CHECK(ra < 2 * rw + 0.002);

  SUBCASE("max_init_frames bounds the set: frames outside the window are dropped or merged") {
    p.max_init_frames = 16;
    SlidingWindow<10> capped(p);
    REQUIRE(run_until_initialized(capped, s));
    const InitQuality qc = init_quality(capped, s);
    const auto& tc = capped.last_alignment_frames();
    std::printf("[init frames, at most 16] %zu frames, scale %+.2f %%, gravity %.3f deg, window states %.2e m\n", tc.size(),
                100 * qc.scale_err, qc.gravity_deg, window_rmse(capped, s));
    REQUIRE(tc.back() == tw.back());
    CHECK(tc.size() == 16);
    for (const std::int64_t tk : tc) CHECK(std::find(t.begin(), t.end(), tk) != t.end());
    for (const std::int64_t tk : tw) CHECK(std::find(tc.begin(), tc.end(), tk) != tc.end());
    CHECK(std::abs(qc.scale_err - qw.scale_err) < 0.01);
    CHECK(std::abs(qc.gravity_deg - qw.gravity_deg) < 0.1);
    CHECK(window_rmse(capped, s) < 0.01);
  }
}

TEST_CASE("sliding window: max_init_frames below the window is an error") {
  EstimatorParams p;
  p.max_init_frames = 10;
  CHECK_THROWS_WITH_AS(SlidingWindow<10>{p}, doctest::Contains("max_init_frames"), roft::Error);
  p.max_init_frames = 11;
  CHECK_NOTHROW(SlidingWindow<10>{p});
}
