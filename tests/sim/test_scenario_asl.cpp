// sim::read_scenario (the presets and bad files) and the EuRoC/ASL writer (a generated sequence
// read back by roft::io::read_euroc and the calibration readers: exact numbers, stamps, images).
#include <doctest/doctest.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "render_fixture.hpp"
#include "roft/io/calibration.hpp"
#include "roft/io/euroc.hpp"
#include "roft/sim/scenario.hpp"
#include "roft/sim/sequence.hpp"

using namespace roft;
using namespace roft::sim;
namespace fs = std::filesystem;

namespace {

std::string write_tmp(const std::string& name, const std::string& text) {
  fs::create_directories(test::sim::scratch_dir());
  const std::string p = test::sim::scratch_dir() + "/" + name;
  std::ofstream(p) << text;
  return p;
}

std::string scenario_error(const std::string& text) {
  const std::string p = write_tmp("bad.json", text);
  return test::error_of([&] { read_scenario(p); });
}

}  // namespace

TEST_SUITE("sim") {
  TEST_CASE("the committed presets parse and say what they are") {
    for (const char* name : {"normal", "textureless", "lighting", "dark", "aggressive"}) {
      const Scenario s = read_scenario(test::sim::scenarios_dir() + "/" + name + ".json");
      CHECK(s.name == name);
      CHECK(!s.description.empty());
      CHECK(s.camera_rate_hz == 20.0);
    }
    const Scenario t = read_scenario(test::sim::scenarios_dir() + "/textureless.json");
    CHECK(t.scene.wall_strength < 0.1);
    const Scenario l = read_scenario(test::sim::scenarios_dir() + "/lighting.json");
    CHECK(l.lighting.events.size() == 6);
    CHECK(l.lighting.period_s == 20.0);
    const Scenario a = read_scenario(test::sim::scenarios_dir() + "/aggressive.json");
    CHECK(a.time_scale == 1.6);
    CHECK(a.render.blur_samples == 5);
    const Scenario d = read_scenario(test::sim::scenarios_dir() + "/dark.json");
    CHECK(d.lighting.ambient < 0.2);
  }

  TEST_CASE("the UMA-VI scenario takes UMA-VI's camera, extrinsics and td; its imu block the IMU densities") {
    const Scenario u = read_scenario(test::sim::scenarios_dir() + "/umavi_sunover.json");
    REQUIRE(u.calibration.has_value());
    CHECK(u.calibration->camera.width() == 752);
    CHECK(u.calibration->T_b_c->coeff(0, 0) == doctest::Approx(-0.9996891001069981));
    CHECK(u.td_s == doctest::Approx(0.00534915928352496));
    // The committed scenarios simulate a MEMS IMU (EuRoC's Kalibr densities), not the config's tuning values.
    CHECK(u.imu.noise.acc_n == doctest::Approx(2.0e-3));
    CHECK(u.imu.noise.gyr_w == doctest::Approx(1.9393e-5));
    // Without an imu block the config's densities are the simulated ones.
    const std::string config = test::sim::scenarios_dir() + "/../config/umavi_cam2_mono_imu.yaml";
    const Scenario c = read_scenario(write_tmp("umavi_config_only.json", R"({"camera": {"uma_vi_config": ")" + config + R"("}})"));
    CHECK(c.imu.noise.acc_n == doctest::Approx(0.1));
    CHECK(c.imu.noise.gyr_n == doctest::Approx(0.01));
    CHECK(scenario_error(R"({"camera": {"uma_vi_config": "/nonexistent/u.yaml"}})").find("/nonexistent/u.yaml") != std::string::npos);
    CHECK(scenario_error(R"({"camera": {"uma_vi_config": "a.yaml", "sensor_yaml": "b.yaml"}})").find("camera: give at most one of sensor_yaml and uma_vi_config") != std::string::npos);
  }

  TEST_CASE("camera-IMU time offset: the frame stamped t shows the pose at t + td") {
    Scenario sc = read_scenario(test::sim::scenarios_dir() + "/normal.json");
    sc.scene.texture_size = 256;
    sc.td_s = 0.02;
    RandomParams rp;
    rp.duration_s = 2;
    const Trajectory tr = Trajectory::random(rp, 5);
    const std::string dir = test::sim::scratch_dir() + "/td";
    fs::remove_all(dir);
    SequenceOptions opt;
    opt.start_s = 0.5;
    opt.duration_s = 0.3;
    opt.noise = false;
    generate_sequence(sc, tr, opt, dir);
    const io::EurocDataset ds = io::read_euroc(dir);
    REQUIRE(ds.cameras[0].images.size() == 6);  // stamps 0.5 .. 0.75 s: 0.8 + td would leave the window
    const cv::Mat img = cv::imread(ds.cameras[0].images[2].path, cv::IMREAD_UNCHANGED);
    CHECK(ds.cameras[0].images[2].t_ns == tr.stamp_ns(0.6));
    const auto cal = euroc_cam0_calibration();
    SceneParams sp = sc.scene;
    sp.seed = sc.scene.seed + 1000 * opt.seed;
    const Scene scene = build_scene(sample_positions(tr, 0, tr.t_end(), Eigen::Isometry3d(*cal.T_b_c)), sp);
    RenderParams r = sc.render;
    r.noise = false;
    const Renderer<test::sim::Camera> ren(cal.camera, Eigen::Isometry3d(*cal.T_b_c), r);
    const cv::Mat at_td = ren.render(scene, tr, {}, 0.62, 0.1, 2).image, at_t = ren.render(scene, tr, {}, 0.6, 0.1, 2).image;
    CHECK(cv::norm(img, at_td, cv::NORM_INF) == 0);
    CHECK(cv::norm(img, at_t, cv::NORM_INF) > 20);
  }

  TEST_CASE("bad scenario files: errors name the file, the key and what was expected") {
    CHECK(scenario_error(R"({"scene": {"wall_strenght": 1}})").find("bad.json: scene.wall_strenght: unknown key; expected one of: wall_strength") != std::string::npos);
    CHECK(scenario_error(R"({"scene": {"boxes": "six"}})").find("bad.json: scene.boxes: expected an integer, got string \"six\"") != std::string::npos);
    CHECK(scenario_error(R"({"scene": {"boxes": 2.5}})").find("scene.boxes: expected an integer") != std::string::npos);
    CHECK(scenario_error(R"({"render": {"supersample": 0}})").find("render.supersample: is 0, expected an integer in [1, 8]") != std::string::npos);
    CHECK(scenario_error(R"({"scene": {"albedo": 1.5}})").find("scene.albedo: is 1.5, expected a value in [0, 1]") != std::string::npos);
    CHECK(scenario_error(R"({"scene": {"wall_texture": "marble"}})").find("scene.wall_texture: texture 'marble', expected noise, blobs") != std::string::npos);
    CHECK(scenario_error(R"({"scene": {"texture_size": 1000}})").find("scene.texture_size: is 1000, expected a power of two") != std::string::npos);
    CHECK(scenario_error(R"({"imu": {"ba0": [1, 2]}})").find("imu.ba0: expected an array of 3 numbers, got [1,2]") != std::string::npos);
    CHECK(scenario_error(R"({"trajectory": {"order": 5}})").find("trajectory.order: is 5, expected 4 (cubic) or 6") != std::string::npos);
    CHECK(scenario_error(R"({"lighting": {"events": [{"type": "strobe"}]}})").find("lighting.events[0].type: 'strobe', expected gain_jump") != std::string::npos);
    CHECK(scenario_error(R"({"lighting": {"events": [{"type": "flicker", "t0": 1, "t1": 2, "freq": 3}]}})").find("lighting.events[0].freq: unknown key") != std::string::npos);
    CHECK(scenario_error(R"({"lighting": {"events": [{"type": "ramp", "t0": 3, "t1": 2}]}})").find("bad.json: lighting event 0: ramp needs t1 > t0") != std::string::npos);
    CHECK(scenario_error(R"({"lighting": {"events": {"type": "ramp"}}})").find("lighting.events: expected an array") != std::string::npos);
    CHECK(scenario_error("{\n  \"name\": \"x\",\n  \"scene\": {\n}")
              .find("bad.json: not valid JSON: [json.exception.parse_error.101] parse error at line 4") != std::string::npos);
    // Found by fuzzing: a number beyond double's range (nlohmann's out_of_range, not a parse_error).
    CHECK(scenario_error(R"({"imu": {"rate_hz": 1e999}})").find("bad.json: not valid JSON: [json.exception.out_of_range.406] number overflow") != std::string::npos);
    CHECK(scenario_error("[1, 2]").find("bad.json: the document: expected a JSON object") != std::string::npos);
    CHECK(test::error_of([] { read_scenario("/nonexistent/s.json"); }).find("/nonexistent/s.json: cannot open the scenario file") != std::string::npos);
    // Comments are allowed (a scenario is a text file for people).
    const std::string p = write_tmp("commented.json", "{\n  // a comment\n  \"name\": \"c\"\n}\n");
    CHECK(read_scenario(p).name == "c");
  }

  TEST_CASE("ASL round trip: read_euroc reads the generated sequence back exactly") {
    Scenario sc = read_scenario(test::sim::scenarios_dir() + "/normal.json");
    sc.scene.texture_size = 256;
    sc.td_s = 0.0;
    RandomParams rp;
    rp.duration_s = 3;
    const Trajectory tr = Trajectory::random(rp, 31, 1'403'638'519'492'829'440);
    const std::string dir = test::sim::scratch_dir() + "/asl_roundtrip";
    fs::remove_all(dir);
    SequenceOptions opt;
    opt.start_s = 1.0;
    opt.duration_s = 0.5;
    opt.depth = true;
    opt.seed = 3;
    const SequenceReport rep = generate_sequence(sc, tr, opt, dir);
    CHECK(rep.frames == 11);
    CHECK(rep.imu_samples == 101);

    const io::EurocDataset ds = io::read_euroc(dir);
    CHECK(ds.warnings.empty());
    REQUIRE(ds.cameras.size() == 1);
    REQUIRE(ds.cameras[0].images.size() == 11);
    CHECK(ds.cameras[0].images[0].t_ns == tr.stamp_ns(1.0));
    CHECK(ds.cameras[0].images[1].t_ns - ds.cameras[0].images[0].t_ns == 50'000'000);
    REQUIRE(ds.imu.size() == 101);
    REQUIRE(ds.groundtruth.size() == 101);
    // The same numbers as synthesize_imu gives for the same window and seed, to the last bit.
    ImuSynthParams ip = sc.imu;
    ip.seed = 3;
    ip.t_begin_s = 1.0;
    ip.t_end_s = 1.5;
    const ImuSequence imu = synthesize_imu(tr, ip);
    bool same = true;
    for (std::size_t i = 0; i < imu.samples.size(); ++i) {
      same = same && ds.imu[i].t_ns == imu.samples[i].t_ns && ds.imu[i].acc == imu.samples[i].acc &&
             ds.imu[i].gyro == imu.samples[i].gyro;
      const GroundTruthState &a = ds.groundtruth[i], &b = imu.truth[i];
      same = same && a.t_ns == b.t_ns && a.p_w_b == b.p_w_b && a.v_w_b == b.v_w_b && a.ba == b.ba && a.bg == b.bg &&
             a.has_velocity_bias && a.q_w_b.angularDistance(b.q_w_b) < 1e-15;
    }
    CHECK(same);
    // Calibration: the camera and T_b_c read back are EuRoC cam0's.
    REQUIRE(!ds.cameras[0].sensor_yaml.empty());
    const auto cal = io::read_euroc_sensor_yaml<camera::PinholeRadtan<double>>(ds.cameras[0].sensor_yaml);
    const auto ref = euroc_cam0_calibration();
    CHECK(cal.camera.params() == ref.camera.params());
    CHECK(cal.camera.width() == 752);
    CHECK(cal.camera.height() == 480);
    CHECK(*cal.T_b_c == *ref.T_b_c);
    CHECK(*cal.rate_hz == 20.0);
    const auto committed = test::sim::euroc_cam0();  // the dataset's own file says the same
    CHECK((committed.camera.params() - ref.camera.params()).norm() < 1e-12);
    CHECK((*committed.T_b_c - *ref.T_b_c).norm() < 1e-12);
    const std::string imu_yaml = test::read_text(fs::path(dir) / "mav0/imu0/sensor.yaml");
    CHECK(imu_yaml.find("accelerometer_noise_density: 0.002") != std::string::npos);
    CHECK(imu_yaml.find("gyroscope_random_walk: 1.9393e-05") != std::string::npos);
    // Images: 8-bit 752x480; depth 16-bit millimetres listed with the same stamps.
    const cv::Mat img = cv::imread(ds.cameras[0].images[3].path, cv::IMREAD_UNCHANGED);
    CHECK(img.type() == CV_8UC1);
    CHECK(img.cols == 752);
    const auto depth = io::read_image_list(dir + "/mav0/depth0/data.csv", dir + "/mav0/depth0/data");
    REQUIRE(depth.size() == 11);
    CHECK(depth[3].t_ns == ds.cameras[0].images[3].t_ns);
    const cv::Mat d = cv::imread(depth[3].path, cv::IMREAD_UNCHANGED);
    CHECK(d.type() == CV_16UC1);
    CHECK(cv::countNonZero(d) > 0.99 * d.total());
    // Provenance: the scenario and the options.
    const std::string info = test::read_text(fs::path(dir) / "mav0/sim.json");
    CHECK(info.find("\"name\": \"normal\"") != std::string::npos);
    CHECK(info.find("\"seed\": 3") != std::string::npos);

    CHECK(test::error_of([&] {
            SequenceOptions o;
            o.start_s = 5;
            generate_sequence(sc, tr, o, dir);
          }).find("is empty or outside the trajectory") != std::string::npos);
  }
}
