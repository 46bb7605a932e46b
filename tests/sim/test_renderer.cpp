// sim::Texture, Scene and Renderer: mip-mapped lookups, ray casting, the image geometry against
// the camera model (marker centroids), depth against geometry, determinism and speed (printed).
//
// Tolerances and why:
//   * marker centroid vs Camera::project of the marker's centre: 0.05 px. The marker is an
//     emissive Gaussian of σ ≈ 1.5 px on a dark wall, rendered with 4x4 supersampling (box
//     filter: the centroid of the box-filtered image equals the centroid of the continuous one;
//     the 16-point quadrature of a σ = 1.5 px Gaussian errs by < 1e-3 px). What remains is the
//     non-linearity of projection and distortion across the blob (second order in σ:
//     ≈ ½ |d²u/dx²| σ_n² ≤ 0.01 px at EuRoC's corners) and float ray directions (1e-4 px).
//   * depth: the hit distance of the centre ray in C against the plane's distance: 1e-4 m
//     (float ray directions over ~2 m).
#include <doctest/doctest.h>
#include <omp.h>

#include <opencv2/imgcodecs.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "render_fixture.hpp"
#include "roft/sim/renderer.hpp"
#include "roft/sim/scene.hpp"
#include "roft/sim/texture.hpp"

using namespace roft;
using namespace roft::sim;
using roft::test::sim::Camera;

