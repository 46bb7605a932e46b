// sim::UniformBasis, SE3Spline and Trajectory: the basis against its known cubic form, the
// spline's analytic derivatives against central differences of itself, continuity across knots,
// the smoothing fit (against a known trajectory through noisy samples, and against EuRoC's ground
// truth: the committed MH_05, V1_03, V2_03 sequences), random trajectories (peaks, box, closed loop, determinism),
// time scaling and bad input.
//
// Tolerances and why:
//   * derivatives vs central differences (h = 1e-5 s): the difference error is h² f'''/6 plus
//     rounding ε |f| / h, about 1e-8 here; bound 1e-6 relative to the derivative's scale.
//   * fit through samples with 1 mm / 1 mrad noise (200 Hz, knots 0.05 s: ~10 samples per knot
//     and k = 4 control points per sample) and 20 glitches of 5.8 cm: the fitted curve is an
//     average, its error against the true curve must be well below the noise: RMS < 0.6 mm and
//     < 0.6 mrad, and below the plain least-squares fit's.
//   * EuRoC fit: the ground truth is Vicon/Leica at mm level; RMS residual < 5 mm and < 5 mrad
//     (the measured values are printed and reported in docs/simulator.md).
#include <doctest/doctest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <vector>

#include "roft/core/so3.hpp"
#include "roft/io/euroc.hpp"
#include "roft/sim/bspline.hpp"
#include "roft/sim/random.hpp"
#include "roft/sim/trajectory.hpp"
#include "sim_test_support.hpp"

using namespace roft;
using namespace roft::sim;

namespace {

double rot_dist(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return so3::log(Eigen::Quaterniond(A.transpose() * B)).norm();
}

void check_derivatives(const Trajectory& tr, const char* what) {
  const double h = 1e-5;
  double worst_v = 0, worst_a = 0, worst_w = 0, worst_dw = 0;
  for (int j = 1; j < 60; ++j) {
    const double t = tr.t_begin() + (tr.t_end() - tr.t_begin()) * j / 60.0 + 0.0123;
    if (t + h > tr.t_end()) continue;
    const PoseDerivatives d = tr.at(t), dp = tr.at(t + h), dm = tr.at(t - h);
    const Eigen::Vector3d v_fd = (dp.T_w_b.translation() - dm.T_w_b.translation()) / (2 * h);
    const Eigen::Vector3d a_fd = (dp.v_w - dm.v_w) / (2 * h);
    const Eigen::Vector3d w_fd =
        so3::log(Eigen::Quaterniond(dm.T_w_b.linear().transpose() * dp.T_w_b.linear())) / (2 * h);
    const Eigen::Vector3d dw_fd = (dp.w_b - dm.w_b) / (2 * h);
    worst_v = std::max(worst_v, (v_fd - d.v_w).norm() / (1 + d.v_w.norm()));
    worst_a = std::max(worst_a, (a_fd - d.a_w).norm() / (1 + d.a_w.norm()));
    worst_w = std::max(worst_w, (w_fd - d.w_b).norm() / (1 + d.w_b.norm()));
    worst_dw = std::max(worst_dw, (dw_fd - d.dw_b).norm() / (1 + d.dw_b.norm()));
  }
  std::printf("[sim] %s: derivative vs central difference (relative): v %.2e, a %.2e, w %.2e, dw %.2e\n", what,
              worst_v, worst_a, worst_w, worst_dw);
  CHECK(worst_v < 1e-6);
  CHECK(worst_a < 1e-6);
  CHECK(worst_w < 1e-6);
  CHECK(worst_dw < 1e-5);
}

RandomParams lively(double T, bool closed = false, int order = 4) {
  RandomParams p;
  p.duration_s = T;
  p.max_speed_mps = 1.5;
  p.max_angular_rate_rps = 1.5;
  p.closed_loop = closed;
  p.order = order;
  return p;
}

}  // namespace

