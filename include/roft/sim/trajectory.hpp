// roft/sim/trajectory.hpp — a continuous-time body trajectory: the SE(3) B-spline of
// roft/sim/bspline.hpp fitted to stamped poses (EuRoC ground truth) or generated at random.
//
// Time: t [s] relative to an origin t0_ns (int64 ns, e.g. the first ground-truth stamp; EuRoC
// stamps are ~1.4e18 ns, beyond a double's exact range), t ∈ [t_begin(), t_end()] = [0, T].
// A time scale s plays the motion s times faster: pose(t) = spline(s t), v and ω scale by s,
// a and α by s² (Trajectory::time_scaled; "aggressive" scenarios).
//
// Fit (Trajectory::fit): the poses are of the body (IMU) frame. With Δt' = (t_last - t_first)/n,
// n = max(1, round((t_last - t_first)/knot_dt)), the control positions minimize the linear least
// squares  Σ_s ω_s |p(t_s) - p_s|² + λ Σ_m |c_{m+1} - 2 c_m + c_{m-1}|²  (λ = regularization, a
// small weight that only matters where samples are missing), solved by sparse Cholesky, with
// Huber weights ω_s = min(1, huber_m / |r_s|) from the previous pass's residuals (robust_iterations
// passes; the ground truth has glitches: MH_05's Leica track jumps by ~1 cm at 79.35 s). The control
// rotations start as the ground truth at each control point's centre time and are refined by a
// Gauss-Newton iteration on the body-frame residuals r_s = Log(R(t_s)ᵀ R_s) with the Jacobian
// approximated by the basis weights (exact to first order in the spline's increments d_j):
//   (AᵀΩA + λ DᵀD) δ = AᵀΩ r,   R_m <- R_m Exp(δ_m),
// until max |δ| < 1e-9 rad. A smoothing fit with knots 0.05 s averages the ground truth's mm-level
// noise instead of interpolating it (FitReport gives the residuals).
//
// Random (Trajectory::random): per axis a sum of 6 sinusoids, amplitudes ∝ 1/h, filling a box;
// yaw a sum of sinusoids of up to ±π, pitch and roll of up to ±0.3 rad, about a base orientation
// in which a camera mounted at R_b_c looks horizontally along world x with its image "down" along
// gravity: R_w_b0 = R_w_c0 R_b_cᵀ, R_w_c0 = [[0,0,1],[-1,0,0],[0,-1,0]] (the default R_b_c is
// EuRoC's cam0 mount rounded to axes: body x up, body z forward). The tempo is chosen so the peak speed is max_speed; the
// angle amplitudes are scaled so the peak angular rate is max_angular_rate (iterated, since ω is
// not linear in the angles). closed_loop: integer harmonics of the duration, so the control
// points repeat with period n and the trajectory ends exactly where, and as, it starts (pose,
// velocity, angular rate).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/measurements.hpp"
#include "roft/core/so3.hpp"
#include "roft/sim/bspline.hpp"
#include "roft/sim/random.hpp"

namespace roft::sim {

/// How Trajectory::fit builds the spline.
struct FitParams {
  int order = 4;                 ///< 4 cubic, 6 quintic
  double knot_dt_s = 0.05;       ///< requested knot spacing [s] (adjusted to divide the span)
  double regularization = 1e-3;  ///< λ of the second-difference penalty [dimensionless weight]
  int rotation_iterations = 20;  ///< Gauss-Newton steps (stops earlier at 1e-9 rad)
  double huber_m = 0.005;        ///< Huber threshold of the position residual [m]; 0: plain least squares
  int robust_iterations = 3;     ///< reweighting passes when huber_m > 0
};

/// The fit's residuals against the samples it was fitted to.
struct FitReport {
  std::size_t samples = 0;
  double rms_position_m = 0, max_position_m = 0;
  double rms_rotation_rad = 0, max_rotation_rad = 0;
  int rotation_iterations = 0;
};

/// Parameters of Trajectory::random.
struct RandomParams {
  double duration_s = 60.0;                                ///< T [s]
  double knot_dt_s = 0.1;                                  ///< knot spacing [s]
  int order = 4;
  double max_speed_mps = 1.0;                              ///< peak |v| [m/s]
  double max_angular_rate_rps = 1.0;                       ///< peak |ω| [rad/s]
  Eigen::Vector3d center_w{0.0, 0.0, 1.5};                 ///< box centre [m]
  Eigen::Vector3d half_extent_m{2.0, 2.0, 0.5};            ///< box half sizes [m]
  bool closed_loop = false;                                ///< end where (and as) it starts
  Eigen::Matrix3d R_b_c = (Eigen::Matrix3d() << 0, -1, 0, 1, 0, 0, 0, 0, 1).finished();  ///< camera mount
};

/// A body trajectory with exact derivatives (see the header's top).
class Trajectory {
 public:
  Trajectory() = default;
  Trajectory(SE3Spline spline, int64_t t0_ns, double time_scale = 1.0)
      : spline_(std::move(spline)), t0_ns_(t0_ns), scale_(time_scale) {
    require(time_scale > 0 && std::isfinite(time_scale),
            "Trajectory: time scale " + std::to_string(time_scale) + ", expected > 0");
  }

