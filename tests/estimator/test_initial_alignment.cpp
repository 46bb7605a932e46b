// Visual-inertial alignment against a known trajectory: gyroscope bias, scale, gravity, velocities.
// roft's headers first: Ceres brings glog, whose CHECK macro doctest.h must override.
#include "roft/estimator/initial_alignment.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "imu_synthetic.hpp"

using namespace roft;
using namespace roft::estimator;

namespace {

Eigen::Isometry3d euroc_T_b_c() {
  Eigen::Matrix4d T;
  T << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975, 0.999557249008, 0.0149672133247,
      0.025715529948, -0.064676986768, -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949, 0, 0, 0, 1;
  Eigen::Isometry3d I(T);
  I.linear() = Eigen::Quaterniond(T.topLeftCorner<3, 3>()).normalized().toRotationMatrix();
  return I;
}

struct Window {
  std::vector<Eigen::Quaterniond> q_l_c;
  std::vector<Eigen::Vector3d> p_l_c;
  std::vector<ImuPreintegration> pre;
  Eigen::Vector3d g_l, bg;
  std::vector<Eigen::Vector3d> v_l;
  double scale = 2.5;  // metres per SfM unit
};

/// 11 frames at 10 Hz from t0 on the analytic trajectory, IMU at 200 Hz with gyroscope bias bg
/// and (optionally) white noise of EuRoC's ADIS16448 densities (Kalibr: acc_n 2.0e-3, gyr_n 1.6968e-4).
Window make_window(double t0, bool noisy, unsigned seed = 1) {
  const test::imu::Trajectory traj;
  const Eigen::Vector3d g_w(0, 0, -9.81007);
  const Eigen::Isometry3d T_b_c = euroc_T_b_c();
  Window w;
  w.bg = Eigen::Vector3d(0.01, -0.02, 0.015);
  ImuNoise noise;
  noise.acc_n = 2.0e-3, noise.gyr_n = 1.6968e-4, noise.acc_w = 3.0e-3, noise.gyr_w = 1.9393e-5;
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0, 1);
  const double rate = 200, dt = 1 / rate;
  auto reading = [&](double t) {
    auto r = traj.imu(t, g_w, Eigen::Vector3d::Zero(), w.bg);
    if (noisy) {
      r.acc += noise.acc_n * std::sqrt(rate) * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      r.gyr += noise.gyr_n * std::sqrt(rate) * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    }
    return r;
  };
  Eigen::Isometry3d T_w_c0;
  for (int k = 0; k <= 10; ++k) {
    const double t = t0 + 0.1 * k;
    const auto st = traj.at(t);
    Eigen::Isometry3d T_w_b = Eigen::Isometry3d::Identity();
    T_w_b.linear() = st.q_w_b.toRotationMatrix();
    T_w_b.translation() = st.p_w_b;
    const Eigen::Isometry3d T_w_c = T_w_b * T_b_c;
    if (k == 0) {
      T_w_c0 = T_w_c;
      w.g_l = T_w_c0.linear().transpose() * g_w;
    }
    const Eigen::Isometry3d T_l_c = T_w_c0.inverse() * T_w_c;
    w.q_l_c.emplace_back(T_l_c.linear());
    w.p_l_c.push_back(T_l_c.translation() / w.scale);
    w.v_l.push_back(T_w_c0.linear().transpose() * st.v_w);
    if (k < 10) {
      const auto r0 = reading(t);
      ImuPreintegration p(r0.acc, r0.gyr, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), noise);
      for (int s = 1; s <= 20; ++s) {
        const auto r = reading(t + s * dt);
        p.push_back(dt, r.acc, r.gyr);
      }
      w.pre.push_back(p);
    }
  }
  return w;
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180 / M_PI;
}

}  // namespace

