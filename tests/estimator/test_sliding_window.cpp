// The sliding-window estimator end to end on synthetic data: the analytic trajectory of
// imu_synthetic.hpp, IMU at 200 Hz, a camera at 20 Hz with EuRoC's cam0 intrinsics and T_BS, 300
// points in a slab above the trajectory (the EuRoC camera looks along the body z axis).
// Ceres brings glog, whose CHECK macro doctest.h must override: roft's headers come first.
#include "roft/estimator/sliding_window.hpp"

#include <doctest/doctest.h>

#include <Eigen/SVD>

#include <cstdio>
#include <random>

#include "imu_synthetic.hpp"

using namespace roft::estimator;
namespace imu = roft::test::imu;

namespace {

constexpr double kFx = 458.654, kFy = 457.296, kCx = 367.215, kCy = 248.375;
constexpr int kWidth = 752, kHeight = 480;

Eigen::Isometry3d euroc_T_b_c() {
  Eigen::Matrix4d T;
  T << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975, 0.999557249008, 0.0149672133247,
      0.025715529948, -0.064676986768, -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949, 0, 0, 0,
      1;
  Eigen::Isometry3d I(T);
  I.linear() = Eigen::Quaterniond(T.topLeftCorner<3, 3>()).normalized().toRotationMatrix();
  return I;
}

struct SimOptions {
  double duration = 20.0;  // s
  double pixel_noise = 0;  // px (std)
  bool imu_noise = false;  // EuRoC (Kalibr) densities, plus biases
  unsigned seed = 7;
};

struct Sim {
  imu::Trajectory traj;
  Eigen::Vector3d g_w{0, 0, -9.81007};
  Eigen::Isometry3d T_b_c = euroc_T_b_c();
  std::vector<Eigen::Vector3d> points;
  std::vector<roft::ImuSample> imu;
  std::vector<roft::frontend::FeatureFrame> frames;
};

Sim make_sim(const SimOptions& o) {
  Sim s;
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> n01(0, 1);
  for (int i = 0; i < 300; ++i) s.points.emplace_back(4.0 * u(rng), 4.0 * u(rng), 3.75 + 1.25 * u(rng));
  const ImuNoise kal = ImuNoise::euroc_kalibr();
  const double dt = 0.005;
  Eigen::Vector3d ba = Eigen::Vector3d::Zero(), bg = Eigen::Vector3d::Zero();
  if (o.imu_noise) {
    ba = Eigen::Vector3d(0.05, -0.08, 0.1);
    bg = Eigen::Vector3d(0.003, -0.002, 0.004);
  }
  for (int k = 0; k * dt <= o.duration + 0.1; ++k) {
    const double t = k * dt;
    imu::Reading r = s.traj.imu(t, s.g_w, ba, bg);
    if (o.imu_noise) {
      const Eigen::Vector3d na(n01(rng), n01(rng), n01(rng)), ng(n01(rng), n01(rng), n01(rng));
      r.acc += kal.acc_n / std::sqrt(dt) * na;
      r.gyr += kal.gyr_n / std::sqrt(dt) * ng;
      ba += kal.acc_w * std::sqrt(dt) * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      bg += kal.gyr_w * std::sqrt(dt) * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    }
    s.imu.push_back({static_cast<std::int64_t>(std::llround(t * 1e9)), r.gyr, r.acc});
  }
  std::normal_distribution<double> npx(0, o.pixel_noise > 0 ? o.pixel_noise : 1.0);
  std::vector<Eigen::Vector2d> prev_xy(s.points.size());
  std::vector<int> count(s.points.size(), 0);
  const double fdt = 0.05;
  for (int f = 0; 0.0025 + f * fdt <= o.duration; ++f) {
    const double t = 0.0025 + f * fdt;  // between IMU samples: exercises the interpolation
    const imu::State st = s.traj.at(t);
    Eigen::Isometry3d T_w_b = Eigen::Isometry3d::Identity();
    T_w_b.linear() = st.q_w_b.toRotationMatrix();
    T_w_b.translation() = st.p_w_b;
    const Eigen::Isometry3d T_c_w = (T_w_b * s.T_b_c).inverse();
    roft::frontend::FeatureFrame fr;
    fr.timestamp_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      const Eigen::Vector3d pc = T_c_w * s.points[i];
      bool seen = false;
      if (pc.z() > 0.2) {
        Eigen::Vector2d uv(kFx * pc.x() / pc.z() + kCx, kFy * pc.y() / pc.z() + kCy);
        if (o.pixel_noise > 0) uv += o.pixel_noise * Eigen::Vector2d(npx(rng), npx(rng)) / o.pixel_noise;
        if (uv.x() >= 0 && uv.x() < kWidth && uv.y() >= 0 && uv.y() < kHeight) {
          seen = true;
          roft::frontend::FeatureObservation ob;
          ob.id = static_cast<int>(i);
          ob.uv = uv;
          ob.xyz1 = Eigen::Vector3d((uv.x() - kCx) / kFx, (uv.y() - kCy) / kFy, 1.0);
          ob.track_count = ++count[i];
          if (count[i] > 1) ob.velocity = (ob.xyz1.head<2>() - prev_xy[i]) / fdt;
          prev_xy[i] = ob.xyz1.head<2>();
          fr.features.push_back(ob);
        }
      }
      if (!seen) count[i] = 0;
    }
    s.frames.push_back(std::move(fr));
  }
  return s;
}

