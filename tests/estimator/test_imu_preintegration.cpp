// ImuPreintegration: input errors, convergence of the midpoint rule on an analytic trajectory, the
// propagated Jacobian against re-integration, first-order bias correction, the propagated
// covariance against Monte Carlo, and the preintegrated motion against EuRoC V1_02's ground truth.
//
// Tolerances and why (every test prints the values it reached):
//   * midpoint rule vs the analytic trajectory: the error is O(Δt²), so halving Δt (200 -> 400 Hz)
//     must divide it by 4: ratio within [3.5, 4.5]; at 200 Hz over 1 s, |r_p| <= 1.5e-4 m (the
//     trapezoid position step misses Δt³ ȧ/12 per step: 1.6e-7 m at this trajectory's 15 m/s³, times
//     200 steps, plus the velocity error integrated).
//   * J (bias columns) vs central differences of the re-integration (step 1e-6): 1e-6 relative per
//     3x3 block: F is the exact Jacobian of the discrete step, so only the differences' own error
//     (about 1e-9) remains.
//   * bias correction: the error of the first-order correction is O(|Δb|²): shrinking Δb by 10 must
//     shrink it by about 100 (ratio <= 0.012, the exact ratio is 0.01 plus O(|Δb|³)).
//   * covariance vs 4000 Monte-Carlo runs: each variance within 10% (the sampling error of a
//     variance from 4000 runs is √(2/4000) = 2.2%), the whitened sample covariance within 0.1 of I
//     entrywise (sampling error 0.016-0.022 per entry), the mean NEES within 5% of 15 (sampling
//     error 0.6%).
//   * EuRoC V1_02: see the test case's comment.
#include <ceres/manifold.h>  // before doctest: its CHECK must not replace glog's in Ceres' headers
#include <doctest/doctest.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "../numerical_jacobian.hpp"
#include "../test_support.hpp"
#include "imu_synthetic.hpp"
#include "roft/core/error.hpp"
#include "roft/estimator/imu_preintegration.hpp"
#include "roft/io/euroc.hpp"

using namespace roft;
using estimator::ImuNoise;
using estimator::ImuNoiseModel;
using estimator::ImuPreintegration;
namespace so3 = roft::so3;
using Vector9 = Eigen::Matrix<double, 9, 1>;
using Vector15 = ImuPreintegration::Vector15;
using Matrix15 = ImuPreintegration::Matrix15;