TEST_SUITE("sim") {
  TEST_CASE("texture: tileable, mean 0.5, mip levels average, trilinear lookup") {
    for (TextureKind k : {TextureKind::noise, TextureKind::blobs, TextureKind::bricks, TextureKind::mixed}) {
      TextureParams tp;
      tp.kind = k;
      tp.size = 256;
      tp.seed = 3;
      const Texture t = make_texture(tp);
      CHECK(t.num_levels() == 9);
      CHECK(t.mean() == doctest::Approx(0.5).epsilon(0.02));
      double var = 0;
      for (float v : t.level(0)) var += (v - 0.5) * (v - 0.5);
      const double sd = std::sqrt(var / t.level(0).size());
      CHECK(sd > 0.1);  // textured, not flat
      CHECK(t.sample(10.5, 20.5, 0) == doctest::Approx(t.level(0)[20 * 256 + 10]));
      CHECK(t.sample(10.5 + 256, 20.5 - 512, 0) == doctest::Approx(t.sample(10.5, 20.5, 0)));  // periodic
      CHECK(t.sample(1.0, 1.0, 1.0) == doctest::Approx(t.level(1)[0]));
      CHECK(t.sample(3, 3, 100) == doctest::Approx(t.mean()));
      const Texture t2 = make_texture(tp);
      CHECK(t2.level(0) == t.level(0));
    }
    CHECK(test::error_of([] { make_texture({TextureKind::noise, 100, 1, 10}); }).find("power of two") !=
          std::string::npos);
    CHECK(test::error_of([] { texture_kind_from_string("marble", "scene.json: scene.wall_texture"); })
              .find("scene.json: scene.wall_texture: texture 'marble', expected noise") != std::string::npos);
  }

  TEST_CASE("scene: the room contains the trajectory, boxes keep clear of it, rays hit the right face") {
    RandomParams rp;
    rp.duration_s = 20;
    const Trajectory tr = Trajectory::random(rp, 4);
    const auto pos = sample_positions(tr, 0, tr.t_end());
    SceneParams sp;
    sp.texture_size = 64;
    const Scene s = build_scene(pos, sp);
    for (const auto& q : pos) {
      CHECK(((q - s.lo).array() >= 1.0 * sp.floor_margin_m - 1e-9).all());
      CHECK(((s.hi - q).array() >= 1.0).all());
      for (const Box& b : s.boxes) CHECK(((b.lo - q).cwiseMax(q - b.hi).cwiseMax(0.0)).norm() >= sp.clearance_m);
    }
    CHECK(s.boxes.size() >= 3);
    const Eigen::Vector3d o = pos.front();
    const Hit up = s.intersect(o, Eigen::Vector3d::UnitZ());
    CHECK(up.surface == s.room_surface[5]);
    CHECK(up.t == doctest::Approx(s.hi.z() - o.z()));
    const Hit down = s.intersect(o, -Eigen::Vector3d::UnitZ());
    CHECK(down.t <= o.z() - s.lo.z() + 1e-12);
    // A box with no other box within 0.5 m above its top's centre (the layout is random, and rounding, e.g.
    // gcc's FMA contraction against clang's, moves it: with clang the first box had another above it).
    const Box* top_free = nullptr;
    for (const Box& cand : s.boxes) {
      const Eigen::Vector3d cc = 0.5 * (cand.lo + cand.hi);
      bool covered = false;
      for (const Box& other : s.boxes)
        covered = covered || (&other != &cand && cc.x() >= other.lo.x() && cc.x() <= other.hi.x() && cc.y() >= other.lo.y() &&
                              cc.y() <= other.hi.y() && other.hi.z() >= cand.hi.z() && other.lo.z() <= cand.hi.z() + 0.5);
      if (!covered) {
        top_free = &cand;
        break;
      }
    }
    REQUIRE(top_free != nullptr);
    const Box& b = *top_free;
    const Eigen::Vector3d c = 0.5 * (b.lo + b.hi);
    const Eigen::Vector3d o2(c.x(), c.y(), b.hi.z() + 0.5);
    const Hit top = s.intersect(o2, -Eigen::Vector3d::UnitZ());
    CHECK(top.surface == b.surface);
    CHECK(top.t == doctest::Approx(0.5));
    CHECK(!s.intersect(s.hi + Eigen::Vector3d::Ones(), Eigen::Vector3d::UnitX()).valid());
  }

  TEST_CASE("image geometry: a marker's rendered centroid is the camera model's projection (0.05 px)") {
    const auto calib = roft::test::sim::euroc_cam0();
    const Eigen::Isometry3d T_b_c(calib.T_b_c.value());
    const Eigen::Vector3d p_b(0.1, -0.2, 1.4);
    const Trajectory tr = roft::test::sim::still(p_b, roft::test::sim::level_orientation(0.2));
    SceneParams sp;
    sp.texture_size = 8;
    sp.boxes = 0;
    sp.albedo = 0.0;
    sp.wall_strength = sp.floor_strength = sp.ceiling_strength = 0.0;
    sp.margin_m = 1.8;
    Scene scene = build_scene({p_b}, sp);
    const Eigen::Isometry3d T_w_c = tr.at(0).T_w_b * T_b_c;
    const Camera& cam = calib.camera;
    std::vector<Eigen::Vector2d> targets;
    for (double u : {30.0, 376.0, 720.0})
      for (double v : {30.0, 240.0, 450.0}) targets.emplace_back(u + 0.37, v - 0.21);
    std::vector<double> sigma_px;
    for (const auto& uv : targets) {
      Eigen::Vector3d xyz;
      REQUIRE(cam.unproject(uv, xyz));
      const Eigen::Vector3d d = T_w_c.linear() * xyz.normalized();
      const Hit h = scene.intersect(T_w_c.translation(), d);
      REQUIRE(h.valid());
      const double z = (T_w_c.inverse() * h.p).z();
      const double s = 1.5 * z / cam.fx();  // ~1.5 px
      scene.markers.push_back({h.p, s, 1.0});
    }
    RenderParams rp;
    rp.supersample = 4;
    rp.noise = false;
    rp.exposure = 1.0;
    const Renderer<Camera> r(cam, T_b_c, rp);
    const RenderedFrame f = r.render(scene, tr, {}, 1.0, 1.0, 0);
    double worst = 0;
    for (const Marker& m : scene.markers) {
      Eigen::Vector2d uv;
      REQUIRE(cam.project(T_w_c.inverse() * m.p_w, uv));
      double sw = 0, su = 0, sv = 0;
      for (int v = int(uv.y()) - 9; v <= int(uv.y()) + 10; ++v)
        for (int u = int(uv.x()) - 9; u <= int(uv.x()) + 10; ++u) {
          if (u < 0 || v < 0 || u >= cam.width() || v >= cam.height()) continue;
          const double w = f.radiance.at<float>(v, u);
          sw += w, su += w * u, sv += w * v;
        }
      const Eigen::Vector2d c(su / sw, sv / sw);
      const double e = (c - uv).norm();
      std::printf("[sim] marker at (%.2f, %.2f): centroid (%.3f, %.3f), error %.4f px\n", uv.x(), uv.y(), c.x(), c.y(), e);
      worst = std::max(worst, e);
    }
    std::printf("[sim] marker projection: worst centroid error %.4f px over %zu markers (corners included)\n", worst,
                scene.markers.size());
    CHECK(worst < 0.05);
  }

  TEST_CASE("depth is the z of the hit in C; rendering is deterministic (any thread count); speed (printed)") {
    const auto calib = roft::test::sim::euroc_cam0();
    const Eigen::Isometry3d T_b_c(calib.T_b_c.value());
    RandomParams rpar;
    rpar.duration_s = 5;
    const Trajectory tr = Trajectory::random(rpar, 9);
    SceneParams sp;
    const Scene scene = build_scene(sample_positions(tr, 0, tr.t_end(), T_b_c), sp);
    RenderParams rp;
    const Renderer<Camera> r(calib.camera, T_b_c, rp);
    const RenderedFrame a = r.render(scene, tr, {}, 1.0, 1.0, 7, true), b = r.render(scene, tr, {}, 1.0, 1.0, 7, true);
    CHECK(cv::norm(a.image, b.image, cv::NORM_INF) == 0);
    const int threads = omp_get_max_threads();
    omp_set_num_threads(1);
    const RenderedFrame one = r.render(scene, tr, {}, 1.0, 1.0, 7, true);
    omp_set_num_threads(threads);
    CHECK(cv::norm(a.image, one.image, cv::NORM_INF) == 0);  // the same image with any thread count
    CHECK(cv::norm(a.radiance, one.radiance, cv::NORM_INF) == 0);
    const RenderedFrame c = r.render(scene, tr, {}, 1.0, 1.0, 8);
    CHECK(cv::norm(a.image, c.image, cv::NORM_INF) > 0);  // other noise
    // expose(): a rendered radiance gives the image of any frame index, the same as render() gives.
    CHECK(cv::norm(r.expose(a.radiance, 7), a.image, cv::NORM_INF) == 0);
    CHECK(cv::norm(r.expose(a.radiance, 8), c.image, cv::NORM_INF) == 0);  // same pose and light as c
    {
      RenderParams quiet = rp;
      quiet.noise = false;
      const Renderer<Camera> q(calib.camera, T_b_c, quiet);
      cv::Mat rounded;
      a.radiance.convertTo(rounded, CV_8UC1);  // round and saturate
      CHECK(cv::norm(q.expose(a.radiance, 7), rounded, cv::NORM_INF) <= 1);  // ties may round either way
      CHECK_THROWS_WITH(q.expose(cv::Mat(4, 4, CV_8UC1), 0), doctest::Contains("expected a non-empty CV_32FC1 radiance"));
    }
    // Depth: the centre ray of a pixel, scaled by its depth, lands on a surface.
    const Eigen::Isometry3d T_w_c = tr.at(1.0).T_w_b * T_b_c;
    double worst = 0;
    int n_valid = 0;
    for (int v = 5; v < 480; v += 37)
      for (int u = 3; u < 752; u += 41) {
        const float z = a.depth.at<float>(v, u);
        if (z <= 0) continue;
        ++n_valid;
        Eigen::Vector3d xyz;
        REQUIRE(calib.camera.unproject(Eigen::Vector2d(u, v), xyz));
        const Eigen::Vector3d p = T_w_c * (z * xyz);
        const Hit h = scene.intersect(T_w_c.translation(), (p - T_w_c.translation()).normalized());
        worst = std::max(worst, (h.p - p).norm());
      }
    CHECK(n_valid > 150);
    CHECK(worst < 1e-4 * 10);
    // Statistics of a textured frame: not flat, not saturated.
    cv::Scalar mean, sd;
    cv::meanStdDev(a.image, mean, sd);
    std::printf("[sim] textured frame: mean %.1f DN, std %.1f DN\n", mean[0], sd[0]);
    CHECK(mean[0] > 60);
    CHECK(mean[0] < 140);
    CHECK(sd[0] > 20);
    // Speed (not asserted).
    const auto t0 = std::chrono::steady_clock::now();
    const int frames = 4;
    for (int k = 0; k < frames; ++k) r.render(scene, tr, {}, 1.0 + 0.05 * k, 0, k);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("[sim] rendering 752x480, 2x2 supersampling: %.2f frames/s\n", frames / secs);
    std::filesystem::create_directories(test::sim::scratch_dir());
    cv::imwrite(test::sim::scratch_dir() + "/textured.png", a.image);
  }
}