EstimatorParams params_for(const Sim& s) {
  EstimatorParams p;
  p.T_b_c = s.T_b_c;
  p.noise = ImuNoise::euroc_vins_mono();
  p.g_norm = 9.81007;
  return p;
}

/// Feeds the IMU up to the first sample after each frame, then the frame. `hook(i)` may replace frame i.
struct RunResult {
  std::vector<State> states;
  std::vector<imu::State> truth;
  double mean_solve_ms = 0, max_solve_ms = 0;
  int solves = 0;
};

template <int N, class Hook>
RunResult run(SlidingWindow<N>& est, const Sim& s, Hook hook) {
  RunResult r;
  std::size_t next = 0;
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    const auto& fr = s.frames[i];
    while (next < s.imu.size() && (next == 0 || s.imu[next - 1].t_ns < fr.timestamp_ns)) est.add_imu(s.imu[next++]);
    const std::optional<State> st = est.add_frame(hook(i, fr));
    if (st) {
      r.states.push_back(*st);
      r.truth.push_back(s.traj.at(1e-9 * static_cast<double>(st->t_ns)));
      const double ms = est.last_solve().solve_ms + est.last_solve().marginalization_ms;
      r.mean_solve_ms += ms;
      r.max_solve_ms = std::max(r.max_solve_ms, ms);
      ++r.solves;
    }
  }
  if (r.solves) r.mean_solve_ms /= r.solves;
  return r;
}

/// Umeyama/Kabsch: R, t (and s if with_scale) minimizing |s R est + t - truth|.
struct Alignment {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double s = 1;
  double rmse = 0;
};
Alignment align(const std::vector<Eigen::Vector3d>& est, const std::vector<Eigen::Vector3d>& gt, bool with_scale) {
  Alignment a;
  const std::size_t n = est.size();
  Eigen::Vector3d me = Eigen::Vector3d::Zero(), mg = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) me += est[i], mg += gt[i];
  me /= static_cast<double>(n);
  mg /= static_cast<double>(n);
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  double var = 0;
  for (std::size_t i = 0; i < n; ++i) {
    C += (gt[i] - mg) * (est[i] - me).transpose();
    var += (est[i] - me).squaredNorm();
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) S(2, 2) = -1;
  a.R = svd.matrixU() * S * svd.matrixV().transpose();
  if (with_scale) a.s = (svd.singularValues().asDiagonal() * S).trace() / var;
  a.t = mg - a.s * a.R * me;
  double sq = 0;
  for (std::size_t i = 0; i < n; ++i) sq += (a.s * a.R * est[i] + a.t - gt[i]).squaredNorm();
  a.rmse = std::sqrt(sq / static_cast<double>(n));
  return a;
}