TEST_SUITE("estimator") {
TEST_CASE("alignment recovers gyroscope bias, scale, gravity and velocities (noise-free IMU)") {
  Window w = make_window(0.7, false);
  const AlignmentResult r = visual_inertial_alignment(w.q_l_c, w.p_l_c, w.pre, euroc_T_b_c(), 9.81007);
  REQUIRE_MESSAGE(r.ok, r.why);
  double v_err = 0;
  for (int k = 0; k <= 10; ++k) v_err = std::max(v_err, (r.v_l[k] - w.v_l[k]).norm());
  MESSAGE("noise-free: bg error " << (r.bg - w.bg).norm() << " rad/s, scale error " << std::abs(r.scale / w.scale - 1) * 100
                                  << " %, gravity direction " << angle_deg(r.g_l, w.g_l) << " deg, velocity " << v_err
                                  << " m/s, excitation " << r.excitation << " m/s^2");
  // Bounds from the midpoint integration over 0.1 s of this motion (errors of order 1e-5).
  CHECK((r.bg - w.bg).norm() < 1e-4);
  CHECK(std::abs(r.scale / w.scale - 1) < 1e-3);
  CHECK(angle_deg(r.g_l, w.g_l) < 0.05);
  CHECK(std::abs(r.g_l.norm() - 9.81007) < 1e-9);
  CHECK(v_err < 0.01);
}

TEST_CASE("alignment with EuRoC-level IMU noise: scale within 5 %, gravity within 1 degree (20 windows)") {
  double worst_scale = 0, worst_g = 0, worst_std = 0, z2 = 0;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    Window w = make_window(0.3 * seed, true, seed);
    const AlignmentResult r = visual_inertial_alignment(w.q_l_c, w.p_l_c, w.pre, euroc_T_b_c(), 9.81007);
    REQUIRE_MESSAGE(r.ok, r.why);
    worst_scale = std::max(worst_scale, std::abs(r.scale / w.scale - 1));
    worst_g = std::max(worst_g, angle_deg(r.g_l, w.g_l));
    worst_std = std::max(worst_std, r.scale_rel_std);
    z2 += std::pow((r.scale / w.scale - 1) / r.scale_rel_std, 2);
  }
  const double z_rms = std::sqrt(z2 / 20);
  MESSAGE("noisy IMU, 20 windows: worst scale error " << 100 * worst_scale << " %, worst gravity direction " << worst_g
                                                      << " deg, largest relative scale std " << 100 * worst_std
                                                      << " %, scale error / its std RMS " << z_rms);
  // The scale's standard deviation is the size of its error, though optimistic: measured 3.5 here (noise-free
  // structure; the unweighted fit takes the rows as independent, while an interval's preintegration errors
  // are correlated and accumulate), 1.5 over 100 seeds of the 60 s MH_05 windows with 1 px tracks.
  CHECK(z_rms > 0.3);
  CHECK(z_rms < 6.0);
  CHECK(worst_std < 0.5);  // all accepted
  CHECK(worst_scale < 0.05);
  CHECK(worst_g < 1.0);
}