namespace {

using test::contains;

const Eigen::Vector3d kGravity(0, 0, -9.81);

/// Preintegrates the analytic trajectory's IMU over [t0, t0 + T] at `rate` Hz, biases ba, bg in
/// the readings and as linearization point.
ImuPreintegration integrate_trajectory(const test::imu::Trajectory& traj, double t0, double T, double rate,
                                       const Eigen::Vector3d& ba, const Eigen::Vector3d& bg, const ImuNoise& noise,
                                       const Eigen::Vector3d& ba_lin, const Eigen::Vector3d& bg_lin) {
  const int n = static_cast<int>(std::lround(T * rate));
  const double dt = T / n;
  const test::imu::Reading r0 = traj.imu(t0, kGravity, ba, bg);
  ImuPreintegration pre(r0.acc, r0.gyr, ba_lin, bg_lin, noise);
  for (int k = 1; k <= n; ++k) {
    const test::imu::Reading r = traj.imu(t0 + k * dt, kGravity, ba, bg);
    pre.push_back(dt, r.acc, r.gyr);
  }
  return pre;
}

/// [δp, Log(δq), δv] of a preintegration, with the rotation relative to q_ref.
Vector9 deltas(const ImuPreintegration& pre, const Eigen::Quaterniond& q_ref) {
  Vector9 d;
  d << pre.delta_p(), so3::log(q_ref.conjugate() * pre.delta_q()), pre.delta_v();
  return d;
}

ImuNoise test_noise(ImuNoiseModel model) {
  ImuNoise n{0.02, 0.002, 0.001, 0.0001, 9.81, model};
  return n;
}

// ---- a midpoint integrator of the test's own, for the Monte Carlo runs (no Jacobians) ----------

struct Deltas {
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
};

void midpoint_step(Deltas& d, double dt, const Eigen::Vector3d& acc0, const Eigen::Vector3d& gyr0,
                   const Eigen::Vector3d& acc1, const Eigen::Vector3d& gyr1, const Eigen::Vector3d& ba,
                   const Eigen::Vector3d& bg) {
  const Eigen::Vector3d w = 0.5 * (gyr0 + gyr1) - bg;
  const Eigen::Quaterniond q1 = (d.q * Eigen::Quaterniond(Eigen::AngleAxisd(w.norm() * dt, w.normalized()))).normalized();
  const Eigen::Vector3d a = 0.5 * (d.q * (acc0 - ba) + q1 * (acc1 - ba));
  d.p += d.v * dt + 0.5 * a * dt * dt;
  d.v += a * dt;
  d.q = q1;
}

/// The 15-dim error of a run against the noise-free one: [δp, δθ (right), δv, b_lin - b_end].
Vector15 run_error(const Deltas& d, const Deltas& ref, const Eigen::Vector3d& dba_end, const Eigen::Vector3d& dbg_end) {
  Vector15 e;
  e << d.p - ref.p, so3::log(ref.q.conjugate() * d.q), d.v - ref.v, -dba_end, -dbg_end;
  return e;
}

struct CovarianceComparison {
  double worst_variance_ratio = 0;  // max |S_ii / P_ii - 1|
  double worst_whitened = 0;        // max |L⁻¹ S L⁻ᵀ - I|
  double mean_nees = 0;             // mean eᵀ P⁻¹ e (15 expected)
  Eigen::Matrix<double, 15, 1> ratio;
};

CovarianceComparison compare(const std::vector<Vector15>& errors, const Matrix15& P) {
  Vector15 mean = Vector15::Zero();
  for (const auto& e : errors) mean += e;
  mean /= static_cast<double>(errors.size());
  Matrix15 S = Matrix15::Zero();
  for (const auto& e : errors) S += (e - mean) * (e - mean).transpose();
  S /= static_cast<double>(errors.size() - 1);
  const Eigen::LLT<Matrix15> llt(P);
  REQUIRE(llt.info() == Eigen::Success);
  const Matrix15 Linv = llt.matrixL().solve(Matrix15::Identity());
  CovarianceComparison c;
  c.worst_whitened = (Linv * S * Linv.transpose() - Matrix15::Identity()).cwiseAbs().maxCoeff();
  for (int i = 0; i < 15; ++i) {
    c.ratio[i] = S(i, i) / P(i, i);
    c.worst_variance_ratio = std::max(c.worst_variance_ratio, std::abs(c.ratio[i] - 1.0));
  }
  for (const auto& e : errors) c.mean_nees += (Linv * e).squaredNorm();
  c.mean_nees /= static_cast<double>(errors.size());
  return c;
}

enum class Simulated { per_step_independent, per_sample };

/// Monte Carlo over `runs` noisy copies of the trajectory's IMU (1 s at 200 Hz). per_step_independent
/// draws n_a0, n_g0, n_a1, n_g1 afresh for every step (the 18-dim model's own assumption) with
/// standard deviations √Q; per_sample adds one noise to each sample, shared by the two steps it
/// ends and starts, of standard deviation `sample_sd` (acc, gyr); biases walk by `walk_sd` per step.
std::vector<Vector15> monte_carlo(const test::imu::Trajectory& traj, Simulated sim, const ImuNoise& noise,
                                  const Eigen::Vector2d& sample_sd, const Eigen::Vector2d& walk_sd, int runs,
                                  const Eigen::Vector3d& ba, const Eigen::Vector3d& bg, Deltas& reference) {
  const int n = 200;
  const double dt = 1.0 / n;
  std::vector<test::imu::Reading> clean(n + 1);
  for (int k = 0; k <= n; ++k) clean[k] = traj.imu(0.3 + k * dt, kGravity, ba, bg);
  reference = Deltas{};
  for (int k = 0; k < n; ++k)
    midpoint_step(reference, dt, clean[k].acc, clean[k].gyr, clean[k + 1].acc, clean[k + 1].gyr, ba, bg);
  const Eigen::Matrix<double, 18, 1> q = noise.step_covariance_diagonal(dt);
  const double sd_a = std::sqrt(q[0]), sd_g = std::sqrt(q[3]);
  std::mt19937 rng(2024);
  std::normal_distribution<double> N(0.0, 1.0);
  const auto gauss = [&](double sd) { return Eigen::Vector3d(sd * N(rng), sd * N(rng), sd * N(rng)); };
  std::vector<Vector15> errors;
  errors.reserve(runs);
  std::vector<Eigen::Vector3d> acc(n + 1), gyr(n + 1);
  for (int run = 0; run < runs; ++run) {
    Deltas d;
    Eigen::Vector3d dba = Eigen::Vector3d::Zero(), dbg = Eigen::Vector3d::Zero();  // true - linearization
    if (sim == Simulated::per_sample) {
      for (int k = 0; k <= n; ++k) {
        acc[k] = clean[k].acc + dba + gauss(sample_sd[0]);
        gyr[k] = clean[k].gyr + dbg + gauss(sample_sd[1]);
        if (k < n) dba += gauss(walk_sd[0]), dbg += gauss(walk_sd[1]);
      }
      for (int k = 0; k < n; ++k) midpoint_step(d, dt, acc[k], gyr[k], acc[k + 1], gyr[k + 1], ba, bg);
    } else {
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector3d a0 = clean[k].acc + dba + gauss(sd_a), g0 = clean[k].gyr + dbg + gauss(sd_g);
        const Eigen::Vector3d a1 = clean[k + 1].acc + dba + gauss(sd_a), g1 = clean[k + 1].gyr + dbg + gauss(sd_g);
        midpoint_step(d, dt, a0, g0, a1, g1, ba, bg);
        dba += gauss(walk_sd[0]);
        dbg += gauss(walk_sd[1]);
      }
    }
    errors.push_back(run_error(d, reference, dba, dbg));
  }
  return errors;
}

