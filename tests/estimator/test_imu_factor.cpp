// ImuFactor: residual at the exact states of an analytic trajectory, analytic Jacobians against
// central differences through the pose manifold and against ceres autodiff of a templated residual
// written here independently; a Ceres problem that recovers perturbed states.
// (ceres::GradientChecker is not used: its ProbeResults holds Eigen matrices allocated inside
// Debian's libceres, built without -march=native, and freed here with AVX-512's 64-byte Eigen
// alignment, which crashes in free(). Any Ceres API passing Eigen objects across has that problem.)
//
// Tolerances and why:
//   * whitened residual at the exact states, noise-free 200 Hz IMU, windows 0.05-0.5 s: every
//     |S r|_i <= 0.2 with VINS-Mono's noise, <= 0.4 with Kalibr's. What remains is the midpoint
//     rule's discretization error (O(Δt²), test_imu_preintegration.cpp checks the order): the
//     position step δv Δt + ½ ā Δt² with the trapezoid ā misses Δt³ ȧ / 12 per step, 1.6e-7 m at
//     this trajectory's jerk (15 m/s³), 1.7e-6 m over 0.05 s, a tenth of σ_p; VINS-Mono has the same.
//   * Jacobians vs central differences in the tangent space (step 1e-6): 1e-6 relative, per 3-row
//     block of the unweighted residual and for the whitened 15-row Jacobian Ceres sees.
//   * vs autodiff: 1e-10 relative (both exact; rounding of the 1e4-1e6 whitening scale).
//   * the Ceres chain (3 windows of 0.3 s) converges to the preintegrated motion (final cost
//     <= 1e-6), which is the truth up to the midpoint rule's error accumulated along the chain:
//     2e-4 m, 5e-5 rad, 2e-4 m/s (measured 6.6e-5, 1.3e-5, 8.2e-5), from 0.3 m, 0.2 rad, 0.5 m/s.
#include <ceres/autodiff_cost_function.h>
#include <ceres/jet.h>
#include <ceres/manifold.h>  // before doctest: its CHECK must not replace glog's in Ceres' headers
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <doctest/doctest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "../numerical_jacobian.hpp"
#include "../test_support.hpp"
#include "imu_synthetic.hpp"
#include "roft/core/error.hpp"
#include "roft/estimator/imu_factor.hpp"
#include "roft/estimator/imu_preintegration.hpp"
#include "roft/estimator/pose_manifold.hpp"

using namespace roft;
using estimator::ImuFactor;
using estimator::ImuNoise;
using estimator::ImuNoiseModel;
using estimator::ImuPreintegration;
using estimator::PoseManifold;
namespace so3 = roft::so3;
using Vector7 = Eigen::Matrix<double, 7, 1>;
using Vector9 = Eigen::Matrix<double, 9, 1>;
using Vector15 = ImuPreintegration::Vector15;
using Matrix15 = ImuPreintegration::Matrix15;

