// Timestamp association with evo's semantics: nearest stamp within max_diff, the shorter trajectory
// matched into the longer, ties to the earlier pose, offsets on the estimate, duplicates kept.
#include <doctest/doctest.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/eval/association.hpp"

using namespace roft::eval;

namespace {
constexpr std::int64_t ms = 1'000'000;
std::vector<std::int64_t> stamps(std::int64_t t0, std::int64_t step, int n) {
  std::vector<std::int64_t> t;
  for (int i = 0; i < n; ++i) t.push_back(t0 + i * step);
  return t;
}
}  // namespace

TEST_SUITE("eval_metrics") {
TEST_CASE("association: a 20 Hz jittered estimate into a 200 Hz ground truth") {
  const std::int64_t t0 = 1'403'636'580'000'000'000;
  const auto gt = stamps(t0, 5 * ms, 2000);  // 10 s
  std::mt19937 rng(1);
  std::uniform_int_distribution<std::int64_t> jitter(-2 * ms, 2 * ms);
  std::vector<std::int64_t> est;
  std::vector<std::size_t> expected;
  for (int k = 0; k < 200; ++k) {
    const std::int64_t j = jitter(rng);
    est.push_back(t0 + k * 50 * ms + j);
    // the nearest 5 ms grid point (|j| <= 2 ms < 2.5 ms): index 10 k + round(j / 5 ms) = 10 k
    expected.push_back(static_cast<std::size_t>(10 * k));
  }
  est.front() = t0 + 1 * ms;  // inside the grid anyway
  const Association a = associate_timestamps(gt, est);
  CHECK(a.est_is_shorter);
  CHECK(a.max_pairs == 200);
  REQUIRE(a.size() == 200);
  for (std::size_t k = 0; k < 200; ++k) {
    CHECK(a.est_index[k] == k);
    CHECK(a.ref_index[k] == expected[k]);
  }
}

TEST_CASE("association: missing ground truth drops the estimate poses farther than max_diff") {
  auto gt = stamps(0, 10 * ms, 100);                // 0 .. 990 ms
  gt.erase(gt.begin() + 40, gt.begin() + 60);       // gap: 400 .. 590 ms missing (390 -> 600)
  const auto est = stamps(3 * ms, 20 * ms, 40);     // 3, 23, ..., 783 ms
  const Association a = associate_timestamps(gt, est);
  // est at 383 -> gt 380 (3 ms) kept; 403 -> 390 (13 ms) dropped ... 583 -> 600 (17 ms) dropped; 603 -> 600 kept
  for (std::size_t k = 0; k < a.size(); ++k) {
    const std::int64_t d = est[a.est_index[k]] - gt[a.ref_index[k]];
    CHECK(std::abs(d) <= 10 * ms);
  }
  int dropped = 0;
  for (std::int64_t t : est) dropped += t > 390 * ms && t < 600 * ms - 10 * ms + 1;
  CHECK(a.size() == est.size() - static_cast<std::size_t>(dropped));
  CHECK(dropped == 10);  // 403, 423, ..., 583
}

TEST_CASE("association: max_diff is inclusive, to the nanosecond") {
  const std::vector<std::int64_t> gt = {0, 100 * ms};
  CHECK(associate_timestamps(gt, {10 * ms}).size() == 1);
  CHECK_THROWS_AS(associate_timestamps(gt, {10 * ms + 1}), roft::Error);
  CHECK(associate_timestamps(gt, {10 * ms + 1}, {.max_diff_ns = 11 * ms}).size() == 1);
}

TEST_CASE("association: the shorter trajectory is matched into the longer (evo's rule)") {
  // A 10 Hz ground truth and a 100 Hz estimate: each ground-truth pose gets its nearest estimate.
  const auto gt = stamps(0, 100 * ms, 10);
  const auto est = stamps(1 * ms, 10 * ms, 100);
  const Association a = associate_timestamps(gt, est);
  CHECK_FALSE(a.est_is_shorter);
  CHECK(a.max_pairs == 10);
  REQUIRE(a.size() == 10);
  for (std::size_t k = 0; k < 10; ++k) {
    CHECK(a.ref_index[k] == k);
    CHECK(a.est_index[k] == 10 * k);
  }
  // Equal lengths: the estimate is matched into the reference; a reference pose may serve twice.
  const Association b = associate_timestamps({0, 10 * ms, 20 * ms}, {9 * ms, 11 * ms, 30 * ms});
  CHECK(b.est_is_shorter);
  CHECK(b.ref_index == std::vector<std::size_t>{1, 1, 2});
  CHECK(b.est_index == std::vector<std::size_t>{0, 1, 2});
}

TEST_CASE("association: ties go to the earlier pose; duplicated stamps both match") {
  const Association a = associate_timestamps({0, 10 * ms, 20 * ms, 30 * ms}, {5 * ms, 25 * ms});
  CHECK(a.ref_index == std::vector<std::size_t>{0, 2});
  // A duplicated reference stamp: the first of the copies (numpy's argmin).
  CHECK(nearest_index({0, 10, 10, 10, 20}, 12) == 1);
  CHECK(nearest_index({0, 10, 10, 20}, 15) == 1);
  CHECK(nearest_index({0, 10, 10, 20}, 16) == 3);
  CHECK(nearest_index({0, 10, 20}, -5) == 0);
  CHECK(nearest_index({0, 10, 20}, 99) == 2);
  // A duplicated estimate stamp (evo's V102.txt has four): both rows pair with the same pose.
  const Association d = associate_timestamps(stamps(0, 5 * ms, 100), {50 * ms, 100 * ms, 100 * ms, 150 * ms});
  CHECK(d.est_index == std::vector<std::size_t>{0, 1, 2, 3});
  CHECK(d.ref_index == std::vector<std::size_t>{10, 20, 20, 30});
}

TEST_CASE("association: the offset is added to the estimate's stamps") {
  const auto gt = stamps(0, 50 * ms, 20);
  auto est = stamps(500 * ms, 50 * ms, 5);  // = gt[10..14] shifted by +0 ... with offset -250 ms: gt[5..9]
  const Association a = associate_timestamps(gt, est, {.max_diff_ns = 10 * ms, .offset_ns = -250 * ms});
  CHECK(a.ref_index == std::vector<std::size_t>{5, 6, 7, 8, 9});
  // Also when the estimate is the longer trajectory.
  const Association b = associate_timestamps(stamps(500 * ms, 50 * ms, 3), stamps(0, 50 * ms, 30), {.offset_ns = 250 * ms});
  CHECK_FALSE(b.est_is_shorter);
  CHECK(b.est_index == std::vector<std::size_t>{5, 6, 7});
}

TEST_CASE("association: no overlap, empty or unsorted input is an error that says so") {
  try {
    associate_timestamps(stamps(0, 10 * ms, 10), stamps(5'000 * ms, 10 * ms, 10));
    FAIL("expected an error");
  } catch (const roft::Error& e) {
    CHECK(std::string(e.what()).find("no matching timestamps") != std::string::npos);
    CHECK(std::string(e.what()).find("max. time difference 0.01") != std::string::npos);
  }
  CHECK_THROWS_AS(associate_timestamps({}, {1}), roft::Error);
  CHECK_THROWS_AS(associate_timestamps({1}, {}), roft::Error);
  CHECK_THROWS_AS(associate_timestamps({0, 20, 10}, {1}), roft::Error);
}

TEST_CASE("association: trajectories reduced to the pairs") {
  std::vector<roft::StampedPose> gt, est;
  for (int i = 0; i < 10; ++i) gt.push_back({i * 100 * ms, Eigen::Vector3d(i, 0, 0), Eigen::Quaterniond::Identity()});
  for (int i = 0; i < 3; ++i) est.push_back({(3 * i + 1) * 100 * ms + 2 * ms, Eigen::Vector3d(0, i, 0), Eigen::Quaterniond::Identity()});
  const MatchedTrajectories m = associate(gt, est);
  REQUIRE(m.ref.size() == 3);
  REQUIRE(m.est.size() == 3);
  for (int i = 0; i < 3; ++i) {
    CHECK(m.ref[static_cast<std::size_t>(i)].p_w_b.x() == 3 * i + 1);
    CHECK(m.est[static_cast<std::size_t>(i)].p_w_b.y() == i);
  }
}
}