ImuPreintegration preintegrate_reference(const test::imu::Trajectory& traj, const ImuNoise& noise,
                                         const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) {
  return integrate_trajectory(traj, 0.3, 1.0, 200.0, ba, bg, noise, ba, bg);
}

void print_comparison(const char* what, const CovarianceComparison& c) {
  std::printf("  %s: max |S_ii/P_ii - 1| = %.3f, max |whitened - I| = %.3f, mean NEES = %.2f (15)\n", what,
              c.worst_variance_ratio, c.worst_whitened, c.mean_nees);
  std::printf("    S_ii/P_ii  p %.3f %.3f %.3f  th %.3f %.3f %.3f  v %.3f %.3f %.3f  ba %.3f %.3f %.3f  bg %.3f %.3f %.3f\n",
              c.ratio[0], c.ratio[1], c.ratio[2], c.ratio[3], c.ratio[4], c.ratio[5], c.ratio[6], c.ratio[7],
              c.ratio[8], c.ratio[9], c.ratio[10], c.ratio[11], c.ratio[12], c.ratio[13], c.ratio[14]);
}

// ---- EuRoC V1_02 ------------------------------------------------------------------------------

struct WindowStatistic {
  int windows = 0;
  double mean_nees = 0;      // mean rᵀ P⁻¹ r over the 9 motion components
  double median_nees = 0;
  double within_95 = 0;      // fraction with NEES below the χ²(9) 95% point, 16.92
  Eigen::Vector3d rms = Eigen::Vector3d::Zero();        // |r_p| [m], |r_θ| [rad], |r_v| [m/s], RMS
  Eigen::Vector3d predicted = Eigen::Vector3d::Zero();  // √tr of the P blocks, RMS over windows
};

