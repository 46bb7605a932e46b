// The ground-truth flow the generator implies (depth and poses) against RAFT-small's flow on two
// well-textured renders: a check of the renderer's geometry and of RAFT on our images.
//
// Ground truth for pixel x of frame 1 with depth z: x' = π(T_c2_w T_w_c1 z π⁻¹(x)); pixels
// occluded in frame 2 (the predicted depth differs from frame 2's rendered depth by > 2 %) or
// leaving it are excluded. RAFT-small, 12 iterations, full resolution, EuRoC-like noise on.
// Bound: median end-point error < 0.5 px (RAFT-small's EPE on real-ish synthetic data is ~1 px
// mean, dominated by edges and texture-poor regions; the median over a textured room measures
// the bulk). The measured numbers are printed and reported in docs/simulator.md.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "render_fixture.hpp"
#include "roft/io/image.hpp"
#include "roft/raft.hpp"
#include "roft/sim/renderer.hpp"
#include "roft/sim/scene.hpp"

using namespace roft;
using namespace roft::sim;
using roft::test::sim::Camera;

TEST_SUITE("sim") {
  TEST_CASE("ground-truth flow from depth and poses agrees with RAFT-small on two renders") {
    const std::string weights = std::string(ROFT_WEIGHTS_DIR) + "/raft-small.safetensors";
    if (!std::filesystem::exists(weights)) {
      MESSAGE("skipped: " << weights << " not found");
      return;
    }
    const auto calib = roft::test::sim::euroc_cam0();
    const Camera& cam = calib.camera;
    const Eigen::Isometry3d T_b_c(calib.T_b_c.value());
    RandomParams rpar;
    rpar.duration_s = 6;
    rpar.max_speed_mps = 1.0;
    rpar.max_angular_rate_rps = 0.8;
    const Trajectory tr = Trajectory::random(rpar, 12);
    SceneParams sp;
    sp.seed = 5;
    const Scene scene = build_scene(sample_positions(tr, 0, tr.t_end(), T_b_c), sp);
    RenderParams rp;
    const Renderer<Camera> r(cam, T_b_c, rp);
    const double t1 = 2.0, t2 = 2.05;
    const RenderedFrame f1 = r.render(scene, tr, {}, t1, t1, 1, true), f2 = r.render(scene, tr, {}, t2, t2, 2, true);
    const Eigen::Isometry3d T_w_c1 = tr.at(t1).T_w_b * T_b_c, T_w_c2 = tr.at(t2).T_w_b * T_b_c;
    const Eigen::Isometry3d T_c2_c1 = T_w_c2.inverse() * T_w_c1;

    raft::RaftSmall raft(weights);
    const raft::FlowResult fr =
        raft.compute(io::to_rgb(io::mat_to_tensor(f1.image)), io::to_rgb(io::mat_to_tensor(f2.image)), 12);
    std::vector<double> epe;
    double gt_mag = 0;
    for (int v = 0; v < cam.height(); ++v)
      for (int u = 0; u < cam.width(); ++u) {
        const float z = f1.depth.at<float>(v, u);
        if (z <= 0) continue;
        Eigen::Vector3d xyz;
        if (!cam.unproject(Eigen::Vector2d(u, v), xyz)) continue;
        const Eigen::Vector3d p2 = T_c2_c1 * (z * xyz);
        Eigen::Vector2d uv2;
        if (!cam.project(p2, uv2) || !cam.in_image(uv2, 1.0)) continue;
        const float z2 = f2.depth.at<float>(static_cast<int>(std::lround(uv2.y())), static_cast<int>(std::lround(uv2.x())));
        if (std::abs(z2 - p2.z()) > 0.02 * p2.z()) continue;  // occluded
        const Eigen::Vector2d gt = uv2 - Eigen::Vector2d(u, v);
        const Eigen::Vector2d est(fr.flow(0, v, u), fr.flow(1, v, u));
        epe.push_back((est - gt).norm());
        gt_mag += gt.norm();
      }
    REQUIRE(epe.size() > 200000);
    gt_mag /= epe.size();
    std::vector<double> sorted = epe;
    std::sort(sorted.begin(), sorted.end());
    double mean = 0;
    for (double e : epe) mean += e;
    mean /= epe.size();
    const double median = sorted[sorted.size() / 2], p90 = sorted[sorted.size() * 9 / 10];
    const double below1 = static_cast<double>(std::lower_bound(sorted.begin(), sorted.end(), 1.0) - sorted.begin()) / sorted.size();
    std::printf("[sim] RAFT-small vs ground-truth flow (mean |flow| %.2f px, %zu pixels): EPE median %.3f px, mean %.3f, "
                "90th percentile %.3f, %.1f %% below 1 px\n",
                gt_mag, epe.size(), median, mean, p90, 100 * below1);
    CHECK(gt_mag > 3.0);  // a real motion
    CHECK(median < 0.5);
    CHECK(mean < 1.5);
  }
}
