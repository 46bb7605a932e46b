// roft/eval/epipolar.hpp — epipolar geometry for judging correspondences without flow ground truth.
//
// Two views of a rigid scene with relative pose T_c1_c0 = (R_c1_c0, t_c1_c0) (a point p_c0 in
// view 0 is p_c1 = R_c1_c0 p_c0 + t_c1_c0 in view 1). On the normalized planes
//     x1^T E x0 = 0,   E = [t_c1_c0]_x R_c1_c0,
// and on the undistorted pixel planes of pinhole matrices K0, K1
//     u1^T F u0 = 0,   F = K1^-T E K0^-1.
// The Sampson error is the first-order geometric distance of a correspondence to that constraint,
//     e = (u1^T F u0)^2 / ((F u0)_1^2 + (F u0)_2^2 + (F^T u1)_1^2 + (F^T u1)_2^2),
// returned as sqrt(e) (pixels when F is in pixels): the smallest joint displacement of the two
// points that satisfies the constraint, to first order. For rectified stereo (horizontal epipolar
// lines) and a vertical disagreement d, it is d / sqrt(2) (tested).
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <limits>

#include "roft/core/so3.hpp"

namespace roft::eval {

/// E = [t_c1_c0]_x R_c1_c0.
inline Eigen::Matrix3d essential(const Eigen::Matrix3d& R_c1_c0, const Eigen::Vector3d& t_c1_c0) {
  return so3::skew(t_c1_c0) * R_c1_c0;
}

/// K = [fx 0 cx; 0 fy cy; 0 0 1].
inline Eigen::Matrix3d pinhole_matrix(double fx, double fy, double cx, double cy) {
  Eigen::Matrix3d K;
  K << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return K;
}

/// F = K1^-T E K0^-1: the fundamental matrix between undistorted pixel planes.
inline Eigen::Matrix3d fundamental(const Eigen::Matrix3d& E, const Eigen::Matrix3d& K0, const Eigen::Matrix3d& K1) {
  return K1.inverse().transpose() * E * K0.inverse();
}

/// sqrt of the Sampson error of the correspondence u0 <-> u1 under F (u1^T F u0 = 0); NaN where it
/// is undefined (F = 0, e.g. zero baseline, or both points at their epipoles), never a perfect 0.
inline double sampson_distance(const Eigen::Matrix3d& F, const Eigen::Vector2d& u0, const Eigen::Vector2d& u1) {
  const Eigen::Vector3d a = u0.homogeneous(), b = u1.homogeneous();
  const Eigen::Vector3d Fa = F * a, Ftb = F.transpose() * b;
  const double num = b.dot(Fa);
  const double den = Fa.x() * Fa.x() + Fa.y() * Fa.y() + Ftb.x() * Ftb.x() + Ftb.y() * Ftb.y();
  return den > 0 ? std::abs(num) / std::sqrt(den) : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace roft::eval
