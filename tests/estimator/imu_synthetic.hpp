// tests/estimator/imu_synthetic.hpp — an analytic body trajectory and its noise-free IMU, for the
// preintegration and IMU factor tests.
//
// Position: sinusoids of 0.8-1.5 m at 0.2-0.45 Hz. Orientation: ZYX Euler angles
// R_w_b = Rz(ψ) Ry(θ) Rx(φ), each a sinusoid of 0.3-0.6 rad at 0.25-0.5 Hz, so |ω| reaches about
// 1.5 rad/s and |a| about 4 m/s². Derivatives are analytic:
//   ω_b = (Ry Rx)ᵀ ψ̇ e_z + Rxᵀ θ̇ e_y + φ̇ e_x           (Ṙ = R [ω_b]×)
//   acc_b = R_w_bᵀ (p̈_w - g_w) + ba,   gyr_b = ω_b + bg   (what an IMU with biases ba, bg reads)
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <random>

namespace roft::test::imu {

inline constexpr double kTwoPi = 6.283185307179586;

struct State {
  double t = 0;
  Eigen::Vector3d p_w_b, v_w, a_w;  // m, m/s, m/s²
  Eigen::Quaterniond q_w_b;
  Eigen::Vector3d w_b;  // body angular rate, rad/s
};

struct Reading {
  Eigen::Vector3d acc, gyr;
};

/// The analytic trajectory of the header's top.
struct Trajectory {
  // x(t) = A sin(2π f t + φ0) per axis.
  Eigen::Vector3d pos_amp{1.5, 1.0, 0.8}, pos_freq{0.2, 0.3, 0.45}, pos_phase{0.0, 0.7, 1.9};
  Eigen::Vector3d ang_amp{0.6, 0.4, 0.3}, ang_freq{0.25, 0.4, 0.5}, ang_phase{0.3, 1.1, 2.0};  // yaw, pitch, roll

  static void sinusoid(double A, double f, double ph, double t, double& x, double& dx, double& ddx) {
    const double w = kTwoPi * f, s = std::sin(w * t + ph), c = std::cos(w * t + ph);
    x = A * s;
    dx = A * w * c;
    ddx = -A * w * w * s;
  }

  State at(double t) const {
    State st;
    st.t = t;
    for (int k = 0; k < 3; ++k) sinusoid(pos_amp[k], pos_freq[k], pos_phase[k], t, st.p_w_b[k], st.v_w[k], st.a_w[k]);
    double e[3], de[3], dde[3];
    for (int k = 0; k < 3; ++k) sinusoid(ang_amp[k], ang_freq[k], ang_phase[k], t, e[k], de[k], dde[k]);
    const Eigen::AngleAxisd Rz(e[0], Eigen::Vector3d::UnitZ()), Ry(e[1], Eigen::Vector3d::UnitY()),
        Rx(e[2], Eigen::Vector3d::UnitX());
    st.q_w_b = Eigen::Quaterniond(Rz * Ry * Rx).normalized();
    const Eigen::Matrix3d RyRx = (Ry * Rx).toRotationMatrix(), Rxm = Rx.toRotationMatrix();
    st.w_b = RyRx.transpose() * Eigen::Vector3d(0, 0, de[0]) + Rxm.transpose() * Eigen::Vector3d(0, de[1], 0) +
             Eigen::Vector3d(de[2], 0, 0);
    return st;
  }

  /// What an ideal IMU with biases ba, bg reads at t, gravity g_w.
  Reading imu(double t, const Eigen::Vector3d& g_w, const Eigen::Vector3d& ba = Eigen::Vector3d::Zero(),
              const Eigen::Vector3d& bg = Eigen::Vector3d::Zero()) const {
    const State st = at(t);
    return {st.q_w_b.toRotationMatrix().transpose() * (st.a_w - g_w) + ba, st.w_b + bg};
  }
};

inline Eigen::Quaterniond random_quaternion(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized();
}

inline Eigen::Vector3d random_vector(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return scale * Eigen::Vector3d(u(rng), u(rng), u(rng));
}

}  // namespace roft::test::imu