  /// Fits the spline to body poses sorted by strictly increasing time (>= 2 poses spanning > 0).
  static Trajectory fit(const std::vector<StampedPose>& poses, const FitParams& params = {},
                        FitReport* report = nullptr);
  static Trajectory fit(const std::vector<GroundTruthState>& gt, const FitParams& params = {},
                        FitReport* report = nullptr) {
    std::vector<StampedPose> p;
    p.reserve(gt.size());
    for (const auto& g : gt) p.push_back({g.t_ns, g.p_w_b, g.q_w_b});
    return fit(p, params, report);
  }
  /// A smooth random trajectory (see the header's top); t0_ns = 0 unless given.
  static Trajectory random(const RandomParams& params, std::uint64_t seed, int64_t t0_ns = 0);

  /// The same motion played `s` times faster (times scale with it).
  Trajectory time_scaled(double s) const { return Trajectory(spline_, t0_ns_, scale_ * s); }

  double t_begin() const { return 0.0; }
  double t_end() const { return spline_.duration() / scale_; }
  int64_t t0_ns() const { return t0_ns_; }
  double time_scale() const { return scale_; }
  const SE3Spline& spline() const { return spline_; }
  /// t [s] of an absolute stamp [ns].
  double seconds(int64_t t_ns) const { return static_cast<double>(t_ns - t0_ns_) * 1e-9; }
  /// The absolute stamp [ns] of t [s], rounded to the nearest ns.
  int64_t stamp_ns(double t_s) const { return t0_ns_ + static_cast<int64_t>(std::llround(t_s * 1e9)); }

  /// Pose and derivatives at t [s]; throws roft::Error outside [t_begin, t_end] (1 µs slack).
  PoseDerivatives at(double t_s) const {
    require(t_s >= t_begin() - 1e-6 && t_s <= t_end() + 1e-6,
            "Trajectory::at: t = " + std::to_string(t_s) + " s outside [" + std::to_string(t_begin()) + ", " +
                std::to_string(t_end()) + "] s");
    PoseDerivatives d = spline_.eval(scale_ * t_s);
    d.v_w *= scale_;
    d.a_w *= scale_ * scale_;
    d.w_b *= scale_;
    d.dw_b *= scale_ * scale_;
    return d;
  }
  PoseDerivatives at_ns(int64_t t_ns) const { return at(seconds(t_ns)); }

 private:
  SE3Spline spline_;
  int64_t t0_ns_ = 0;
  double scale_ = 1.0;
};

namespace detail {

/// The orientation at time t_ns by slerp between the samples around it (clamped at the ends).
inline Eigen::Quaterniond slerp_at(const std::vector<StampedPose>& p, const std::vector<double>& t, double ts) {
  if (ts <= t.front()) return p.front().q_w_b;
  if (ts >= t.back()) return p.back().q_w_b;
  const std::size_t j = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), ts) - t.begin());
  const double a = (ts - t[j - 1]) / (t[j] - t[j - 1]);
  return p[j - 1].q_w_b.slerp(a, p[j].q_w_b);
}

}  // namespace detail

