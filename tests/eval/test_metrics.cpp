// ATE, RPE and the whole evaluation on synthetic trajectories with known answers, the statistics,
// and the trajectory-file reader (formats, duplicates, errors naming file and line).
#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/eval.hpp"  // the umbrella compiles as a whole
#include "roft/eval/evaluate.hpp"
#include "roft/eval/statistics.hpp"
#include "roft/eval/trajectory_file.hpp"

using namespace roft::eval;
using roft::StampedPose;

namespace {
constexpr std::int64_t ms = 1'000'000;

/// A curved ground truth: positions on a helix, orientations turning about a tilted axis.
std::vector<StampedPose> helix(int n) {
  std::vector<StampedPose> v;
  for (int i = 0; i < n; ++i) {
    const double s = 0.05 * i;
    v.push_back({i * 50 * ms, Eigen::Vector3d(2 * std::cos(s), 2 * std::sin(s), 0.1 * s),
                 Eigen::Quaterniond(Eigen::AngleAxisd(1.3 * s, Eigen::Vector3d(0.1, -0.3, 1).normalized()))});
  }
  return v;
}

Eigen::Isometry3d iso(const StampedPose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = p.q_w_b.toRotationMatrix();
  T.translation() = p.p_w_b;
  return T;
}
StampedPose pose(std::int64_t t, const Eigen::Isometry3d& T) {
  return {t, T.translation(), Eigen::Quaterniond(T.rotation()).normalized()};
}

std::string tmp(const std::string& name) {
  std::filesystem::create_directories(ROFT_EVAL_TMP_DIR);
  return std::string(ROFT_EVAL_TMP_DIR) + "/" + name;
}
void write(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }
}  // namespace

