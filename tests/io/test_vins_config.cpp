// The VINS-style configs: both committed configs, both dialects, and every bad field.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "roft/io/calibration.hpp"
#include "roft/io/vins_config.hpp"
#include "../test_support.hpp"

using namespace roft;
using namespace roft::io;

namespace {
const std::string kConfigDir = ROFT_EXAMPLES_CONFIG_DIR;
const std::string kData = ROFT_TEST_DATA_DIR;

/// A copy of `text` written as NAME in a fresh temp folder (with the camera file beside it).
std::string write_temp(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "roft_test_config";
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(kConfigDir + "/umavi_cam2_pinhole.yaml", dir / "umavi_cam2_pinhole.yaml",
                             std::filesystem::copy_options::overwrite_existing);
  const auto p = dir / name;
  std::ofstream(p) << text;
  return p.string();
}
std::string replace(std::string s, const std::string& re, const std::string& by) {
  return std::regex_replace(s, std::regex(re), by, std::regex_constants::format_first_only);
}
}  // namespace

TEST_SUITE("io") {
TEST_CASE("the committed EuRoC config: camera and extrinsic as EuRoC's sensor.yaml, VINS-Mono's IMU noise") {
  const VinsConfig c = read_vins_config(kConfigDir + "/euroc_mono_imu.yaml");
  CHECK(c.camera_kind == camera::CameraModelKind::PinholeRadtan);
  const auto cam = c.camera<camera::PinholeRadtan<double>>();
  const auto ref = io::read_euroc_sensor_yaml<camera::PinholeRadtan<double>>(
      kData + "/euroc/V1_01_mini/mav0/cam0/sensor.yaml");
  CHECK((cam.params() - ref.camera.params()).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((c.T_b_c - *ref.T_b_c).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(c.acc_n == 0.08);
  CHECK(c.gyr_w == 2.0e-6);
  CHECK(c.g_norm == 9.81007);
  CHECK(c.td == 0.0);
  CHECK(c.keyframe_parallax == 10.0);
  CHECK(c.max_speed == 6.0);
  CHECK(c.init_max_scale_rel_std == 0.2);
  CHECK(c.pixel_sigma == 1.5);
  CHECK(c.keep_imu_chain);  // roft's key; VinsConfig's default (a file without it) is VINS-Mono's false
  CHECK(c.max_num_iterations == 8);
  // Not VINS-Mono's 0.04 s: a wall-clock bound makes runs load-dependent (docs/estimator.md, determinism).
  CHECK(c.max_solver_time == 10.0);
  CHECK(c.max_cnt == 150);
  CHECK(c.min_dist == 30.0);
}

TEST_CASE("the committed UMA-VI config (VINS-Fusion dialect, cam0_calib beside it)") {
  const VinsConfig c = read_vins_config(kConfigDir + "/umavi_cam2_mono_imu.yaml");
  CHECK(c.camera_path.ends_with("umavi_cam2_pinhole.yaml"));
  const auto cam = c.camera<camera::PinholeRadtan<double>>();
  CHECK(cam.fx() == doctest::Approx(605.74557772998530));
  CHECK(c.T_b_c(0, 0) == doctest::Approx(-0.9996891001069981));
  CHECK(c.T_b_c(2, 3) == doctest::Approx(-0.03159608818108305));
  CHECK(c.td == doctest::Approx(0.00534915928352496));
  CHECK(c.acc_n == 0.1);
  CHECK(c.gyr_w == 0.0001);
  CHECK(c.max_solver_time == 10.0);
}

TEST_CASE("VINS-Mono's extrinsicRotation / extrinsicTranslation give the same T_b_c") {
  std::string text = test::read_text(kConfigDir + "/euroc_mono_imu.yaml");
  text = replace(text, R"(body_T_cam0:[^\]]*\])",
                 "extrinsicRotation: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
                 "   data: [0.0148655429818, -0.999880929698, 0.00414029679422,\n"
                 "          0.999557249008, 0.0149672133247, 0.025715529948,\n"
                 "          -0.0257744366974, 0.00375618835797, 0.999660727178]\n"
                 "extrinsicTranslation: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n"
                 "   data: [-0.0216401454975, -0.064676986768, 0.00981073058949]");
  const VinsConfig a = read_vins_config(write_temp("mono_dialect.yaml", text));
  const VinsConfig b = read_vins_config(kConfigDir + "/euroc_mono_imu.yaml");
  CHECK((a.T_b_c - b.T_b_c).cwiseAbs().maxCoeff() < 1e-15);
}

TEST_CASE("bad configs are refused with the file, the field and the line") {
  const std::string euroc = test::read_text(kConfigDir + "/euroc_mono_imu.yaml");
  const std::string uma = test::read_text(kConfigDir + "/umavi_cam2_mono_imu.yaml");
  struct Case {
    const char* what;
    std::string text;
    const char* message;
    bool from_uma = false;
    bool has_line = true;  // a missing field has no line to name
  };
  const Case cases[] = {
      {"no acc_n", replace(euroc, R"(acc_n: 0.08\n)", ""), "acc_n", false, false},
      {"negative gyr_n", replace(euroc, R"(gyr_n: 0.004)", "gyr_n: -0.004"), "gyr_n' is -0.004, expected a positive value"},
      {"acc_w not a number", replace(euroc, R"(acc_w: 0.00004)", "acc_w: small"), "acc_w' is 'small', expected a number"},
      {"estimate_extrinsic 2", replace(euroc, R"(estimate_extrinsic: 0)", "estimate_extrinsic: 2"), "does not support"},
      {"iterations 0", replace(euroc, R"(max_num_iterations: 8)", "max_num_iterations: 0"), "expected an integer in [1, 1000]"},
      {"width mismatch (VINS-Fusion)", replace(uma, R"(image_width: 752)", "image_width: 640"), "image_width' is 640, but the camera", true},
      {"missing camera file", replace(uma, R"(cam0_calib: "umavi_cam2_pinhole.yaml")", "cam0_calib: \"nope.yaml\""), "names 'nope.yaml', but ", true},
      {"camera file name too long (the system refuses to look it up)",
       replace(uma, R"(cam0_calib: "umavi_cam2_pinhole.yaml")", "cam0_calib: \"" + std::string(300, 'a') + ".yaml\""),
       "cannot be looked up: File name too long", true},
      {"no camera at all", replace(uma, R"(cam0_calib: "umavi_cam2_pinhole.yaml"\n)", ""), "neither 'model_type'", true, false},
      {"no extrinsic", replace(euroc, R"(body_T_cam0:[^\]]*\])", ""), "extrinsicRotation", false, false},
      {"non-rigid extrinsic", replace(euroc, R"(0.0148655429818, -0.999880929698)", "0.5, -0.999880929698"), "body_T_cam0"},
      {"td out of range", replace(euroc, R"(td: 0.0)", "td: 5.0"), "td' is 5.0, expected a value in [-1, 1]"},
      {"negative max_speed", replace(euroc, R"(max_speed: 6.0)", "max_speed: -1"),
       "max_speed' is -1, expected a value in [0, 10000]"},
      {"negative init_max_scale_rel_std", replace(euroc, R"(init_max_scale_rel_std: 0.2)", "init_max_scale_rel_std: -0.1"),
       "init_max_scale_rel_std' is -0.1, expected a value in [0, 1000000]"},
      {"zero pixel_sigma", replace(euroc, R"(pixel_sigma: 1.5)", "pixel_sigma: 0"),
       "pixel_sigma' is 0, expected a value in [0.01, 100]"},
      {"keep_imu_chain not a flag", replace(euroc, R"(keep_imu_chain: 1)", "keep_imu_chain: 2"),
       "keep_imu_chain' is a scalar ('2'), expected 0 or 1 (or true / false)"},
  };
  for (const auto& c : cases) {
    const std::string what = c.what;
    CAPTURE(what);
    REQUIRE(c.text != (c.from_uma ? uma : euroc));  // the edit applied
    const std::string path = write_temp("bad.yaml", c.text);
    try {
      read_vins_config(path);
      FAIL("no error for " << what);
    } catch (const Error& e) {
      const std::string m = e.what();
      CHECK_MESSAGE(m.find(path) != std::string::npos, m);
      CHECK_MESSAGE(m.find(c.message) != std::string::npos, m);
      if (c.has_line) CHECK_MESSAGE(m.find("line") != std::string::npos, m);
    }
  }
  CHECK_THROWS_WITH_AS(read_vins_config("/nonexistent/config.yaml"), doctest::Contains("/nonexistent/config.yaml"), Error);
}
}