TEST_SUITE("sim") {
  TEST_CASE("uniform B-spline basis: the cubic matrix, partition of unity, cumulative sums") {
    const UniformBasis b4(4);
    const double M4[4][4] = {{1, 4, 1, 0}, {-3, 0, 3, 0}, {3, -6, 3, 0}, {-1, 3, -3, 1}};
    for (int n = 0; n < 4; ++n)
      for (int j = 0; j < 4; ++j) CHECK(b4.M(n, j) == doctest::Approx(M4[n][j] / 6.0).epsilon(1e-14));
    for (int k : {4, 5, 6, 8}) {
      const UniformBasis b(k);
      for (double u : {0.0, 0.3, 0.77, 1.0}) {
        double B[8], dB[8], ddB[8], L[8], dL[8], ddL[8];
        b.eval(u, B, dB, ddB);
        b.eval_cumulative(u, L, dL, ddL);
        double s = 0, ds = 0, dds = 0;
        for (int j = 0; j < k; ++j) {
          s += B[j], ds += dB[j], dds += ddB[j];
          CHECK(B[j] >= -1e-15);
        }
        CHECK(s == doctest::Approx(1.0).epsilon(1e-13));
        CHECK(std::abs(ds) < 1e-12);
        CHECK(std::abs(dds) < 1e-11);
        CHECK(L[0] == doctest::Approx(1.0).epsilon(1e-13));
        CHECK(L[k - 1] == doctest::Approx(B[k - 1]).epsilon(1e-13));
      }
    }
    CHECK(test::error_of([] { UniformBasis b(9); }).find("order 9, expected 2..8") != std::string::npos);
  }

  TEST_CASE("spline derivatives equal central differences of the spline (cubic and quintic)") {
    check_derivatives(Trajectory::random(lively(8.0), 3), "cubic random");
    check_derivatives(Trajectory::random(lively(8.0, false, 6), 4), "quintic random");
    check_derivatives(Trajectory::random(lively(8.0), 5).time_scaled(1.7), "cubic random x1.7");
  }

  TEST_CASE("the spline is continuous across knots (pose, velocity, acceleration, angular rate)") {
    const Trajectory tr = Trajectory::random(lively(4.0), 11);
    const SE3Spline& s = tr.spline();
    double worst = 0;
    for (int i = 1; i < s.num_segments(); ++i) {
      const double tk = i * s.dt();
      const PoseDerivatives a = s.eval(tk - 1e-12), b = s.eval(tk + 1e-12);
      worst = std::max({worst, (a.T_w_b.translation() - b.T_w_b.translation()).norm(), (a.v_w - b.v_w).norm(),
                        (a.a_w - b.a_w).norm() * 1e-2, rot_dist(a.T_w_b.linear(), b.T_w_b.linear()),
                        (a.w_b - b.w_b).norm()});
    }
    CHECK(worst < 1e-8);
  }

  TEST_CASE("random trajectories: peak speed and rate, the box, determinism, closed loop") {
    RandomParams p = lively(30.0);
    const Trajectory a = Trajectory::random(p, 42), b = Trajectory::random(p, 42), c = Trajectory::random(p, 43);
    double vmax = 0, wmax = 0, diff = 0, dc = 0;
    bool in_box = true;
    for (int j = 0; j <= 3000; ++j) {
      const double t = a.t_end() * j / 3000.0;
      const PoseDerivatives da = a.at(t), db = b.at(t), dcc = c.at(t);
      vmax = std::max(vmax, da.v_w.norm());
      wmax = std::max(wmax, da.w_b.norm());
      diff = std::max(diff, (da.T_w_b.matrix() - db.T_w_b.matrix()).norm());
      dc = std::max(dc, (da.T_w_b.translation() - dcc.T_w_b.translation()).norm());
      in_box = in_box && ((da.T_w_b.translation() - p.center_w).cwiseAbs().array() <= p.half_extent_m.array() + 1e-9).all();
    }
    std::printf("[sim] random trajectory: peak speed %.3f m/s (asked %.2f), peak rate %.3f rad/s (asked %.2f)\n", vmax,
                p.max_speed_mps, wmax, p.max_angular_rate_rps);
    CHECK(a.t_end() == doctest::Approx(30.0));
    CHECK(vmax <= p.max_speed_mps * 1.02);
    CHECK(vmax >= p.max_speed_mps * 0.5);
    CHECK(wmax == doctest::Approx(p.max_angular_rate_rps).epsilon(0.05));
    CHECK(in_box);
    CHECK(diff == 0.0);
    CHECK(dc > 0.1);

    const Trajectory loop = Trajectory::random(lively(20.0, true), 7);
    const PoseDerivatives s = loop.at(0.0), e = loop.at(loop.t_end());
    CHECK((s.T_w_b.translation() - e.T_w_b.translation()).norm() < 1e-9);
    CHECK(rot_dist(s.T_w_b.linear(), e.T_w_b.linear()) < 1e-9);
    CHECK((s.v_w - e.v_w).norm() < 1e-9);
    CHECK((s.w_b - e.w_b).norm() < 1e-9);
    CHECK((s.a_w - e.a_w).norm() < 1e-6);  // and so the IMU: a loop played lap after lap (bench/soak.cpp) is smooth
    // Short loops: the speed's tempo is an integer number of cycles within the knot bound (a 3 s loop has room for
    // one), and a loop too short for one cycle is an error (it used to come out open).
    const Trajectory short_loop = Trajectory::random(lively(3.0, true), 7);
    CHECK((short_loop.at(0.0).T_w_b.translation() - short_loop.at(short_loop.t_end()).T_w_b.translation()).norm() < 1e-9);
    CHECK((short_loop.at(0.0).v_w - short_loop.at(short_loop.t_end()).v_w).norm() < 1e-9);
    CHECK_THROWS_WITH(Trajectory::random(lively(2.0, true), 7), doctest::Contains("a closed loop needs duration_s >= 24 knot_dt_s"));
    const PoseDerivatives mid = loop.at(loop.t_end() / 2.3);
    CHECK((mid.T_w_b.translation() - s.T_w_b.translation()).norm() > 1e-3);
    // The camera looks horizontally (body z, EuRoC cam0's optical axis) and body x is up on average.
    CHECK(std::abs(s.T_w_b.linear().col(2).z()) < 0.7);
  }

  TEST_CASE("fit through noisy samples (and glitches) of a known trajectory recovers it below the noise") {
    const Trajectory truth = Trajectory::random(lively(20.0), 21);
    Rng rng(5);
    std::vector<StampedPose> samples;
    for (int64_t t_ns = 0; t_ns <= 20'000'000'000; t_ns += 5'000'000) {
      const PoseDerivatives d = truth.at_ns(t_ns);
      StampedPose s;
      s.t_ns = t_ns + 1'403'638'519'492'829'440;  // EuRoC-like absolute stamps
      s.p_w_b = d.T_w_b.translation() + 1e-3 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
      s.q_w_b = Eigen::Quaterniond(d.T_w_b.linear()) *
                so3::exp(1e-3 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()));
      samples.push_back(s);
    }
    // Glitches like those of real ground truth: 20 samples 5 cm off (Huber-weighted down).
    for (int j = 0; j < 20; ++j) samples[200 * j + 37].p_w_b += Eigen::Vector3d(0.05, -0.03, 0.0);
    FitReport rep;
    const Trajectory fit = Trajectory::fit(samples, {}, &rep);
    FitParams plain;
    plain.huber_m = 0;
    const Trajectory fit_plain = Trajectory::fit(samples, plain);
    CHECK(fit.t0_ns() == samples.front().t_ns);
    CHECK(fit.t_end() == doctest::Approx(20.0).epsilon(1e-12));
    double sp = 0, sr = 0, sv = 0, spl = 0;
    int n = 0;
    for (double t = 0.05; t < 19.95; t += 0.01, ++n) {
      const PoseDerivatives a = fit.at(t), b = truth.at(t);
      spl += (fit_plain.at(t).T_w_b.translation() - b.T_w_b.translation()).squaredNorm();
      sp += (a.T_w_b.translation() - b.T_w_b.translation()).squaredNorm();
      sr += std::pow(rot_dist(a.T_w_b.linear(), b.T_w_b.linear()), 2);
      sv += (a.v_w - b.v_w).squaredNorm();
    }
    const double rp = std::sqrt(sp / n), rr = std::sqrt(sr / n), rv = std::sqrt(sv / n);
    std::printf("[sim] fit through 1 mm / 1 mrad noise: residual RMS %.3f mm, %.3f mrad (%d iterations); vs truth "
                "%.3f mm, %.3f mrad, velocity %.4f m/s\n",
                rep.rms_position_m * 1e3, rep.rms_rotation_rad * 1e3, rep.rotation_iterations, rp * 1e3, rr * 1e3, rv);
    std::printf("[sim]   the same without Huber weights: %.3f mm vs truth\n", std::sqrt(spl / n) * 1e3);
    CHECK(std::sqrt(spl / n) > rp);
    CHECK(rp < 0.6e-3);
    CHECK(rr < 0.6e-3);
    CHECK(rv < 0.02);
  }

  TEST_CASE("fit to EuRoC ground truth (MH_05, V1_03, V2_03, whole sequences)") {
    for (const char* name : {"MH_05_difficult.csv", "V1_03_difficult.csv", "V2_03_difficult.csv"}) {
      const std::string path = test::sim::euroc_groundtruth(name);
      const auto gt = io::read_euroc_groundtruth_csv(path);
      FitReport rep;
      const Trajectory tr = Trajectory::fit(gt, {}, &rep);
      double vmax = 0, wmax = 0;
      for (double t = 0; t < tr.t_end(); t += 0.01) {
        const PoseDerivatives d = tr.at(t);
        vmax = std::max(vmax, d.v_w.norm());
        wmax = std::max(wmax, d.w_b.norm());
      }
      std::printf("[sim] fit %s: %zu poses, %.1f s, residual RMS %.2f mm (max %.2f), %.3f mrad (max %.3f), "
                  "%d GN iterations; peak %.2f m/s, %.2f rad/s\n",
                  name, rep.samples, tr.t_end(), rep.rms_position_m * 1e3, rep.max_position_m * 1e3,
                  rep.rms_rotation_rad * 1e3, rep.max_rotation_rad * 1e3, rep.rotation_iterations, vmax, wmax);
      CHECK(rep.rms_position_m < 5e-3);
      CHECK(rep.rms_rotation_rad < 5e-3);
      // The ground truth's own velocity column against the spline's derivative.
      double sv = 0;
      for (std::size_t i = 100; i + 100 < gt.size(); i += 10) sv += (tr.at_ns(gt[i].t_ns).v_w - gt[i].v_w_b).squaredNorm();
      const double rv = std::sqrt(sv / ((gt.size() - 200) / 10.0));
      std::printf("[sim]   velocity vs the CSV's v column: RMS %.4f m/s\n", rv);
      CHECK(rv < 0.05);
    }
  }

  TEST_CASE("bad input: too few or unsorted poses, times outside the trajectory, bad parameters") {
    std::vector<StampedPose> one(1);
    CHECK(test::error_of([&] { Trajectory::fit(one); }).find("1 poses, expected at least 2") != std::string::npos);
    std::vector<StampedPose> uns(3);
    uns[0].t_ns = 0, uns[1].t_ns = 20, uns[2].t_ns = 10;
    CHECK(test::error_of([&] { Trajectory::fit(uns); }).find("pose 2 (t = 10 ns) is not after") != std::string::npos);
    const Trajectory tr = Trajectory::random(lively(2.0), 1);
    CHECK(test::error_of([&] { tr.at(2.5); }).find("outside [0.000000, 2.000000]") != std::string::npos);
    CHECK(test::error_of([&] { tr.at(-0.1); }).find("outside") != std::string::npos);
    RandomParams bad = lively(2.0);
    bad.max_speed_mps = 0;
    CHECK(test::error_of([&] { Trajectory::random(bad, 1); }).find("max_speed_mps") != std::string::npos);
    CHECK(test::error_of([&] { tr.time_scaled(-1); }).find("time scale") != std::string::npos);
  }
}