inline Trajectory Trajectory::fit(const std::vector<StampedPose>& poses, const FitParams& fp, FitReport* report) {
  require(poses.size() >= 2, "Trajectory::fit: " + std::to_string(poses.size()) + " poses, expected at least 2");
  for (std::size_t s = 1; s < poses.size(); ++s)
    require(poses[s].t_ns > poses[s - 1].t_ns, "Trajectory::fit: pose " + std::to_string(s) + " (t = " +
                                                   std::to_string(poses[s].t_ns) +
                                                   " ns) is not after the previous one; expected increasing stamps");
  require(fp.knot_dt_s > 0 && fp.order % 2 == 0 && fp.order >= 4 && fp.order <= 8,
          "Trajectory::fit: knot_dt_s must be > 0 and order 4, 6 or 8");
  const int64_t t0 = poses.front().t_ns;
  std::vector<double> t(poses.size());
  for (std::size_t s = 0; s < poses.size(); ++s) t[s] = static_cast<double>(poses[s].t_ns - t0) * 1e-9;
  const double span = t.back();
  const int nseg = std::max(1, static_cast<int>(std::lround(span / fp.knot_dt_s)));
  const double dt = span / nseg;
  const int k = fp.order, N = nseg + k - 1;
  const UniformBasis basis(k);

  // A: samples x control points, k non-zeros per row (basis weights W, segment seg).
  std::vector<int> seg(t.size());
  std::vector<std::array<double, UniformBasis::kMaxOrder>> W(t.size());
  for (std::size_t s = 0; s < t.size(); ++s) {
    const double x = t[s] / dt;
    const int i = std::clamp(static_cast<int>(std::floor(x)), 0, nseg - 1);
    seg[s] = i;
    basis.eval(x - i, W[s].data(), nullptr, nullptr);
  }
  // Normal matrix AᵀΩA + λ DᵀD for sample weights ω (Ω = diag ω).
  std::vector<double> omega(t.size(), 1.0);
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> chol;
  auto factor = [&] {
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(t.size() * k * k + 9 * N);
    for (std::size_t s = 0; s < t.size(); ++s)
      for (int a = 0; a < k; ++a)
        for (int b = 0; b < k; ++b) trip.emplace_back(seg[s] + a, seg[s] + b, omega[s] * W[s][a] * W[s][b]);
    const double lam = fp.regularization;
    for (int m = 1; m + 1 < N; ++m) {
      const int idx[3] = {m - 1, m, m + 1};
      const double c[3] = {1, -2, 1};
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) trip.emplace_back(idx[a], idx[b], lam * c[a] * c[b]);
    }
    // Definite without a ridge: the penalty's null space (lines in m) is fixed by >= 2 sample times.
    Eigen::SparseMatrix<double> Nm(N, N);
    Nm.setFromTriplets(trip.begin(), trip.end());
    chol.compute(Nm);
    require(chol.info() == Eigen::Success, "Trajectory::fit: the normal equations are singular");
  };
  auto eval_pos = [&](const Eigen::MatrixXd& C, std::size_t s) {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (int a = 0; a < k; ++a) p += W[s][a] * C.row(seg[s] + a).transpose();
    return p;
  };

  // Positions, reweighted (Huber) so that glitches in the ground truth do not bend the curve.
  Eigen::MatrixXd C;
  const int passes = fp.huber_m > 0 ? 1 + std::max(0, fp.robust_iterations) : 1;
  for (int pass = 0; pass < passes; ++pass) {
    factor();
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(N, 3);
    for (std::size_t s = 0; s < t.size(); ++s)
      for (int a = 0; a < k; ++a) rhs.row(seg[s] + a) += omega[s] * W[s][a] * poses[s].p_w_b.transpose();
    C = chol.solve(rhs);
    if (pass + 1 < passes)
      for (std::size_t s = 0; s < t.size(); ++s) {
        const double r = (eval_pos(C, s) - poses[s].p_w_b).norm();
        omega[s] = r <= fp.huber_m ? 1.0 : fp.huber_m / r;
      }
  }
  std::vector<Eigen::Vector3d> pos(N);
  for (int m = 0; m < N; ++m) pos[m] = C.row(m).transpose();

  // Rotations: initial guess at each control point's centre time, then Gauss-Newton.
  std::vector<Eigen::Matrix3d> rot(N);
  for (int m = 0; m < N; ++m)
    rot[m] = detail::slerp_at(poses, t, (m - (k - 2) / 2.0) * dt).normalized().toRotationMatrix();
  SE3Spline spline(k, dt, pos, rot);
  std::vector<Eigen::Matrix3d> R_gt(t.size());
  for (std::size_t s = 0; s < t.size(); ++s) R_gt[s] = poses[s].q_w_b.normalized().toRotationMatrix();
  int it = 0;
  for (; it < fp.rotation_iterations; ++it) {
    Eigen::MatrixXd r = Eigen::MatrixXd::Zero(N, 3);
    for (std::size_t s = 0; s < t.size(); ++s) {
      const Eigen::Matrix3d R = spline.eval(t[s]).T_w_b.linear();
      const Eigen::Vector3d e = so3::log(Eigen::Quaterniond(R.transpose() * R_gt[s]));
      for (int a = 0; a < k; ++a) r.row(seg[s] + a) += omega[s] * W[s][a] * e.transpose();
    }
    const Eigen::MatrixXd delta = chol.solve(r);
    for (int m = 0; m < N; ++m) rot[m] = rot[m] * so3::exp(delta.row(m).transpose()).toRotationMatrix();
    spline.set_rotations(rot);
    if (delta.cwiseAbs().maxCoeff() < 1e-9) {
      ++it;
      break;
    }
  }
  if (report) {
    FitReport rep;
    rep.samples = t.size();
    rep.rotation_iterations = it;
    double sp = 0, sr = 0;
    for (std::size_t s = 0; s < t.size(); ++s) {
      const PoseDerivatives d = spline.eval(t[s]);
      const double ep = (d.T_w_b.translation() - poses[s].p_w_b).norm();
      const double er = so3::log(Eigen::Quaterniond(d.T_w_b.linear().transpose() * R_gt[s])).norm();
      sp += ep * ep, sr += er * er;
      rep.max_position_m = std::max(rep.max_position_m, ep);
      rep.max_rotation_rad = std::max(rep.max_rotation_rad, er);
    }
    rep.rms_position_m = std::sqrt(sp / t.size());
    rep.rms_rotation_rad = std::sqrt(sr / t.size());
    *report = rep;
  }
  return Trajectory(std::move(spline), t0);
}

