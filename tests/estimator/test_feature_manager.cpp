// FeatureManager: VINS-Mono's keyframe decision on synthetic tracks (parallax above/below 10 px at focal
// 460, the frame pair it looks at, forced keyframes), DLT triangulation against ground-truth points
// (noise-free and with 1 px noise, against the first-order covariance), depth checks, the inverse-depth
// vector, and the window bookkeeping when the oldest frame (with depth shift) or the second-newest leaves.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "roft/estimator/feature_manager.hpp"

using namespace roft;
using estimator::DepthStatus;
using estimator::FeatureManager;
using Decision = estimator::KeyframeDecision;

namespace {

constexpr double kFocal = 460.0;

frontend::FeatureObservation obs(int id, const Eigen::Vector2d& xy, int track_count = 1) {
  frontend::FeatureObservation f;
  f.id = id;
  f.xyz1 = Eigen::Vector3d(xy.x(), xy.y(), 1.0);
  f.uv = kFocal * xy + Eigen::Vector2d(376, 240);
  f.track_count = track_count;
  return f;
}

// A frame with features ids [first, first + count) at base positions spread on the plane, shifted by
// `shift_px` pixels (at focal 460) along x.
frontend::FeatureFrame shifted_frame(int first, int count, double shift_px, std::int64_t t_ns = 0) {
  frontend::FeatureFrame f;
  f.timestamp_ns = t_ns;
  for (int k = 0; k < count; ++k) {
    const int id = first + k;
    const Eigen::Vector2d base(-0.4 + 0.8 * ((id * 37) % 100) / 100.0, -0.3 + 0.6 * ((id * 53) % 100) / 100.0);
    f.features.push_back(obs(id, base + Eigen::Vector2d(shift_px / kFocal, 0)));
  }
  return f;
}

// Ground truth for the triangulation tests: body poses along a sideways arc with rotation, EuRoC cam0's
// extrinsic, points in front of the first camera.
struct World {
  std::vector<Eigen::Vector3d> p_w_b;
  std::vector<Eigen::Quaterniond> q_w_b;
  Eigen::Vector3d p_b_c;
  Eigen::Quaterniond q_b_c;
  std::vector<Eigen::Vector3d> points;  // world

  Eigen::Matrix3d R_w_c(int k) const { return (q_w_b[static_cast<std::size_t>(k)] * q_b_c).toRotationMatrix(); }
  Eigen::Vector3d p_w_c(int k) const {
    return p_w_b[static_cast<std::size_t>(k)] + q_w_b[static_cast<std::size_t>(k)] * p_b_c;
  }
  Eigen::Vector3d in_camera(int k, const Eigen::Vector3d& X) const { return R_w_c(k).transpose() * (X - p_w_c(k)); }
  estimator::CameraPose camera(int k) const { return {R_w_c(k), p_w_c(k)}; }
};

World make_world(int frames, int n_points, std::mt19937& rng, double step = 0.08) {
  World w;
  Eigen::Matrix3d R;
  R << 0.0148655429818, -0.999880929698, 0.00414029679422, 0.999557249008, 0.0149672133247, 0.025715529948,
      -0.0257744366974, 0.00375618835797, 0.999660727178;
  w.q_b_c = Eigen::Quaterniond(R).normalized();
  w.p_b_c = Eigen::Vector3d(-0.0216401454975, -0.064676986768, 0.00981073058949);
  for (int k = 0; k < frames; ++k) {
    w.p_w_b.emplace_back(step * k, 0.02 * std::sin(k), 0.01 * k);
    w.q_w_b.push_back(Eigen::Quaterniond(Eigen::AngleAxisd(0.03 * k, Eigen::Vector3d(0.2, 1, 0.1).normalized())));
  }
  std::uniform_real_distribution<double> u(-0.5, 0.5), depth(2, 10);
  while (static_cast<int>(w.points.size()) < n_points) {
    const double z = depth(rng);
    const Eigen::Vector3d Xc(u(rng) * z, u(rng) * z, z);
    const Eigen::Vector3d X = w.R_w_c(0) * Xc + w.p_w_c(0);
    bool ok = true;
    for (int k = 0; k < frames; ++k) ok = ok && w.in_camera(k, X).z() > 1.0;
    if (ok) w.points.push_back(X);
  }
  return w;
}

// The frame k of the world: every point seen, with optional normalized-plane noise.
frontend::FeatureFrame world_frame(const World& w, int k, double noise, std::mt19937& rng, int first_id = 0) {
  std::normal_distribution<double> n(0, 1);
  frontend::FeatureFrame f;
  for (std::size_t i = 0; i < w.points.size(); ++i) {
    const Eigen::Vector3d Xc = w.in_camera(k, w.points[i]);
    f.features.push_back(obs(first_id + static_cast<int>(i), Xc.head<2>() / Xc.z() + noise * Eigen::Vector2d(n(rng), n(rng))));
  }
  return f;
}

}  // namespace

