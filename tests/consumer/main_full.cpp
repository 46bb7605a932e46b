// A whole-pipeline user of the installed package: the window and the odometry (Ceres), and a
// camera on ceres::Jet whose automatic derivative matches the model's analytic Jacobian.
#include <ceres/jet.h>

#include <cmath>
#include <cstdio>

#include <roft/camera/pinhole_radtan.hpp>
#include <roft/estimator/sliding_window.hpp>
#include <roft/pipeline/odometry.hpp>

int main() {
  using J = ceres::Jet<double, 3>;
  const roft::camera::PinholeRadtan<double> cam(752, 480, 458.654, 457.296, 367.215, 248.375, -0.2834, 0.0739, 1.9e-4, 1.8e-5);
  const Eigen::Vector3d p(0.3, -0.2, 2.0);
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> J_p;
  if (!cam.project(p, uv, &J_p)) return 1;
  const auto cam_j = cam.cast<J>();
  Eigen::Matrix<J, 3, 1> pj;
  for (int i = 0; i < 3; ++i) pj[i] = J(p[i], i);
  Eigen::Matrix<J, 2, 1> uvj;
  if (!cam_j.project(pj, uvj)) return 1;
  double worst = 0;
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) worst = std::fmax(worst, std::abs(uvj[r].v[c] - J_p(r, c)));
  std::printf("pixel (%.3f, %.3f); Jet against analytic Jacobian: %.2e\n", uv.x(), uv.y(), worst);
  return worst < 1e-9 ? 0 : 1;
}