inline Trajectory Trajectory::random(const RandomParams& rp, std::uint64_t seed, int64_t t0_ns) {
  require(rp.duration_s > 0 && rp.knot_dt_s > 0 && rp.knot_dt_s <= rp.duration_s,
          "Trajectory::random: duration_s and knot_dt_s must be > 0 with knot_dt_s <= duration_s");
  require(rp.max_speed_mps > 0 && rp.max_angular_rate_rps > 0,
          "Trajectory::random: max_speed_mps and max_angular_rate_rps must be > 0");
  require((rp.half_extent_m.array() > 0).all(), "Trajectory::random: half_extent_m must be > 0 on every axis");
  require(rp.order % 2 == 0 && rp.order >= 4 && rp.order <= 8, "Trajectory::random: order must be 4, 6 or 8");
  Rng rng(seed);
  const int k = rp.order;
  const int nseg = std::max(1, static_cast<int>(std::lround(rp.duration_s / rp.knot_dt_s)));
  const double dt = rp.duration_s / nseg, T = nseg * dt;
  const int N = nseg + k - 1;
  constexpr int H = 6;
  constexpr double kTwoPi = 6.283185307179586;
  struct Wave {
    double f[H], ph[H], a[H];
  };
  // Frequencies in cycles over T (integers for a closed loop), phases, amplitudes ∝ 1/h.
  auto make_wave = [&](double amp) {
    Wave w;
    double sum = 0;
    for (int h = 0; h < H; ++h) {
      w.f[h] = rp.closed_loop ? h + 1.0 : h + 1.0 + rng.uniform(-0.4, 0.4);
      w.ph[h] = rng.uniform(0, kTwoPi);
      w.a[h] = rng.uniform(0.5, 1.0) / (h + 1.0);
      sum += w.a[h];
    }
    for (int h = 0; h < H; ++h) w.a[h] *= amp / sum;  // |sum| <= amp
    return w;
  };
  Wave wp[3], wa[3];
  for (int d = 0; d < 3; ++d) wp[d] = make_wave(rp.half_extent_m[d]);
  const double ang_amp[3] = {3.14159, 0.3, 0.3};  // yaw, pitch, roll
  for (int d = 0; d < 3; ++d) wa[d] = make_wave(ang_amp[d]);
  const double yaw0 = rng.uniform(0, kTwoPi);
  auto value = [&](const Wave& w, double tempo, double x) {  // x in cycles of T
    double v = 0;
    for (int h = 0; h < H; ++h) v += w.a[h] * std::sin(kTwoPi * w.f[h] * tempo * x + w.ph[h]);
    return v;
  };
  Eigen::Matrix3d R_w_c0;
  R_w_c0 << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // optical axis along world x, image down along -z
  const Eigen::Matrix3d R0 = R_w_c0 * rp.R_b_c.transpose();
  auto build = [&](double tempo, double pos_gain, double ang_gain) {
    std::vector<Eigen::Vector3d> pos(N);
    std::vector<Eigen::Matrix3d> rot(N);
    for (int m = 0; m < N; ++m) {
      const double x = (m - (k - 2) / 2.0) * dt / T;
      for (int d = 0; d < 3; ++d) pos[m][d] = rp.center_w[d] + pos_gain * value(wp[d], tempo, x);
      const double yaw = yaw0 + ang_gain * value(wa[0], tempo, x), pitch = ang_gain * value(wa[1], tempo, x),
                   roll = ang_gain * value(wa[2], tempo, x);
      rot[m] = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix() *
               R0;
    }
    return SE3Spline(k, dt, pos, rot);
  };
  auto peaks = [&](const SE3Spline& s, double& vmax, double& wmax) {
    vmax = wmax = 0;
    const int n = std::max(200, static_cast<int>(T * 100));
    for (int j = 0; j <= n; ++j) {
      const PoseDerivatives d = s.eval(T * j / n);
      vmax = std::max(vmax, d.v_w.norm());
      wmax = std::max(wmax, d.w_b.norm());
    }
  };
  // Tempo from the speed at tempo 1 (speed is linear in tempo); integer for a closed loop.
  double vmax, wmax;
  peaks(build(1.0, 1.0, 1.0), vmax, wmax);
  double tempo = rp.max_speed_mps / std::max(vmax, 1e-12);
  const double max_tempo = T / (4.0 * H * dt);  // keep the highest harmonic above 4 knots per cycle
  if (rp.closed_loop) {  // an integer number of cycles over T, within the bound
    require(max_tempo >= 1.0, "Trajectory::random: a closed loop needs duration_s >= " + std::to_string(4 * H) +
                                  " knot_dt_s (" + std::to_string(4 * H * dt) + " s), got " + std::to_string(T) + " s");
    tempo = std::min(std::max(1.0, std::round(tempo)), std::floor(max_tempo));
  } else {
    tempo = std::min(tempo, max_tempo);
  }
  double pos_gain = 1.0, ang_gain = 1.0;
  SE3Spline s = build(tempo, pos_gain, ang_gain);
  peaks(s, vmax, wmax);
  if (vmax > rp.max_speed_mps) pos_gain = rp.max_speed_mps / vmax;
  for (int iter = 0; iter < 6; ++iter) {
    ang_gain *= rp.max_angular_rate_rps / std::max(wmax, 1e-12);
    ang_gain = std::min(ang_gain, 2.0);  // tilt stays below ~0.6 rad
    s = build(tempo, pos_gain, ang_gain);
    peaks(s, vmax, wmax);
    if (std::abs(wmax - rp.max_angular_rate_rps) < 1e-3 * rp.max_angular_rate_rps) break;
  }
  return Trajectory(std::move(s), t0_ns);
}

}  // namespace roft::sim