namespace {

using test::contains;

const Eigen::Vector3d kGravity(0, 0, -9.81);

struct Params {
  Vector7 pose_i, pose_j;
  Vector9 sb_i, sb_j;
  std::array<const double*, 4> ptr() const { return {pose_i.data(), sb_i.data(), pose_j.data(), sb_j.data()}; }
};

Vector7 pose_of(const test::imu::State& s) {
  Vector7 x;
  x << s.p_w_b, s.q_w_b.coeffs();
  return x;
}

Vector9 speed_bias(const Eigen::Vector3d& v, const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) {
  Vector9 x;
  x << v, ba, bg;
  return x;
}

ImuPreintegration integrate(const test::imu::Trajectory& traj, double t0, double T, const Eigen::Vector3d& ba,
                            const Eigen::Vector3d& bg, const ImuNoise& noise) {
  const int n = static_cast<int>(std::lround(T * 200.0));
  const double dt = T / n;
  const test::imu::Reading r0 = traj.imu(t0, kGravity, ba, bg);
  ImuPreintegration pre(r0.acc, r0.gyr, ba, bg, noise);
  for (int k = 1; k <= n; ++k) {
    const test::imu::Reading r = traj.imu(t0 + k * dt, kGravity, ba, bg);
    pre.push_back(dt, r.acc, r.gyr);
  }
  return pre;
}

Vector15 whitened(const ImuFactor& f, const Params& x) {
  const auto p = x.ptr();
  Vector15 r;
  REQUIRE(f.Evaluate(p.data(), r.data(), nullptr));
  return r;
}

Vector15 unweighted(const ImuFactor& f, const Params& x) {
  const auto p = x.ptr();
  Vector15 r;
  f.evaluate_tangent(p.data(), r, nullptr, nullptr, nullptr, nullptr);
  return r;
}

/// x with block `b` moved by δ in its tangent space (PoseManifold for poses, + for speed-bias).
Params moved(const Params& x, int b, const Eigen::VectorXd& d) {
  Params y = x;
  const PoseManifold m;
  if (b == 0) m.Plus(x.pose_i.data(), d.data(), y.pose_i.data());
  if (b == 2) m.Plus(x.pose_j.data(), d.data(), y.pose_j.data());
  if (b == 1) y.sb_i += d;
  if (b == 3) y.sb_j += d;
  return y;
}

/// Random states around the preintegrated motion: pose_j = pose_i ∘ (δp, δq) ⊕ noise, biases off the
/// linearization point; `twist` adds a rotation about the body z axis of pose_j (3.6 rad turns
/// the rotation residual's quaternion past w = 0 and exercises its sign flip).
Params random_states(const ImuPreintegration& pre, std::mt19937& rng, double twist = 0.0) {
  Params x;
  const Eigen::Quaterniond q_i = test::imu::random_quaternion(rng);
  const Eigen::Vector3d p_i = test::imu::random_vector(rng, 3.0), v_i = test::imu::random_vector(rng, 2.0);
  const double T = pre.sum_dt();
  const Eigen::Vector3d p_j = p_i + v_i * T + 0.5 * kGravity * T * T + q_i * pre.delta_p() + test::imu::random_vector(rng, 0.2);
  const Eigen::Vector3d v_j = v_i + kGravity * T + q_i * pre.delta_v() + test::imu::random_vector(rng, 0.3);
  const Eigen::Quaterniond q_j = (q_i * pre.delta_q() * so3::exp(test::imu::random_vector(rng, 0.3)) *
                                  so3::exp(Eigen::Vector3d(0, 0, twist)))
                                     .normalized();
  x.pose_i << p_i, q_i.coeffs();
  x.pose_j << p_j, q_j.coeffs();
  x.sb_i = speed_bias(v_i, pre.linearized_ba() + test::imu::random_vector(rng, 0.05),
                      pre.linearized_bg() + test::imu::random_vector(rng, 0.005));
  x.sb_j = speed_bias(v_j, pre.linearized_ba() + test::imu::random_vector(rng, 0.05),
                      pre.linearized_bg() + test::imu::random_vector(rng, 0.005));
  return x;
}

/// The IMU residual written again, templated, on the ambient parameters (for ceres autodiff); the
/// preintegration enters as constants.
struct TemplatedImuResidual {
  Eigen::Vector3d dp, dv, ba_lin, bg_lin, g;
  Eigen::Quaterniond dq;
  Eigen::Matrix3d Jp_ba, Jp_bg, Jq_bg, Jv_ba, Jv_bg;
  double T;
  Matrix15 S;

  explicit TemplatedImuResidual(const ImuFactor& f) {
    const ImuPreintegration& p = f.preintegration();
    const auto& J = p.jacobian();
    constexpr int P = ImuPreintegration::O_P, R = ImuPreintegration::O_R, V = ImuPreintegration::O_V,
                  BA = ImuPreintegration::O_BA, BG = ImuPreintegration::O_BG;
    dp = p.delta_p(), dv = p.delta_v(), dq = p.delta_q(), ba_lin = p.linearized_ba(), bg_lin = p.linearized_bg();
    g = f.gravity_w(), T = p.sum_dt(), S = f.sqrt_information();
    Jp_ba = J.block<3, 3>(P, BA), Jp_bg = J.block<3, 3>(P, BG), Jq_bg = J.block<3, 3>(R, BG);
    Jv_ba = J.block<3, 3>(V, BA), Jv_bg = J.block<3, 3>(V, BG);
  }

  template <class T_>
  static Eigen::Quaternion<T_> exp(const Eigen::Matrix<T_, 3, 1>& th) {
    using std::cos;
    using std::sin;
    using std::sqrt;
    const T_ phi = sqrt(th.squaredNorm());  // θ_c != 0 in these tests (random biases)
    Eigen::Quaternion<T_> q;
    q.w() = cos(T_(0.5) * phi);
    q.vec() = (sin(T_(0.5) * phi) / phi) * th;
    return q;
  }

