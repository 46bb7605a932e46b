// roft/estimator/initial_alignment.hpp — visual-inertial alignment, the second step of VINS-Mono's
// initialization: from the window's up-to-scale camera poses (initial_sfm.hpp) and the
// preintegrated IMU between consecutive frames, the gyroscope bias, then the metric scale, the
// velocities and gravity by linear least squares, then gravity refined on its tangent plane.
//
// Frames: l is the SfM reference camera; b_k the body (IMU) at frame k; T_b_c the camera in the body.
// Body poses from the camera poses: R_l_bk = R_l_ck R_b_c^T, and with the scale s,
//     p_l_bk = s p_l_ck - R_l_bk p_b_c.
// Gravity g_l is the gravity acceleration in frame l (pointing down, |g_l| = g_norm): the IMU reads
// acc = R_w_b^T (a_w - g_w) + ba. With velocities v_k expressed in b_k, the preintegration between
// frames i and j = i + 1 (time dt) satisfies
//     dp_ij = R_bi_l (p_l_bj - p_l_bi - R_l_bi v_i dt - g_l dt^2 / 2),
//     dv_ij = R_bi_l (R_l_bj v_j - R_l_bi v_i - g_l dt),
// which is linear in x = [v_0 .. v_{n-1}, g_l, s] (s scaled by 100 for conditioning, as VINS-Mono):
//     -dt v_i - (R_bi_l dt^2 / 2) g_l + R_bi_l (p_l_cj - p_l_ci) s = dp_ij - p_b_c + R_bi_l R_l_bj p_b_c
//     -v_i + R_bi_l R_l_bj v_j - R_bi_l dt g_l                     = dv_ij.
// Gyroscope bias: for each pair, 2 vec(dq_ij^-1 (R_l_bi^T R_l_bj)) = J_q_bg d_bg (least squares).
// Refinement: g_l = g_norm g_hat + B w with B a basis of g_hat's tangent plane, 4 iterations.
// Failures say why: too little excitation, a negative scale, gravity of the wrong magnitude, a scale
// the window does not determine. The last is roft's addition (VINS-Mono accepts any s > 0): the refined
// solve is a least-squares fit, so its scale has a standard deviation, sigma_s^2 = sigma^2 (A^T A)^-1_ss
// with sigma^2 = r^T r / (rows - unknowns) (optimistic: the rows' errors are correlated); above
// max_scale_rel_std x |s| the attempt is refused and the next window tried (3 frames fit exactly: no
// sigma^2 to estimate, refused while the check is on). Measured (docs/estimator.md,
// failure detection): 1.0-5.9 % on 100 synthetic MH_05 windows (|error| / sigma_s RMS 1.5); 0.8-48 %
// on the rendered sequences' accepted initializations, 100 % and 142 % for the two KLT textureless
// ones that drifted away (3.3 m and 5.0 m ATE), and 23 % for the next attempt of one of them.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/estimator/imu_preintegration.hpp"

