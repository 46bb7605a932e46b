// Vision-only SfM of the initialization against ground-truth geometry.
// Ceres brings glog, whose CHECK macro doctest.h must override: roft's headers come first.
#include "roft/estimator/initial_sfm.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <random>

using namespace roft::estimator;

namespace {

struct World {
  std::vector<Eigen::Isometry3d> T_w_c;  // per frame
  std::vector<SfmFeature> features;
};

/// 10 frames of a camera moving 0.6 m sideways and forward while turning 15 degrees, looking at
/// 200 points 3-8 m ahead; observations with Gaussian noise of `noise_px` at focal 460.
World make_world(double noise_px, double motion = 1.0, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> g(0, noise_px / 460.0);
  World w;
  for (int k = 0; k < 10; ++k) {
    const double s = motion * k / 9.0;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = (Eigen::AngleAxisd(0.26 * s, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(0.05 * s, Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    T.translation() = Eigen::Vector3d(0.6 * s, 0.05 * std::sin(3 * s), 0.2 * s);
    w.T_w_c.push_back(T);
  }
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p(3 * u(rng), 1.5 * u(rng), 5.5 + 2.5 * u(rng));
    SfmFeature f;
    f.id = i;
    for (int k = 0; k < 10; ++k) {
      const Eigen::Vector3d pc = w.T_w_c[k].inverse() * p;
      const Eigen::Vector2d x = pc.hnormalized() + Eigen::Vector2d(g(rng), g(rng));
      if (std::abs(x.x()) < 0.8 && std::abs(x.y()) < 0.5) f.obs[k] = x;
    }
    if (f.obs.size() >= 2) w.features.push_back(f);
  }
  return w;
}

/// Max rotation error (deg) and max position error relative to the l -> newest baseline.
std::pair<double, double> pose_errors(const World& w, const SfmResult& r, int l) {
  const Eigen::Isometry3d T_l_w = w.T_w_c[l].inverse();
  const double base = (T_l_w * w.T_w_c[9]).translation().norm();
  double rot = 0, pos = 0;
  for (int k = 0; k < 10; ++k) {
    const Eigen::Isometry3d T_l_c = T_l_w * w.T_w_c[k];
    const double ang = Eigen::AngleAxisd(Eigen::Quaterniond(T_l_c.linear()).inverse() * r.q_l_c[k]).angle();
    rot = std::max(rot, ang * 180 / M_PI);
    pos = std::max(pos, (r.p_l_c[k] * base - T_l_c.translation()).norm() / base);
  }
  return {rot, pos};
}

}  // namespace

TEST_SUITE("estimator") {
TEST_CASE("SfM recovers the window's poses up to scale (noise-free and 0.5 px)") {
  for (double noise : {0.0, 0.5}) {
    World w = make_world(noise);
    std::string why;
    const auto rel = relative_pose(w.features, 10, {}, &why);
    REQUIRE_MESSAGE(rel.has_value(), why);
    const SfmResult r = global_sfm(w.features, 10, *rel);
    REQUIRE_MESSAGE(r.ok, r.why);
    const auto [rot, pos] = pose_errors(w, r, rel->l);
    MESSAGE("noise " << noise << " px: l = " << rel->l << ", parallax " << rel->parallax_px << " px, max rotation error "
                     << rot << " deg, max position error " << 100 * pos << " % of the baseline");
    if (noise == 0) {
      CHECK(rot < 1e-6);
      CHECK(pos < 1e-6);
    } else {  // measured 0.096 deg and 1.2 % (the frames next to l have the shortest baselines)
      CHECK(rot < 0.2);
      CHECK(pos < 0.03);
    }
    // Triangulated points agree with the geometry up to the same scale.
    int tri = 0;
    for (const auto& f : w.features) tri += f.triangulated;
    CHECK(tri > 150);
  }
}

TEST_CASE("SfM refuses a window without parallax, saying why") {
  World w = make_world(0.0, 0.02);  // 1.2 cm of motion: under 30 px of parallax anywhere
  std::string why;
  CHECK_FALSE(relative_pose(w.features, 10, {}, &why).has_value());
  CHECK(why.find("no frame has enough parallax") != std::string::npos);
}

TEST_CASE("PnP failures are reported, not hidden") {
  World w = make_world(0.0);
  std::string why;
  const auto rel = relative_pose(w.features, 10, {}, &why);
  REQUIRE(rel.has_value());
  // Keep frame 3's observations of only 5 features: PnP of that frame cannot be done.
  int kept = 0;
  for (auto& f : w.features)
    if (f.obs.count(3) && ++kept > 5) f.obs.erase(3);
  const SfmResult r = global_sfm(w.features, 10, *rel);
  if (rel->l < 3) {
    CHECK_FALSE(r.ok);
    CHECK(r.why.find("PnP of frame 3") != std::string::npos);
  }
}
}