  template <class T_>
  bool operator()(const T_* pose_i, const T_* sb_i, const T_* pose_j, const T_* sb_j, T_* out) const {
    using V3 = Eigen::Matrix<T_, 3, 1>;
    const Eigen::Map<const V3> p_i(pose_i), v_i(sb_i), ba_i(sb_i + 3), bg_i(sb_i + 6);
    const Eigen::Map<const V3> p_j(pose_j), v_j(sb_j), ba_j(sb_j + 3), bg_j(sb_j + 6);
    const Eigen::Map<const Eigen::Quaternion<T_>> q_i(pose_i + 3), q_j(pose_j + 3);
    const V3 dba = ba_i - ba_lin.cast<T_>(), dbg = bg_i - bg_lin.cast<T_>();
    const V3 dp_c = dp.cast<T_>() + Jp_ba.cast<T_>() * dba + Jp_bg.cast<T_>() * dbg;
    const V3 dv_c = dv.cast<T_>() + Jv_ba.cast<T_>() * dba + Jv_bg.cast<T_>() * dbg;
    const Eigen::Quaternion<T_> dq_c = dq.cast<T_>() * exp<T_>(V3(Jq_bg.cast<T_>() * dbg));
    const Eigen::Quaternion<T_> q_i_inv = q_i.conjugate();
    const T_ Tt(T);
    Eigen::Matrix<T_, 15, 1> r;
    r.template segment<3>(0) = q_i_inv * V3(p_j - p_i - v_i * Tt - T_(0.5) * g.cast<T_>() * Tt * Tt) - dp_c;
    const Eigen::Quaternion<T_> e = dq_c.conjugate() * (q_i_inv * q_j);
    r.template segment<3>(3) = (e.w() < T_(0) ? T_(-2) : T_(2)) * e.vec();
    r.template segment<3>(6) = q_i_inv * V3(v_j - v_i - g.cast<T_>() * Tt) - dv_c;
    r.template segment<3>(9) = ba_j - ba_i;
    r.template segment<3>(12) = bg_j - bg_i;
    Eigen::Map<Eigen::Matrix<T_, 15, 1>> res(out);
    res = S.cast<T_>() * r;
    return true;
  }
};

/// The tangent Jacobians Ceres forms: J_ambient · PlusJacobian for the poses.
std::array<Eigen::MatrixXd, 4> ceres_tangent_jacobians(const ceres::CostFunction& f, const Params& x) {
  Eigen::Matrix<double, 15, 7, Eigen::RowMajor> Ja0, Ja2;
  Eigen::Matrix<double, 15, 9, Eigen::RowMajor> Ja1, Ja3;
  double* jac[4] = {Ja0.data(), Ja1.data(), Ja2.data(), Ja3.data()};
  Vector15 r;
  const auto p = x.ptr();
  REQUIRE(f.Evaluate(p.data(), r.data(), jac));
  return {Eigen::MatrixXd(Ja0 * PoseManifold::plus_jacobian(x.pose_i.data())), Eigen::MatrixXd(Ja1),
          Eigen::MatrixXd(Ja2 * PoseManifold::plus_jacobian(x.pose_j.data())), Eigen::MatrixXd(Ja3)};
}

}  // namespace

