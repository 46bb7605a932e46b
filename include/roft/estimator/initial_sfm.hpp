// roft/estimator/initial_sfm.hpp — vision-only structure from motion over the window, the first
// step of VINS-Mono's visual-inertial initialization.
//
//   1. relative_pose(): among the window's frames, the first frame l whose correspondences with the
//      newest frame have enough parallax (mean >= min_parallax_px at the virtual focal 460, >= 20
//      correspondences) gives R, t (unit baseline) from the five-point method (cv::findEssentialMat,
//      RANSAC at ransac_px / 460 on the normalized plane) and cv::recoverPose (cheirality).
//   2. global_sfm(): with frame l at the origin and the newest frame at (R, t): triangulate what
//      l and the newest see; for frames l+1 .. newest-1, PnP (cv::solvePnP, from the previous pose)
//      then triangulate with the newest; triangulate l+1 .. newest-1 with l; for frames l-1 .. 0,
//      PnP and triangulate with l; triangulate what is left from its first and last observations;
//      then a Ceres bundle adjustment of every pose and point (reprojection on the normalized
//      plane, frame l fixed, the newest frame's position fixed: the gauge and the scale).
// The result is up to scale, in frame l's camera coordinates: T_l_ck for each frame k.
//   3. localize_frame(): a frame outside the window (VINS-Mono's non-keyframes of all_image_frame) by
//      PnP against the triangulated points.
// Each failure says why (too little parallax, PnP with too few points, BA did not converge).
#pragma once

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "roft/core/error.hpp"