namespace roft::estimator {

struct AlignmentParams {
  double min_excitation = 0.25;   ///< m/s^2: std of the mean accelerations over the window (VINS-Mono: 0.25); 0 disables
  double max_gravity_error = 0.5; ///< m/s^2: |g_l| from the linear solve vs g_norm (VINS-Mono: 0.5)
  int refine_iterations = 4;
  /// The scale's standard deviation over |scale| above which the attempt fails (0 disables; roft's
  /// addition, VINS-Mono has none). 0.2 (measured, docs/estimator.md): the synthetic windows stay below
  /// 6 %, the rendered runs' good initializations mostly below 15 %; the refused ones were retried later.
  double max_scale_rel_std = 0.2;
};

struct AlignmentResult {
  bool ok = false;
  std::string why;
  Eigen::Vector3d bg = Eigen::Vector3d::Zero();  ///< gyroscope bias, rad/s
  double scale = 0;                              ///< metres per SfM unit
  Eigen::Vector3d g_l = Eigen::Vector3d::Zero(); ///< gravity in frame l, m/s^2
  std::vector<Eigen::Quaterniond> q_l_b;         ///< body orientations in frame l
  std::vector<Eigen::Vector3d> p_l_b;            ///< body positions in frame l, metres (frame 0 at the origin)
  std::vector<Eigen::Vector3d> v_l;              ///< body velocities in frame l, m/s
  double excitation = 0;                         ///< m/s^2, the measure min_excitation bounds
  /// The scale's standard deviation relative to |scale|, from the last linear solve as a least-squares
  /// fit: sigma^2 (A^T A)^-1 with sigma^2 = r^T r / (rows - unknowns) (unweighted, as the solve); set
  /// also when a scale check fails; infinity when rows <= unknowns (6 (n - 1) rows for 3 n + 4 or
  /// 3 n + 3 unknowns: 3 frames fit exactly), which the check refuses unless it is disabled.
  double scale_rel_std = 0;
  double residual_rms = 0;                       ///< sqrt(r^T r / rows) of that solve (m and m/s mixed)
};

namespace internal {
/// An orthonormal basis (3x2) of the plane orthogonal to the unit vector a.
inline Eigen::Matrix<double, 3, 2> tangent_basis(const Eigen::Vector3d& a) {
  const Eigen::Vector3d tmp = std::abs(a.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d b1 = (tmp - a * a.dot(tmp)).normalized();
  Eigen::Matrix<double, 3, 2> B;
  B << b1, a.cross(b1);
  return B;
}
}  // namespace internal

/// Aligns frames 0..n-1 (q_l_c, p_l_c from SfM) with pre[k], the preintegration from frame k to
/// k + 1 (n - 1 of them, repropagated here with the estimated gyroscope bias and ba = 0).
inline AlignmentResult visual_inertial_alignment(const std::vector<Eigen::Quaterniond>& q_l_c,
                                                 const std::vector<Eigen::Vector3d>& p_l_c,
                                                 std::vector<ImuPreintegration>& pre, const Eigen::Isometry3d& T_b_c,
                                                 double g_norm, const AlignmentParams& prm = {}) {
  const int n = static_cast<int>(q_l_c.size());
  require(n >= 3 && static_cast<int>(p_l_c.size()) == n && static_cast<int>(pre.size()) == n - 1,
          "visual_inertial_alignment: need n >= 3 poses and n - 1 preintegrations");
  AlignmentResult r;
  const Eigen::Matrix3d R_b_c = T_b_c.linear();
  const Eigen::Vector3d p_b_c = T_b_c.translation();
  std::vector<Eigen::Matrix3d> R_l_b(n);
  for (int k = 0; k < n; ++k) R_l_b[k] = q_l_c[k].toRotationMatrix() * R_b_c.transpose();

  // Gyroscope bias.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (int i = 0; i + 1 < n; ++i) {
    const Eigen::Quaterniond q_ij(R_l_b[i].transpose() * R_l_b[i + 1]);
    const Eigen::Matrix3d J = pre[i].jacobian().block<3, 3>(ImuPreintegration::O_R, ImuPreintegration::O_BG);
    const Eigen::Vector3d e = 2.0 * (pre[i].delta_q().inverse() * q_ij).vec();
    A += J.transpose() * J;
    b += J.transpose() * e;
  }
  r.bg = pre[0].linearized_bg() + A.ldlt().solve(b);
  for (auto& p : pre) p.repropagate(Eigen::Vector3d::Zero(), r.bg);

  // Excitation: the spread of the mean accelerations dv / dt over the window.
  {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    std::vector<Eigen::Vector3d> acc;
    for (const auto& p : pre) acc.push_back(p.delta_v() / p.sum_dt()), mean += acc.back();
    mean /= static_cast<double>(acc.size());
    double var = 0;
    for (const auto& a : acc) var += (a - mean).squaredNorm();
    r.excitation = std::sqrt(var / static_cast<double>(acc.size()));
    if (prm.min_excitation > 0 && r.excitation < prm.min_excitation) {
      r.why = "too little excitation: the mean accelerations vary by " + std::to_string(r.excitation) + " m/s^2 (" +
              std::to_string(prm.min_excitation) + " needed)";
      return r;
    }
  }