TEST_CASE("alignment says why it fails") {
  // Too little excitation: the same window slowed down to near-constant velocity.
  Window w = make_window(0.7, false);
  AlignmentParams strict;
  strict.min_excitation = 100.0;
  AlignmentResult r = visual_inertial_alignment(w.q_l_c, w.p_l_c, w.pre, euroc_T_b_c(), 9.81007, strict);
  CHECK_FALSE(r.ok);
  CHECK(r.why.find("too little excitation") != std::string::npos);
  // Wrong gravity magnitude: a config that claims g = 20 m/s^2.
  Window w2 = make_window(0.7, false);
  r = visual_inertial_alignment(w2.q_l_c, w2.p_l_c, w2.pre, euroc_T_b_c(), 20.0);
  CHECK_FALSE(r.ok);
  CHECK(r.why.find("gravity of") != std::string::npos);
  // A structure that does not follow the motion (SfM positions off by as much as the window moves): the
  // fit is poor and the scale undetermined.
  Window w4 = make_window(0.7, false);
  std::mt19937 rng(5);
  std::normal_distribution<double> n01(0, 1);
  const double moved = (w4.p_l_c.back() - w4.p_l_c.front()).norm();
  for (auto& p : w4.p_l_c) p += moved * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
  AlignmentParams lax;
  lax.max_gravity_error = 100.0;  // let the scale check speak
  r = visual_inertial_alignment(w4.q_l_c, w4.p_l_c, w4.pre, euroc_T_b_c(), 9.81007, lax);
  MESSAGE("scrambled structure: " << (r.ok ? "accepted" : r.why) << ", relative scale std " << r.scale_rel_std);
  CHECK_FALSE(r.ok);
  CHECK(r.why.find("does not determine the scale") != std::string::npos);
  CHECK(r.scale_rel_std > 0.5);
  // A mirrored structure (negative scale).
  Window w3 = make_window(0.7, false);
  for (auto& p : w3.p_l_c) p = -p;
  r = visual_inertial_alignment(w3.q_l_c, w3.p_l_c, w3.pre, euroc_T_b_c(), 9.81007);
  CHECK_FALSE(r.ok);
  CHECK_THROWS_AS(visual_inertial_alignment({}, {}, w.pre, euroc_T_b_c(), 9.81), Error);
}

TEST_CASE("alignment: 3 frames fit exactly, so the scale check refuses them unless it is disabled") {
  // 6 (n - 1) = 12 rows for 3 n + 4 = 13 (free gravity) and 3 n + 3 = 12 (refined) unknowns: no residual
  // to estimate sigma^2 from. 4 frames (18 rows for 16 / 15 unknowns) are the fewest the check accepts.
  const auto first = [](const Window& w, int n) {
    Window c = w;
    c.q_l_c.resize(static_cast<std::size_t>(n));
    c.p_l_c.resize(static_cast<std::size_t>(n));
    c.pre.erase(c.pre.begin() + (n - 1), c.pre.end());  // ImuPreintegration has no default constructor
    return c;
  };
  Window w3 = first(make_window(0.7, false), 3);
  AlignmentParams no_excitation_bound;
  no_excitation_bound.min_excitation = 0;  // 3 frames have too few mean accelerations to measure it
  AlignmentParams lax = no_excitation_bound;
  lax.max_gravity_error = 100.0;  // 12 rows for 13 unknowns leave gravity free too: let the scale check speak
  AlignmentResult r = visual_inertial_alignment(w3.q_l_c, w3.p_l_c, w3.pre, euroc_T_b_c(), 9.81007, lax);
  CHECK_FALSE(r.ok);
  CHECK(r.why.find("does not determine the scale") != std::string::npos);
  CHECK(r.why.find("12 rows for 13 unknowns (3 frames)") != std::string::npos);
  CHECK(std::isinf(r.scale_rel_std));
  AlignmentParams unchecked = lax;
  unchecked.max_scale_rel_std = 0;
  w3 = first(make_window(0.7, false), 3);
  r = visual_inertial_alignment(w3.q_l_c, w3.p_l_c, w3.pre, euroc_T_b_c(), 9.81007, unchecked);
  CHECK(r.why.find("does not determine the scale") == std::string::npos);
  Window w4 = first(make_window(0.7, false), 4);
  r = visual_inertial_alignment(w4.q_l_c, w4.p_l_c, w4.pre, euroc_T_b_c(), 9.81007, no_excitation_bound);
  MESSAGE("4 frames: " << (r.ok ? "accepted" : r.why) << ", scale " << r.scale << " (true " << w4.scale
                       << "), relative std " << r.scale_rel_std);
  CHECK(r.ok);
  CHECK(std::isfinite(r.scale_rel_std));
  CHECK(r.scale == doctest::Approx(w4.scale).epsilon(0.05));
}
}
