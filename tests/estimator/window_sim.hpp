// tests/estimator/window_sim.hpp — synthetic visual-inertial runs for the SlidingWindow tests: a
// body trajectory (imu_synthetic.hpp's analytic one, or a spline through real EuRoC ground truth),
// its IMU at 200 Hz (optionally with EuRoC's Kalibr densities and biases), and a camera at 20 Hz with
// EuRoC's cam0 intrinsics and T_BS seeing 3D points, emitted as the tracker's feature messages (at
// most max_features per frame, new ones at least min_distance_px from the tracked ones, as
// goodFeaturesToTrack under the tracker's mask).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numeric>
#include <random>
#include <vector>

#include "imu_synthetic.hpp"
#include "roft/core/measurements.hpp"
#include "roft/estimator/imu_noise.hpp"
#include "roft/frontend/feature_frame.hpp"

namespace roft::test::window {

namespace imu = roft::test::imu;

inline constexpr double kFx = 458.654, kFy = 457.296, kCx = 367.215, kCy = 248.375;
inline constexpr int kWidth = 752, kHeight = 480;

/// EuRoC's cam0 T_BS (camera in the body), its rotation re-orthonormalized.
inline Eigen::Isometry3d euroc_T_b_c() {
  Eigen::Matrix4d T;
  T << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975, 0.999557249008, 0.0149672133247,
      0.025715529948, -0.064676986768, -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949, 0, 0, 0,
      1;
  Eigen::Isometry3d I(T);
  I.linear() = Eigen::Quaterniond(T.topLeftCorner<3, 3>()).normalized().toRotationMatrix();
  return I;
}

/// A body motion: the true state at t [s] (p_w_b, v_w, a_w, q_w_b, w_b filled).
using MotionFn = std::function<imu::State(double)>;

inline MotionFn analytic_motion(imu::Trajectory traj = {}) {
  return [traj](double t) { return traj.at(t); };
}

struct SimOptions {
  double duration = 20.0;  // s
  double pixel_noise = 0;  // px (std)
  bool imu_noise = false;  // EuRoC (Kalibr) densities, plus biases
  unsigned seed = 7;
  int max_features = 0;          // per frame; 0: every visible point
  double min_distance_px = 0;    // between a new feature and the tracked ones
  double min_depth = 0.2;        // m
  Eigen::Vector3d ba0{0.05, -0.08, 0.1}, bg0{0.003, -0.002, 0.004};  // initial biases when imu_noise
};

struct Sim {
  MotionFn motion;
  Eigen::Vector3d g_w{0, 0, -9.81007};
  Eigen::Isometry3d T_b_c = euroc_T_b_c();
  std::vector<Eigen::Vector3d> points;
  std::vector<roft::ImuSample> imu;
  std::vector<roft::frontend::FeatureFrame> frames;
  std::vector<Eigen::Vector3d> ba, bg;  // the true biases per IMU sample
  std::vector<std::size_t> track_point; // feature id -> index into points (ids are never reused)
};

/// 300 points in a slab above imu_synthetic.hpp's analytic trajectory (its camera looks up).
inline std::vector<Eigen::Vector3d> slab_points(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < 300; ++i) p.emplace_back(4.0 * u(rng), 4.0 * u(rng), 3.75 + 1.25 * u(rng));
  return p;
}

/// Points on the walls, floor and ceiling of a room [lo, hi] (area density per m²), plus `inside`
/// points spread through its volume: depth variety for the camera.
inline std::vector<Eigen::Vector3d> room_points(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double density,
                                                int inside, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Eigen::Vector3d> p;
  const Eigen::Vector3d d = hi - lo;
  for (int axis = 0; axis < 3; ++axis) {
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    const int n = static_cast<int>(density * d[a] * d[b]);
    for (int side = 0; side < 2; ++side) {
      for (int i = 0; i < n; ++i) {
        Eigen::Vector3d x;
        x[axis] = side ? hi[axis] : lo[axis];
        x[a] = lo[a] + d[a] * u(rng);
        x[b] = lo[b] + d[b] * u(rng);
        p.push_back(x);
      }
    }
  }
  for (int i = 0; i < inside; ++i) p.push_back(lo + Eigen::Vector3d(u(rng), u(rng), u(rng)).cwiseProduct(d));
  return p;
}

