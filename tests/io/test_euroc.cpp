// EuRoC/ASL and TUM readers: the committed real excerpts, ground truth and peer trajectories, and
// one test per kind of defect, each written into a temporary copy of the real files (every error
// must be a roft::Error naming the file and the line; every skipped row a warning that does).
#include <doctest/doctest.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "../test_support.hpp"
#include "roft/io/euroc.hpp"

using namespace roft;
namespace fs = std::filesystem;

namespace {

using test::read_text;
using test::error_of;
using test::contains;

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

std::string mini_dir() { return test::data_dir() + "/euroc/V1_01_mini"; }

void write_text(const fs::path& p, const std::string& s) {
  fs::create_directories(p.parent_path());
  std::ofstream f(p, std::ios::binary);
  f << s;
  REQUIRE(f.good());
}
std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}
std::string join(const std::vector<std::string>& lines, const char* eol = "\n") {
  std::string s;
  for (const auto& l : lines) s += l + eol;
  return s;
}

/// A temporary copy of V1_01_mini: the real CSV and YAML files, and empty placeholders for the
/// images that exist (the readers only check that they exist). Removed on destruction.
struct TempSequence {
  fs::path dir;
  TempSequence() {
    static int counter = 0;
    std::random_device rd;
    dir = fs::temp_directory_path() / ("roft_test_euroc_" + std::to_string(rd()) + "_" + std::to_string(++counter));
    const fs::path src = fs::path(mini_dir());
    for (const auto& e : fs::recursive_directory_iterator(src)) {
      const fs::path rel = fs::relative(e.path(), src);
      if (e.is_directory()) {
        fs::create_directories(dir / rel);
      } else if (e.path().extension() == ".png") {
        write_text(dir / rel, "");
      } else {
        write_text(dir / rel, read_text(e.path()));
      }
    }
  }
  ~TempSequence() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  TempSequence(const TempSequence&) = delete;
  TempSequence& operator=(const TempSequence&) = delete;

  std::string path(const std::string& rel) const { return (dir / rel).string(); }
  std::vector<std::string> lines(const std::string& rel) const { return lines_of(read_text(dir / rel)); }
  /// Replaces 1-based line `n` of `rel` with `text`.
  void set_line(const std::string& rel, std::size_t n, const std::string& text) const {
    auto l = lines(rel);
    REQUIRE(n >= 1);
    REQUIRE(n <= l.size());
    l[n - 1] = text;
    write_text(dir / rel, join(l));
  }
  void write(const std::string& rel, const std::string& text) const { write_text(dir / rel, text); }
};

const std::string kCam0 = "mav0/cam0/data.csv";
const std::string kCam1 = "mav0/cam1/data.csv";
const std::string kImu = "mav0/imu0/data.csv";
const std::string kGt = "mav0/state_groundtruth_estimate0/data.csv";

template <class V>
bool strictly_increasing(const V& v) {
  for (std::size_t i = 1; i < v.size(); ++i)
    if (!(v[i].t_ns > v[i - 1].t_ns)) return false;
  return true;
}

/// The numbers of a comma-separated line, parsed by the C library (independently of roft).
std::vector<double> c_numbers(const std::string& line) {
  std::vector<double> out;
  std::stringstream ss(line);
  for (std::string f; std::getline(ss, f, ',');) out.push_back(std::strtod(f.c_str(), nullptr));
  return out;
}

}  // namespace

