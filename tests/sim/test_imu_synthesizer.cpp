// sim::synthesize_imu: consistency (integrating the exact IMU reproduces the trajectory), noise
// statistics (Allan deviation against the requested densities), biases in the truth,
// determinism and bad input.
//
// Tolerances and why:
//   * consistency: RK4 on (q, v, p) with the IMU read at the stage times: synthesized at 2 kHz for
//     steps of 1 ms, and the 200 Hz stream itself (what imu0/data.csv holds) with steps of 10 ms
//     (samples k, k+1, k+2 as the stage values). RK4's global error is O(h⁴); a cubic spline's jerk
//     jumps at every knot, which costs O(h³) per knot; over 10 s the position error stays below the
//     issue's 1 mm (measured values are printed). Bound: 1 mm (the issue's), 1 mm/s, 1e-5 rad.
//   * Allan deviation at τ = 1 s from 1000 s at 200 Hz: the overlapping estimator's relative
//     standard error at N/m = 1000 is about 2-3 %; bound 10 % (the issue's) on each of 6 axes.
#include <doctest/doctest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <vector>

#include "roft/io/euroc.hpp"
#include "roft/sim/allan_deviation.hpp"
#include "roft/sim/imu_synthesizer.hpp"
#include "roft/sim/trajectory.hpp"
#include "sim_test_support.hpp"

using namespace roft;
using namespace roft::sim;

namespace {

struct State {
  Eigen::Quaterniond q;
  Eigen::Vector3d v, p;
};

/// RK4 over (q, v, p) with readings at t, t + h/2, t + h given by samples[2i], [2i+1], [2i+2].
State integrate_rk4(const std::vector<ImuSample>& s, State x, double h, double g_norm, int steps) {
  const Eigen::Vector3d g(0, 0, -g_norm);
  struct D {
    Eigen::Vector4d dq;
    Eigen::Vector3d dv, dp;
  };
  auto f = [&](const Eigen::Quaterniond& q, const Eigen::Vector3d& v, const ImuSample& m) {
    D d;
    const Eigen::Quaterniond w(0, m.gyro.x(), m.gyro.y(), m.gyro.z());
    d.dq = 0.5 * (q * w).coeffs();
    d.dv = q.normalized() * m.acc + g;
    d.dp = v;
    return d;
  };
  auto add = [](const State& x, const D& d, double a) {
    State y;
    y.q.coeffs() = x.q.coeffs() + a * d.dq;
    y.v = x.v + a * d.dv;
    y.p = x.p + a * d.dp;
    return y;
  };
  for (int i = 0; i < steps; ++i) {
    const ImuSample &m0 = s[2 * i], &m1 = s[2 * i + 1], &m2 = s[2 * i + 2];
    const D k1 = f(x.q, x.v, m0);
    const State x2 = add(x, k1, h / 2);
    const D k2 = f(x2.q, x2.v, m1);
    const State x3 = add(x, k2, h / 2);
    const D k3 = f(x3.q, x3.v, m1);
    const State x4 = add(x, k3, h);
    const D k4 = f(x4.q, x4.v, m2);
    x.q.coeffs() += h / 6 * (k1.dq + 2 * k2.dq + 2 * k3.dq + k4.dq);
    x.q.normalize();
    x.v += h / 6 * (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv);
    x.p += h / 6 * (k1.dp + 2 * k2.dp + 2 * k3.dp + k4.dp);
  }
  return x;
}

void check_consistency(const Trajectory& tr, double t0, const char* what, double rate_hz = 2000) {
  ImuSynthParams p;
  p.rate_hz = rate_hz;
  p.white_noise = p.bias_walk = false;
  p.t_begin_s = t0;
  p.t_end_s = t0 + 10.0;
  const ImuSequence seq = synthesize_imu(tr, p);
  const int n = static_cast<int>(std::lround(10 * rate_hz));
  REQUIRE(static_cast<int>(seq.samples.size()) == n + 1);
  const GroundTruthState& g0 = seq.truth.front();
  State x{g0.q_w_b, g0.v_w_b, g0.p_w_b};
  x = integrate_rk4(seq.samples, x, 2.0 / rate_hz, p.noise.g_norm, n / 2);
  const GroundTruthState& g1 = seq.truth.back();
  const double ep = (x.p - g1.p_w_b).norm(), ev = (x.v - g1.v_w_b).norm();
  const double er = so3::log(x.q.conjugate() * g1.q_w_b).norm();
  double path = 0;
  for (std::size_t i = 1; i < seq.truth.size(); ++i) path += (seq.truth[i].p_w_b - seq.truth[i - 1].p_w_b).norm();
  std::printf("[sim] IMU consistency (%s, 10 s, %.1f m of path, IMU %.0f Hz, RK4 steps of %.0f ms): position error "
              "%.3e m, velocity %.3e m/s, rotation %.3e rad\n",
              what, path, rate_hz, 2e3 / rate_hz, ep, ev, er);
  CHECK(ep < 1e-3);
  CHECK(ev < 1e-3);
  CHECK(er < 1e-5);
}

std::vector<double> channel(const ImuSequence& a, const ImuSequence& b, int c) {
  std::vector<double> y(a.samples.size());
  for (std::size_t i = 0; i < y.size(); ++i)
    y[i] = c < 3 ? a.samples[i].acc[c] - b.samples[i].acc[c] : a.samples[i].gyro[c - 3] - b.samples[i].gyro[c - 3];
  return y;
}

}  // namespace