namespace roft::estimator {

/// One feature's observations over the window: frame index -> undistorted normalized point (x, y).
struct SfmFeature {
  int id = -1;
  std::map<int, Eigen::Vector2d> obs;
  bool triangulated = false;
  Eigen::Vector3d p_l = Eigen::Vector3d::Zero();  ///< position in frame l's camera coordinates
};

struct SfmParams {
  double virtual_focal = 460.0;  ///< pixels the thresholds refer to
  double min_parallax_px = 30.0; ///< mean parallax to accept frame l (VINS-Mono: 30)
  int min_correspondences = 20;
  double ransac_px = 0.3;        ///< five-point RANSAC threshold
  int min_inliers = 12;          ///< after RANSAC (VINS-Mono: 12)
  int min_pnp_points = 15;       ///< VINS-Mono: 15
  int min_localize_points = 6;   ///< localize_frame(): PnP of a frame outside the window (VINS-Mono: 6)
  int ba_iterations = 50;
};

struct RelativePose {
  int l = -1;                  ///< the reference frame
  Eigen::Matrix3d R_l_n;       ///< newest camera orientation in frame l
  Eigen::Vector3d t_l_n;       ///< newest camera position in frame l (unit norm)
  double parallax_px = 0;
  int inliers = 0;
};

struct SfmResult {
  bool ok = false;
  std::string why;                     ///< the reason when !ok
  std::vector<Eigen::Quaterniond> q_l_c;  ///< per frame: camera orientation in frame l
  std::vector<Eigen::Vector3d> p_l_c;     ///< per frame: camera position in frame l (up to scale)
  double final_cost = 0;
};

namespace internal {

/// Linear (DLT) triangulation from two normalized observations and camera poses T_c_l (world = l).
inline Eigen::Vector3d triangulate(const Eigen::Matrix<double, 3, 4>& P0, const Eigen::Matrix<double, 3, 4>& P1,
                                   const Eigen::Vector2d& x0, const Eigen::Vector2d& x1) {
  Eigen::Matrix4d A;
  A.row(0) = x0.x() * P0.row(2) - P0.row(0);
  A.row(1) = x0.y() * P0.row(2) - P0.row(1);
  A.row(2) = x1.x() * P1.row(2) - P1.row(0);
  A.row(3) = x1.y() * P1.row(2) - P1.row(1);
  // A [X; 1] = 0 solved for X by least squares (points at infinity do not occur in a window
  // that passed the parallax test, and fail the depth checks if they do).
  const Eigen::Matrix<double, 4, 3> M = A.leftCols<3>();
  const Eigen::Vector4d b = -A.col(3);
  return (M.transpose() * M).ldlt().solve(M.transpose() * b);
}

/// Reprojection on the normalized plane for the bundle adjustment (pose as angle-axis + t, T_c_l).
struct SfmReprojection {
  Eigen::Vector2d x;
  template <class T>
  bool operator()(const T* aa_c_l, const T* t_c_l, const T* p_l, T* r) const {
    T p[3];
    ceres::AngleAxisRotatePoint(aa_c_l, p_l, p);
    p[0] += t_c_l[0], p[1] += t_c_l[1], p[2] += t_c_l[2];
    r[0] = p[0] / p[2] - T(x.x());
    r[1] = p[1] / p[2] - T(x.y());
    return true;
  }
};

}  // namespace internal

/// Step 1: the reference frame and the relative pose to the newest frame (`n_frames` frames, the
/// newest is n_frames - 1), or nullopt with `why` set.
inline std::optional<RelativePose> relative_pose(const std::vector<SfmFeature>& features, int n_frames,
                                                 const SfmParams& p, std::string* why = nullptr) {
  const int newest = n_frames - 1;
  std::string reasons;
  for (int l = 0; l < newest; ++l) {
    std::vector<cv::Point2d> a, b;
    double parallax = 0;
    for (const auto& f : features) {
      auto il = f.obs.find(l), in = f.obs.find(newest);
      if (il == f.obs.end() || in == f.obs.end()) continue;
      a.emplace_back(il->second.x(), il->second.y());
      b.emplace_back(in->second.x(), in->second.y());
      parallax += (il->second - in->second).norm();
    }
    if (static_cast<int>(a.size()) < p.min_correspondences) continue;
    parallax = parallax / static_cast<double>(a.size()) * p.virtual_focal;
    if (parallax < p.min_parallax_px) {
      if (reasons.empty()) reasons = "most parallax " + std::to_string(parallax) + " px";
      continue;
    }
    cv::Mat mask;
    const cv::Mat E = cv::findEssentialMat(a, b, 1.0, cv::Point2d(0, 0), cv::RANSAC, 0.999, p.ransac_px / p.virtual_focal, mask);
    if (E.rows != 3 || E.cols != 3) continue;  // no or several solutions
    cv::Mat R, t;
    const int inliers = cv::recoverPose(E, a, b, R, t, 1.0, cv::Point2d(0, 0), mask);
    if (inliers < p.min_inliers) {
      reasons = "frame " + std::to_string(l) + ": only " + std::to_string(inliers) + " five-point inliers";
      continue;
    }
    // recoverPose gives x_n = R x_l + t (T_n_l); we keep T_l_n.
    Eigen::Matrix3d R_n_l;
    Eigen::Vector3d t_n_l;
    cv::cv2eigen(R, R_n_l);
    cv::cv2eigen(t, t_n_l);
    RelativePose rp;
    rp.l = l;
    rp.R_l_n = R_n_l.transpose();
    rp.t_l_n = -R_n_l.transpose() * t_n_l;
    rp.parallax_px = parallax;
    rp.inliers = inliers;
    return rp;
  }
  if (why) *why = "no frame has enough parallax with the newest (" + std::to_string(p.min_parallax_px) + " px needed" +
                  (reasons.empty() ? std::string(", or too few correspondences") : "; " + reasons) + ")";
  return std::nullopt;
}

/// Step 2: every frame's pose in frame l and the triangulated points (features updated in place).
inline SfmResult global_sfm(std::vector<SfmFeature>& features, int n_frames, const RelativePose& rel, const SfmParams& p = {}) {
  SfmResult res;
  const int l = rel.l, newest = n_frames - 1;
  require(l >= 0 && l < newest, "global_sfm: reference frame out of range");
  // Poses as T_c_l (x_c = R_c_l x_l + t_c_l).
  std::vector<Eigen::Matrix3d> R(n_frames, Eigen::Matrix3d::Identity());
  std::vector<Eigen::Vector3d> t(n_frames, Eigen::Vector3d::Zero());
  std::vector<bool> known(n_frames, false);
  known[l] = true;
  R[newest] = rel.R_l_n.transpose();
  t[newest] = -R[newest] * rel.t_l_n;
  known[newest] = true;
  const auto P = [&](int k) {
    Eigen::Matrix<double, 3, 4> M;
    M << R[k], t[k];
    return M;
  };
  const auto triangulate_pair = [&](int a, int b) {
    for (auto& f : features) {
      if (f.triangulated) continue;
      auto ia = f.obs.find(a), ib = f.obs.find(b);
      if (ia == f.obs.end() || ib == f.obs.end()) continue;
      const Eigen::Vector3d X = internal::triangulate(P(a), P(b), ia->second, ib->second);
      if ((R[a] * X + t[a]).z() <= 0 || (R[b] * X + t[b]).z() <= 0) continue;  // behind a camera
      f.p_l = X;
      f.triangulated = true;
    }
  };
  const auto pnp = [&](int k, int from) -> bool {
    std::vector<cv::Point3d> obj;
    std::vector<cv::Point2d> img;
    for (const auto& f : features) {
      if (!f.triangulated) continue;
      auto it = f.obs.find(k);
      if (it == f.obs.end()) continue;
      obj.emplace_back(f.p_l.x(), f.p_l.y(), f.p_l.z());
      img.emplace_back(it->second.x(), it->second.y());
    }
    if (static_cast<int>(obj.size()) < p.min_pnp_points) {
      res.why = "PnP of frame " + std::to_string(k) + ": only " + std::to_string(obj.size()) + " triangulated points (" +
                std::to_string(p.min_pnp_points) + " needed)";
      return false;
    }
    cv::Mat rvec, tvec, Rcv;
    cv::eigen2cv(R[from], Rcv);
    cv::Rodrigues(Rcv, rvec);
    cv::eigen2cv(t[from], tvec);
    const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
    if (!cv::solvePnP(obj, img, K, cv::noArray(), rvec, tvec, true)) {
      res.why = "PnP of frame " + std::to_string(k) + " failed";
      return false;
    }
    cv::Rodrigues(rvec, Rcv);
    cv::cv2eigen(Rcv, R[k]);
    cv::cv2eigen(tvec, t[k]);
    known[k] = true;
    return true;
  };

  for (auto& f : features) f.triangulated = false;
  triangulate_pair(l, newest);
  for (int k = l + 1; k < newest; ++k) {
    if (!pnp(k, k - 1)) return res;
    triangulate_pair(k, newest);
  }
  for (int k = l + 1; k < newest; ++k) triangulate_pair(l, k);
  for (int k = l - 1; k >= 0; --k) {
    if (!pnp(k, k + 1)) return res;
    triangulate_pair(k, l);
  }
  for (auto& f : features) {  // the rest: first and last observation
    if (f.triangulated || f.obs.size() < 2) continue;
    const int a = f.obs.begin()->first, b = f.obs.rbegin()->first;
    if (a == b || !known[a] || !known[b]) continue;
    const Eigen::Vector3d X = internal::triangulate(P(a), P(b), f.obs.begin()->second, f.obs.rbegin()->second);
    if ((R[a] * X + t[a]).z() <= 0 || (R[b] * X + t[b]).z() <= 0) continue;
    f.p_l = X;
    f.triangulated = true;
  }

  // Bundle adjustment (angle-axis + t per frame, T_c_l).
  std::vector<Eigen::Vector3d> aa(n_frames);
  for (int k = 0; k < n_frames; ++k) {
    const Eigen::AngleAxisd a(R[k]);
    aa[k] = a.angle() * a.axis();
  }
  ceres::Problem problem;
  int residuals = 0;
  for (auto& f : features) {
    if (!f.triangulated) continue;
    for (const auto& [k, x] : f.obs) {
      auto* cost = new ceres::AutoDiffCostFunction<internal::SfmReprojection, 2, 3, 3, 3>(new internal::SfmReprojection{x});
      problem.AddResidualBlock(cost, nullptr, aa[k].data(), t[k].data(), f.p_l.data());
      ++residuals;
    }
  }
  if (residuals == 0) {
    res.why = "no triangulated points for the bundle adjustment";
    return res;
  }
  problem.SetParameterBlockConstant(aa[l].data());
  problem.SetParameterBlockConstant(t[l].data());
  // The scale gauge: |t_c_l| of the newest frame (= its distance to l) stays 1; its direction is
  // refined (VINS-Mono fixes the whole translation, which freezes the five-point direction error
  // into the rotations: measured 14 deg of gravity error at 1 px noise in the window test).
  problem.SetManifold(t[newest].data(), new ceres::SphereManifold<3>());
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_SCHUR;
  o.max_num_iterations = p.ba_iterations;
  o.num_threads = 1;
  o.logging_type = ceres::SILENT;  // a failed step is reported in res.why (an initialization event), not on stderr
  ceres::Solver::Summary s;
  ceres::Solve(o, &problem, &s);
  res.final_cost = s.final_cost;
  if (s.termination_type != ceres::CONVERGENCE && s.final_cost > 5e-3) {
    res.why = "the bundle adjustment did not converge (" + s.message + ")";
    return res;
  }
  res.q_l_c.resize(n_frames);
  res.p_l_c.resize(n_frames);
  for (int k = 0; k < n_frames; ++k) {
    const double ang = aa[k].norm();
    const Eigen::Matrix3d R_c_l =
        ang > 0 ? Eigen::AngleAxisd(ang, aa[k] / ang).toRotationMatrix() : Eigen::Matrix3d::Identity();
    res.q_l_c[k] = Eigen::Quaterniond(R_c_l.transpose()).normalized();
    res.p_l_c[k] = -R_c_l.transpose() * t[k];
  }
  res.ok = true;
  return res;
}

/// A camera pose in frame l: orientation and position (up to the SfM's scale).
struct CameraPoseL {
  Eigen::Quaterniond q_l_c = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_l_c = Eigen::Vector3d::Zero();
};

/// Localizes a frame that took no part in global_sfm() (VINS-Mono's initialStructure for the frames of
/// all_image_frame that are not keyframes): PnP (cv::solvePnP, iterative, from `guess`) of its
/// observations `obs` (feature id -> normalized point) against the triangulated `features`. nullopt
/// with the reason in *why when fewer than p.min_localize_points are triangulated or PnP fails.
inline std::optional<CameraPoseL> localize_frame(const std::vector<SfmFeature>& features,
                                                 const std::vector<std::pair<int, Eigen::Vector2d>>& obs,
                                                 const CameraPoseL& guess, const SfmParams& p = {},
                                                 std::string* why = nullptr) {
  std::map<int, const SfmFeature*> by_id;
  for (const auto& f : features)
    if (f.triangulated) by_id[f.id] = &f;
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (const auto& [id, x] : obs) {
    const auto it = by_id.find(id);
    if (it == by_id.end()) continue;
    const Eigen::Vector3d& X = it->second->p_l;
    obj.emplace_back(X.x(), X.y(), X.z());
    img.emplace_back(x.x(), x.y());
  }
  if (static_cast<int>(obj.size()) < p.min_localize_points) {
    if (why) *why = "only " + std::to_string(obj.size()) + " triangulated points (" + std::to_string(p.min_localize_points) +
                    " needed)";
    return std::nullopt;
  }
  const Eigen::Matrix3d R_c_l0 = guess.q_l_c.toRotationMatrix().transpose();
  const Eigen::Vector3d t_c_l0 = -R_c_l0 * guess.p_l_c;
  cv::Mat rvec, tvec, Rcv;
  cv::eigen2cv(R_c_l0, Rcv);
  cv::Rodrigues(Rcv, rvec);
  cv::eigen2cv(t_c_l0, tvec);
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  if (!cv::solvePnP(obj, img, K, cv::noArray(), rvec, tvec, true)) {
    if (why) *why = "PnP failed";
    return std::nullopt;
  }
  cv::Rodrigues(rvec, Rcv);
  Eigen::Matrix3d R_c_l;
  Eigen::Vector3d t_c_l;
  cv::cv2eigen(Rcv, R_c_l);
  cv::cv2eigen(tvec, t_c_l);
  if (!R_c_l.allFinite() || !t_c_l.allFinite()) {
    if (why) *why = "PnP gave a non-finite pose";
    return std::nullopt;
  }
  return CameraPoseL{Eigen::Quaterniond(R_c_l.transpose()).normalized(), -R_c_l.transpose() * t_c_l};
}

}  // namespace roft::estimator