/// IMU at 200 Hz from `ideal` (the noise-free reading at t), frames at 20 Hz between IMU samples.
inline Sim make_sim(const SimOptions& o, MotionFn motion, std::vector<Eigen::Vector3d> points,
                    const std::function<imu::Reading(double)>& ideal) {
  Sim s;
  s.motion = std::move(motion);
  s.points = std::move(points);
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> n01(0, 1);
  const roft::estimator::ImuNoise kal = roft::estimator::ImuNoise::euroc_kalibr();
  const double dt = 0.005;
  Eigen::Vector3d ba = Eigen::Vector3d::Zero(), bg = Eigen::Vector3d::Zero();
  if (o.imu_noise) {
    ba = o.ba0;
    bg = o.bg0;
  }
  for (int k = 0; k * dt <= o.duration + 0.1; ++k) {
    const double t = k * dt;
    imu::Reading r = ideal(t);
    r.acc += ba;
    r.gyr += bg;
    s.ba.push_back(ba);
    s.bg.push_back(bg);
    if (o.imu_noise) {
      const Eigen::Vector3d na(n01(rng), n01(rng), n01(rng)), ng(n01(rng), n01(rng), n01(rng));
      r.acc += kal.acc_n / std::sqrt(dt) * na;
      r.gyr += kal.gyr_n / std::sqrt(dt) * ng;
      ba += kal.acc_w * std::sqrt(dt) * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      bg += kal.gyr_w * std::sqrt(dt) * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    }
    s.imu.push_back({static_cast<std::int64_t>(std::llround(t * 1e9)), r.gyr, r.acc});
  }
  std::normal_distribution<double> npx(0, 1.0);
  std::vector<Eigen::Vector2d> prev_xy(s.points.size());
  std::vector<int> count(s.points.size(), 0), track_id(s.points.size(), -1);
  std::vector<int> order(s.points.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  const double fdt = 0.05;
  for (int f = 0; 0.0025 + f * fdt <= o.duration; ++f) {
    const double t = 0.0025 + f * fdt;  // between IMU samples: exercises the interpolation
    const imu::State st = s.motion(t);
    Eigen::Isometry3d T_w_b = Eigen::Isometry3d::Identity();
    T_w_b.linear() = st.q_w_b.toRotationMatrix();
    T_w_b.translation() = st.p_w_b;
    const Eigen::Isometry3d T_c_w = (T_w_b * s.T_b_c).inverse();
    std::vector<Eigen::Vector2d> uv_true(s.points.size());
    std::vector<char> visible(s.points.size(), 0);
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      const Eigen::Vector3d pc = T_c_w * s.points[i];
      if (pc.z() <= o.min_depth) continue;
      const Eigen::Vector2d uv(kFx * pc.x() / pc.z() + kCx, kFy * pc.y() / pc.z() + kCy);
      if (uv.x() >= 0 && uv.x() < kWidth && uv.y() >= 0 && uv.y() < kHeight) {
        visible[i] = 1;
        uv_true[i] = uv;
      }
    }
    // Continuing tracks first, then new points in a fixed random order, as a tracker would.
    std::vector<std::size_t> chosen;
    for (std::size_t i = 0; i < s.points.size(); ++i)
      if (visible[i] && count[i] > 0) chosen.push_back(i);
    if (o.max_features > 0 && static_cast<int>(chosen.size()) > o.max_features) chosen.resize(static_cast<std::size_t>(o.max_features));
    const std::size_t kept = chosen.size();
    for (int idx : order) {
      if (o.max_features > 0 && static_cast<int>(chosen.size()) >= o.max_features) break;
      const std::size_t i = static_cast<std::size_t>(idx);
      if (!visible[i] || count[i] > 0) continue;
      bool far = true;
      if (o.min_distance_px > 0)
        for (std::size_t c : chosen)
          if ((uv_true[c] - uv_true[i]).norm() < o.min_distance_px) {
            far = false;
            break;
          }
      if (far) chosen.push_back(i);
    }
    std::vector<char> in(s.points.size(), 0);
    for (std::size_t c : chosen) in[c] = 1;
    for (std::size_t i = 0; i < s.points.size(); ++i)
      if (!in[i]) count[i] = 0;
    (void)kept;
    std::sort(chosen.begin(), chosen.end());
    roft::frontend::FeatureFrame fr;
    fr.timestamp_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
    for (std::size_t i : chosen) {
      Eigen::Vector2d uv = uv_true[i];
      if (o.pixel_noise > 0) uv += o.pixel_noise * Eigen::Vector2d(npx(rng), npx(rng));
      roft::frontend::FeatureObservation ob;
      if (count[i] == 0) {
        track_id[i] = static_cast<int>(s.track_point.size());
        s.track_point.push_back(i);
      }
      ob.id = track_id[i];
      ob.uv = uv;
      ob.xyz1 = Eigen::Vector3d((uv.x() - kCx) / kFx, (uv.y() - kCy) / kFy, 1.0);
      ob.track_count = ++count[i];
      if (count[i] > 1) ob.velocity = (ob.xyz1.head<2>() - prev_xy[i]) / fdt;
      prev_xy[i] = ob.xyz1.head<2>();
      fr.features.push_back(ob);
    }
    s.frames.push_back(std::move(fr));
  }
  return s;
}

