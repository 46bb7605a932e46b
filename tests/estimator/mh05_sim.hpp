// tests/estimator/mh05_sim.hpp — EuRoC MH_05's real motion as a synthetic run (issue 4's 60 s proof):
// the first 61 s of MH_05_difficult's ground truth (committed at 40 Hz:
// tests/data/estimator/MH_05_gt_61s_40hz.csv; hand-held excitation, a pause, then flight at up to
// 2.3 m/s), fitted by roft::sim's cubic B-spline (knots every 0.05 s), whose exact derivatives give
// the IMU. Points on the walls, floor and ceiling of a room 4 m beyond the trajectory's bounding box
// and 1500 inside it (window_sim.hpp's room_points, seeded by o.seed).
#pragma once

#include <string>
#include <vector>

#include "../test_support.hpp"
#include "roft/io/euroc.hpp"
#include "roft/sim/imu_synthesizer.hpp"
#include "roft/sim/trajectory.hpp"
#include "window_sim.hpp"

namespace roft::test::window {

struct Mh05 {
  roft::sim::Trajectory traj;
  Sim sim;
};

/// The settings of the 60 s proof: at most 150 features per frame, new ones >= 30 px from the tracked
/// ones (VINS-Mono's max_cnt and min_dist), depth >= 0.5 m, 1 px pixel noise, EuRoC's Kalibr IMU
/// densities with biases.
inline SimOptions mh05_options(double duration, unsigned seed) {
  SimOptions o;
  o.duration = duration;
  o.pixel_noise = 1.0;
  o.imu_noise = true;
  o.seed = seed;
  o.max_features = 150;
  o.min_distance_px = 30;
  o.min_depth = 0.5;
  return o;
}

inline Mh05 make_mh05_sim(const SimOptions& o) {
  const std::string csv = roft::test::data_dir() + "/estimator/MH_05_gt_61s_40hz.csv";
  const std::vector<roft::GroundTruthState> gt = roft::io::read_euroc_groundtruth_csv(csv);
  Mh05 m;
  m.traj = roft::sim::Trajectory::fit(gt);
  Eigen::Vector3d lo = gt.front().p_w_b, hi = lo;
  for (const auto& g : gt) lo = lo.cwiseMin(g.p_w_b), hi = hi.cwiseMax(g.p_w_b);
  lo -= Eigen::Vector3d(4, 4, 0);
  lo.z() = 0.0;
  hi += Eigen::Vector3d(4, 4, 3);
  const roft::sim::Trajectory traj = m.traj;
  const double g = 9.81007;
  const auto motion = [traj](double t) {
    const roft::sim::PoseDerivatives d = traj.at(t);
    imu::State s;
    s.t = t;
    s.p_w_b = d.T_w_b.translation();
    s.q_w_b = Eigen::Quaterniond(d.T_w_b.linear());
    s.v_w = d.v_w;
    s.a_w = d.a_w;
    s.w_b = d.w_b;
    return s;
  };
  const auto ideal = [traj, g](double t) {
    const roft::ImuSample s = roft::sim::ideal_imu(traj, t, g);
    return imu::Reading{s.acc, s.gyro};
  };
  m.sim = make_sim(o, motion, room_points(lo, hi, 3.0, 1500, o.seed), ideal);
  return m;
}

}  // namespace roft::test::window
