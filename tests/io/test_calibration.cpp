// Calibration readers: every reader on the real files (values spot-checked against the file
// text), Kalibr vs EuRoC extrinsics, the UMA-VI profile, run-time model detection, the YAML
// reader (io/internal/yaml.hpp over yaml-cpp), and one test per kind of bad input (each error must name the file and field).
#include <doctest/doctest.h>

#include <Eigen/LU>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "../test_support.hpp"
#include "roft/camera.hpp"
#include "roft/io/calibration.hpp"
#include "roft/io/uma_vi.hpp"

using namespace roft;
using camera::CameraModelKind;
using camera::Equidistant;
using camera::PinholeRadtan;
namespace fs = std::filesystem;

namespace {

using test::error_of;
using test::contains;

std::string euroc_cam(int i) {
  return test::data_dir() + "/euroc/V1_01_mini/mav0/cam" + std::to_string(i) + "/sensor.yaml";
}
std::string cam_data(const std::string& f) { return test::data_dir() + "/camera/" + f; }

/// A fresh folder under the system's temp directory, removed at the end of the test.
struct TempDir {
  fs::path path;
  TempDir() {
    static std::atomic<int> counter{0};
    path = fs::temp_directory_path() /
           ("roft_test_camera_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  /// Writes `text` to `name` in the folder; returns its path.
  std::string write(const std::string& name, const std::string& text) const {
    const fs::path p = path / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
};

/// The text of a file with `from` replaced by `to` (which must occur).
std::string edited(const std::string& path, const std::string& from, const std::string& to) {
  std::string s = test::read_text(path);
  const auto i = s.find(from);
  REQUIRE_MESSAGE(i != std::string::npos, "'" << from << "' not in " << path);
  s.replace(i, from.size(), to);
  return s;
}

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

const Eigen::Matrix4d& euroc_cam0_T_BS() {
  static const Eigen::Matrix4d T = [] {
    Eigen::Matrix4d m;
    m << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975, 0.999557249008, 0.0149672133247,
        0.025715529948, -0.064676986768, -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949, 0.0,
        0.0, 0.0, 1.0;
    return m;
  }();
  return T;
}

/// A camchain as Kalibr itself writes it: no %YAML header, T_cam_imu (IMU -> camera) as block
/// sequences at the key's indentation, 12 significant digits.
std::string kalibr_layout(const Eigen::Matrix4d& T_cam_imu, const std::string& dist_model, const std::string& dist) {
  std::string s = "cam0:\n  T_cam_imu:\n";
  char b[256];
  for (int r = 0; r < 4; ++r) {
    std::snprintf(b, sizeof b, "  - [%.12g, %.12g, %.12g, %.12g]\n", T_cam_imu(r, 0), T_cam_imu(r, 1),
                  T_cam_imu(r, 2), T_cam_imu(r, 3));
    s += b;
  }
  s += "  cam_overlaps: []\n  camera_model: pinhole\n  distortion_coeffs: " + dist +
       "\n  distortion_model: " + dist_model +
       "\n  intrinsics: [458.654, 457.296, 367.215, 248.375]\n  resolution: [752, 480]\n"
       "  rostopic: /cam0/image_raw\n  timeshift_cam_imu: -0.0005\n";
  return s;
}

}  // namespace

TEST_SUITE("io") {
  // ---- the real files ----------------------------------------------------------------------

  TEST_CASE("calibration: EuRoC cam0 and cam1 sensor.yaml") {
    const auto c0 = io::read_euroc_sensor_yaml(euroc_cam(0));
    CHECK(c0.camera.width() == 752);
    CHECK(c0.camera.height() == 480);
    CHECK(c0.camera.fx() == 458.654);
    CHECK(c0.camera.fy() == 457.296);
    CHECK(c0.camera.cx() == 367.215);
    CHECK(c0.camera.cy() == 248.375);
    CHECK(c0.camera.params()[4] == -0.28340811);
    CHECK(c0.camera.params()[5] == 0.07395907);
    CHECK(c0.camera.params()[6] == 0.00019359);
    CHECK(c0.camera.params()[7] == 1.76187114e-05);
    REQUIRE(c0.rate_hz);
    CHECK(*c0.rate_hz == 20);
    REQUIRE(c0.T_b_c);
    CHECK(*c0.T_b_c == euroc_cam0_T_BS());  // bit-exact: the same decimal text
    CHECK_FALSE(c0.td_s);
    CHECK(c0.source == euroc_cam(0));
    const auto c1 = io::read_euroc_sensor_yaml<PinholeRadtan<double>>(euroc_cam(1));
    CHECK(c1.camera.fx() == 457.587);
    CHECK(c1.camera.params()[7] == -3.55590700e-05);
    CHECK((*c1.T_b_c)(1, 3) == 0.0453689425024);
  }

  TEST_CASE("calibration: Kalibr camchain (OpenVINS' EuRoC copy, T_imu_cam) equals EuRoC's sensor.yaml") {
    for (int i : {0, 1}) {
      const auto k = io::read_kalibr_camchain(cam_data("kalibr_imucam_chain.yaml"), "cam" + std::to_string(i));
      const auto e = io::read_euroc_sensor_yaml(euroc_cam(i));
      CHECK(k.camera.params() == e.camera.params());
      CHECK(k.camera.width() == e.camera.width());
      REQUIRE(k.T_b_c);
      CHECK((*k.T_b_c - *e.T_b_c).cwiseAbs().maxCoeff() <= 1e-15);  // T_imu_cam is T_BS, digit for digit
      CHECK_FALSE(k.rate_hz);
    }
  }

  TEST_CASE("calibration: Kalibr's own layout (no header, T_cam_imu): its inverse equals EuRoC's T_BS") {
    TempDir tmp;
    const Eigen::Matrix4d T_cam_imu = euroc_cam0_T_BS().inverse();
    const std::string p =
        tmp.write("camchain-imucam.yaml",
                  kalibr_layout(T_cam_imu, "radtan", "[-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]"));
    const auto k = io::read_kalibr_camchain(p, "cam0");
    REQUIRE(k.T_b_c);
    const double d = (*k.T_b_c - euroc_cam0_T_BS()).cwiseAbs().maxCoeff();
    std::printf("  Kalibr T_cam_imu (12 digits) inverted vs EuRoC T_BS: max %.3g\n", d);
    CHECK(d <= 1e-6);
    REQUIRE(k.td_s);
    CHECK(*k.td_s == -0.0005);
    CHECK(k.camera.fx() == 458.654);
    // an equidistant camchain, and "none"
    const std::string pe = tmp.write("eq.yaml", kalibr_layout(T_cam_imu, "equidistant", "[0.01, -0.02, 0.003, -0.0004]"));
    CHECK(io::detect_camera_model(pe) == CameraModelKind::Equidistant);
    const auto ke = io::read_kalibr_camchain<Equidistant<double>>(pe);
    CHECK(ke.camera.params()[7] == -0.0004);
    const std::string pn = tmp.write("none.yaml", kalibr_layout(T_cam_imu, "none", "[]"));
    CHECK(io::read_kalibr_camchain(pn).camera.params().tail<4>().isZero());
  }

  TEST_CASE("calibration: camodocal / VINS camera YAML, PINHOLE (UMA-VI cam2) and KANNALA_BRANDT") {
    const auto c = io::read_vins_camera_yaml(cam_data("umavi_cam2_pinhole.yaml"));
    CHECK(c.camera.width() == 752);
    CHECK(c.camera.height() == 480);
    CHECK(c.camera.fx() == 6.0574557772998530e+02);
    CHECK(c.camera.fy() == 6.0797354149955750e+02);
    CHECK(c.camera.cx() == 3.7036057368013400e+02);
    CHECK(c.camera.cy() == 2.0606348100221066e+02);
    CHECK(c.camera.params()[4] == -1.1566634307511932e-01);
    CHECK(c.camera.params()[7] == -1.8357664315637888e-03);
    CHECK_FALSE(c.T_b_c);
    TempDir tmp;
    const std::string kb = tmp.write("kb.yaml",
                                     "%YAML:1.0\n---\nmodel_type: KANNALA_BRANDT\ncamera_name: camera\n"
                                     "image_width: 752\nimage_height: 480\nprojection_parameters:\n"
                                     "   k2: -0.1\n   k3: 0.01\n   k4: -0.002\n   k5: 0.0003\n"
                                     "   mu: 460.5\n   mv: 459.5\n   u0: 367.25\n   v0: 248.75\n");
    const auto e = io::read_vins_camera_yaml<Equidistant<double>>(kb);
    Eigen::Matrix<double, 8, 1> expect;
    expect << 460.5, 459.5, 367.25, 248.75, -0.1, 0.01, -0.002, 0.0003;
    CHECK(e.camera.params() == expect);
    CHECK(has(error_of([&] { io::read_vins_camera_yaml<PinholeRadtan<double>>(kb); }),
              kb + ": field 'model_type' is 'KANNALA_BRANDT' (equidistant), this reader expects pinhole-radtan"));
  }

  TEST_CASE("calibration: AirVO stereo YAML (UMA-VI Bumblebee), both sides") {
    const auto l = io::read_airvo_stereo_yaml(cam_data("airvo_uma_bumblebee.yaml"), "LEFT");
    CHECK(l.camera.width() == 1024);
    CHECK(l.camera.height() == 768);
    CHECK(l.camera.fx() == 548.675336190778);
    CHECK(l.camera.fy() == 549.8818969986276);
    CHECK(l.camera.cx() == 516.3866093184781);
    CHECK(l.camera.cy() == 399.5429120347567);
    CHECK(l.camera.params()[4] == -0.06871322616238257);
    CHECK(l.camera.params()[7] == 0.005970525621928401);
    const auto r = io::read_uma_vi_bumblebee(cam_data("airvo_uma_bumblebee.yaml"), "RIGHT");
    CHECK(r.camera.fx() == 546.704969318968);
    CHECK(r.camera.cy() == 381.4119390580929);
    CHECK(r.camera.params()[6] == -0.007300242063869814);
    CHECK(has(error_of([&] { io::read_airvo_stereo_yaml(cam_data("airvo_uma_bumblebee.yaml"), "CENTER"); }),
              "camera 'CENTER' requested, expected 'LEFT' or 'RIGHT'"));
  }

  TEST_CASE("calibration: the UMA-VI profile (VINS-Fusion config + the camera file it names)") {
    const auto p = io::read_uma_vi_profile(cam_data("umavi_parking-eng1_SunOver_hybrid_frontend.yaml"));
    CHECK(fs::path(p.camera_path).filename() == "umavi_cam2_pinhole.yaml");
    CHECK(p.camera.fx() == 6.0574557772998530e+02);
    CHECK(p.camera.width() == 752);
    CHECK(p.T_b_c(0, 0) == -0.9996891001069981);
    CHECK(p.T_b_c(0, 3) == 0.11425322792996404);
    CHECK(p.T_b_c(2, 3) == -0.03159608818108305);
    CHECK(p.T_b_c.row(3) == Eigen::RowVector4d(0, 0, 0, 1));
    CHECK(p.acc_n == 0.1);
    CHECK(p.gyr_n == 0.01);
    CHECK(p.acc_w == 0.001);
    CHECK(p.gyr_w == 0.0001);
    CHECK(p.g_norm == 9.81007);
    CHECK(p.td == 0.00534915928352496);
    CHECK(p.estimate_extrinsic == 1);
    CHECK(p.estimate_td == false);
    CHECK(p.num_of_cam == 1);
    CHECK(p.imu_topic == "/imu0");
    CHECK(p.image0_topic == "/cam0/image_raw");
    CHECK(p.max_cnt == 150);
    CHECK(p.min_dist == 10);
    CHECK(p.freq == 10);
    CHECK(p.F_threshold == 1.0);
    CHECK(p.max_solver_time == 0.04);
    CHECK(p.max_num_iterations == 8);
    CHECK(p.keyframe_parallax == 10.0);
  }

  TEST_CASE("calibration: run-time detection and dispatch") {
    CHECK(io::detect_calibration_format(euroc_cam(0)) == io::CalibrationFormat::EurocSensor);
    CHECK(io::detect_calibration_format(cam_data("kalibr_imucam_chain.yaml")) ==
          io::CalibrationFormat::KalibrCamchain);
    CHECK(io::detect_calibration_format(cam_data("umavi_cam2_pinhole.yaml")) == io::CalibrationFormat::VinsCamera);
    CHECK(io::detect_calibration_format(cam_data("airvo_uma_bumblebee.yaml")) ==
          io::CalibrationFormat::AirvoStereo);
    CHECK(io::detect_camera_model(euroc_cam(0)) == CameraModelKind::PinholeRadtan);
    CHECK(io::detect_camera_model(cam_data("kalibr_imucam_chain.yaml"), "cam1") == CameraModelKind::PinholeRadtan);
    CHECK(io::detect_camera_model(cam_data("umavi_cam2_pinhole.yaml")) == CameraModelKind::PinholeRadtan);
    CHECK(io::detect_camera_model(cam_data("airvo_uma_bumblebee.yaml")) == CameraModelKind::Equidistant);
    const auto width_of = [](const auto& calib) { return calib.camera.width(); };
    CHECK(io::visit_camera_calibration(cam_data("airvo_uma_bumblebee.yaml"), "RIGHT", width_of) == 1024);
    CHECK(io::visit_camera_calibration(euroc_cam(1), "", width_of) == 752);
    const auto k = io::read_camera_calibration<PinholeRadtan<double>>(cam_data("kalibr_imucam_chain.yaml"), "cam1");
    CHECK(k.camera.fx() == 457.587);
    CHECK(has(error_of([&] { io::detect_calibration_format(test::data_dir() + "/euroc/V1_01_mini/mav0/body.yaml"); }),
              "body.yaml: not a camera calibration roft knows"));
    CHECK(has(error_of([&] {
                io::detect_camera_model(cam_data("umavi_parking-eng1_SunOver_hybrid_frontend.yaml"));
              }),
              "a VINS-Fusion config, not a camera calibration: its camera is the file named by 'cam0_calib'"));
  }

  TEST_CASE("calibration: the YAML reader") {
    const std::string text =
        "%YAML:1.0\n---\n# comment\nplain: hello world  # trailing comment\n"
        "quoted: \"a # not a comment\\n\"\nsingle: 'it''s'\nnum: -1.5e-3\n"
        "flow: {a: 1, b: [2, 3], 'c d': x}\nmulti: [1, 2,\n        3, 4]\n"
        "nested:\n  inner:\n    - a\n    - k: v\n      k2: [w]\n    -\n      deep: 1\n"
        "compact:\n- [1, 2]\n- [3, 4]\nempty:\nlast: ~\n";
    const auto d = io::internal::yaml::Document::parse(text, "mem.yaml");
    const auto& r = d.root();
    CHECK(d.get_string(d.at(r, "plain")) == "hello world");
    CHECK(d.get_string(d.at(r, "quoted")) == "a # not a comment\n");
    CHECK(d.get_string(d.at(r, "single")) == "it's");
    CHECK(d.get_double(d.at(r, "num")) == -1.5e-3);
    const auto& flow = d.at(r, "flow");
    CHECK(d.get_int(d.at(flow, "a")) == 1);
    CHECK(d.get_doubles(d.at(flow, "b"), 2) == std::vector<double>{2, 3});
    CHECK(d.get_string(d.at(flow, "c d")) == "x");
    CHECK(d.get_doubles(d.at(r, "multi"), 4) == std::vector<double>{1, 2, 3, 4});
    const auto& inner = d.at(d.at(r, "nested"), "inner");
    REQUIRE(inner.is_sequence());
    REQUIRE(inner.items.size() == 3);
    CHECK(d.get_string(inner.items[0]) == "a");
    CHECK(d.get_string(d.at(inner.items[1], "k")) == "v");
    CHECK(d.at(inner.items[1], "k2").items.size() == 1);
    CHECK(d.get_int(d.at(inner.items[2], "deep")) == 1);
    CHECK(inner.items[1].name == "nested.inner[1]");
    CHECK(d.get_matrix(d.at(r, "compact"), 2, 2) == (Eigen::Matrix2d() << 1, 2, 3, 4).finished());
    CHECK(d.at(r, "empty").is_null());
    CHECK(d.at(r, "last").is_null());
    CHECK(d.at(r, "num").line == 7);
    // a byte order mark and CRLF line ends (files saved on Windows)
    const auto w = io::internal::yaml::Document::parse("\xEF\xBB\xBF%YAML:1.0\r\na: [1, 2]\r\nb: x\r\n", "win.yaml");
    CHECK(w.get_doubles(w.at(w.root(), "a"), 2) == std::vector<double>{1, 2});
    CHECK(w.get_string(w.at(w.root(), "b")) == "x");
  }

  // ---- bad inputs ----------------------------------------------------------------------------

  TEST_CASE("calibration errors: missing files") {
    const std::string p = "/nonexistent/sensor.yaml";
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p), contains(p + ": cannot open file"), Error);
    CHECK_THROWS_WITH_AS(io::read_kalibr_camchain(p), contains(p + ": cannot open file"), Error);
    CHECK_THROWS_WITH_AS(io::read_vins_camera_yaml(p), contains(p + ": cannot open file"), Error);
    CHECK_THROWS_WITH_AS(io::read_airvo_stereo_yaml(p), contains(p + ": cannot open file"), Error);
    CHECK_THROWS_WITH_AS(io::detect_camera_model(p), contains(p + ": cannot open file"), Error);
    CHECK_THROWS_WITH_AS(io::read_uma_vi_profile(p), contains(p + ": cannot open file"), Error);
  }