TEST_SUITE("io_datasets") {
  TEST_CASE("euroc: the committed V1_01_mini excerpt") {
    std::vector<std::string> seen;
    io::ReadPolicy policy;
    policy.on_warning = [&](const std::string& w) { seen.push_back(w); };
    const io::EurocDataset ds = io::read_euroc(mini_dir(), policy);
    const std::string mav0 = mini_dir() + "/mav0";
    CHECK(ds.root == mav0);
    REQUIRE(ds.cameras.size() == 2);
    const io::CameraStream& cam0 = ds.cameras[0];
    const io::CameraStream* cam1 = ds.camera("cam1");
    REQUIRE(cam1 != nullptr);
    CHECK(ds.camera("cam2") == nullptr);
    CHECK(cam0.name == "cam0");
    CHECK(cam0.sensor_yaml == mav0 + "/cam0/sensor.yaml");
    REQUIRE(cam0.images.size() == 40);
    CHECK(cam0.images.front().t_ns == 1403715273262142976);
    CHECK(cam0.images.front().path == mav0 + "/cam0/data/1403715273262142976.png");
    CHECK(cam0.images.back().t_ns == 1403715275212143104);
    CHECK(fs::is_regular_file(cam0.images.back().path));
    CHECK(strictly_increasing(cam0.images));

    // cam1/data.csv has 40 rows; the images of lines 22-41 are missing.
    REQUIRE(cam1->images.size() == 20);
    CHECK(cam1->images.front().t_ns == 1403715273262142976);
    CHECK(cam1->images.back().t_ns == 1403715274212143104);
    REQUIRE(ds.warnings.size() == 20);
    for (std::size_t i = 0; i < 20; ++i) {
      CAPTURE(ds.warnings[i]);
      CHECK(has(ds.warnings[i], mav0 + "/cam1/data.csv:" + std::to_string(22 + i) + ": image "));
      CHECK(has(ds.warnings[i], "does not exist; row skipped"));
    }
    CHECK(has(ds.warnings[0], mav0 + "/cam1/data/1403715274262142976.png"));
    CHECK(seen == ds.warnings);

    // IMU: 591 rows at 200 Hz; the first compared with the file's text.
    REQUIRE(ds.imu.size() == 591);
    CHECK(strictly_increasing(ds.imu));
    const auto imu_lines = lines_of(read_text(mav0 + "/imu0/data.csv"));
    const std::vector<double> first = c_numbers(imu_lines[1]);
    REQUIRE(first.size() == 7);
    CHECK(ds.imu[0].t_ns == 1403715273262142976);
    for (int k = 0; k < 3; ++k) {
      CHECK(ds.imu[0].gyro[k] == first[1 + k]);
      CHECK(ds.imu[0].acc[k] == first[4 + k]);
    }
    CHECK(ds.imu[0].gyro.x() == -0.0020943951023931952);
    CHECK(ds.imu[0].acc.z() == -3.6938381666666662);
    CHECK(ds.imu.back().t_ns == 1403715276212143104);

    // Ground truth: 40 rows of 17 columns, quaternion w first in the file.
    CHECK(ds.groundtruth_path == mav0 + "/state_groundtruth_estimate0/data.csv");
    REQUIRE(ds.groundtruth.size() == 40);
    CHECK(strictly_increasing(ds.groundtruth));
    const GroundTruthState& g = ds.groundtruth[0];
    CHECK(g.t_ns == 1403715273262142976);
    CHECK(g.has_velocity_bias);
    CHECK(g.p_w_b.isApprox(Eigen::Vector3d(0.878895, 2.1834, 0.948427), 1e-15));
    CHECK(std::abs(g.q_w_b.norm() - 1.0) < 1e-14);
    CHECK(g.q_w_b.coeffs().isApprox(Eigen::Vector4d(-0.824237, -0.106942, -0.551702, 0.069433), 1e-5));  // x y z w
    CHECK(g.v_w_b.isApprox(Eigen::Vector3d(0.00157587, 0.00179383, -0.00231615), 1e-15));
    CHECK(g.bg.isApprox(Eigen::Vector3d(-0.00224703, 0.0215352, 0.0770299), 1e-15));
    CHECK(g.ba.isApprox(Eigen::Vector3d(-0.0180115, 0.0659796, 0.0309774), 1e-15));
    CHECK(ds.groundtruth.back().t_ns == 1403715275212142848);
  }

  TEST_CASE("euroc: mav0 itself, a trailing slash, and the free functions alone") {
    const std::string mav0 = mini_dir() + "/mav0";
    std::vector<std::string> w;
    const auto a = io::read_euroc(mav0);
    const auto b = io::read_euroc(mini_dir() + "/");
    CHECK(a.root == mav0);
    CHECK(b.root == mav0);
    CHECK(a.cameras[0].images.size() == 40);
    CHECK(b.imu.size() == 591);
    const auto cam1 = io::read_image_list(mav0 + "/cam1/data.csv", mav0 + "/cam1/data", {}, &w);
    CHECK(cam1.size() == 20);
    CHECK(w.size() == 20);
    CHECK(io::read_imu_csv(mav0 + "/imu0/data.csv").size() == 591);
    CHECK(io::read_euroc_groundtruth_csv(mav0 + "/state_groundtruth_estimate0/data.csv").size() == 40);
    // Keep: the disk is not checked.
    io::ReadPolicy keep;
    keep.missing_image = io::OnMissingImage::keep;
    CHECK(io::read_image_list(mav0 + "/cam1/data.csv", mav0 + "/cam1/data", keep, &w).size() == 40);
  }

  TEST_CASE("euroc: without a vector or callback, warnings go to std::cerr") {
    std::ostringstream captured;
    std::streambuf* old = std::cerr.rdbuf(captured.rdbuf());
    const std::string mav0 = mini_dir() + "/mav0";
    const auto cam1 = io::read_image_list(mav0 + "/cam1/data.csv", mav0 + "/cam1/data");
    std::cerr.rdbuf(old);
    CHECK(cam1.size() == 20);
    CHECK(has(captured.str(), "roft: warning: " + mav0 + "/cam1/data.csv:22: image"));
    CHECK(lines_of(captured.str()).size() == 20);
  }

  TEST_CASE("euroc: the committed MH_01 excerpt, full-sequence ground truth and peers' TUM files") {
    const std::string d = test::data_dir();
    {
      const auto ds = io::read_euroc(d + "/euroc/MH_01_10s");
      CHECK(ds.warnings.empty());
      REQUIRE(ds.cameras.size() == 1);
      REQUIRE(ds.cameras[0].images.size() == 200);
      CHECK(ds.cameras[0].images.front().t_ns == 1403636584763555584);
      CHECK(ds.cameras[0].images.back().t_ns == 1403636594713555456);
      REQUIRE(ds.imu.size() == 2290);
      CHECK(ds.imu[0].t_ns == 1403636583763559936);
      CHECK(ds.imu[0].gyro.x() == 0.0523598776);
      CHECK(ds.imu[0].acc.z() == -4.3557870417);
      CHECK(ds.groundtruth_path == d + "/euroc/MH_01_10s/groundtruth.tum");
      REQUIRE(ds.groundtruth.size() == 2290);
      CHECK(ds.groundtruth[0].t_ns == 1403636583763560000);  // "1403636583.76356", exactly
      CHECK_FALSE(ds.groundtruth[0].has_velocity_bias);
      CHECK(ds.groundtruth[0].p_w_b == Eigen::Vector3d(4.704289, -1.764755, 0.778351));
      // The file's quaternion (norm 1 + 1.2e-5, six decimals), normalized by the reader.
      CHECK(ds.groundtruth[0].q_w_b.coeffs().isApprox(Eigen::Vector4d(-0.168396, -0.814859, -0.099678, 0.545651).normalized(), 1e-12));
      CHECK(ds.groundtruth.back().t_ns == 1403636595208560000);
      CHECK(strictly_increasing(ds.groundtruth));
      CHECK(strictly_increasing(ds.imu));
    }
    {
      // The 30 s window's ground truth (TUM, body frame, 200 Hz) the VINS-Mono peer run is scored on.
      const auto t = io::read_tum_trajectory(d + "/euroc/groundtruth/MH_01_excerpt_30s.tum");
      REQUIRE(t.size() == 7033);
      CHECK(t.front().t_ns == 1403636580838560000);
      CHECK(t.back().t_ns == 1403636615998560000);
    }
    {
      const auto gt = io::read_euroc_groundtruth_csv(d + "/euroc/groundtruth/V1_01_easy.csv");
      CHECK(gt.size() == 2895);
      CHECK(gt[0].has_velocity_bias);
      for (const char* name : {"MH_05_difficult.csv", "V1_03_difficult.csv", "V2_03_difficult.csv"}) {
        const auto g = io::read_euroc_groundtruth_csv(d + "/euroc/groundtruth/" + name);
        CHECK_MESSAGE(g.size() > 20000, name);  // whole sequences at 200 Hz
        CHECK(strictly_increasing(g));
      }
    }
    {
      // TUM files with scientific-notation seconds, converted exactly.
      const auto t = io::read_tum_trajectory(d + "/peers/vins_mono_rpg/MH_01_stamped_traj_estimate.txt");
      REQUIRE(!t.empty());
      CHECK(t[0].t_ns == 1403636579763555527);
      CHECK(t[0].q_w_b.w() == 1.0);
      // evo's own V102.txt repeats 4 timestamps (lines 433, 684, 736, 788): the later rows are skipped.
      std::vector<std::string> w;
      const std::string v102_path = d + "/peers/evo/V102.txt";
      const auto v102 = io::read_tum_trajectory(v102_path, {}, &w);
      CHECK(v102[0].t_ns == 1403715529112143517);
      REQUIRE(w.size() == 4);
      CHECK(w[0] == v102_path + ":433: duplicate timestamp 1403715572212143183 (already at line 432); later row skipped");
      CHECK(strictly_increasing(v102));
    }
  }

  TEST_CASE("euroc: missing folders and files are named") {
    TempSequence s;
    const std::string root = s.dir.string();
    CHECK_THROWS_WITH_AS(io::read_euroc(root + "/nope"), contains(root + "/nope: no such directory"), Error);
    fs::create_directories(s.dir / "empty");
    CHECK_THROWS_WITH_AS(io::read_euroc(root + "/empty"), contains(root + "/empty: no mav0/ folder"), Error);

    fs::remove(s.dir / kCam0);
    CHECK_THROWS_WITH_AS(io::read_euroc(root), contains(s.path(kCam0) + ": missing (cam0 is mandatory)"), Error);
    fs::remove_all(s.dir / "mav0/cam0");
    CHECK_THROWS_WITH_AS(io::read_euroc(root), contains(s.path("mav0/cam0") + ": missing"), Error);

    TempSequence t;
    fs::remove(t.dir / kImu);
    CHECK_THROWS_WITH_AS(io::read_euroc(t.dir.string()), contains(t.path(kImu) + ": missing (imu0 is mandatory)"),
                         Error);
    CHECK_THROWS_WITH_AS(io::read_imu_csv(t.path(kImu)), contains(t.path(kImu) + ": cannot open file"), Error);
    CHECK_THROWS_WITH_AS(io::read_imu_csv(t.path("mav0")), contains(t.path("mav0") + ": is a directory"), Error);

    // cam1 present without its data.csv: a warning, the sequence still reads.
    TempSequence u;
    fs::remove(u.dir / kCam1);
    const auto ds = io::read_euroc(u.dir.string());
    CHECK(ds.cameras.size() == 1);
    REQUIRE(ds.warnings.size() == 1);
    CHECK(has(ds.warnings[0], u.path(kCam1) + ": missing; cam1 not read"));
  }

  TEST_CASE("euroc: malformed rows stop the reader, naming file, line and what was expected") {
    TempSequence s;
    const std::string imu = s.path(kImu);
    const auto original = s.lines(kImu);
    s.set_line(kImu, 17, "1403715273337142976,0.1,0.2,0.3,0.4");
    CHECK(error_of([&] { io::read_euroc(s.dir.string()); }) ==
          imu + ":17: expected 7 comma-separated numbers (timestamp_ns, w_x, w_y, w_z, a_x, a_y, a_z), got 5");

    s.set_line(kImu, 17, original[16]);
    s.set_line(kImu, 5, "1403715273282142976,0.1,abc,0.3,0.4,0.5,0.6");
    CHECK(error_of([&] { io::read_imu_csv(imu); }) == imu + ":5: field 3 (w_y): expected a number, got 'abc'");
    s.set_line(kImu, 5, "1403715273282142976,0.1,0.2,nan,0.4,0.5,0.6");
    CHECK(error_of([&] { io::read_imu_csv(imu); }) == imu + ":5: field 4 (w_z): expected a finite number, got 'nan'");
    s.set_line(kImu, 5, "1403715273282142976,0.1,0.2,0.3,0.4,0.5,0.6,");
    CHECK(has(error_of([&] { io::read_imu_csv(imu); }), imu + ":5: expected 7 comma-separated numbers"));
    s.set_line(kImu, 5, original[4]);

    const std::string cam0 = s.path(kCam0);
    s.set_line(kCam0, 3, "-1403715273362142976,1403715273362142976.png");
    CHECK(error_of([&] { io::read_euroc(s.dir.string()); }) ==
          cam0 + ":3: field 1 (timestamp_ns): expected a non-negative timestamp in nanoseconds, got '-1403715273362142976'");
    s.set_line(kCam0, 3, "99999999999999999999,1403715273362142976.png");
    CHECK(error_of([&] { io::read_euroc(s.dir.string()); }) ==
          cam0 + ":3: field 1 (timestamp_ns): got '99999999999999999999', which overflows int64 nanoseconds");
    s.set_line(kCam0, 3, "1403715273.362142976,1403715273362142976.png");
    CHECK(has(error_of([&] { io::read_euroc(s.dir.string()); }), cam0 + ":3: field 1 (timestamp_ns): expected an integer"));
    s.set_line(kCam0, 3, "1403715273362142976,");
    CHECK(error_of([&] { io::read_euroc(s.dir.string()); }) ==
          cam0 + ":3: field 2 (filename): expected an image file name, got an empty field");
    s.set_line(kCam0, 3, "1403715273362142976");
    CHECK(error_of([&] { io::read_euroc(s.dir.string()); }) ==
          cam0 + ":3: expected 2 comma-separated fields (timestamp_ns, filename), got 1");

    // The skip policy: the row is dropped with a warning that names it.
    io::ReadPolicy skip;
    skip.malformed = io::OnMalformed::skip;
    const auto ds = io::read_euroc(s.dir.string(), skip);
    CHECK(ds.cameras[0].images.size() == 39);
    REQUIRE(ds.warnings.size() == 21);
    CHECK(ds.warnings[0] == cam0 + ":3: expected 2 comma-separated fields (timestamp_ns, filename), got 1; row skipped");
  }

  TEST_CASE("euroc: malformed ground truth (columns, quaternion)") {
    TempSequence s;
    const std::string gt = s.path(kGt);
    const auto original = s.lines(kGt);
    s.set_line(kGt, 2, "1403715273262142976,0.878895,2.1834,0.948427,0.069433,-0.824237,-0.106942,-0.551702,0.00157587");
    CHECK(error_of([&] { io::read_euroc(s.dir.string()); }) ==
          gt + ":2: expected 17 comma-separated numbers (timestamp_ns, p_x, p_y, p_z, q_w, q_x, q_y, q_z, v_x, v_y, "
               "v_z, bg_x, bg_y, bg_z, ba_x, ba_y, ba_z) or 8 for the pose-only variant (timestamp_ns, p_x, p_y, p_z, "
               "q_w, q_x, q_y, q_z), got 9");
    s.set_line(kGt, 2, original[1]);
    s.set_line(kGt, 4, "1403715273362142976,0.879043,2.18353,0.948278,0.0694202,-0.824264,-0.106935,-0.551665");
    CHECK(error_of([&] { io::read_euroc_groundtruth_csv(gt); }) ==
          gt + ":4: expected 17 comma-separated numbers (timestamp_ns, p_x, p_y, p_z, q_w, q_x, q_y, q_z, v_x, v_y, "
               "v_z, bg_x, bg_y, bg_z, ba_x, ba_y, ba_z) as at line 2, got 8");
    s.set_line(kGt, 4, "1403715273362142976,0.879043,2.18353,0.948278,0.5,0,0,0,0,0,0,0,0,0,0,0,0");
    CHECK(error_of([&] { io::read_euroc_groundtruth_csv(gt); }) ==
          gt + ":4: fields 5-8 (q_w, q_x, q_y, q_z): quaternion (w, x, y, z) = (0.5, 0, 0, 0) has norm 0.5, expected 1 "
               "(within 0.001)");

    // The 8-column (pose-only) variant.
    std::vector<std::string> pose_only = {"#timestamp [ns],p_x,p_y,p_z,q_w,q_x,q_y,q_z"};
    for (std::size_t i = 1; i < original.size(); ++i) {
      auto f = c_numbers(original[i]);
      std::string row = original[i].substr(0, original[i].find(','));
      for (int k = 1; k < 8; ++k) row += "," + io::internal::format_double(f[k]);
      pose_only.push_back(row);
    }
    s.write(kGt, join(pose_only));
    const auto poses = io::read_euroc_groundtruth_csv(gt);
    REQUIRE(poses.size() == 40);
    CHECK_FALSE(poses[0].has_velocity_bias);
    CHECK(poses[0].p_w_b.x() == 0.878895);
    CHECK(poses[0].ba.isZero());
  }

  TEST_CASE("euroc: duplicate timestamps (skip the later row, or stop)") {
    TempSequence s;
    const std::string cam0 = s.path(kCam0);
    const auto l = s.lines(kCam0);
    s.set_line(kCam0, 5, l[3]);  // line 5 repeats line 4
    const auto ds = io::read_euroc(s.dir.string());
    CHECK(ds.cameras[0].images.size() == 39);
    CHECK(strictly_increasing(ds.cameras[0].images));
    REQUIRE(ds.warnings.size() == 21);
    CHECK(ds.warnings[0] == cam0 + ":5: duplicate timestamp 1403715273362142976 (already at line 4); later row skipped");
    io::ReadPolicy strict;
    strict.duplicate = io::OnDuplicate::error;
    CHECK(error_of([&] { io::read_euroc(s.dir.string(), strict); }) ==
          cam0 + ":5: duplicate timestamp 1403715273362142976 (already at line 4); expected strictly increasing timestamps");
  }

  TEST_CASE("euroc: unsorted timestamps (stop, or sort with a warning)") {
    TempSequence s;
    const std::string imu = s.path(kImu);
    auto l = s.lines(kImu);
    const auto sorted = io::read_imu_csv(imu);
    std::swap(l[9], l[10]);  // lines 10 and 11
    s.write(kImu, join(l));
    const std::string t10 = l[9].substr(0, l[9].find(',')), t11 = l[10].substr(0, l[10].find(','));
    CHECK(error_of([&] { io::read_euroc(s.dir.string()); }) ==
          imu + ":11: timestamp " + t11 + " is earlier than " + t10 + " at line 10; expected increasing timestamps");
    io::ReadPolicy sort;
    sort.unsorted = io::OnUnsorted::sort;
    std::vector<std::string> w;
    const auto imu_sorted = io::read_imu_csv(imu, sort, &w);
    REQUIRE(imu_sorted.size() == sorted.size());
    for (std::size_t i = 0; i < sorted.size(); ++i) {
      CHECK(imu_sorted[i].t_ns == sorted[i].t_ns);
      CHECK(imu_sorted[i].gyro == sorted[i].gyro);
    }
    REQUIRE(w.size() == 1);
    CHECK(w[0] == imu + ":11: timestamp " + t11 + " is earlier than " + t10 + " at line 10; rows sorted by timestamp");
    // Sorting first, then duplicates: a repeated timestamp far away is found after sorting.
    l = s.lines(kImu);
    l[30] = l[3];
    s.write(kImu, join(l));
    w.clear();
    CHECK(io::read_imu_csv(imu, sort, &w).size() == sorted.size() - 1);
    REQUIRE(w.size() == 3);
    CHECK(has(w[2], imu + ":31: duplicate timestamp"));
    CHECK(has(w[2], "(already at line 4); later row skipped"));
  }

  TEST_CASE("euroc: missing images (skip with a warning, stop, or keep)") {
    TempSequence s;
    const std::string cam0 = s.path(kCam0);
    const std::string img = s.path("mav0/cam0/data/1403715273512143104.png");  // line 7
    fs::remove(img);
    const auto ds = io::read_euroc(s.dir.string());
    CHECK(ds.cameras[0].images.size() == 39);
    REQUIRE(ds.warnings.size() == 21);
    CHECK(ds.warnings[0] == cam0 + ":7: image " + img + " does not exist; row skipped");
    io::ReadPolicy strict;
    strict.missing_image = io::OnMissingImage::error;
    CHECK(error_of([&] { io::read_euroc(s.dir.string(), strict); }) == cam0 + ":7: image " + img + " does not exist");
    io::ReadPolicy keep;
    keep.missing_image = io::OnMissingImage::keep;
    const auto kept = io::read_euroc(s.dir.string(), keep);
    CHECK(kept.cameras[0].images.size() == 40);
    CHECK(kept.cameras[1].images.size() == 40);
    CHECK(kept.warnings.empty());

    // Every cam0 image missing: cam0 must not be empty.
    fs::remove_all(s.dir / "mav0/cam0/data");
    const std::string e = error_of([&] { io::read_euroc(s.dir.string()); });
    CHECK(has(e, cam0 + ": no images left, every row was skipped (the first: " + cam0 + ":2: image"));
    // Every cam1 image missing: cam1 is kept, empty, with a warning.
    TempSequence t;
    fs::remove_all(t.dir / "mav0/cam1/data");
    const auto ds1 = io::read_euroc(t.dir.string());
    CHECK(ds1.cameras[1].images.empty());
    REQUIRE(ds1.warnings.size() == 41);
    CHECK(ds1.warnings[40] == t.path(kCam1) + ": no images left, every row was skipped; cam1 is empty");
  }

  TEST_CASE("euroc: CRLF, a byte-order mark, trailing whitespace and blank lines are accepted") {
    TempSequence s;
    const auto reference = io::read_euroc(s.dir.string());
    for (const std::string& rel : {kCam0, kCam1, kImu, kGt}) {
      auto l = s.lines(rel);
      for (std::size_t i = 1; i < l.size(); i += 3) l[i] += "  \t";
      s.write(rel, "\xEF\xBB\xBF" + join(l, "\r\n") + "\r\n\r\n   \r\n\n");
    }
    const auto ds = io::read_euroc(s.dir.string());
    REQUIRE(ds.cameras.size() == 2);
    CHECK(ds.cameras[0].images.size() == 40);
    CHECK(ds.cameras[0].images.back().path == reference.cameras[0].images.back().path);
    CHECK(ds.cameras[1].images.size() == 20);
    REQUIRE(ds.imu.size() == reference.imu.size());
    for (std::size_t i = 0; i < ds.imu.size(); ++i) {
      CHECK(ds.imu[i].t_ns == reference.imu[i].t_ns);
      CHECK(ds.imu[i].acc == reference.imu[i].acc);
    }
    REQUIRE(ds.groundtruth.size() == 40);
    CHECK(ds.groundtruth[39].ba == reference.groundtruth[39].ba);
    CHECK(ds.warnings == reference.warnings);  // the same line numbers
  }

  TEST_CASE("euroc: files with no data rows are errors") {
    TempSequence s;
    s.write(kCam0, "#timestamp [ns],filename\n");
    CHECK(error_of([&] { io::read_euroc(s.dir.string()); }) ==
          s.path(kCam0) + ": no images: the file has no data rows (only a header, comments or nothing)");
    s.write(kCam0, "");
    CHECK(has(error_of([&] { io::read_euroc(s.dir.string()); }), s.path(kCam0) + ": no images"));
    TempSequence t;
    t.write(kImu, "#timestamp [ns],w_RS_S_x [rad s^-1]\r\n\r\n");
    CHECK(has(error_of([&] { io::read_euroc(t.dir.string()); }), t.path(kImu) + ": no IMU samples: the file has no data rows"));
    t.write(kImu, "1403715273262142976,0,0,0,0,0,x\n");
    io::ReadPolicy skip;
    skip.malformed = io::OnMalformed::skip;
    CHECK(has(error_of([&] { io::read_euroc(t.dir.string(), skip); }),
              t.path(kImu) + ": no IMU samples left, every row was skipped (the first: " + t.path(kImu) + ":1: field 7"));
  }

  TEST_CASE("euroc: ground truth from groundtruth.tum beside mav0") {
    TempSequence s;
    fs::remove_all(s.dir / "mav0/state_groundtruth_estimate0");
    s.write("groundtruth.tum",
            "# timestamp(s) tx ty tz qx qy qz qw\n"
            "1403715273.262142976 1 2 3 0 0 0 1\n"
            "1403715273.3121431 4 5 6 0 0 0.70710678 0.70710678\n");
    const auto ds = io::read_euroc(s.dir.string());
    CHECK(ds.groundtruth_path == s.path("groundtruth.tum"));
    REQUIRE(ds.groundtruth.size() == 2);
    CHECK(ds.groundtruth[0].t_ns == 1403715273262142976);
    CHECK(ds.groundtruth[1].t_ns == 1403715273312143100);
    CHECK(ds.groundtruth[1].p_w_b == Eigen::Vector3d(4, 5, 6));
    CHECK(std::abs(ds.groundtruth[1].q_w_b.norm() - 1) < 1e-15);
    CHECK_FALSE(ds.groundtruth[1].has_velocity_bias);
    CHECK(io::read_euroc(s.path("mav0")).groundtruth.size() == 2);  // also when given mav0

    // A TUM-VI-like sequence: mocap0 only, which is not taken as the body's ground truth.
    fs::remove(s.dir / "groundtruth.tum");
    s.write("mav0/mocap0/data.csv", "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],"
                                    "q_RS_y [],q_RS_z []\n1403715273262142976,1,2,3,1,0,0,0\n");
    const auto tumvi = io::read_euroc(s.dir.string());
    CHECK(tumvi.groundtruth.empty());
    CHECK(tumvi.groundtruth_path.empty());
    CHECK(has(tumvi.warnings.back(), s.path("mav0/mocap0/data.csv") + ": present but not read as ground truth"));
    const auto mocap = io::read_euroc_groundtruth_csv(s.path("mav0/mocap0/data.csv"));
    REQUIRE(mocap.size() == 1);
    CHECK(mocap[0].q_w_b.w() == 1.0);
    CHECK_FALSE(mocap[0].has_velocity_bias);

    TempSequence t;
    t.write("groundtruth.tum", "1403715273.262142976 1 2 3 0 0 0 1\n");
    const auto both = io::read_euroc(t.dir.string());
    CHECK(both.groundtruth.size() == 40);
    CHECK(both.warnings.back() == t.path("groundtruth.tum") + ": present but not read (ground truth taken from " +
                                      t.path(kGt) + ")");
  }

  TEST_CASE("tum: bad rows") {
    TempSequence s;
    const std::string p = s.path("bad.tum");
    s.write("bad.tum", "# t x y z qx qy qz qw\n1.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 0 0.9\n");
    CHECK(error_of([&] { io::read_tum_trajectory(p); }) ==
          p + ":3: fields 5-8 (qx, qy, qz, qw): quaternion (w, x, y, z) = (0.9, 0, 0, 0) has norm 0.9, expected 1 (within "
              "0.001)");
    io::ReadPolicy skip;
    skip.malformed = io::OnMalformed::skip;
    std::vector<std::string> w;
    CHECK(io::read_tum_trajectory(p, skip, &w).size() == 1);
    REQUIRE(w.size() == 1);
    CHECK(has(w[0], p + ":3: fields 5-8"));
    io::ReadPolicy loose;
    loose.quaternion_tolerance = 0.2;
    const auto loose_read = io::read_tum_trajectory(p, loose);
    REQUIRE(loose_read.size() == 2);
    CHECK(loose_read[1].q_w_b.w() == 1.0);  // normalized

    s.write("bad.tum", "1.0,0,0,0,0,0,0,1\n");
    CHECK(error_of([&] { io::read_tum_trajectory(p); }) ==
          p + ":1: expected 8 space-separated numbers (t [s], x, y, z, qx, qy, qz, qw), got 1");
    s.write("bad.tum", "\n\n-1.0 0 0 0 0 0 0 1\n");
    CHECK(has(error_of([&] { io::read_tum_trajectory(p); }), p + ":3: field 1 (t [s]): expected a non-negative time"));
    s.write("bad.tum", "1.0 0 0 0 0 0 0 1\n1e30 0 0 0 0 0 0 1\n");
    CHECK(has(error_of([&] { io::read_tum_trajectory(p); }), p + ":2: field 1 (t [s]): got '1e30', which overflows"));
    s.write("bad.tum", "2.0 0 0 0 0 0 0 1\n1.0 0 0 0 0 0 0 1\n");
    CHECK(error_of([&] { io::read_tum_trajectory(p); }) ==
          p + ":2: timestamp 1000000000 is earlier than 2000000000 at line 1; expected increasing timestamps");
    s.write("bad.tum", "# only a header\n");
    CHECK(error_of([&] { io::read_tum_trajectory(p); }) ==
          p + ": no poses: the file has no data rows (only a header, comments or nothing)");
  }

  TEST_CASE("tum: seconds are converted to nanoseconds exactly, from the text") {
    auto ns = [](const char* s) {
      int64_t v = -1;
      const std::string err = io::internal::parse_seconds_ns(s, v);
      CAPTURE(s);
      CAPTURE(err);
      REQUIRE(err.empty());
      return v;
    };
    auto bad = [](const char* s) {
      int64_t v = 0;
      return io::internal::parse_seconds_ns(s, v);
    };
    CHECK(ns("1403636580.838555000") == 1403636580838555000);
    CHECK(ns("1403636580.83856") == 1403636580838560000);
    CHECK(ns("1403715273.262142976") == 1403715273262142976);
    CHECK(ns("1.403636579763555527e+09") == 1403636579763555527);
    CHECK(ns("1403636579763555527E-9") == 1403636579763555527);
    CHECK(ns("12") == 12000000000);
    CHECK(ns("5.") == 5000000000);
    CHECK(ns(".5") == 500000000);
    CHECK(ns("0") == 0);
    CHECK(ns("000.000000001") == 1);
    CHECK(ns("0.0000000005") == 1);        // halves round up
    CHECK(ns("0.00000000049999") == 0);
    CHECK(ns("1.9999999999") == 2000000000);
    CHECK(ns("1e-20") == 0);
    CHECK(ns("9223372036.854775807") == std::numeric_limits<int64_t>::max());
    CHECK(has(bad("9223372036.854775808"), "overflows int64"));
    CHECK(has(bad("9223372036.8547758075"), "overflows int64"));
    CHECK(has(bad("1e10000000000"), "overflows int64"));
    for (const char* s : {"", "-1", "+1", "1.2.3", "abc", "1e", "1e+", "nan", "inf", "1 ", ".", "e5", "0x10"})
      CHECK_FALSE(bad(s).empty());
  }

  TEST_CASE("tum: write then read is nanosecond-exact") {
    TempSequence s;
    const std::string p = s.path("out.tum");
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-100, 100);
    std::vector<StampedPose> poses;
    for (int64_t t : {int64_t{0}, int64_t{1}, int64_t{999999999}, int64_t{1000000000}, int64_t{1403636580838555000},
                      int64_t{1403636580838555001}, std::numeric_limits<int64_t>::max()}) {
      StampedPose q;
      q.t_ns = t;
      q.p_w_b = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 1e-3;
      q.q_w_b = Eigen::Quaterniond(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng))).normalized();
      poses.push_back(q);
    }
    io::write_tum_trajectory(p, poses);
    const std::string text = read_text(p);
    CHECK(has(text, "\n1403636580.838555000 "));
    CHECK(has(text, "\n0.000000001 "));
    CHECK(has(text, "\n9223372036.854775807 "));
    const auto back = io::read_tum_trajectory(p);
    REQUIRE(back.size() == poses.size());
    for (std::size_t i = 0; i < poses.size(); ++i) {
      CHECK(back[i].t_ns == poses[i].t_ns);
      CHECK(back[i].p_w_b == poses[i].p_w_b);
      CHECK((back[i].q_w_b.coeffs() - poses[i].q_w_b.coeffs()).cwiseAbs().maxCoeff() < 1e-15);
    }
    StampedPose neg;
    neg.t_ns = -1;
    CHECK(has(error_of([&] { io::write_tum_trajectory(p, {neg}); }), p + ": pose 0 has negative timestamp -1 ns"));
    StampedPose inf;
    inf.p_w_b.x() = std::numeric_limits<double>::infinity();
    CHECK(has(error_of([&] { io::write_tum_trajectory(p, {poses[0], inf}); }), p + ": pose 1 (t = 0 ns) has a non-finite"));
    CHECK(has(error_of([&] { io::write_tum_trajectory(s.path("no/such/dir/x.tum"), poses); }), "cannot open for writing"));
  }

  TEST_CASE("tum: a stream writes what write_tum_trajectory writes, readable after every pose; files replaced atomically") {
    TempSequence s;
    std::vector<StampedPose> poses;
    for (int k = 0; k < 5; ++k) {
      StampedPose q;
      q.t_ns = 1403636580838555000 + 50'000'000LL * k;
      q.p_w_b = Eigen::Vector3d(0.1 * k, -0.2, 1.0 / 3.0);
      q.q_w_b = Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * k, Eigen::Vector3d::UnitZ()));
      poses.push_back(q);
    }
    const std::string whole = s.path("whole.tum"), streamed = s.path("streamed.tum");
    io::write_tum_trajectory(whole, poses);
    CHECK_FALSE(std::filesystem::exists(whole + ".tmp"));
    {
      io::TumTrajectoryStream tum(streamed);
      CHECK(read_text(streamed) == "# timestamp(s) tx ty tz qx qy qz qw\n");  // the header, on disk at once
      for (std::size_t i = 0; i < poses.size(); ++i) {
        tum.append(poses[i]);
        // what a process killed now would leave: every pose so far, on disk (flushed), readable
        CHECK(io::read_tum_trajectory(streamed).size() == i + 1);
      }
      CHECK(tum.size() == poses.size());
      StampedPose inf = poses[0];
      inf.q_w_b.coeffs()[0] = std::numeric_limits<double>::quiet_NaN();
      CHECK(has(error_of([&] { tum.append(inf); }), streamed + ": pose 5 (t = 1403636580838555000 ns) has a non-finite value"));
    }
    CHECK(read_text(streamed) == read_text(whole));
    CHECK(has(error_of([&] { io::TumTrajectoryStream bad(s.path("no/such/dir/x.tum")); }), "x.tum: cannot open for writing"));
    // write_file_atomically replaces the whole file and leaves no temporary.
    const std::string f = s.path("metrics.json");
    io::write_file_atomically(f, "{\"a\": 1}\n");
    io::write_file_atomically(f, "{}\n");
    CHECK(read_text(f) == "{}\n");
    CHECK_FALSE(std::filesystem::exists(f + ".tmp"));
    CHECK(has(error_of([&] { io::write_file_atomically(s.path("no/such/dir/m.json"), "x"); }), "m.json.tmp: cannot open for writing"));
  }
}