/// The analytic trajectory of imu_synthetic.hpp over the slab of points (the original test scene).
inline Sim make_analytic_sim(const SimOptions& o) {
  const imu::Trajectory traj;
  const Eigen::Vector3d g_w(0, 0, -9.81007);
  return make_sim(o, analytic_motion(traj), slab_points(o.seed), [traj, g_w](double t) { return traj.imu(t, g_w); });
}

/// Umeyama/Kabsch: R, t (and s if with_scale) minimizing |s R est + t - truth|.
struct Alignment {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double s = 1;
  double rmse = 0;
};
inline Alignment align(const std::vector<Eigen::Vector3d>& est, const std::vector<Eigen::Vector3d>& gt,
                       bool with_scale) {
  Alignment a;
  const std::size_t n = est.size();
  Eigen::Vector3d me = Eigen::Vector3d::Zero(), mg = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) me += est[i], mg += gt[i];
  me /= static_cast<double>(n);
  mg /= static_cast<double>(n);
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  double var = 0;
  for (std::size_t i = 0; i < n; ++i) {
    C += (gt[i] - mg) * (est[i] - me).transpose();
    var += (est[i] - me).squaredNorm();
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) S(2, 2) = -1;
  a.R = svd.matrixU() * S * svd.matrixV().transpose();
  if (with_scale) a.s = (svd.singularValues().asDiagonal() * S).trace() / var;
  a.t = mg - a.s * a.R * me;
  double sq = 0;
  for (std::size_t i = 0; i < n; ++i) sq += (a.s * a.R * est[i] + a.t - gt[i]).squaredNorm();
  a.rmse = std::sqrt(sq / static_cast<double>(n));
  return a;
}

/// The angle [deg] between the gravity directions of two body orientations (yaw-free).
inline double gravity_angle_deg(const Eigen::Quaterniond& q_w_b_est, const Eigen::Quaterniond& q_w_b_true) {
  const Eigen::Vector3d a = q_w_b_est.conjugate() * Eigen::Vector3d(0, 0, -1);
  const Eigen::Vector3d b = q_w_b_true.conjugate() * Eigen::Vector3d(0, 0, -1);
  return std::acos(std::clamp(a.dot(b), -1.0, 1.0)) * 180.0 / M_PI;
}

/// The first initialization's own result against the truth (any estimator with last_alignment(), an
/// AlignmentResult, and last_alignment_frames(), its frames' stamps).
struct InitQuality {
  double scale_err = 0;    // Sim3 scale of the aligned body positions onto the truth, minus 1
  double shape_rmse = 0;   // m, the RMSE left after that Sim3 alignment
  double gravity_deg = 0;  // gravity direction in body frame 0 vs the truth
};

template <class Estimator>
InitQuality init_quality(const Estimator& est, const Sim& s) {
  const auto& ar = est.last_alignment();
  const auto& t = est.last_alignment_frames();
  std::vector<Eigen::Vector3d> pe, pt;
  for (std::size_t k = 0; k < t.size() && k < ar.p_l_b.size(); ++k) {
    pe.push_back(ar.p_l_b[k]);
    pt.push_back(s.motion(1e-9 * static_cast<double>(t[k])).p_w_b);
  }
  const Alignment a = align(pe, pt, true);
  const Eigen::Vector3d g_b0 = (ar.q_l_b[0].conjugate() * ar.g_l).normalized();
  const Eigen::Vector3d g_b0_true = s.motion(1e-9 * static_cast<double>(t[0])).q_w_b.conjugate() * Eigen::Vector3d(0, 0, -1);
  return {a.s - 1.0, a.rmse, std::acos(std::clamp(g_b0.dot(g_b0_true), -1.0, 1.0)) * 180.0 / M_PI};
}

/// The window's states against the truth: frames 0 .. frame_count() - 1 (right after add_frame returned
/// the initialization frame's state, the initialization window after its first optimization, VINS-Mono's
/// solveOdometry in the same call, less the frame the slide removed). The same measures as
/// init_quality: the Sim3 scale of the positions, the RMSE after it, gravity in body frame 0 (here
/// the window's frame 0 after the slide, one frame later than init_quality's).
template <class Estimator>
InitQuality window_quality(const Estimator& est, const Sim& s) {
  std::vector<Eigen::Vector3d> pe, pt;
  for (int k = 0; k < est.frame_count(); ++k) {
    pe.push_back(est.state(k).p_w_b);
    pt.push_back(s.motion(1e-9 * static_cast<double>(est.state(k).t_ns)).p_w_b);
  }
  const Alignment a = align(pe, pt, true);
  return {a.s - 1.0, a.rmse,
          gravity_angle_deg(est.state(0).q_w_b, s.motion(1e-9 * static_cast<double>(est.state(0).t_ns)).q_w_b)};
}

}  // namespace roft::test::window