TEST_SUITE("eval_metrics") {
TEST_CASE("statistics: evo's rmse, mean, median, std, min, max, sse") {
  const Statistics s = statistics({4, 1, 3, 2});
  CHECK(s.count == 4);
  CHECK(s.mean == doctest::Approx(2.5));
  CHECK(s.median == doctest::Approx(2.5));  // even count: mean of the middle two
  CHECK(s.rmse == doctest::Approx(std::sqrt(7.5)));
  CHECK(s.std == doctest::Approx(std::sqrt(1.25)));  // population std (numpy's ddof = 0)
  CHECK(s.min == 1);
  CHECK(s.max == 4);
  CHECK(s.sse == doctest::Approx(30));
  CHECK(statistics({5, 1, 3}).median == 3);
  CHECK_THROWS_AS(statistics({}), roft::Error);
}

TEST_CASE("ATE: a constant offset is the error without alignment and vanishes with SE3") {
  const auto gt = helix(100);
  auto est = gt;
  for (auto& p : est) p.p_w_b += Eigen::Vector3d(0.3, 0.4, 0);
  const Alignment none = align(gt, est, {.mode = AlignMode::none});
  const AteResult a = ate(gt, none.est);
  CHECK(a.stats.rmse == doctest::Approx(0.5).epsilon(1e-12));
  CHECK(a.stats.min == doctest::Approx(0.5).epsilon(1e-12));
  CHECK(a.stats.max == doctest::Approx(0.5).epsilon(1e-12));
  CHECK(ate(gt, align(gt, est, {.mode = AlignMode::se3}).est).stats.max < 1e-9);
  // ATE is the distance per pose: a sine-shaped error gives the known RMSE 0.2 / sqrt(2)
  auto wavy = gt;
  for (std::size_t i = 0; i < wavy.size(); ++i) wavy[i].p_w_b.z() += 0.2 * std::sin(2 * M_PI * static_cast<double>(i) / 25);
  CHECK(ate(gt, wavy).stats.rmse == doctest::Approx(0.2 / std::sqrt(2)).epsilon(1e-9));
}

TEST_CASE("RPE: a constant per-frame body-frame drift D gives |t_D| for every pair") {
  const auto gt = helix(200);
  Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
  D.translate(Eigen::Vector3d(0.003, -0.004, 0.0));  // 5 mm per frame
  D.rotate(Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitZ()));
  std::vector<StampedPose> est = {gt[0]};
  for (std::size_t k = 1; k < gt.size(); ++k)
    est.push_back(pose(gt[k].t_ns, iso(est.back()) * (iso(gt[k - 1]).inverse() * iso(gt[k])) * D));
  const RpeResult r = rpe(gt, est);
  REQUIRE(r.pairs.size() == 199);
  CHECK(r.pairs.front() == std::pair<std::size_t, std::size_t>{0, 1});
  CHECK(r.stats.min == doctest::Approx(0.005).epsilon(1e-9));
  CHECK(r.stats.max == doctest::Approx(0.005).epsilon(1e-9));
  CHECK(r.t_ns[0] == gt[1].t_ns);
  // Invariant to an SE3 alignment of the estimate and to origin alignment.
  const Alignment a = align(gt, est, {.mode = AlignMode::se3, .origin = true});
  CHECK(rpe(gt, a.est).stats.rmse == doctest::Approx(0.005).epsilon(1e-9));
  // delta 3 frames, consecutive: pairs (0,3), (3,6), ...; E = Q_rel^-1 (Q_01 D Q_12 D Q_23 D) in closed form
  const RpeResult r3 = rpe(gt, est, {.delta = 3});
  CHECK(r3.pairs.size() == 66);
  CHECK(r3.pairs[1] == std::pair<std::size_t, std::size_t>{3, 6});
  const Eigen::Isometry3d Q01 = iso(gt[0]).inverse() * iso(gt[1]), Q12 = iso(gt[1]).inverse() * iso(gt[2]),
                          Q23 = iso(gt[2]).inverse() * iso(gt[3]);
  const Eigen::Isometry3d E = (Q01 * Q12 * Q23).inverse() * (Q01 * D * Q12 * D * Q23 * D);
  CHECK(r3.errors[0] == doctest::Approx(E.translation().norm()).epsilon(1e-9));
  // all pairs: (i, i + 3) for every i
  CHECK(rpe(gt, est, {.delta = 3, .all_pairs = true}).pairs.size() == 197);
}

TEST_CASE("RPE: constant-velocity scale drift: closed form, and Sim3 alignment removes it") {
  // ground truth along x at 0.1 m per frame; the estimate at 0.11 m per frame, no rotation
  std::vector<StampedPose> gt, est;
  for (int i = 0; i < 50; ++i) {
    gt.push_back({i * 50 * ms, Eigen::Vector3d(0.1 * i, 0.02 * i * i / 50.0, 0.01 * std::sin(i)), Eigen::Quaterniond::Identity()});
    est.push_back({i * 50 * ms, 1.1 * gt.back().p_w_b, Eigen::Quaterniond::Identity()});
  }
  const RpeResult r = rpe(gt, est);
  for (std::size_t k = 0; k < r.pairs.size(); ++k)
    CHECK(r.errors[k] == doctest::Approx(0.1 * (gt[k + 1].p_w_b - gt[k].p_w_b).norm()).epsilon(1e-9));
  // Sim3 alignment scales the estimate's translations (evo_rpe -a -s): the error disappears.
  const Alignment s = align(gt, est, {.mode = AlignMode::sim3});
  CHECK(s.transform.s == doctest::Approx(1 / 1.1).epsilon(1e-12));
  CHECK(rpe(gt, s.est).stats.max < 1e-12);
}