TEST_SUITE("estimator") {
  TEST_CASE("imu factor: sizes, and a covariance that cannot be inverted is an error") {
    const ImuNoise noise = ImuNoise::euroc_vins_mono();
    const Eigen::Vector3d z = Eigen::Vector3d::Zero(), acc(0, 0, 9.81);
    ImuPreintegration pre(acc, z, z, z, noise);
    CHECK_THROWS_WITH_AS(ImuFactor(pre, kGravity), contains("over 0 steps (0 s) is not positive definite"), Error);
    pre.push_back(0.005, acc, z);
    pre.push_back(0.005, acc, z);
    const ImuFactor f(pre);
    CHECK(f.num_residuals() == 15);
    CHECK(f.parameter_block_sizes() == std::vector<int32_t>{7, 9, 7, 9});
    CHECK(f.gravity_w() == Eigen::Vector3d(0, 0, -9.81007));
  }

  TEST_CASE("imu factor: the whitened residual at the exact states of an analytic trajectory is the discretization error") {
    const test::imu::Trajectory traj;
    const Eigen::Vector3d ba(0.05, -0.08, 0.1), bg(0.01, -0.02, 0.015);
    double worst[2] = {0, 0};
    int which = 0;
    for (const ImuNoise& noise : {ImuNoise::euroc_vins_mono(), ImuNoise::euroc_kalibr()}) {
      for (double T : {0.05, 0.1, 0.2, 0.5}) {
        double w = 0;
        Vector15 worst_r = Vector15::Zero();
        for (double t0 : {0.4, 1.7, 3.3}) {
          const ImuPreintegration pre = integrate(traj, t0, T, ba, bg, noise);
          const ImuFactor f(pre, kGravity);
          const test::imu::State a = traj.at(t0), b = traj.at(t0 + T);
          const Params x{pose_of(a), pose_of(b), speed_bias(a.v_w, ba, bg), speed_bias(b.v_w, ba, bg)};
          const Vector15 r = whitened(f, x);
          if (r.cwiseAbs().maxCoeff() > w) w = r.cwiseAbs().maxCoeff(), worst_r = unweighted(f, x);
        }
        std::printf("  exact states, %s, T = %.2f s: max |S r|_i = %.3g (|r_p| %.2g m, |r_th| %.2g rad, |r_v| %.2g m/s)\n",
                    which == 0 ? "VINS-Mono noise" : "Kalibr noise   ", T, w, worst_r.segment<3>(0).norm(),
                    worst_r.segment<3>(3).norm(), worst_r.segment<3>(6).norm());
        worst[which] = std::max(worst[which], w);
      }
      ++which;
    }
    CHECK(worst[0] <= 0.2);
    CHECK(worst[1] <= 0.4);
  }

  TEST_CASE("imu factor: analytic Jacobians equal central differences through the manifold and ceres autodiff") {
    const test::imu::Trajectory traj;
    std::mt19937 rng(17);
    double worst_fd_blocks = 0, worst_fd_whitened = 0, worst_autodiff = 0;
    int flipped = 0;
    for (int trial = 0; trial < 24; ++trial) {
      const ImuNoise noise = trial % 2 ? ImuNoise::euroc_kalibr() : ImuNoise::euroc_vins_mono();
      const double T = std::vector<double>{0.05, 0.1, 0.3, 0.5}[trial % 4];
      const ImuPreintegration pre = integrate(traj, 0.2 + 0.37 * trial, T, test::imu::random_vector(rng, 0.2),
                                              test::imu::random_vector(rng, 0.02), noise);
      const ImuFactor f(pre, kGravity);
      const Params x = random_states(pre, rng, trial % 6 == 5 ? 3.6 : 0.0);
      {
        const Eigen::Map<const Eigen::Quaterniond> qi(x.pose_i.data() + 3), qj(x.pose_j.data() + 3);
        flipped += (pre.corrected_delta_q(x.sb_i.segment<3>(6)).conjugate() * (qi.conjugate() * qj)).w() < 0;
      }
      // Unweighted tangent Jacobians, per 3-row block, against differences of evaluate_tangent.
      Eigen::Matrix<double, 15, 6> Jp_i, Jp_j;
      Eigen::Matrix<double, 15, 9> Js_i, Js_j;
      Vector15 r;
      const auto p = x.ptr();
      f.evaluate_tangent(p.data(), r, &Jp_i, &Js_i, &Jp_j, &Js_j);
      const std::array<Eigen::MatrixXd, 4> J_analytic = {Jp_i, Js_i, Jp_j, Js_j};
      const std::array<Eigen::MatrixXd, 4> J_ceres = ceres_tangent_jacobians(f, x);
      for (int b = 0; b < 4; ++b) {
        const int n = b % 2 == 0 ? 6 : 9;
        const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
        const Eigen::MatrixXd N = test::numerical_jacobian(
            [&](const Eigen::VectorXd& d) -> Eigen::VectorXd { return unweighted(f, moved(x, b, d)); }, zero);
        for (int rb = 0; rb < 5; ++rb) {
          const Eigen::MatrixXd A = J_analytic[b].middleRows(3 * rb, 3), Nb = N.middleRows(3 * rb, 3);
          if (Nb.cwiseAbs().maxCoeff() < 1e-12) {
            CHECK(A.cwiseAbs().maxCoeff() < 1e-12);
            continue;
          }
          worst_fd_blocks = std::max(worst_fd_blocks, test::relative_difference(A, Nb));
        }
        const Eigen::MatrixXd Nw = test::numerical_jacobian(
            [&](const Eigen::VectorXd& d) -> Eigen::VectorXd { return whitened(f, moved(x, b, d)); }, zero);
        worst_fd_whitened = std::max(worst_fd_whitened, test::relative_difference(J_ceres[b], Nw));
      }
      // ceres autodiff of the templated residual, ambient, then times PlusJacobian.
      const ceres::AutoDiffCostFunction<TemplatedImuResidual, 15, 7, 9, 7, 9> autodiff(new TemplatedImuResidual(f));
      const std::array<Eigen::MatrixXd, 4> J_auto = ceres_tangent_jacobians(autodiff, x);
      CHECK((whitened(f, x) - [&] {
              Vector15 ra;
              REQUIRE(autodiff.Evaluate(p.data(), ra.data(), nullptr));
              return ra;
            }())
                .cwiseAbs()
                .maxCoeff() <= 1e-9 * std::max(1.0, whitened(f, x).cwiseAbs().maxCoeff()));
      for (int b = 0; b < 4; ++b)
        worst_autodiff = std::max(worst_autodiff, test::relative_difference(J_ceres[b], J_auto[b]));
    }
    std::printf("  imu factor Jacobians (24 random states, %d with the rotation residual's sign flipped): vs central "
                "differences %.2g per block, %.2g whitened; vs autodiff %.2g\n",
                flipped, worst_fd_blocks, worst_fd_whitened, worst_autodiff);
    CHECK(flipped >= 2);
    CHECK(worst_fd_blocks <= 1e-6);
    CHECK(worst_fd_whitened <= 1e-6);
    CHECK(worst_autodiff <= 1e-10);
  }

  TEST_CASE("imu factor in Ceres: a chain of four states recovers perturbed poses, velocities and biases") {
    const test::imu::Trajectory traj;
    const Eigen::Vector3d ba(0.05, -0.08, 0.1), bg(0.01, -0.02, 0.015);
    const ImuNoise noise = ImuNoise::euroc_vins_mono();
    const double t0 = 0.9, T = 0.3;
    std::vector<Vector7> truth_pose, pose;
    std::vector<Vector9> truth_sb, sb;
    for (int k = 0; k < 4; ++k) {
      const test::imu::State s = traj.at(t0 + k * T);
      truth_pose.push_back(pose_of(s));
      truth_sb.push_back(speed_bias(s.v_w, ba, bg));
    }
    std::mt19937 rng(23);
    const PoseManifold m;
    pose = truth_pose;
    sb = truth_sb;
    for (int k = 1; k < 4; ++k) {
      Eigen::Matrix<double, 6, 1> d;
      d << test::imu::random_vector(rng, 0.3), test::imu::random_vector(rng, 0.2);
      m.Plus(truth_pose[k].data(), d.data(), pose[k].data());
      sb[k].segment<3>(0) += test::imu::random_vector(rng, 0.5);
      sb[k].segment<3>(3) += test::imu::random_vector(rng, 0.1);
      sb[k].segment<3>(6) += test::imu::random_vector(rng, 0.01);
    }
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    PoseManifold manifold;
    for (int k = 0; k < 4; ++k) {
      problem.AddParameterBlock(pose[k].data(), 7, &manifold);
      problem.AddParameterBlock(sb[k].data(), 9);
    }
    problem.SetParameterBlockConstant(pose[0].data());
    problem.SetParameterBlockConstant(sb[0].data());
    for (int k = 0; k < 3; ++k)
      problem.AddResidualBlock(new ImuFactor(integrate(traj, t0 + k * T, T, ba, bg, noise), kGravity), nullptr,
                               pose[k].data(), sb[k].data(), pose[k + 1].data(), sb[k + 1].data());
    double initial_cost = 0;
    problem.Evaluate(ceres::Problem::EvaluateOptions(), &initial_cost, nullptr, nullptr, nullptr);
    ceres::Solver::Options so;
    so.max_num_iterations = 30;
    so.function_tolerance = 1e-14;
    so.gradient_tolerance = 1e-14;
    so.parameter_tolerance = 1e-14;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    double err_p = 0, err_th = 0, err_v = 0, err_b = 0;
    for (int k = 1; k < 4; ++k) {
      Eigen::Matrix<double, 6, 1> d;
      m.Minus(pose[k].data(), truth_pose[k].data(), d.data());
      err_p = std::max(err_p, d.head<3>().norm());
      err_th = std::max(err_th, d.tail<3>().norm());
      err_v = std::max(err_v, (sb[k] - truth_sb[k]).head<3>().norm());
      err_b = std::max(err_b, (sb[k] - truth_sb[k]).tail<6>().norm());
    }
    std::printf("  ceres chain: cost %.3g -> %.3g in %d iterations; errors p %.2g m, th %.2g rad, v %.2g m/s, b %.2g\n",
                initial_cost, summary.final_cost, static_cast<int>(summary.iterations.size()), err_p, err_th, err_v, err_b);
    CHECK(summary.IsSolutionUsable());
    CHECK(summary.final_cost <= 1e-6);
    CHECK(err_p <= 2e-4);
    CHECK(err_th <= 5e-5);
    CHECK(err_v <= 2e-4);
    CHECK(err_b <= 1e-9);
  }
}
