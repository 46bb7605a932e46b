// sim::LightingSchedule: the measured mean intensity of rendered frames follows the schedule.
//
// A still camera looks at a textured room; each frame's mean over the image is compared with the
// first frame's, scaled by the schedule's g(t) a(t) (no spot, no saturation: exposure 0.35, so
// the brightest albedo under the largest gain, 2, stays below 255). Tolerances: noise off,
// float radiance: 1e-4 relative (only float rounding); the 8-bit noisy image: 1 % (rounding and
// zero-mean noise over 360k pixels average out), checked on frames whose mean is above 10 DN:
// in darker ones the noise (σ 2 DN) is clipped at 0 and biases the mean up (the lights-off frame,
// 2.3 DN, measures 2.44 DN; physical, as in a real sensor). The spot must saturate part of the image and leave the rest unchanged.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "render_fixture.hpp"
#include "roft/sim/lighting.hpp"
#include "roft/sim/renderer.hpp"
#include "roft/sim/scene.hpp"

using namespace roft;
using namespace roft::sim;
using roft::test::sim::Camera;

TEST_SUITE("sim") {
  TEST_CASE("lighting: frame means follow gain jumps, darkening, flicker and lights-off; the spot saturates") {
    const auto calib = roft::test::sim::euroc_cam0();
    const Eigen::Isometry3d T_b_c(calib.T_b_c.value());
    const Trajectory tr = roft::test::sim::still({0, 0, 1.4}, roft::test::sim::level_orientation(0.3), 10.0);
    SceneParams sp;
    sp.texture_size = 256;
    sp.texel_m = 0.01;
    sp.boxes = 0;
    const Scene scene = build_scene({Eigen::Vector3d(0, 0, 1.4)}, sp);
    LightingSchedule L;
    LightEvent e;
    e.type = LightEventType::gain_jump, e.t0 = 1.0, e.factor = 2.0, e.recover_s = 0.5;
    L.events.push_back(e);
    e = {};
    e.type = LightEventType::ramp, e.t0 = 3.0, e.t1 = 4.0, e.to = 0.5;
    L.events.push_back(e);
    e = {};
    e.type = LightEventType::flicker, e.t0 = 4.0, e.t1 = 5.0, e.freq_hz = 2.0, e.depth = 0.3;
    L.events.push_back(e);
    e = {};
    e.type = LightEventType::lights_off, e.t0 = 5.0, e.t1 = 6.0, e.level = 0.1, e.fade_s = 0.2;
    L.events.push_back(e);
    L.validate();
    RenderParams rp;
    rp.exposure = 0.35;
    rp.noise = false;
    RenderParams rpn = rp;
    rpn.noise = true;
    rpn.read_noise_dn = 2.0;
    const Renderer<Camera> r(calib.camera, T_b_c, rp), rn(calib.camera, T_b_c, rpn);
    const double times[] = {0.5, 1.0, 1.25, 2.5, 3.5, 4.125, 4.375, 5.1, 5.5, 6.5};
    double ref = 0, ref8 = 0, worst = 0, worst8 = 0;
    for (double t : times) {
      const LightState s = L.at(t, scene.lo, scene.hi);
      const double expect = s.gain * s.ambient;
      const RenderedFrame f = r.render(scene, tr, L, 1.0, t, 0), fn = rn.render(scene, tr, L, 1.0, t, 1);
      const double m = cv::mean(f.radiance)[0], m8 = cv::mean(fn.image)[0];
      if (t == times[0]) ref = m, ref8 = m8;
      const double ratio = m / ref, ratio8 = m8 / ref8;
      std::printf("[sim] lighting t = %.3f s: scheduled g·a %.4f, measured mean %.2f DN (ratio %.4f), 8-bit noisy %.2f "
                  "(ratio %.4f)\n",
                  t, expect, m, ratio, m8, ratio8);
      worst = std::max(worst, std::abs(ratio / expect - 1));
      if (m > 10) worst8 = std::max(worst8, std::abs(ratio8 / expect - 1));  // below, noise clips at 0
      double maxv;
      cv::minMaxLoc(f.radiance, nullptr, &maxv);
      CHECK(maxv < 255);
    }
    std::printf("[sim] lighting: worst relative deviation from the schedule %.2e (float), %.2e (8-bit, noisy)\n", worst,
                worst8);
    CHECK(worst < 1e-4);
    CHECK(worst8 < 0.01);

    // A sun patch on the wall the camera faces: saturates part of the image, the rest unchanged.
    LightingSchedule S;
    e = {};
    e.type = LightEventType::spot, e.t0 = 0, e.t1 = 2, e.from = Eigen::Vector3d(1.0, 0.3, 0.4);
    e.to_pos = Eigen::Vector3d(1.0, 0.7, 0.6), e.radius_m = 0.4, e.intensity = 6.0;
    S.events.push_back(e);
    RenderParams rs;
    rs.noise = false;
    const Renderer<Camera> r2(calib.camera, T_b_c, rs);
    const RenderedFrame off = r2.render(scene, tr, {}, 1.0, 1.0, 0), on = r2.render(scene, tr, S, 1.0, 1.0, 0),
                        late = r2.render(scene, tr, S, 1.0, 3.0, 0);
    const double sat_on = cv::countNonZero(on.image >= 255) / double(on.image.total());
    const double sat_off = cv::countNonZero(off.image >= 255) / double(off.image.total());
    const double changed = cv::countNonZero(on.image != off.image) / double(on.image.total());
    std::printf("[sim] spot: saturated %.1f %% of the image (%.2f %% without), %.1f %% of pixels changed\n",
                100 * sat_on, 100 * sat_off, 100 * changed);
    CHECK(sat_on > 0.03);
    CHECK(sat_off < 0.001);
    CHECK(changed < 0.8);
    CHECK(cv::norm(late.image, off.image, cv::NORM_INF) == 0);  // after t1 the spot is gone

    LightingSchedule bad;
    e = {};
    e.type = LightEventType::flicker, e.t0 = 2, e.t1 = 1, e.freq_hz = 1;
    bad.events.push_back(e);
    CHECK(test::error_of([&] { bad.validate(); }).find("lighting event 0: flicker needs t1 > t0") != std::string::npos);
  }
}