TEST_SUITE("sim") {
  TEST_CASE("IMU consistency: integrating the exact IMU reproduces the trajectory (10 s, < 1 mm)") {
    RandomParams rp;
    rp.duration_s = 12;
    rp.max_speed_mps = 2.0;
    rp.max_angular_rate_rps = 2.0;
    check_consistency(Trajectory::random(rp, 17), 1.0, "random 2 m/s, 2 rad/s");
    check_consistency(Trajectory::random(rp, 17), 1.0, "the same, the 200 Hz stream itself", 200);
    rp.order = 6;
    check_consistency(Trajectory::random(rp, 18), 1.0, "random quintic");
    auto gt = io::read_euroc_groundtruth_csv(test::sim::euroc_groundtruth("V1_03_difficult.csv"));
    REQUIRE(gt.size() > 200 * 40);
    gt.resize(200 * 40);  // the first 40 s
    const Trajectory fit = Trajectory::fit(gt);
    check_consistency(fit, 20.0, "EuRoC V1_03 fit, 20-30 s");
    check_consistency(fit, 20.0, "EuRoC V1_03 fit, the 200 Hz stream", 200);
  }

  TEST_CASE("noise statistics: Allan deviation at tau = 1 s matches the densities within 10 %") {
    RandomParams rp;
    rp.duration_s = 1000;
    rp.knot_dt_s = 0.2;
    const Trajectory tr = Trajectory::random(rp, 3);
    ImuSynthParams clean;
    clean.white_noise = clean.bias_walk = false;
    const ImuSequence ref = synthesize_imu(tr, clean);
    const estimator::ImuNoise n = clean.noise;
    const double dt = 1.0 / clean.rate_hz;
    for (int mode = 0; mode < 2; ++mode) {  // 0: white noise only, 1: white noise and bias walk
      ImuSynthParams p;
      p.bias_walk = mode == 1;
      p.seed = 99 + mode;
      const ImuSequence noisy = synthesize_imu(tr, p);
      REQUIRE(noisy.samples.size() == ref.samples.size());
      for (int c = 0; c < 6; ++c) {
        const double white = c < 3 ? n.acc_n : n.gyr_n, walk = c < 3 ? n.acc_w : n.gyr_w;
        const double expect = std::sqrt(white * white + (mode ? walk * walk / 3.0 : 0.0));
        const double got = allan_deviation(channel(noisy, ref, c), dt, 200);
        std::printf("[sim] Allan deviation %s %s axis %d at 1 s: %.4e, expected %.4e (ratio %.3f)\n",
                    mode ? "white+walk" : "white", c < 3 ? "acc" : "gyr", c % 3, got, expect, got / expect);
        CHECK(got / expect == doctest::Approx(1.0).epsilon(0.10));
      }
      if (mode == 1) {  // the truth carries the walking biases the readings contain
        const auto& last = noisy.truth.back();
        CHECK(last.ba.norm() > 0.1 * n.acc_w * std::sqrt(rp.duration_s));
        CHECK((noisy.truth[1].ba - noisy.truth[0].ba).norm() < 6 * n.acc_w * std::sqrt(dt) * std::sqrt(3.0));
      }
    }
    // Determinism: the same seed gives the same readings, another seed others.
    ImuSynthParams p;
    p.t_end_s = 5;
    const ImuSequence a = synthesize_imu(tr, p), b = synthesize_imu(tr, p);
    p.seed = 2;
    const ImuSequence c = synthesize_imu(tr, p);
    bool same = true, differ = false;
    for (std::size_t i = 0; i < a.samples.size(); ++i) {
      same = same && a.samples[i].acc == b.samples[i].acc && a.samples[i].gyro == b.samples[i].gyro;
      differ = differ || a.samples[i].acc != c.samples[i].acc;
    }
    CHECK(same);
    CHECK(differ);
  }

  TEST_CASE("synthesized IMU: rate, stamps, initial biases, gravity at rest, bad input") {
    RandomParams rp;
    rp.duration_s = 3;
    const Trajectory tr = Trajectory::random(rp, 8, 1'000'000'000);
    ImuSynthParams p;
    p.white_noise = p.bias_walk = false;
    p.ba0 = Eigen::Vector3d(0.1, -0.2, 0.3);
    p.bg0 = Eigen::Vector3d(0.01, 0.02, -0.03);
    const ImuSequence s = synthesize_imu(tr, p);
    CHECK(s.samples.size() == 601);
    CHECK(s.samples.front().t_ns == 1'000'000'000);
    CHECK(s.samples[1].t_ns - s.samples[0].t_ns == 5'000'000);
    const ImuSample ideal = ideal_imu(tr, tr.seconds(s.samples[10].t_ns), p.noise.g_norm);
    CHECK((s.samples[10].acc - ideal.acc - p.ba0).norm() < 1e-12);
    CHECK((s.samples[10].gyro - ideal.gyro - p.bg0).norm() < 1e-12);
    CHECK(s.truth[10].ba == p.ba0);
    // A body at rest reads -g_w = (0, 0, +g) rotated into the body.
    std::vector<StampedPose> still = {{0, {1, 2, 3}, Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()))},
                                      {2'000'000'000, {1, 2, 3}, Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()))}};
    const ImuSequence r = synthesize_imu(Trajectory::fit(still), p);
    const Eigen::Vector3d expect =
        Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()).toRotationMatrix().transpose() * Eigen::Vector3d(0, 0, p.noise.g_norm);
    CHECK((r.samples[50].acc - p.ba0 - expect).norm() < 1e-9);
    CHECK((r.samples[50].gyro - p.bg0).norm() < 1e-9);

    ImuSynthParams bad;
    bad.rate_hz = 0;
    CHECK(test::error_of([&] { synthesize_imu(tr, bad); }).find("rate_hz") != std::string::npos);
    bad = {};
    bad.noise.acc_n = -1;
    CHECK(test::error_of([&] { synthesize_imu(tr, bad); }).find("acc_n") != std::string::npos);
    bad = {};
    bad.t_end_s = 10;
    CHECK(test::error_of([&] { synthesize_imu(tr, bad); }).find("outside the trajectory") != std::string::npos);
    CHECK(test::error_of([] { allan_deviation({1, 2, 3}, 0.01, 2); }).find("expected more than 2m") != std::string::npos);
  }
}