int count_events(const std::vector<Event>& ev, Event::Kind k) {
  int n = 0;
  for (const Event& e : ev) n += e.kind == k;
  return n;
}

struct Metrics {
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
  // Gravity direction in the body at the first estimated frame (yaw-free).
  const auto gravity_error = [&](std::size_t i) {
    const Eigen::Vector3d g_est = r.states[i].q_w_b.conjugate() * Eigen::Vector3d(0, 0, -1);
    const Eigen::Vector3d g_true = r.truth[i].q_w_b.conjugate() * Eigen::Vector3d(0, 0, -1);
    return std::acos(std::clamp(g_est.dot(g_true), -1.0, 1.0)) * 180.0 / M_PI;
  };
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
              name, m.init_time, m.gravity_deg, 100 * m.scale_err, m.ate, r.states.size(), r.mean_solve_ms,
              r.max_solve_ms, est.events().size());
  for (const Event& e : est.events())
    if (e.kind != Event::Kind::InitFailed) std::printf("  event %d at %.2f s: %s\n", static_cast<int>(e.kind), 1e-9 * e.t_ns, e.what.c_str());
  return m;
}

const auto identity_hook = [](std::size_t, const roft::frontend::FeatureFrame& f) { return f; };

}  // namespace

TEST_CASE("sliding window: noise-free synthetic run") {
  const Sim s = make_sim({8.0, 0.0, false, 7});
  SlidingWindow<10> est(params_for(s));
  const RunResult r = run(est, s, identity_hook);
  const Metrics m = evaluate(est, s, r, "noise-free");
  CHECK(m.init_time >= 0);
  CHECK(m.init_time < 2.0);
  CHECK(m.gravity_deg < 1.0);
  CHECK(m.scale_err < 0.05);
  CHECK(m.ate < 0.05);
  CHECK(count_events(est.events(), Event::Kind::Reset) == 0);
}

TEST_CASE("sliding window: EuRoC-level IMU noise and 1 px feature noise") {
  const Sim s = make_sim({20.0, 1.0, true, 11});
  SlidingWindow<10> est(params_for(s));
  const RunResult r = run(est, s, identity_hook);
  const Metrics m = evaluate(est, s, r, "noisy");
  CHECK(m.init_time >= 0);
  CHECK(m.init_time < 2.0);
  CHECK(m.gravity_deg < 1.0);
  CHECK(m.scale_err < 0.05);
  CHECK(m.gravity_max_deg < 1.0);
  CHECK(m.ate < 0.1);
  CHECK(count_events(est.events(), Event::Kind::Reset) == 0);
}

TEST_CASE("sliding window: bad input") {
  const Sim s = make_sim({5.0, 0.0, false, 3});
  SUBCASE("IMU timestamps must increase strictly") {
    SlidingWindow<10> est(params_for(s));
    est.add_imu(s.imu[5]);
    CHECK_THROWS_AS(est.add_imu(s.imu[4]), roft::Error);
    CHECK_THROWS_AS(est.add_imu(s.imu[5]), roft::Error);
    CHECK_NOTHROW(est.add_imu(s.imu[6]));
  }
  SUBCASE("a frame before any IMU is dropped") {
    SlidingWindow<10> est(params_for(s));
    CHECK_FALSE(est.add_frame(s.frames[0]).has_value());
    REQUIRE(est.events().size() == 1);
    CHECK(est.events()[0].kind == Event::Kind::FrameDropped);
    // The run goes on from the next frames.
    const RunResult r = run(est, s, identity_hook);
    CHECK(est.initialized());
    CHECK(r.states.size() > 20);
  }
  SUBCASE("a frame without features after initialization resets, then the estimator recovers") {
    SlidingWindow<10> est(params_for(s));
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
      if (e.kind == Event::Kind::Reset) CHECK(e.what.rfind("reset: ", 0) == 0);
  }
}