/// Non-overlapping windows of `steps` ground-truth rows (40 Hz) over the IMU's span, each
/// preintegrated at the ground-truth biases of its start and compared with the ground truth.
WindowStatistic euroc_windows(const std::vector<ImuSample>& imu, const std::vector<GroundTruthState>& gt, int steps,
                              const ImuNoise& noise) {
  std::map<int64_t, std::size_t> index;
  for (std::size_t k = 0; k < imu.size(); ++k) index[imu[k].t_ns] = k;
  const Eigen::Vector3d g_w = noise.gravity_w();
  std::vector<double> nees;
  WindowStatistic s;
  for (std::size_t i = 0; i + steps < gt.size(); i += steps) {
    const GroundTruthState &a = gt[i], &b = gt[i + steps];
    const auto ia = index.find(a.t_ns), ib = index.find(b.t_ns);
    if (ia == index.end() || ib == index.end()) continue;  // outside the IMU's span
    ImuPreintegration pre(imu[ia->second].acc, imu[ia->second].gyro, a.ba, a.bg, noise);
    for (std::size_t k = ia->second + 1; k <= ib->second; ++k)
      pre.push_back(1e-9 * static_cast<double>(imu[k].t_ns - imu[k - 1].t_ns), imu[k].acc, imu[k].gyro);
    const Vector15 r = pre.evaluate(a.p_w_b, a.q_w_b, a.v_w_b, a.ba, a.bg, b.p_w_b, b.q_w_b, b.v_w_b, b.ba, b.bg, g_w);
    const Eigen::Matrix<double, 9, 9> P9 = pre.covariance().topLeftCorner<9, 9>();
    const Vector9 r9 = r.head<9>();
    nees.push_back(r9.dot(P9.ldlt().solve(r9)));
    for (int c = 0; c < 3; ++c) {
      s.rms[c] += r9.segment<3>(3 * c).squaredNorm();
      s.predicted[c] += P9.block<3, 3>(3 * c, 3 * c).trace();
    }
  }
  s.windows = static_cast<int>(nees.size());
  if (nees.empty()) return s;
  for (double e : nees) s.mean_nees += e, s.within_95 += e <= 16.919 ? 1.0 : 0.0;
  s.mean_nees /= s.windows;
  s.within_95 /= s.windows;
  std::sort(nees.begin(), nees.end());
  s.median_nees = nees[nees.size() / 2];
  s.rms = (s.rms / s.windows).cwiseSqrt();
  s.predicted = (s.predicted / s.windows).cwiseSqrt();
  return s;
}

}  // namespace