TEST_SUITE("estimator") {
  TEST_CASE("feature manager: keyframe by mean parallax between the third- and second-newest frames") {
    for (const double px : {12.0, 10.05, 9.95, 3.0}) {
      FeatureManager<10> fm;
      CHECK(fm.add_frame(0, shifted_frame(0, 50, 0), 0.0));
      CHECK(fm.last_decision().reason == Decision::Reason::FirstFrames);
      CHECK(fm.add_frame(1, shifted_frame(0, 50, px), 0.0));
      // Frame 2 moves a lot: it must not matter, the test looks at frames 0 and 1.
      const bool kf = fm.add_frame(2, shifted_frame(0, 50, px + 40), 0.0);
      const Decision& d = fm.last_decision();
      CHECK(d.tracked == 50);
      CHECK(d.parallax_count == 50);
      CHECK(d.mean_parallax_px == doctest::Approx(px).epsilon(1e-9));
      CHECK(kf == (px > 10.0));
      CHECK(d.reason == (px > 10.0 ? Decision::Reason::Parallax : Decision::Reason::LowParallax));
    }
    // Mixed parallax: the mean over the common features decides (30 at 4 px, 20 at 20 px: mean 10.4 px).
    FeatureManager<10> fm;
    fm.add_frame(0, shifted_frame(0, 50, 0), 0.0);
    frontend::FeatureFrame f1 = shifted_frame(0, 30, 4.0), f1b = shifted_frame(30, 20, 20.0);
    f1.features.insert(f1.features.end(), f1b.features.begin(), f1b.features.end());
    fm.add_frame(1, f1, 0.0);
    CHECK(fm.add_frame(2, shifted_frame(0, 50, 0), 0.0));
    CHECK(fm.last_decision().mean_parallax_px == doctest::Approx(10.4).epsilon(1e-9));
    // Features new in frame 2 do not enter the parallax, and one lost in frame 1 neither.
    FeatureManager<10> fm2;
    fm2.add_frame(0, shifted_frame(0, 60, 0), 0.0);
    fm2.add_frame(1, shifted_frame(0, 40, 2.0), 0.0);
    CHECK_FALSE(fm2.add_frame(2, shifted_frame(0, 70, 30.0), 0.0));
    CHECK(fm2.last_decision().parallax_count == 40);
    CHECK(fm2.last_decision().new_features == 30);
    CHECK(fm2.last_decision().mean_parallax_px == doctest::Approx(2.0).epsilon(1e-9));
  }

  TEST_CASE("feature manager: forced keyframes (few tracked, no common features, VINS-Fusion options)") {
    for (const int n : {19, 20}) {
      FeatureManager<10> fm;
      fm.add_frame(0, shifted_frame(0, n, 0), 0.0);
      fm.add_frame(1, shifted_frame(0, n, 1.0), 0.0);
      const bool kf = fm.add_frame(2, shifted_frame(0, n, 2.0), 0.0);  // 1 px of parallax
      CHECK(kf == (n < 20));
      CHECK(fm.last_decision().reason == (n < 20 ? Decision::Reason::FewTracked : Decision::Reason::LowParallax));
    }
    // 25 features tracked into frame 3 but none of them was in frame 1: nothing to measure, keyframe.
    {
      FeatureManager<10> fm;
      fm.add_frame(0, shifted_frame(0, 30, 0), 0.0);
      fm.add_frame(1, shifted_frame(0, 30, 0), 0.0);
      fm.add_frame(2, shifted_frame(100, 25, 0), 0.0);
      CHECK(fm.add_frame(3, shifted_frame(100, 25, 0.5), 0.0));
      CHECK(fm.last_decision().reason == Decision::Reason::NoCommonFeatures);
    }
    // VINS-Fusion's triggers: fewer than 40 tracks of >= 4 observations; more new than half the tracked.
    {
      estimator::FeatureManagerOptions o;
      o.min_long_tracks = 40;
      FeatureManager<10> fm(o);
      for (int k = 0; k < 3; ++k) fm.add_frame(k, shifted_frame(0, 50, 0.1 * k), 0.0);
      CHECK_FALSE(fm.add_frame(3, shifted_frame(0, 50, 0.3), 0.0));  // 50 tracks of 4 observations: long enough...
      CHECK(fm.last_decision().long_tracks == 50);
      CHECK(fm.last_decision().reason == Decision::Reason::LowParallax);
      CHECK_FALSE(fm.last_decision().keyframe);
      FeatureManager<10> fm2(o);
      for (int k = 0; k < 3; ++k) fm2.add_frame(k, shifted_frame(0, 50, 0.1 * k), 0.0);
      CHECK(fm2.last_decision().long_tracks == 0);
      CHECK(fm2.last_decision().reason == Decision::Reason::FewLongTracks);  // ...in frame 2 they had 3
    }
    {
      estimator::FeatureManagerOptions o;
      o.max_new_ratio = 0.5;
      FeatureManager<10> fm(o);
      fm.add_frame(0, shifted_frame(0, 40, 0), 0.0);
      fm.add_frame(1, shifted_frame(0, 40, 0.1), 0.0);
      CHECK(fm.add_frame(2, shifted_frame(0, 61, 0.2), 0.0));  // 21 new > 0.5 x 40 tracked
      CHECK(fm.last_decision().reason == Decision::Reason::ManyNew);
    }
  }

  TEST_CASE("feature manager: observations, restarted tracks and bad input") {
    FeatureManager<10> fm;
    frontend::FeatureFrame f = shifted_frame(0, 3, 0);
    f.features[1].velocity = Eigen::Vector2d(0.5, -0.25);
    fm.add_frame(0, f, 0.004);
    const estimator::FeatureTrack& t = fm.track(1);
    CHECK(t.start_frame == 0);
    CHECK(t.end_frame() == 0);
    CHECK(t.observations[0].velocity == Eigen::Vector2d(0.5, -0.25));
    CHECK(t.observations[0].td == 0.004);
    CHECK(t.observations[0].uv == f.features[1].uv);
    CHECK(t.status == DepthStatus::None);
    // Feature 2 skips frame 1 and comes back in frame 2: a new track.
    fm.add_frame(1, shifted_frame(0, 2, 0), 0.0);
    fm.add_frame(2, shifted_frame(0, 3, 0), 0.0);
    CHECK(fm.last_decision().restarted == 1);
    CHECK(fm.track(2).start_frame == 2);
    CHECK(fm.track(0).observations.size() == 3);
    frontend::FeatureFrame dup = shifted_frame(0, 2, 0);
    dup.features.push_back(dup.features[0]);
    CHECK_THROWS_AS(fm.add_frame(3, dup, 0.0), Error);
    CHECK_THROWS_AS(fm.add_frame(11, shifted_frame(0, 2, 0), 0.0), Error);
    CHECK_THROWS_AS(fm.add_frame(-1, shifted_frame(0, 2, 0), 0.0), Error);
    CHECK_THROWS_AS((void)fm.track(99), Error);
    CHECK(fm.size() == 3);
    fm.clear();
    CHECK(fm.size() == 0);
    CHECK(fm.solvable_count() == 0);
    CHECK(fm.inverse_depths().size() == 0);
  }

  TEST_CASE("feature manager: restart_tracks_at (tracks across a gap the estimator does not trust)") {
    FeatureManager<10> fm;
    fm.add_frame(0, shifted_frame(0, 4, 0), 0.0);
    fm.add_frame(1, shifted_frame(0, 4, 5), 0.0);
    frontend::FeatureFrame f2 = shifted_frame(0, 3, 10);  // ids 0-2 tracked on, 3 ends in frame 1
    f2.features.push_back(obs(7, Eigen::Vector2d(0.1, 0.1)));  // new in frame 2
    fm.add_frame(2, f2, 0.001);
    CHECK(fm.last_decision().tracked == 3);
    CHECK(fm.restart_tracks_at(2) == 3);  // 0-2; not 3 (not in frame 2), not 7 (starts there)
    for (int id : {0, 1, 2}) {
      const estimator::FeatureTrack& t = fm.track(id);
      CHECK(t.start_frame == 2);
      REQUIRE(t.observations.size() == 1);
      CHECK(t.observations[0].point == f2.features[static_cast<std::size_t>(id)].xyz1);
      CHECK(t.observations[0].td == 0.001);
      CHECK_FALSE(t.has_depth());
      CHECK(t.status == DepthStatus::None);
    }
    CHECK(fm.track(3).observations.size() == 2);
    CHECK(fm.track(3).start_frame == 0);
    CHECK(fm.track(7).start_frame == 2);
    CHECK(fm.restart_tracks_at(2) == 0);  // nothing left that began before frame 2
    CHECK(fm.size() == 5);
  }

  TEST_CASE("feature manager: triangulation accuracy against ground truth (noise-free and 1 px)") {
    std::mt19937 rng(3);
    const int frames = 6;
    const World w = make_world(frames, 300, rng);
    // Noise-free.
    {
      FeatureManager<10> fm;
      for (int k = 0; k < frames; ++k) fm.add_frame(k, world_frame(w, k, 0.0, rng), 0.0);
      const estimator::TriangulationStats s = fm.triangulate(w.p_w_b, w.q_w_b, w.p_b_c, w.q_b_c);
      CHECK(s.attempted == 300);
      CHECK(s.triangulated == 300);
      double worst = 0;
      for (std::size_t i = 0; i < w.points.size(); ++i) {
        const estimator::FeatureTrack& t = fm.track(static_cast<int>(i));
        CHECK(t.status == DepthStatus::Triangulated);
        const Eigen::Vector3d X = w.R_w_c(0) * (t.depth * t.observations[0].point) + w.p_w_c(0);
        worst = std::max(worst, (X - w.points[i]).norm() / w.points[i].norm());
      }
      std::printf("  triangulation, noise-free, 6 frames: max relative 3-D error %.3g over 300 points\n", worst);
      CHECK(worst <= 1e-9);
      CHECK(fm.optimized_ids().size() == 300);
      CHECK(fm.inverse_depths().size() == 300);
    }
    // 1 px of noise (σ = 1/460 on the normalized plane). The DLT is close to the maximum-likelihood
    // estimate here, so the error of its point follows the first-order covariance C = σ² (Jᵀ J)⁻¹ of the
    // point given the observations: the mean normalized squared error (NEES) eᵀ C⁻¹ e is about 3 (χ² with
    // 3 degrees of freedom). The manager keeps the DLT point's depth z in the anchor camera (the point is
    // then taken along the observed anchor ray): its squared error over C_zz averages about 1.
    {
      const double sigma = 1.0 / kFocal;
      FeatureManager<10> fm;
      for (int k = 0; k < frames; ++k) fm.add_frame(k, world_frame(w, k, sigma, rng), 0.0);
      fm.triangulate(w.p_w_b, w.q_w_b, w.p_b_c, w.q_b_c);
      double nees = 0, nees_z = 0, worst_same = 0;
      std::vector<double> rel;
      int defaults = 0;
      const Eigen::Matrix3d R0 = w.R_w_c(0);
      for (std::size_t i = 0; i < w.points.size(); ++i) {
        const estimator::FeatureTrack& t = fm.track(static_cast<int>(i));
        defaults += t.status == DepthStatus::DefaultDepth;
        std::vector<Eigen::Vector3d> rays, t_rel;
        std::vector<Eigen::Matrix3d> R_rel;
        Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
        for (int k = 0; k < frames; ++k) {
          rays.push_back(t.at(k).point);
          R_rel.push_back(R0.transpose() * w.R_w_c(k));
          t_rel.push_back(R0.transpose() * (w.p_w_c(k) - w.p_w_c(0)));
          const Eigen::Vector3d Xc = w.in_camera(k, w.points[i]);
          Eigen::Matrix<double, 2, 3> J;
          J << 1 / Xc.z(), 0, -Xc.x() / (Xc.z() * Xc.z()), 0, 1 / Xc.z(), -Xc.y() / (Xc.z() * Xc.z());
          J = J * w.R_w_c(k).transpose();
          JtJ += J.transpose() * J;
        }
        const estimator::TriangulatedPoint X = estimator::triangulate_dlt(rays, R_rel, t_rel);
        REQUIRE(X.valid);
        worst_same = std::max(worst_same, std::abs(X.point.z() - t.depth) / t.depth);
        const Eigen::Vector3d e = R0 * X.point + w.p_w_c(0) - w.points[i];
        const Eigen::Matrix3d C = sigma * sigma * JtJ.inverse();
        nees += e.dot(C.inverse() * e);
        const Eigen::Vector3d e0 = R0.transpose() * e;  // in the anchor camera
        nees_z += e0.z() * e0.z() / (R0.transpose() * C * R0)(2, 2);
        rel.push_back(std::abs(e0.z()) / w.in_camera(0, w.points[i]).z());
      }
      const double n = static_cast<double>(w.points.size());
      nees /= n;
      nees_z /= n;
      std::sort(rel.begin(), rel.end());
      std::printf("  triangulation, 1 px noise, 6 frames over 0.4 m, depth 2-10 m: NEES %.3f (3 expected), depth %.3f "
                  "(1 expected); relative depth error median %.3g, max %.3g; %d default depths\n",
                  nees, nees_z, rel[rel.size() / 2], rel.back(), defaults);
      CHECK(worst_same <= 1e-12);  // the manager's depth is the DLT's
      CHECK(defaults == 0);
      // 300 points: the mean of χ²₃ has standard deviation 0.14, of χ²₁ 0.08 (heavier tails in practice).
      CHECK(nees >= 2.4);
      CHECK(nees <= 3.8);
      CHECK(nees_z >= 0.7);
      CHECK(nees_z <= 1.4);
      CHECK(rel[rel.size() / 2] <= 0.03);
    }
  }

  TEST_CASE("feature manager: depth checks reject points behind a camera and at infinity") {
    using estimator::triangulate_dlt;
    const std::vector<Eigen::Matrix3d> R = {Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity()};
    const std::vector<Eigen::Vector3d> t = {Eigen::Vector3d::Zero(), Eigen::Vector3d(0.5, 0, 0)};
    auto rays_of = [&](const Eigen::Vector3d& X) {
      std::vector<Eigen::Vector3d> r;
      for (std::size_t k = 0; k < 2; ++k) {
        const Eigen::Vector3d Xk = R[k].transpose() * (X - t[k]);
        r.push_back(Xk / Xk.z());  // what a camera reports: the normalized point, z = 1 whichever side
      }
      return r;
    };
    const auto good = triangulate_dlt(rays_of({0.2, 0.1, 4.0}), R, t);
    CHECK(good.valid);
    CHECK((good.point - Eigen::Vector3d(0.2, 0.1, 4.0)).norm() <= 1e-12);
    const auto behind = triangulate_dlt(rays_of({0.2, 0.1, -4.0}), R, t);  // behind both cameras
    CHECK_FALSE(behind.valid);
    CHECK(behind.point.z() == doctest::Approx(-4.0).epsilon(1e-9));
    // In front of camera 0, behind camera 1 (camera 1 is 3 m ahead, looking the same way).
    const std::vector<Eigen::Vector3d> t2 = {Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0.3, 3.0)};
    std::vector<Eigen::Vector3d> r2 = {Eigen::Vector3d(0.05, 0.02, 1), Eigen::Vector3d::Zero()};
    const Eigen::Vector3d X2 = 2.0 * r2[0];
    r2[1] = (X2 - t2[1]) / (X2 - t2[1]).z();
    const auto behind1 = triangulate_dlt(r2, R, t2);
    CHECK_FALSE(behind1.valid);
    CHECK(behind1.why.find("behind observing camera 1") != std::string::npos);
    // Too close and too far.
    CHECK_FALSE(triangulate_dlt(rays_of({0, 0, 0.05}), R, t).valid);
    CHECK_FALSE(triangulate_dlt(rays_of({0, 0, 50}), R, t, 0.1, 20.0).valid);
    // No baseline: the point is at infinity.
    const std::vector<Eigen::Vector3d> t0 = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    const auto inf = triangulate_dlt(std::vector<Eigen::Vector3d>{{0.1, 0, 1}, {0.1, 0, 1}}, R, t0);
    CHECK_FALSE(inf.valid);
    CHECK_THROWS_AS(triangulate_dlt(rays_of({0, 0, 4}), R, std::vector<Eigen::Vector3d>{t[0]}), Error);

    // In the manager: VINS-Mono's fallback to init_depth, or rejection (left out of the optimizer).
    for (const bool fallback : {true, false}) {
      estimator::FeatureManagerOptions o;
      o.fallback_to_init_depth = fallback;
      FeatureManager<10> fm(o);
      const std::vector<Eigen::Vector3d> p = {Eigen::Vector3d::Zero(), Eigen::Vector3d(0.5, 0, 0)};
      const std::vector<Eigen::Quaterniond> q(2, Eigen::Quaterniond::Identity());
      for (int k = 0; k < 2; ++k) {
        frontend::FeatureFrame f;
        for (int id = 0; id < 2; ++id) {
          const Eigen::Vector3d X = id == 0 ? Eigen::Vector3d(0.2, 0.1, 4.0) : Eigen::Vector3d(0.2, 0.1, -4.0);
          const Eigen::Vector3d Xk = X - p[static_cast<std::size_t>(k)];
          f.features.push_back(obs(id, Xk.head<2>() / Xk.z()));
        }
        fm.add_frame(k, f, 0.0);
      }
      const auto s = fm.triangulate(p, q, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity());
      CHECK(s.triangulated == 1);
      CHECK(fm.track(0).depth == doctest::Approx(4.0).epsilon(1e-12));
      if (fallback) {
        CHECK(s.default_depth == 1);
        CHECK(fm.track(1).status == DepthStatus::DefaultDepth);
        CHECK(fm.track(1).depth == 5.0);
        CHECK(fm.optimized_ids() == std::vector<int>{0, 1});
      } else {
        CHECK(s.rejected == 1);
        CHECK(fm.track(1).status == DepthStatus::Rejected);
        CHECK_FALSE(fm.track(1).has_depth());
        CHECK(fm.optimized_ids() == std::vector<int>{0});
      }
    }
  }

  TEST_CASE("feature manager: the inverse-depth vector, failures, solvable features") {
    std::mt19937 rng(5);
    const World w = make_world(10, 40, rng);
    FeatureManager<10> fm;
    for (int k = 0; k < 10; ++k) fm.add_frame(k, world_frame(w, k, 0.0, rng), 0.0);
    // Features starting in frames 8 and 9 are not solvable (start_frame < WindowSize - 2 = 8).
    CHECK(FeatureManager<10>::solvable(fm.track(0)));
    fm.triangulate(w.p_w_b, w.q_w_b, w.p_b_c, w.q_b_c);
    const std::vector<int> ids = fm.optimized_ids();
    REQUIRE(ids.size() == 40);
    Eigen::VectorXd inv = fm.inverse_depths();
    for (std::size_t i = 0; i < ids.size(); ++i)
      CHECK(inv[static_cast<Eigen::Index>(i)] == doctest::Approx(1.0 / fm.track(ids[i]).depth).epsilon(1e-15));
    inv[3] = -0.2;   // the optimizer put feature ids[3] behind the camera
    inv[7] *= 1.1;
    const double expected7 = 1.0 / inv[7];
    fm.set_inverse_depths(inv);
    CHECK(fm.track(ids[3]).status == DepthStatus::Failed);
    CHECK(fm.track(ids[7]).status == DepthStatus::Solved);
    CHECK(fm.track(ids[7]).depth == doctest::Approx(expected7).epsilon(1e-15));
    CHECK(fm.remove_failures() == 1);
    CHECK_FALSE(fm.contains(ids[3]));
    CHECK(fm.size() == 39);
    CHECK_THROWS_AS(fm.set_inverse_depths(Eigen::VectorXd::Zero(5)), Error);
    const std::vector<int> gone = {ids[0], 12345};
    CHECK(fm.remove_features(gone) == 1);
    CHECK(fm.size() == 38);
    // A feature born in frame 8 (of 0..10) is not solvable even with 3 observations.
    FeatureManager<10> late;
    for (int k = 8; k <= 10; ++k) late.add_frame(k, shifted_frame(0, 5, k), 0.0);
    CHECK(late.track(0).observations.size() == 3);
    CHECK_FALSE(FeatureManager<10>::solvable(late.track(0)));
    CHECK(late.solvable_count() == 0);
    // Correspondences between two frames.
    CHECK(fm.correspondences(0, 9).size() == 38);
    CHECK(fm.correspondences(2, 5)[0].first == fm.track(fm.optimized_ids()[0]).at(2).point);
  }

  TEST_CASE("feature manager: marginalizing the oldest frame shifts depths and keeps the 3-D points") {
    std::mt19937 rng(9);
    const World w = make_world(11, 60, rng);
    estimator::FeatureManagerOptions keep_point;
    keep_point.reanchor = estimator::FeatureManagerOptions::Reanchor::KeepPoint;
    FeatureManager<10> fm(keep_point);
    // 40 features seen in every frame 0..10, 10 seen only in frames 0-1 (removed with frame 0: one
    // observation left), 10 born in frame 2. About 1 px of noise (1/460 on the normalized plane): the
    // point must be kept even though the new anchor's raw observation is off its ray (VINS-Mono's
    // removeBackShiftDepth would move it onto that ray, by ~1e-3 of its distance).
    for (int k = 0; k <= 10; ++k) {
      frontend::FeatureFrame all = world_frame(w, k, 1.0 / 460, rng), f;
      for (const auto& o : all.features) {
        const bool keep = o.id < 40 || (o.id < 50 && k <= 1) || (o.id >= 50 && k >= 2);
        if (keep) f.features.push_back(o);
      }
      fm.add_frame(k, f, 0.0);
    }
    fm.triangulate(w.p_w_b, w.q_w_b, w.p_b_c, w.q_b_c);
    std::vector<Eigen::Vector3d> before(60);
    for (const auto& [id, t] : fm.tracks()) {
      if (!t.has_depth()) continue;
      before[static_cast<std::size_t>(id)] = w.R_w_c(t.start_frame) * (t.depth * t.observations[0].point) + w.p_w_c(t.start_frame);
    }
    CHECK(fm.track(45).observations.size() == 2);
    const Eigen::Vector3d raw1 = fm.track(0).at(1).point;
    fm.remove_oldest_shift_depth(w.camera(0), w.camera(1));
    // The new anchor ray is the estimated point's bearing, not frame 1's noisy observation.
    CHECK(fm.track(0).observations[0].point.z() == doctest::Approx(1.0));
    CHECK((fm.track(0).observations[0].point - raw1).norm() > 1e-5);
    CHECK(fm.size() == 50);  // 40 + 10 born in frame 2; the 10 two-frame tracks left with one observation
    double worst = 0;
    for (const auto& [id, t] : fm.tracks()) {
      REQUIRE(t.has_depth());
      // After the shift frame k of the window is the old frame k + 1.
      const Eigen::Vector3d X = w.R_w_c(t.start_frame + 1) * (t.depth * t.observations[0].point) + w.p_w_c(t.start_frame + 1);
      worst = std::max(worst, (X - before[static_cast<std::size_t>(id)]).norm() / before[static_cast<std::size_t>(id)].norm());
      if (id < 40) {
        CHECK(t.start_frame == 0);
        CHECK(t.observations.size() == 10);
      } else {
        CHECK(t.start_frame == 1);
      }
    }
    std::printf("  depth shift to the new anchor: max relative change of the 3-D point %.3g\n", worst);
    CHECK(worst <= 1e-9);
    {  // VINS-Mono's rule (Reanchor::KeepDepth, the default): the depth in the new anchor, on its raw observation.
      FeatureManager<10> fv;
      std::mt19937 rng2(5);
      for (int k = 0; k <= 10; ++k) fv.add_frame(k, world_frame(w, k, 1.0 / 460, rng2), 0.0);
      fv.triangulate(w.p_w_b, w.q_w_b, w.p_b_c, w.q_b_c);
      const estimator::FeatureTrack t0 = fv.track(0);
      const Eigen::Vector3d X = w.R_w_c(0) * (t0.depth * t0.observations[0].point) + w.p_w_c(0);
      const double z_new = (w.R_w_c(1).transpose() * (X - w.p_w_c(1))).z();
      const Eigen::Vector3d raw = t0.at(1).point;
      fv.remove_oldest_shift_depth(w.camera(0), w.camera(1));
      CHECK(fv.track(0).observations[0].point == raw);
      CHECK(fv.track(0).depth == doctest::Approx(z_new).epsilon(1e-12));
    }
    // A depth that would come out behind the new anchor falls back to init_depth.
    FeatureManager<10> fm2;
    for (int k = 0; k < 3; ++k) {
      frontend::FeatureFrame f;
      f.features.push_back(obs(0, Eigen::Vector2d::Zero()));
      fm2.add_frame(k, f, 0.0);
    }
    fm2.set_depth(0, 3.0);
    estimator::CameraPose c0, c1;
    c1.p = Eigen::Vector3d(0, 0, 4);  // the new anchor is past the point
    fm2.remove_oldest_shift_depth(c0, c1);
    CHECK(fm2.track(0).depth == 5.0);
    CHECK(fm2.track(0).status == DepthStatus::DefaultDepth);
    // remove_oldest (before initialization): no shift, the anchored depths are forgotten.
    FeatureManager<10> fm3;
    for (int k = 0; k < 3; ++k) fm3.add_frame(k, shifted_frame(0, 4, k), 0.0);
    fm3.add_frame(3, shifted_frame(2, 4, 3), 0.0);
    fm3.set_depth(0, 2.0);
    fm3.remove_oldest();
    CHECK(fm3.track(0).start_frame == 0);
    CHECK(fm3.track(0).observations.size() == 2);
    CHECK_FALSE(fm3.track(0).has_depth());
    CHECK(fm3.track(4).start_frame == 2);
  }

  TEST_CASE("feature manager: dropping the second-newest frame") {
    FeatureManager<10> fm;
    // id 0: frames 0..10; id 1: 0..9 (lost in the newest); id 2: born in 10; id 3: only in 9;
    // id 4: born in 9, seen in 10 (anchored in the removed frame); id 5: 0..8.
    for (int k = 0; k <= 10; ++k) {
      frontend::FeatureFrame f;
      auto add = [&](int id) { f.features.push_back(obs(id, Eigen::Vector2d(0.01 * k + 0.1 * id, 0.001 * k))); };
      add(0);
      if (k <= 9) add(1);
      if (k == 10) add(2);
      if (k == 9) add(3);
      if (k >= 9) add(4);
      if (k <= 8) add(5);
      fm.add_frame(k, f, 0.001 * k);
    }
    fm.set_depth(0, 4.0);
    fm.set_depth(4, 3.0);
    const Eigen::Vector3d newest0 = fm.track(0).at(10).point;
    fm.remove_second_newest(10);
    CHECK(fm.track(0).observations.size() == 10);
    CHECK(fm.track(0).end_frame() == 9);
    CHECK(fm.track(0).at(9).point == newest0);
    CHECK(fm.track(0).at(9).td == doctest::Approx(0.010));  // the newest frame's observation, now at index 9
    CHECK(fm.track(0).depth == 4.0);
    CHECK(fm.track(1).end_frame() == 8);
    CHECK(fm.track(2).start_frame == 9);
    CHECK_FALSE(fm.contains(3));
    CHECK(fm.track(4).start_frame == 9);
    CHECK(fm.track(4).observations.size() == 1);
    CHECK_FALSE(fm.track(4).has_depth());
    CHECK(fm.track(5).end_frame() == 8);
    CHECK(fm.track(5).observations.size() == 9);
    // The next frame goes to index 10 again, and tracks continue.
    frontend::FeatureFrame f;
    f.features.push_back(obs(0, Eigen::Vector2d(0.2, 0)));
    f.features.push_back(obs(2, Eigen::Vector2d(0.3, 0)));
    fm.add_frame(10, f, 0.0);
    CHECK(fm.last_decision().restarted == 0);
    CHECK(fm.track(0).end_frame() == 10);
    CHECK(fm.track(2).observations.size() == 2);
    CHECK_THROWS_AS(fm.remove_second_newest(0), Error);
  }
}
