// roft/eval/alignment.hpp — aligning an estimated trajectory to its ground truth as evo does it:
// Umeyama's least-squares SE(3) / Sim(3) fit of the positions (evo/core/geometry.py:
// umeyama_alignment; `-a`, `-a -s`, `-s`, `--n_to_align`) and origin alignment (`--align_origin`).
//
// Umeyama (IEEE PAMI 1991) for points x_i (estimate) and y_i (reference), n of them:
//   mu_x, mu_y the means; sigma_x^2 = 1/n sum |x_i - mu_x|^2; C = 1/n sum (y_i - mu_y)(x_i - mu_x)^T
//   C = U D V^T (SVD); S = diag(1, 1, -1) if det(U) det(V) < 0 else I
//   R = U S V^T;  s = tr(D S) / sigma_x^2 (Sim3; 1 otherwise);  t = mu_y - s R mu_x
// minimizing sum |y_i - (s R x_i + t)|^2. Like evo, fewer than 2 singular values of C above
// machine epsilon (all points on a line, fewer than 3 distinct points) is an error.
// The fitted transform is applied to every estimated pose: p <- s R p + t, q <- R q.
//
// Origin alignment (evo's align_origin): T = T_ref[0] T_est[0]^-1 applied on the left to every
// estimated pose, after the Umeyama step if both are asked for (evo's order).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/measurements.hpp"

namespace roft::eval {

/// x -> s R x + t.
struct Sim3 {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double s = 1.0;

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return s * (R * x) + t; }
  /// The pose moved by the transform: p <- s R p + t, q <- R q (evo's scale() then transform()).
  StampedPose apply(const StampedPose& p) const {
    StampedPose out = p;
    out.p_w_b = *this * p.p_w_b;
    out.q_w_b = Eigen::Quaterniond(R * p.q_w_b.toRotationMatrix()).normalized();
    return out;
  }
  /// After `first`: x -> this(first(x)).
  Sim3 compose(const Sim3& first) const { return {R * first.R, s * (R * first.t) + t, s * first.s}; }
  Eigen::Matrix4d matrix() const {
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    M.topLeftCorner<3, 3>() = s * R;
    M.topRightCorner<3, 1>() = t;
    return M;
  }
};

/// Umeyama's fit of `ref ≈ s R est + t` (s = 1 unless with_scale). `est` and `ref` have the same
/// length. Throws roft::Error for fewer than 3 points or a degenerate (collinear) point set.
/// Accumulates a 3x3 covariance and uses JacobiSVD<Matrix3d> (Eigen's own umeyama on 3xN maps
/// trips GCC 12's false -Warray-bounds under AVX-512).
inline Sim3 umeyama(const std::vector<Eigen::Vector3d>& est, const std::vector<Eigen::Vector3d>& ref, bool with_scale) {
  require(est.size() == ref.size(), "umeyama: " + std::to_string(est.size()) + " estimated vs " +
                                        std::to_string(ref.size()) + " reference points, expected equal counts");
  const std::size_t n = est.size();
  require(n >= 3, "umeyama: " + std::to_string(n) + " matched poses, expected at least 3 for an alignment");
  Eigen::Vector3d mx = Eigen::Vector3d::Zero(), my = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) mx += est[i], my += ref[i];
  const double inv_n = 1.0 / static_cast<double>(n);
  mx *= inv_n;
  my *= inv_n;
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  double var = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d dx = est[i] - mx;
    C.noalias() += (ref[i] - my) * dx.transpose();
    var += dx.squaredNorm();
  }
  C *= inv_n;
  var *= inv_n;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d d = svd.singularValues();
  int rank = 0;
  for (int k = 0; k < 3; ++k) rank += d[k] > std::numeric_limits<double>::epsilon();
  require(rank >= 2, "umeyama: degenerate point set (covariance rank " + std::to_string(rank) +
                         " < 2: the matched positions lie on a line or a point), alignment is not possible");
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) S(2, 2) = -1;
  Sim3 T;
  T.R = svd.matrixU() * S * svd.matrixV().transpose();
  T.s = with_scale ? (d.asDiagonal() * S).trace() / var : 1.0;
  T.t = my - T.s * (T.R * mx);
  return T;
}

/// evo's alignment flags: none; se3 = `-a`; sim3 = `-a -s` (`--correct_scale`); scale = `-s`
/// alone (the Sim3 fit's scale only, no rotation or translation).
enum class AlignMode { none, se3, sim3, scale };

inline const char* to_string(AlignMode m) {
  switch (m) {
    case AlignMode::none: return "none";
    case AlignMode::se3: return "se3";
    case AlignMode::sim3: return "sim3";
    case AlignMode::scale: return "scale";
  }
  return "?";
}

struct AlignOptions {
  AlignMode mode = AlignMode::se3;
  bool origin = false;  ///< evo's --align_origin (after the Umeyama step)
  int n_to_align = -1;  ///< evo's --n_to_align: fit on the first n matched poses only (-1: all)
};

/// The fit applied and the estimate moved by it.
struct Alignment {
  Sim3 transform;                 ///< everything applied to the estimate (Umeyama, then origin)
  std::vector<StampedPose> est;  ///< the aligned estimate
};

/// Aligns `est` to `ref` (matched: same length, pose k with pose k). Throws roft::Error when the
/// fit is impossible (too few or collinear poses) or n_to_align is out of range.
inline Alignment align(const std::vector<StampedPose>& ref, const std::vector<StampedPose>& est,
                       const AlignOptions& opt = {}) {
  require(ref.size() == est.size(), "align: " + std::to_string(est.size()) + " estimated vs " +
                                        std::to_string(ref.size()) + " reference poses, expected matched trajectories");
  Alignment a;
  a.est = est;
  if (opt.mode != AlignMode::none) {
    std::size_t n = est.size();
    if (opt.n_to_align != -1) {
      require(opt.n_to_align >= 1 && static_cast<std::size_t>(opt.n_to_align) <= est.size(),
              "align: n_to_align " + std::to_string(opt.n_to_align) + " is outside 1.." + std::to_string(est.size()) +
                  " (the matched poses)");
      n = static_cast<std::size_t>(opt.n_to_align);
    }
    std::vector<Eigen::Vector3d> x, y;
    x.reserve(n);
    y.reserve(n);
    for (std::size_t i = 0; i < n; ++i) x.push_back(est[i].p_w_b), y.push_back(ref[i].p_w_b);
    Sim3 T = umeyama(x, y, opt.mode == AlignMode::sim3 || opt.mode == AlignMode::scale);
    if (opt.mode == AlignMode::scale) T = Sim3{Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), T.s};
    a.transform = T;
    for (auto& p : a.est) p = T.apply(p);
  }
  if (opt.origin) {
    require(!est.empty(), "align: cannot align the origin of an empty trajectory");
    const Eigen::Matrix3d R_ref = ref.front().q_w_b.toRotationMatrix(), R_est = a.est.front().q_w_b.toRotationMatrix();
    Sim3 O;  // T_ref0 * T_est0^-1
    O.R = R_ref * R_est.transpose();
    O.t = ref.front().p_w_b - O.R * a.est.front().p_w_b;
    a.transform = O.compose(a.transform);
    for (auto& p : a.est) p = O.apply(p);
  }
  return a;
}

}  // namespace roft::eval