  TEST_CASE("calibration errors: missing fields") {
    TempDir tmp;
    std::string p = tmp.write("a.yaml", edited(euroc_cam(0), "intrinsics: [458.654, 457.296, 367.215, 248.375]", ""));
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p), contains(p + ": missing field 'intrinsics'"), Error);
    p = tmp.write("b.yaml", edited(euroc_cam(0), "  rows: 4\n", ""));
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p), contains(p + ": missing field 'T_BS.rows'"), Error);
    p = tmp.write("c.yaml", edited(cam_data("kalibr_imucam_chain.yaml"), "  resolution: [752, 480]\n", ""));
    CHECK_THROWS_WITH_AS(io::read_kalibr_camchain(p), contains(p + ": missing field 'cam0.resolution'"),
                         Error);
    CHECK_THROWS_WITH_AS(io::read_kalibr_camchain(cam_data("kalibr_imucam_chain.yaml"), "cam2"),
                         contains(": missing field 'cam2' (the file has cam0, cam1)"), Error);
    p = tmp.write("d.yaml", edited(cam_data("umavi_cam2_pinhole.yaml"), "   p2: -1.8357664315637888e-03\n", ""));
    CHECK_THROWS_WITH_AS(io::read_vins_camera_yaml(p),
                         contains(p + ": missing field 'distortion_parameters.p2'"), Error);
    p = tmp.write("e.yaml", edited(cam_data("airvo_uma_bumblebee.yaml"), "LEFT.K", "LEFT.KK"));
    CHECK_THROWS_WITH_AS(io::read_airvo_stereo_yaml(p), contains(p + ": missing field 'LEFT.K'"), Error);
    // the UMA-VI profile: fields of the config, and the camera file it names
    const std::string cfg = cam_data("umavi_parking-eng1_SunOver_hybrid_frontend.yaml");
    tmp.write("umavi_cam2_pinhole.yaml", edited(cam_data("umavi_cam2_pinhole.yaml"), "fx", "fx"));
    p = tmp.write("f.yaml", edited(cfg, "gyr_w: 0.0001\n", ""));
    CHECK_THROWS_WITH_AS(io::read_uma_vi_profile(p), contains(p + ": missing field 'gyr_w'"), Error);
    p = tmp.write("g.yaml", edited(cfg, "\"umavi_cam2_pinhole.yaml\"", "\"nothere.yaml\""));
    CHECK_THROWS_WITH_AS(io::read_uma_vi_profile(p),
                         contains(p + ": field 'cam0_calib' names 'nothere.yaml', but "), Error);
  }

  TEST_CASE("calibration errors: wrong number of values") {
    TempDir tmp;
    std::string p = tmp.write("a.yaml", edited(euroc_cam(0), "[458.654, 457.296, 367.215, 248.375]", "[458.654, 457.296, 367.215]"));
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p),
                         contains(p + ": field 'intrinsics' has 3 values, expected 4 (fu, fv, cu, cv)"), Error);
    p = tmp.write("b.yaml", edited(euroc_cam(0), "1.76187114e-05]", "1.76187114e-05, 0.1, 0.2]"));
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p),
                         contains(p + ": field 'distortion_coefficients' has 6 values, expected 4 (k1, k2, p1, p2)"),
                         Error);
    p = tmp.write("c.yaml", edited(euroc_cam(0), "0.0, 0.0, 0.0, 1.0]", "0.0, 0.0, 0.0]"));
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p),
                         contains(p + ": field 'T_BS.data' has 15 values, expected 16 (4x4, row-major)"), Error);
    p = tmp.write("d.yaml", edited(euroc_cam(0), "resolution: [752, 480]", "resolution: [752]"));
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p),
                         contains(p + ": field 'resolution' has 1 values, expected 2 integers (width, height)"),
                         Error);
    p = tmp.write("e.yaml", edited(cam_data("kalibr_imucam_chain.yaml"), "    - [0.0, 0.0, 0.0, 1.0]\n", ""));
    CHECK_THROWS_WITH_AS(io::read_kalibr_camchain(p),
                         contains(p + ": field 'cam0.T_imu_cam' has 3 rows, expected 4 (4x4)"), Error);
    p = tmp.write("f.yaml", edited(cam_data("airvo_uma_bumblebee.yaml"), "   cols: 4\n   dt: d\n   data: [-0.06871322616238257,",
                                   "   cols: 3\n   dt: d\n   data: ["));
    CHECK_THROWS_WITH_AS(io::read_airvo_stereo_yaml(p),
                         contains(p + ": field 'LEFT.D' has 3 values, expected 4 (k1, k2, k3, k4)"), Error);
    // five radtan coefficients: accepted when k3 = 0, refused otherwise
    p = tmp.write("g.yaml", edited(euroc_cam(0), "1.76187114e-05]", "1.76187114e-05, 0.0]"));
    CHECK(io::read_euroc_sensor_yaml(p).camera.params()[7] == 1.76187114e-05);
    p = tmp.write("h.yaml", edited(euroc_cam(0), "1.76187114e-05]", "1.76187114e-05, 0.01]"));
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p),
                         contains(p + ": field 'distortion_coefficients' has k3 = 0.01"), Error);
  }

  TEST_CASE("calibration errors: wrong types and values") {
    TempDir tmp;
    std::string p = tmp.write("a.yaml", edited(euroc_cam(0), "[458.654, 457.296, 367.215, 248.375]", "458.654"));
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p),
                         contains(p + ": field 'intrinsics' is a scalar ('458.654'), expected a sequence of 4 "
                                               "numbers (fu, fv, cu, cv)"),
                         Error);
    p = tmp.write("b.yaml", edited(euroc_cam(0), "457.296", "abc"));
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p),
                         contains(p + ": field 'intrinsics[1]' is 'abc', expected a number"), Error);
    p = tmp.write("c.yaml", edited(euroc_cam(0), "[752, 480]", "[752.5, 480]"));
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p),
                         contains(p + ": field 'resolution[0]' is '752.5', expected an integer"), Error);
    p = tmp.write("d.yaml", edited(euroc_cam(0), "rate_hz: 20", "rate_hz: [20]"));
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p),
                         contains(p + ": field 'rate_hz' is a sequence of 1, expected a number"), Error);
    p = tmp.write("e.yaml", edited(euroc_cam(0), "[458.654, 457.296", "[-458.654, 457.296"));
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p),
                         contains(p + ": field 'intrinsics' has focal lengths -458.654, 457.296, expected both > 0"),
                         Error);
    p = tmp.write("f.yaml", edited(cam_data("umavi_cam2_pinhole.yaml"), "image_width: 752", "image_width: \"752\""));
    CHECK_THROWS_WITH_AS(io::read_vins_camera_yaml(p),
                         contains(p + ": field 'image_width' is a string ('752'), expected an integer"), Error);
    p = tmp.write("g.yaml", edited(cam_data("airvo_uma_bumblebee.yaml"), "data: [548.675336190778, 0,", "data: [548.675336190778, 0.5,"));
    CHECK_THROWS_WITH_AS(io::read_airvo_stereo_yaml(p),
                         contains(p + ": field 'LEFT.K' has skew K[0][1] = 0.5"), Error);
    // the config's image size must be its camera's
    tmp.write("umavi_cam2_pinhole.yaml", edited(cam_data("umavi_cam2_pinhole.yaml"), "fx", "fx"));
    const std::string cfg = cam_data("umavi_parking-eng1_SunOver_hybrid_frontend.yaml");
    p = tmp.write("h.yaml", edited(cfg, "image_width: 752", "image_width: 640"));
    CHECK_THROWS_WITH_AS(io::read_uma_vi_profile(p), contains(p + ": field 'image_width' is 640, but "), Error);
    p = tmp.write("i.yaml", edited(cfg, "acc_n: 0.1", "acc_n: -0.1"));
    CHECK_THROWS_WITH_AS(io::read_uma_vi_profile(p),
                         contains(p + ": field 'acc_n' is -0.1, expected a positive value"), Error);
    // an IMU's sensor.yaml given as a camera's
    const std::string imu = test::data_dir() + "/euroc/V1_01_mini/mav0/imu0/sensor.yaml";
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(imu),
                         contains(imu + ": field 'sensor_type' is 'imu', expected 'camera'"), Error);
  }

  TEST_CASE("calibration errors: unknown or other camera models") {
    TempDir tmp;
    std::string p = tmp.write("a.yaml", edited(euroc_cam(0), "radial-tangential", "fov"));
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p),
                         contains(p + ": field 'distortion_model' is 'fov', expected 'radial-tangential' or "
                                               "'equidistant'"),
                         Error);
    CHECK_THROWS_WITH_AS(io::detect_camera_model(p), contains(p + ": field 'distortion_model' is 'fov'"),
                         Error);
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml<Equidistant<double>>(euroc_cam(0)),
                         contains(euroc_cam(0) + ": field 'distortion_model' is 'radial-tangential' "
                                                          "(pinhole-radtan), this reader expects equidistant"),
                         Error);
    p = tmp.write("b.yaml", edited(cam_data("kalibr_imucam_chain.yaml"), "camera_model: pinhole", "camera_model: omni"));
    CHECK_THROWS_WITH_AS(io::read_kalibr_camchain(p),
                         contains(p + ": field 'cam0.camera_model' is 'omni', expected 'pinhole'"), Error);
    CHECK_THROWS_WITH_AS(io::read_kalibr_camchain<Equidistant<double>>(cam_data("kalibr_imucam_chain.yaml")),
                         contains("field 'cam0.distortion_model' is 'radtan' (pinhole-radtan), this reader "
                                           "expects equidistant"),
                         Error);
    p = tmp.write("c.yaml", edited(cam_data("umavi_cam2_pinhole.yaml"), "PINHOLE", "MEI"));
    CHECK_THROWS_WITH_AS(io::read_vins_camera_yaml(p),
                         contains(p + ": field 'model_type' is 'MEI', expected 'PINHOLE' or 'KANNALA_BRANDT'"),
                         Error);
    p = tmp.write("d.yaml", edited(cam_data("airvo_uma_bumblebee.yaml"), "distortion_type: 1", "distortion_type: 2"));
    CHECK_THROWS_WITH_AS(io::read_airvo_stereo_yaml(p),
                         contains(p + ": field 'distortion_type' is 2, expected 0 (radial-tangential) or 1 "
                                               "(equidistant)"),
                         Error);
    CHECK_THROWS_WITH_AS(io::read_airvo_stereo_yaml<PinholeRadtan<double>>(cam_data("airvo_uma_bumblebee.yaml")),
                         contains("field 'distortion_type' is '1' (equidistant), this reader expects "
                                           "pinhole-radtan"),
                         Error);
  }

  TEST_CASE("calibration errors: transforms that are not rigid") {
    TempDir tmp;
    // rotation scaled by 1.01
    std::string p = tmp.write("a.yaml", edited(euroc_cam(0), "[0.0148655429818, -0.999880929698", "[0.0148655429818, -1.009880929698"));
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p),
                         contains(p + ": field 'T_BS' is not a rigid transform: its rotation is not orthonormal"),
                         Error);
    p = tmp.write("b.yaml", edited(euroc_cam(0), "0.0, 0.0, 0.0, 1.0]", "0.0, 0.0, 0.0, 2.0]"));
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p),
                         contains(p + ": field 'T_BS' is not a rigid transform: last row is [0, 0, 0, 2]"), Error);
    // a reflection: the first row negated
    p = tmp.write("c.yaml", edited(euroc_cam(0), "[0.0148655429818, -0.999880929698, 0.00414029679422,",
                                   "[-0.0148655429818, 0.999880929698, -0.00414029679422,"));
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p),
                         contains(p + ": field 'T_BS' is not a rigid transform: its rotation has determinant -1"),
                         Error);
    p = tmp.write("d.yaml", edited(cam_data("kalibr_imucam_chain.yaml"), "[0.999557249008,", "[0.5,"));
    CHECK_THROWS_WITH_AS(io::read_kalibr_camchain(p),
                         contains(p + ": field 'cam0.T_imu_cam' is not a rigid transform"), Error);
    const std::string cfg = cam_data("umavi_parking-eng1_SunOver_hybrid_frontend.yaml");
    tmp.write("umavi_cam2_pinhole.yaml", edited(cam_data("umavi_cam2_pinhole.yaml"), "fx", "fx"));
    p = tmp.write("e.yaml", edited(cfg, "[-0.9996891001069981,", "[-0.8,"));
    CHECK_THROWS_WITH_AS(io::read_uma_vi_profile(p),
                         contains(p + ": field 'body_T_cam0' is not a rigid transform"), Error);
  }

  TEST_CASE("calibration errors: malformed YAML names the file and line") {
    TempDir tmp;
    std::string p = tmp.write("a.yaml", edited(euroc_cam(0), "[458.654, 457.296, 367.215, 248.375]", "[458.654, 457.296"));
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p), contains(p + ":20: YAML: end of sequence flow not found"), Error);
    p = tmp.write("b.yaml", "a: 1\n\tb: 2\n");
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p), contains(p + ":2: YAML: illegal tab when looking for indentation"),
                         Error);
    p = tmp.write("c.yaml", "a: 1\na: 2\n");
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p), contains(p + ":2: YAML: duplicate key 'a'"), Error);
    p = tmp.write("c2.yaml", "cam0:\n  x: 1\n  y: 2\n  x: 3\n");
    CHECK_THROWS_WITH_AS(io::read_kalibr_camchain(p), contains(p + ":4: YAML: duplicate key 'x' in 'cam0'"), Error);
    p = tmp.write("d.yaml", "a:\n  b: 1\n    c: 2\n");
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p), contains(p + ":3: YAML: illegal map value"), Error);
    p = tmp.write("f.yaml", "a: 1\n---\nb: 2\n");
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p), contains(p + ":2: YAML: a second document"), Error);
    p = tmp.write("f2.yaml", "%YAML:1.0\n---\na: 1\n---\n");
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p), contains(p + ":4: YAML: a second document"), Error);
    // yaml-cpp 0.7 reads an unterminated quoted scalar to the end of the file ("open b: 2"): refused here
    p = tmp.write("g.yaml", "a: \"open\nb: 2\n");
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p), contains(p + ":1: YAML: unterminated quoted string"), Error);
    p = tmp.write("g2.yaml", "a: 'it''s\n");
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p), contains(p + ":1: YAML: unterminated quoted string"), Error);
    p = tmp.write("g3.yaml", "\"a\\\": 1\n");
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p), contains(p + ":1: YAML: unterminated quoted string"), Error);
    p = tmp.write("k.yaml", "? [1, 2]\n: x\n");
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p), contains(p + ":1: YAML: a key that is not a scalar"), Error);
    p = tmp.write("h.yaml", "- 1\n- 2\n");
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p),
                         contains(p + ": expected a map of fields at the top level, got a sequence of 2"), Error);
    p = tmp.write("i.yaml", "");
    CHECK_THROWS_WITH_AS(io::read_kalibr_camchain(p),
                         contains(p + ": expected a map of cameras (cam0, cam1, ...), got empty"), Error);
  }

  TEST_CASE("calibration errors: hostile YAML is refused, not followed") {
    TempDir tmp;
    // 100000 unclosed flow sequences: refused (yaml-cpp reads the unclosed ones as a flow map's key), not a stack overflow
    std::string p = tmp.write("deep.yaml", "a: " + std::string(100000, '['));
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p), contains(p + ":1: YAML: "), Error);
    p = tmp.write("deep2.yaml", "a: " + std::string(300, '[') + std::string(300, ']') + "\n");
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p), contains(p + ":1: YAML: nesting deeper than 256 levels"), Error);
    // a stray ',' after a document: yaml-cpp 0.7's LoadAll never returned on it (fuzz target calibration,
    // tests/fuzz/regressions/calibration/stray_comma_hang), Load dropped what follows
    for (const char* text : {",\n", "- 1\n,\n- 2\n", "# c\n   ,   0.0, 0.0]\n"}) {
      p = tmp.write("comma.yaml", text);
      CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p), contains("YAML: a second document ('---'), or content after the first"),
                           Error);
    }
    // an alias of the node it is in
    p = tmp.write("self.yaml", "a: &x [1, *x]\n");
    CHECK_THROWS_WITH_AS(io::read_euroc_sensor_yaml(p), contains(p + ":1: YAML: "), Error);
    // an alias bomb: 10 levels of 10 aliases each expand to 10^10 nodes
    std::string bomb = "l0: &l0 [x, x, x, x, x, x, x, x, x, x]\n";
    for (int i = 1; i <= 10; ++i) {
      const std::string prev = "*l" + std::to_string(i - 1);
      bomb += "l" + std::to_string(i) + ": &l" + std::to_string(i) + " [";
      for (int j = 0; j < 10; ++j) bomb += (j ? ", " : "") + prev;
      bomb += "]\n";
    }
    p = tmp.write("bomb.yaml", bomb);
    const std::string e = error_of([&] { io::read_euroc_sensor_yaml(p); });
    CHECK(e.rfind(p + ":", 0) == 0);
    CHECK(has(e, ": YAML: the document expands to more than 1000000 nodes"));
  }

  TEST_CASE("calibration: YAML anchors and aliases are read (yaml-cpp), the alias as a copy") {
    const auto d = io::internal::yaml::Document::parse("k: &k [1, 2, 3, 4]\nintrinsics: *k\n", "alias.yaml");
    CHECK(d.get_doubles(d.at(d.root(), "intrinsics"), 4) == std::vector<double>{1, 2, 3, 4});
    CHECK(d.at(d.root(), "intrinsics").name == "intrinsics");
  }
}