  // Linear alignment; gravity either free (3 unknowns) or g_norm g_hat + B w (2 unknowns).
  double rr = 0, scale_var = 0;  // the last solve's r^T r and the scale's variance (x units; inf: not estimable)
  const int rows = 6 * (n - 1);
  int unknowns = 0;                // of the last solve
  const auto solve = [&](const Eigen::Vector3d* g_hat, Eigen::VectorXd& x) {
    double bb = 0;
    const int ng = g_hat ? 2 : 3, N = 3 * n + ng + 1;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(N, N);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(N);
    const Eigen::Matrix<double, 3, 2> B = g_hat ? internal::tangent_basis(*g_hat) : Eigen::Matrix<double, 3, 2>::Zero();
    for (int i = 0; i + 1 < n; ++i) {
      const int j = i + 1;
      const double dt = pre[i].sum_dt();
      const Eigen::Matrix3d R_bi_l = R_l_b[i].transpose();
      Eigen::Matrix<double, 6, Eigen::Dynamic> Ai = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, 6 + ng + 1);
      Eigen::Matrix<double, 6, 1> bi;
      Eigen::Matrix3d Gp = -0.5 * dt * dt * R_bi_l, Gv = -dt * R_bi_l;  // multiply g_l
      Ai.block<3, 3>(0, 0) = -dt * Eigen::Matrix3d::Identity();
      Ai.block<3, 1>(0, 6 + ng) = R_bi_l * (p_l_c[j] - p_l_c[i]) / 100.0;
      bi.head<3>() = pre[i].delta_p() - p_b_c + R_bi_l * R_l_b[j] * p_b_c;
      Ai.block<3, 3>(3, 0) = -Eigen::Matrix3d::Identity();
      Ai.block<3, 3>(3, 3) = R_bi_l * R_l_b[j];
      bi.tail<3>() = pre[i].delta_v();
      if (g_hat) {
        Ai.block<3, 2>(0, 6) = Gp * B;
        Ai.block<3, 2>(3, 6) = Gv * B;
        bi.head<3>() -= Gp * (g_norm * *g_hat);
        bi.tail<3>() -= Gv * (g_norm * *g_hat);
      } else {
        Ai.block<3, 3>(0, 6) = Gp;
        Ai.block<3, 3>(3, 6) = Gv;
      }
      // Scatter into H: the velocities of i and j, then gravity and scale.
      const Eigen::MatrixXd AtA = Ai.transpose() * Ai;
      const Eigen::VectorXd Atb = Ai.transpose() * bi;
      const int idx[2] = {3 * i, 3 * j};
      for (int a = 0; a < 2; ++a) {
        for (int c = 0; c < 2; ++c) H.block<3, 3>(idx[a], idx[c]) += AtA.block<3, 3>(3 * a, 3 * c);
        H.block(idx[a], 3 * n, 3, ng + 1) += AtA.block(3 * a, 6, 3, ng + 1);
        H.block(3 * n, idx[a], ng + 1, 3) += AtA.block(6, 3 * a, ng + 1, 3);
        rhs.segment<3>(idx[a]) += Atb.segment<3>(3 * a);
      }
      H.block(3 * n, 3 * n, ng + 1, ng + 1) += AtA.block(6, 6, ng + 1, ng + 1);
      rhs.segment(3 * n, ng + 1) += Atb.segment(6, ng + 1);
      bb += bi.squaredNorm();
    }
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(1000.0 * H);
    x = ldlt.solve(1000.0 * rhs);
    unknowns = N;
    rr = std::max(0.0, bb - rhs.dot(x));
    Eigen::VectorXd e = Eigen::VectorXd::Zero(N);
    e(N - 1) = 1000.0;
    scale_var = rows > N ? rr / (rows - N) * ldlt.solve(e)(N - 1) : std::numeric_limits<double>::infinity();
    return B;
  };

  Eigen::VectorXd x;
  // The scale (the last unknown, x units) and its standard deviation relative to |s|, from the last solve;
  // a scale within max_scale_rel_std |s| of zero is reported as undetermined whatever its sign.
  const auto scale_check = [&](double s, const char* which) {
    r.scale = s;
    r.residual_rms = std::sqrt(rr / rows);
    r.scale_rel_std = std::sqrt(std::max(0.0, scale_var)) / 100.0 / std::abs(s);
    if (rows <= unknowns && prm.max_scale_rel_std > 0) {  // n <= 3, either gravity: an exact fit
      r.why = std::string("the window does not determine the scale: the ") + which + " has " +
              std::to_string(rows) + " rows for " + std::to_string(unknowns) + " unknowns (" + std::to_string(n) +
              " frames), no redundancy to bound the scale's error (4 frames or more, or max_scale_rel_std 0)";
      return false;
    }
    if (prm.max_scale_rel_std > 0 && !(r.scale_rel_std <= prm.max_scale_rel_std)) {
      r.why = std::string("the window does not determine the scale: the ") + which + " found " + std::to_string(s) +
              " with a relative standard deviation of " + std::to_string(r.scale_rel_std) + " (at most " +
              std::to_string(prm.max_scale_rel_std) + " accepted)";
      return false;
    }
    if (!(s > 0)) {
      r.why = std::string("the ") + which + " found a non-positive scale (" + std::to_string(s) + ")";
      return false;
    }
    return true;
  };
  solve(nullptr, x);
  double s = x(3 * n + 3) / 100.0;
  Eigen::Vector3d g = x.segment<3>(3 * n);
  if (!(std::abs(g.norm() - g_norm) <= prm.max_gravity_error)) {
    r.why = "the linear alignment found gravity of " + std::to_string(g.norm()) + " m/s^2 (expected " +
            std::to_string(g_norm) + ")";
    return r;
  }
  if (!scale_check(s, "linear alignment")) return r;
  for (int it = 0; it < prm.refine_iterations; ++it) {
    const Eigen::Vector3d g_hat = g.normalized();
    const Eigen::Matrix<double, 3, 2> B = solve(&g_hat, x);
    g = (g_norm * g_hat + B * x.segment<2>(3 * n)).normalized() * g_norm;
    s = x(3 * n + 2) / 100.0;
  }
  if (!scale_check(s, "gravity refinement")) return r;
  r.g_l = g;
  r.q_l_b.resize(n);
  r.p_l_b.resize(n);
  r.v_l.resize(n);
  for (int k = 0; k < n; ++k) {
    r.q_l_b[k] = Eigen::Quaterniond(R_l_b[k]).normalized();
    r.p_l_b[k] = s * p_l_c[k] - R_l_b[k] * p_b_c;
    r.v_l[k] = R_l_b[k] * x.segment<3>(3 * k);
  }
  const Eigen::Vector3d p0 = r.p_l_b[0];
  for (auto& p : r.p_l_b) p -= p0;
  r.ok = true;
  return r;
}

}  // namespace roft::estimator