TEST_CASE("RPE: delta in metres picks pairs on the estimate's path as evo does") {
  // 0.125 m steps (exact in binary), delta 0.25 m: ids where the path since the last id reaches
  // 0.25: 2, 4, 6, ... (pose 0 is not an id); pairs (2,4), (4,6), ...
  std::vector<StampedPose> est, gt;
  for (int i = 0; i < 21; ++i) {
    est.push_back({i * 50 * ms, Eigen::Vector3d(0.125 * i, 0, 0), Eigen::Quaterniond::Identity()});
    gt.push_back({i * 50 * ms, Eigen::Vector3d(0.12 * i, 0, 0), Eigen::Quaterniond::Identity()});
  }
  const RpeResult r = rpe(gt, est, {.delta = 0.25, .unit = DeltaUnit::metres});
  REQUIRE(r.pairs.size() == 9);
  CHECK(r.pairs.front() == std::pair<std::size_t, std::size_t>{2, 4});
  CHECK(r.pairs.back() == std::pair<std::size_t, std::size_t>{18, 20});
  CHECK(r.stats.mean == doctest::Approx(0.01));  // 2 * (0.125 - 0.12)
  // from the reference's path (0.12 m steps): ids 3, 6, 9, ... (0.36 >= 0.25)
  const RpeResult rr = rpe(gt, est, {.delta = 0.25, .unit = DeltaUnit::metres, .pairs_from_reference = true});
  CHECK(rr.pairs.front() == std::pair<std::size_t, std::size_t>{3, 6});
  // all pairs: each i with the j whose path distance is nearest 0.25 (within 10 %): j = i + 2
  const RpeResult ra = rpe(gt, est, {.delta = 0.25, .unit = DeltaUnit::metres, .all_pairs = true});
  CHECK(ra.pairs.size() == 19);
  CHECK(ra.pairs.front() == std::pair<std::size_t, std::size_t>{0, 2});
  // too long a delta: no pairs, an error
  CHECK_THROWS_AS(rpe(gt, est, {.delta = 100, .unit = DeltaUnit::metres}), roft::Error);
  CHECK_THROWS_AS(rpe(gt, est, {.delta = 30}), roft::Error);
  CHECK_THROWS_AS(rpe(gt, est, {.delta = 1.5}), roft::Error);
}

TEST_CASE("evaluate: associate, align and measure in one call; evo's command lines") {
  const auto gt = helix(400);  // 20 Hz
  std::vector<StampedPose> est;
  Sim3 T;
  T.R = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T.t = Eigen::Vector3d(1, 2, 3);
  T.s = 0.8;
  for (std::size_t i = 10; i < 300; i += 2) {
    StampedPose p = T.apply(gt[i]);
    p.t_ns += 3 * ms;  // within 10 ms
    est.push_back(p);
  }
  EvalOptions opt;
  opt.align.mode = AlignMode::sim3;
  const EvalResult r = evaluate(gt, est, opt);
  CHECK(r.association.size() == est.size());
  CHECK(r.ref[0].t_ns == gt[10].t_ns);
  CHECK(r.alignment.s == doctest::Approx(1 / 0.8).epsilon(1e-12));
  CHECK(r.ate.stats.max < 1e-9);
  CHECK(r.rpe.stats.max < 1e-9);
  CHECK(r.rpe.pairs.size() == est.size() - 1);
  const EvoCommands c = evo_commands("euroc", "gt.csv", "est.txt", opt);
  CHECK(c.ape == "evo_ape euroc gt.csv est.txt -a -s -r trans_part");
  CHECK(c.rpe == "evo_rpe euroc gt.csv est.txt -a -s -r trans_part --delta 1 --delta_unit f");
  const EvoCommands d = evo_commands(
      "tum", "a", "b",
      {.association = {.offset_ns = 500 * ms}, .align = {.mode = AlignMode::none, .origin = true},
       .rpe = {.delta = 0.5, .unit = DeltaUnit::metres}});
  CHECK(d.ape == "evo_ape tum a b --align_origin --t_offset 0.5 -r trans_part");
  CHECK(d.rpe == "evo_rpe tum a b --align_origin --t_offset 0.5 -r trans_part --delta 0.5 --delta_unit m");
}