TEST_SUITE("estimator") {
  TEST_CASE("imu preintegration: errors name the sample and what was expected") {
    const ImuNoise noise = ImuNoise::euroc_vins_mono();
    const Eigen::Vector3d z = Eigen::Vector3d::Zero(), acc(0, 0, 9.81);
    ImuPreintegration pre(acc, z, z, z, noise);
    pre.push_back(0.005, acc, z);
    pre.push_back(0.005, acc, z);
    CHECK_THROWS_WITH_AS(pre.push_back(0.0, acc, z), contains("sample 3 (0.01 s after the first) has dt = 0 s, expected dt > 0"),
                         Error);
    CHECK_THROWS_WITH_AS(pre.push_back(-0.005, acc, z), contains("sample 3"), Error);
    CHECK_THROWS_WITH_AS(pre.push_back(std::nan(""), acc, z), contains("expected dt > 0"), Error);
    CHECK_THROWS_WITH_AS(pre.push_back(0.005, Eigen::Vector3d(0, std::nan(""), 0), z), contains("sample 3 has a non-finite"),
                         Error);
    CHECK(pre.samples().size() == 2);  // nothing was added by the failed calls
    ImuNoise bad = noise;
    bad.gyr_w = 0;
    CHECK_THROWS_WITH_AS(ImuPreintegration(acc, z, z, z, bad), contains("gyr_w = 0, expected a finite value > 0"), Error);
    CHECK_THROWS_WITH_AS(ImuNoise{}.validate(), contains("acc_n = 0"), Error);
    // One step: δp and δv are then perfectly correlated, P singular; the message says what is needed.
    ImuPreintegration one(acc, z, z, z, noise);
    one.push_back(0.005, acc, z);
    CHECK_THROWS_WITH_AS(one.sqrt_information(), contains("expected at least 2 steps"), Error);
    CHECK_NOTHROW(pre.sqrt_information());
  }

  TEST_CASE("imu noise: VINS-Mono's Q digit for digit, and the continuous-time Q") {
    const ImuNoise v = ImuNoise::euroc_vins_mono();
    const auto qv = v.step_covariance_diagonal(0.005);
    CHECK(qv[0] == 0.08 * 0.08);
    CHECK(qv[3] == 0.004 * 0.004);
    CHECK(qv[6] == 0.08 * 0.08);
    CHECK(qv[9] == 0.004 * 0.004);
    CHECK(qv[12] == 0.00004 * 0.00004);
    CHECK(qv[15] == 2e-6 * 2e-6);
    const ImuNoise k = ImuNoise::euroc_kalibr();
    const auto qk = k.step_covariance_diagonal(0.005);
    CHECK(qk[0] == doctest::Approx(2.0 * 2e-3 * 2e-3 / 0.005).epsilon(1e-15));
    CHECK(qk[12] == doctest::Approx(3e-3 * 3e-3 / 0.005).epsilon(1e-15));
    CHECK(k.gravity_w().z() == -9.81007);
  }

  TEST_CASE("imu preintegration: the midpoint rule converges as dt^2 to the analytic motion") {
    const test::imu::Trajectory traj;
    const ImuNoise noise = test_noise(ImuNoiseModel::vins_mono);
    const double t0 = 0.7, T = 1.0;
    const Eigen::Vector3d ba(0.05, -0.08, 0.1), bg(0.01, -0.02, 0.015);
    const test::imu::State a = traj.at(t0), b = traj.at(t0 + T);
    double err[2];
    Vector15 r200;
    for (int i = 0; i < 2; ++i) {
      const ImuPreintegration pre = integrate_trajectory(traj, t0, T, i == 0 ? 200.0 : 400.0, ba, bg, noise, ba, bg);
      CHECK(pre.sum_dt() == doctest::Approx(T).epsilon(1e-14));
      const Vector15 r = pre.evaluate(a.p_w_b, a.q_w_b, a.v_w, ba, bg, b.p_w_b, b.q_w_b, b.v_w, ba, bg, kGravity);
      err[i] = r.head<9>().norm();
      if (i == 0) r200 = r;
    }
    std::printf("  midpoint vs analytic over 1 s: |r| = %.3g at 200 Hz (|r_p| %.2g m, |r_th| %.2g rad, |r_v| %.2g m/s), "
                "%.3g at 400 Hz, ratio %.2f\n",
                err[0], r200.segment<3>(0).norm(), r200.segment<3>(3).norm(), r200.segment<3>(6).norm(), err[1],
                err[0] / err[1]);
    CHECK(r200.segment<3>(0).norm() <= 1.5e-4);
    CHECK(err[0] / err[1] >= 3.5);
    CHECK(err[0] / err[1] <= 4.5);
  }

  TEST_CASE("imu preintegration: the propagated Jacobian equals re-integration at perturbed biases") {
    const test::imu::Trajectory traj;
    for (const ImuNoiseModel model : {ImuNoiseModel::vins_mono, ImuNoiseModel::continuous_time}) {
      const ImuNoise noise = test_noise(model);
      const Eigen::Vector3d ba(0.05, -0.08, 0.1), bg(0.01, -0.02, 0.015);
      const ImuPreintegration pre = integrate_trajectory(traj, 1.1, 1.0, 200.0, ba, bg, noise, ba, bg);
      Eigen::VectorXd b0(6);
      b0.head<3>() = ba;
      b0.tail<3>() = bg;
      const Eigen::MatrixXd J_num = test::numerical_jacobian(
          [&](const Eigen::VectorXd& b) -> Eigen::VectorXd {
            const ImuPreintegration p = integrate_trajectory(traj, 1.1, 1.0, 200.0, ba, bg, noise, b.head<3>(), b.tail<3>());
            return deltas(p, pre.delta_q());
          },
          b0);
      const Eigen::Matrix<double, 9, 6> J = pre.jacobian().block<9, 6>(0, ImuPreintegration::O_BA);
      double worst = 0;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 2; ++c) {
          const Eigen::MatrixXd A = J.block<3, 3>(3 * r, 3 * c), N = J_num.block(3 * r, 3 * c, 3, 3);
          if (N.cwiseAbs().maxCoeff() == 0) {
            CHECK(A.cwiseAbs().maxCoeff() == 0);  // d δθ / d ba
            continue;
          }
          worst = std::max(worst, test::relative_difference(A, N));
        }
      std::printf("  J(bias columns) vs re-integration: max block-relative difference %.2g\n", worst);
      CHECK(worst <= 1e-6);
      // The bias rows of J stay the identity; nothing else reaches them.
      CHECK((pre.jacobian().bottomLeftCorner<6, 9>().cwiseAbs().maxCoeff() == 0));
      CHECK((pre.jacobian().bottomRightCorner<6, 6>() == Eigen::Matrix<double, 6, 6>::Identity()));
    }
  }

  TEST_CASE("imu preintegration: first-order bias correction, and repropagation") {
    const test::imu::Trajectory traj;
    const ImuNoise noise = test_noise(ImuNoiseModel::vins_mono);
    const Eigen::Vector3d ba(0.05, -0.08, 0.1), bg(0.01, -0.02, 0.015);
    const ImuPreintegration pre = integrate_trajectory(traj, 2.0, 1.0, 200.0, ba, bg, noise, ba, bg);
    const Eigen::Vector3d dir_a = Eigen::Vector3d(0.6, -0.3, 0.74).normalized(), dir_g = Eigen::Vector3d(-0.2, 0.9, 0.4).normalized();
    double e[2][3];
    for (int i = 0; i < 2; ++i) {
      // |Δba| = 0.1 m/s², |Δbg| = 0.01 rad/s (VINS-Mono's repropagation thresholds), then a tenth.
      const double scale = i == 0 ? 1.0 : 0.1;
      const Eigen::Vector3d ba2 = ba + 0.1 * scale * dir_a, bg2 = bg + 0.01 * scale * dir_g;
      ImuPreintegration re = pre;
      CHECK(re.bias_moved_far(ba2, bg2) == false);  // on the threshold, not beyond it
      re.repropagate(ba2, bg2);
      e[i][0] = (pre.corrected_delta_p(ba2, bg2) - re.delta_p()).norm();
      e[i][1] = so3::log(re.delta_q().conjugate() * pre.corrected_delta_q(bg2)).norm();
      e[i][2] = (pre.corrected_delta_v(ba2, bg2) - re.delta_v()).norm();
    }
    std::printf("  bias correction error over 1 s at |dba| = 0.1, |dbg| = 0.01: p %.2g m, th %.2g rad, v %.2g m/s; "
                "ratios at a tenth: %.4f %.4f %.4f\n",
                e[0][0], e[0][1], e[0][2], e[1][0] / e[0][0], e[1][1] / e[0][1], e[1][2] / e[0][2]);
    for (int c = 0; c < 3; ++c) CHECK(e[1][c] / e[0][c] <= 0.012);
    CHECK(pre.bias_moved_far(ba + Eigen::Vector3d(0.11, 0, 0), bg));
    CHECK(pre.bias_moved_far(ba, bg + Eigen::Vector3d(0, 0, 0.011)));

    // Repropagation equals a fresh integration at the new biases, exactly (the same operations).
    const Eigen::Vector3d ba3 = ba + Eigen::Vector3d(0.2, 0.1, -0.3), bg3 = bg + Eigen::Vector3d(-0.03, 0.02, 0.01);
    ImuPreintegration re = pre;
    re.repropagate(ba3, bg3);
    const ImuPreintegration fresh = integrate_trajectory(traj, 2.0, 1.0, 200.0, ba, bg, noise, ba3, bg3);
    CHECK(re.delta_p() == fresh.delta_p());
    CHECK(re.delta_v() == fresh.delta_v());
    CHECK(re.delta_q().coeffs() == fresh.delta_q().coeffs());
    CHECK(re.jacobian() == fresh.jacobian());
    CHECK(re.covariance() == fresh.covariance());
    CHECK(re.sum_dt() == fresh.sum_dt());
    CHECK(re.linearized_ba() == ba3);
    CHECK(re.linearized_bg() == bg3);
  }

  TEST_CASE("imu preintegration: propagated covariance vs Monte Carlo (both noise models)") {
    const test::imu::Trajectory traj;
    const Eigen::Vector3d ba(0.05, -0.08, 0.1), bg(0.01, -0.02, 0.015);
    const double dt = 1.0 / 200;
    const int runs = 4000;
    Deltas reference;
    {  // vins_mono: per-sample standard deviations acc_n, gyr_n at both ends of each step, walks w·Δt.
      const ImuNoise noise{0.2, 0.02, 0.2, 0.02, 9.81, ImuNoiseModel::vins_mono};
      const ImuPreintegration pre = preintegrate_reference(traj, noise, ba, bg);
      const auto errors = monte_carlo(traj, Simulated::per_step_independent, noise, {0, 0},
                                      {noise.acc_w * dt, noise.gyr_w * dt}, runs, ba, bg, reference);
      // The test's integrator and the library's agree on the noise-free run.
      CHECK((reference.p - pre.delta_p()).norm() <= 1e-12);
      CHECK((reference.v - pre.delta_v()).norm() <= 1e-12);
      CHECK(so3::log(reference.q.conjugate() * pre.delta_q()).norm() <= 1e-12);
      const CovarianceComparison c = compare(errors, pre.covariance());
      print_comparison("vins_mono model vs its own noise (independent per step)", c);
      CHECK(c.worst_variance_ratio <= 0.10);
      CHECK(c.worst_whitened <= 0.10);
      CHECK(c.mean_nees == doctest::Approx(15.0).epsilon(0.05));
    }
    {  // continuous_time: one white-noise sample of variance σ²/Δt per IMU sample, walks w √Δt per step.
      const ImuNoise noise{0.02, 0.002, 0.02, 0.002, 9.81, ImuNoiseModel::continuous_time};
      const ImuPreintegration pre = preintegrate_reference(traj, noise, ba, bg);
      const auto errors = monte_carlo(traj, Simulated::per_sample, noise,
                                      {noise.acc_n / std::sqrt(dt), noise.gyr_n / std::sqrt(dt)},
                                      {noise.acc_w * std::sqrt(dt), noise.gyr_w * std::sqrt(dt)}, runs, ba, bg, reference);
      const CovarianceComparison c = compare(errors, pre.covariance());
      print_comparison("continuous_time model vs per-sample white noise", c);
      CHECK(c.worst_variance_ratio <= 0.10);
      CHECK(c.worst_whitened <= 0.10);
      CHECK(c.mean_nees == doctest::Approx(15.0).epsilon(0.05));
    }
    {  // What VINS-Mono's model says of a real sensor's per-sample noise: half the variance it sees.
      const ImuNoise noise{0.2, 0.02, 1e-6, 1e-7, 9.81, ImuNoiseModel::vins_mono};
      const ImuPreintegration pre = preintegrate_reference(traj, noise, ba, bg);
      const auto errors = monte_carlo(traj, Simulated::per_sample, noise, {noise.acc_n, noise.gyr_n},
                                      {noise.acc_w * dt, noise.gyr_w * dt}, runs, ba, bg, reference);
      const CovarianceComparison c = compare(errors, pre.covariance());
      print_comparison("vins_mono model vs per-sample noise of sd acc_n, gyr_n (expected ratio 2)", c);
      for (int i = 0; i < 9; ++i) {
        CHECK(c.ratio[i] >= 1.8);
        CHECK(c.ratio[i] <= 2.2);
      }
    }
  }

  // EuRoC V1_02 (real ADIS16448 at 200 Hz; ground truth: state_groundtruth_estimate0 at 40 Hz with
  // velocities and biases, the same clock as the IMU): windows of 0.05 to 0.5 s preintegrated at the
  // ground-truth biases and compared with the ground-truth relative motion through the residual
  // (r_p, r_θ, r_v), weighted by the propagated covariance: NEES = rᵀ P⁻¹ r, 9 on average if the
  // noise model and the ground truth were both exact.
  //
  // Measured (the committed 20 s slice; the 40 s it was cut from within 30 %): neither configuration
  // reaches 9. VINS-Mono's config in VINS-Mono's model: mean NEES 78 (0.05 s) to 215 (0.5 s), i.e.
  // its σ would need ×3 to ×5; Kalibr's datasheet densities, continuous_time: 230 to 600 (σ ×5 to
  // ×8); Kalibr's values in VINS-Mono's model: ~1e5 (400 = 2/Δt times more, the discretization
  // alone). The residuals grow ∝ T (|r_v|/T ≈ 64-84 mm/s², |r_θ|/T ≈ 2.4-5.0 mrad/s at every length),
  // not ∝ √T as white noise would: they are slowly varying errors of the IMU or of the ground truth
  // (itself an estimate), not the white noise the model describes. Checked outside the test (an
  // independent numpy midpoint integration gives the same residuals): the IMU/ground-truth time
  // alignment is best at zero shift (±1 sample: |r_θ| ×3-4), the ground-truth bias signs are right
  // (negated or zero biases: ×2-8 worse), and an affine scale/misalignment fit of the errors on the
  // motion removes under 5% of them.
  //
  // Asserted, with the reason:
  //   (1) accuracy of the preintegration itself against the real motion, as equivalent rates: RMS
  //       |r_v| <= 0.1 m/s² · T, |r_θ| <= 6 mrad/s · T, |r_p| <= 0.1 m/s² · T² (measured 64-84
  //       mm/s², 2.4-5.0 mrad/s, <= 0.07 T²). A wrong bias sign gives 0.27-0.54 m/s², a gravity or
  //       frame error metres per second squared.
  //   (2) the NEES stays where V1_02 puts it: VINS-Mono config / vins_mono within [20, 500],
  //       Kalibr / continuous_time within [60, 1500] (a covariance 10x too large or too small in
  //       σ² leaves these ranges).
  TEST_CASE("imu preintegration on EuRoC V1_02: preintegrated motion vs ground truth, normalized error") {
    struct Source {
      std::string name, dir;
    };
    const std::vector<Source> sources = {{"committed 20 s slice", std::string(ROFT_TEST_DATA_DIR) + "/estimator/V1_02_imu_slice/mav0"}};

    struct Setting {
      const char* name;
      ImuNoise noise;
    };
    ImuNoise kalibr_in_vins = ImuNoise::euroc_kalibr();
    kalibr_in_vins.model = ImuNoiseModel::vins_mono;
    ImuNoise vins_continuous = ImuNoise::euroc_vins_mono();
    vins_continuous.model = ImuNoiseModel::continuous_time;
    const std::vector<Setting> settings = {{"Kalibr densities, continuous_time", ImuNoise::euroc_kalibr()},
                                           {"VINS-Mono config, vins_mono", ImuNoise::euroc_vins_mono()},
                                           {"VINS-Mono config, continuous_time", vins_continuous},
                                           {"Kalibr densities, vins_mono", kalibr_in_vins}};
    for (const Source& src : sources) {
      const auto imu = io::read_imu_csv(src.dir + "/imu0/data.csv");
      const auto gt = io::read_euroc_groundtruth_csv(src.dir + "/gt0/data.csv");
      REQUIRE(!gt.empty());
      REQUIRE(gt.front().has_velocity_bias);
      std::printf("  EuRoC V1_02, %s: %zu IMU samples, %zu ground-truth rows\n", src.name.c_str(), imu.size(), gt.size());
      std::printf("    %-36s %6s %5s %9s %8s %6s %6s   %-22s %-22s %-22s\n", "noise", "window", "n", "meanNEES", "median",
                  "<95%", "sd x", "|r_p| rms/pred [mm]", "|r_th| [mrad]", "|r_v| [mm/s]");
      for (const Setting& st : settings) {
        for (int steps : {2, 4, 8, 20}) {
          const WindowStatistic w = euroc_windows(imu, gt, steps, st.noise);
          REQUIRE(w.windows >= 30);
          std::printf("    %-36s %5.3fs %5d %9.2f %8.2f %5.0f%% %6.2f   %9.3f / %-9.3f %9.3f / %-9.3f %9.3f / %-9.3f\n",
                      st.name, steps * 0.025, w.windows, w.mean_nees, w.median_nees, 100 * w.within_95,
                      std::sqrt(w.mean_nees / 9.0), 1e3 * w.rms[0],
                      1e3 * w.predicted[0], 1e3 * w.rms[1], 1e3 * w.predicted[1], 1e3 * w.rms[2], 1e3 * w.predicted[2]);
          const double T = steps * 0.025;
          CHECK(w.rms[0] <= 0.1 * T * T);
          CHECK(w.rms[1] <= 6e-3 * T);
          CHECK(w.rms[2] <= 0.1 * T);
          if (&st == &settings[0]) {
            CHECK(w.mean_nees >= 60.0);
            CHECK(w.mean_nees <= 1500.0);
          }
          if (&st == &settings[1]) {
            CHECK(w.mean_nees >= 20.0);
            CHECK(w.mean_nees <= 500.0);
          }
        }
      }
    }
  }
}