TEST_CASE("trajectory files: TUM and EuRoC CSV detected; duplicates kept as evo keeps them, or dropped") {
  const std::string tum = tmp("dup.txt"), csv = tmp("gt.csv"), csv_txt = tmp("gt_as_txt.data");
  write(tum,
        "# t x y z qx qy qz qw\n"
        "1.5 1 2 3 0 0 0 1\n"
        "1.6 1 2 4 0 0 0 1\n"
        "1.6 1 2 5 0 0 0 1\n"
        "1.7 1 2 6 0 0 0 2\n");  // quaternion norm 2: off by more than the tolerance
  CHECK_THROWS_WITH_AS(read_trajectory(tum), doctest::Contains("dup.txt:5: fields 5-8 (qx, qy, qz, qw)"), roft::Error);
  write(tum,
        "# t x y z qx qy qz qw\n"
        "1.5 1 2 3 0 0 0 1\n"
        "1.6 1 2 4 0 0 0 1\n"
        "1.6 1 2 5 0 0 0 1\n"
        "1.7 1 2 6 0 0 0.6 0.8\n");
  const TrajectoryFile keep = read_trajectory(tum);
  CHECK(keep.format == TrajectoryFormat::tum);
  REQUIRE(keep.poses.size() == 4);
  CHECK(keep.duplicate_rows == 1);
  CHECK(keep.poses[2].p_w_b.z() == 5);
  CHECK(keep.poses[3].t_ns == 1'700'000'000);
  CHECK(keep.poses[3].q_w_b.z() == doctest::Approx(0.6));
  REQUIRE(keep.warnings.size() == 1);
  CHECK(keep.warnings[0].find("dup.txt:4: duplicate timestamp") != std::string::npos);
  CHECK(keep.warnings[0].find("kept") != std::string::npos);
  const TrajectoryFile first = read_trajectory(tum, Duplicates::first);
  REQUIRE(first.poses.size() == 3);
  CHECK(first.poses[2].p_w_b.z() == 6);

  const std::string row = ",1,2,3,1,0,0,0,0,0,0,0,0,0,0,0,0\n";
  write(csv, "#timestamp,...\n1000" + row + "2000" + row);
  const TrajectoryFile c = read_trajectory(csv);
  CHECK(c.format == TrajectoryFormat::euroc_csv);
  CHECK(c.poses.size() == 2);
  CHECK(c.poses[1].t_ns == 2000);
  write(csv_txt, "1000,1,2,3,1,0,0,0\n2000,1,2,3,0,1,0,0\n");  // 8-column pose CSV, detected by content
  const TrajectoryFile c8 = read_trajectory(csv_txt);
  CHECK(c8.format == TrajectoryFormat::euroc_csv);
  CHECK(c8.poses[1].q_w_b.x() == 1);
}

TEST_CASE("trajectory files: errors name the file, the line and what was expected") {
  CHECK_THROWS_WITH_AS(read_trajectory("/nonexistent/traj.txt"), doctest::Contains("/nonexistent/traj.txt: cannot open"),
                       roft::Error);
  const std::string bad = tmp("bad.txt"), empty = tmp("empty.txt"), unsorted = tmp("unsorted.csv");
  write(bad, "1.5 1 2 3 0 0 0 1\n1.6 1 2 x 0 0 0 1\n");
  CHECK_THROWS_WITH_AS(read_trajectory(bad), doctest::Contains("bad.txt:2: field 4 (z): expected a number, got 'x'"),
                       roft::Error);
  write(empty, "# only a comment\n");
  CHECK_THROWS_WITH_AS(read_trajectory(empty), doctest::Contains("empty.txt: no poses"), roft::Error);
  write(unsorted, "2000,1,2,3,1,0,0,0\n1000,1,2,3,1,0,0,0\n");
  CHECK_THROWS_WITH_AS(read_trajectory(unsorted), doctest::Contains("unsorted.csv:2: timestamp 1000 is earlier"),
                       roft::Error);
}
}
