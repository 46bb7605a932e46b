// The PNG plot module: data land on the pixels the axes map them to, in their colours; ticks are
// nice numbers; box-plot statistics are matplotlib's; files are written losslessly.
#include <doctest/doctest.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/eval/plot.hpp"

using namespace roft::eval::plot;

namespace {
int count_near(const cv::Mat& img, Color c, int tol, cv::Rect roi = {}) {
  if (roi.area() == 0) roi = cv::Rect(0, 0, img.cols, img.rows);
  int n = 0;
  for (int y = roi.y; y < roi.y + roi.height; ++y)
    for (int x = roi.x; x < roi.x + roi.width; ++x) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      n += std::abs(p[0] - c.b) <= tol && std::abs(p[1] - c.g) <= tol && std::abs(p[2] - c.r) <= tol;
    }
  return n;
}
bool is(const cv::Mat& img, int row, int col, Color c) { return img.at<cv::Vec3b>(row, col) == c.vec3b(); }
std::string tmp(const std::string& name) {
  std::filesystem::create_directories(ROFT_EVAL_TMP_DIR);
  return std::string(ROFT_EVAL_TMP_DIR) + "/" + name;
}
}  // namespace

TEST_SUITE("eval_metrics") {
TEST_CASE("plot: ticks are 1, 2 or 5 times a power of ten, inside the limits") {
  CHECK(internal::nice_step(10, 5) == 2);
  CHECK(internal::nice_step(0.37, 4) == doctest::Approx(0.1));
  CHECK(internal::nice_step(700, 3) == 200);
  const auto t = internal::ticks(-0.13, 0.92, 5);
  REQUIRE(t.size() == 5);
  CHECK(t.front() == doctest::Approx(0.0));
  CHECK(t.back() == doctest::Approx(0.8));
  CHECK(internal::tick_label(0.2, 0.2) == "0.2");
  CHECK(internal::tick_label(1500, 500) == "1500");
  CHECK(internal::tick_label(0.05, 0.05) == "0.05");
}

TEST_CASE("plot: a known line series lands on the rows and columns the axes map it to") {
  FigureOptions o;
  o.width = 400, o.height = 300, o.antialias = false, o.legend = false, o.grid = false;
  o.xlim = {{0.0, 4.0}}, o.ylim = {{-1.0, 1.0}};
  const Series horizontal{"", {{0.5, 0.5}, {3.5, 0.5}}, colors::red, 1, false};
  const Series vertical{"", {{3.0, -0.8}, {3.0, 0.8}}, colors::ours, 1, false};
  const Figure f = render_lines({horizontal, vertical}, o);
  CHECK(f.image.cols == 400);
  CHECK(f.image.rows == 300);
  const cv::Rect A = f.axes.area;
  // the mapping: x0 at the left edge, y1 at the top
  CHECK(f.axes.to_pixel(0, 1).x == A.x);
  CHECK(f.axes.to_pixel(0, 1).y == A.y);
  CHECK(f.axes.to_pixel(4, -1).x == A.x + A.width);
  CHECK(f.axes.to_pixel(4, -1).y == A.y + A.height);
  const int row = static_cast<int>(std::lround(f.axes.to_pixel(0, 0.5).y));
  const int c0 = static_cast<int>(std::lround(f.axes.to_pixel(0.5, 0).x)), c1 = static_cast<int>(std::lround(f.axes.to_pixel(3.5, 0).x));
  for (int c = c0; c <= c1; c += 7) {
    if (std::abs(c - f.axes.to_pixel(3.0, 0).x) < 2) continue;  // the crossing
    CHECK(is(f.image, row, c, colors::red));
    CHECK_FALSE(is(f.image, row - 4, c, colors::red));
    CHECK_FALSE(is(f.image, row + 4, c, colors::red));
  }
  CHECK_FALSE(is(f.image, row, c0 - 5, colors::red));  // it ends where the data ends
  CHECK_FALSE(is(f.image, row, c1 + 5, colors::red));
  const int col = static_cast<int>(std::lround(f.axes.to_pixel(3.0, 0).x));
  const int r0 = static_cast<int>(std::lround(f.axes.to_pixel(0, 0.8).y)), r1 = static_cast<int>(std::lround(f.axes.to_pixel(0, -0.8).y));
  int green = 0;
  for (int r = r0; r <= r1; ++r) green += is(f.image, r, col, colors::ours);
  CHECK(green >= (r1 - r0 + 1) - 2);  // all but where the red line crosses
  CHECK(count_near(f.image, colors::ours, 0) == doctest::Approx(r1 - r0 + 1).epsilon(0.05));
  // the frame of the axes is black, the background white
  CHECK(is(f.image, A.y, A.x + A.width / 2, colors::black));
  CHECK(is(f.image, A.y + 5, A.x + 5, colors::white));
  // tick labels: dark pixels left of the area and below it
  CHECK(count_near(f.image, colors::black, 100, cv::Rect(0, A.y, A.x - 8, A.height)) > 20);
  CHECK(count_near(f.image, colors::black, 100, cv::Rect(A.x, A.y + A.height + 8, A.width, 25)) > 20);
}

TEST_CASE("plot: trajectories overlaid at equal scale, in the paper's colours, with a legend") {
  std::vector<roft::StampedPose> gt, raft, klt;
  for (int i = 0; i <= 200; ++i) {
    const double s = 2 * M_PI * i / 200;
    gt.push_back({i, Eigen::Vector3d(4 * std::cos(s), std::sin(s), 0), Eigen::Quaterniond::Identity()});
    raft.push_back({i, Eigen::Vector3d(4.1 * std::cos(s), 1.05 * std::sin(s), 0), Eigen::Quaterniond::Identity()});
    klt.push_back({i, Eigen::Vector3d(3.6 * std::cos(s), 0.8 * std::sin(s) + 0.2, 0), Eigen::Quaterniond::Identity()});
  }
  FigureOptions o;
  o.title = "top view";
  const Figure f = render_trajectories(gt, {{"RAFT", raft, colors::ours}, {"KLT", klt, colors::klt}}, o);
  const Axes& a = f.axes;
  // equal aspect: a metre is as many pixels along x as along y
  CHECK((a.to_pixel(1, 0).x - a.to_pixel(0, 0).x) == doctest::Approx(a.to_pixel(0, 0).y - a.to_pixel(0, 1).y).epsilon(1e-9));
  // each trajectory is drawn where it is: its rightmost point in its colour
  for (auto [p, c] : {std::pair{Eigen::Vector2d(4, 0), colors::ground_truth}, std::pair{Eigen::Vector2d(4.1, 0), colors::ours},
                      std::pair{Eigen::Vector2d(3.6, 0.2), colors::klt}}) {
    const cv::Point2d q = a.to_pixel(p.x(), p.y());
    CHECK(count_near(f.image, c, 40, cv::Rect(static_cast<int>(q.x) - 3, static_cast<int>(q.y) - 3, 7, 7)) > 0);
  }
  CHECK(count_near(f.image, colors::ours, 30) > 500);
  CHECK(count_near(f.image, colors::klt, 30) > 500);
  CHECK(count_near(f.image, colors::ground_truth, 30) > 500);
  // the legend: a box with each colour's sample line in one corner of the area
  bool found = false;
  for (const cv::Rect corner : {cv::Rect(a.area.x, a.area.y, 200, 100), cv::Rect(a.area.x + a.area.width - 200, a.area.y, 200, 100),
                                cv::Rect(a.area.x, a.area.y + a.area.height - 100, 200, 100),
                                cv::Rect(a.area.x + a.area.width - 200, a.area.y + a.area.height - 100, 200, 100)})
    found |= count_near(f.image, colors::ours, 10, corner) > 30 && count_near(f.image, colors::klt, 10, corner) > 30 &&
             count_near(f.image, colors::ground_truth, 10, corner) > 30;
  CHECK(found);
}

TEST_CASE("plot: box statistics are matplotlib's, and the boxes are drawn there") {
  const BoxStats b = box_stats({9, 1, 2, 3, 4, 5, 6, 7, 8, 100});
  CHECK(b.q1 == doctest::Approx(3.25));  // numpy.percentile([1..9, 100], 25)
  CHECK(b.median == doctest::Approx(5.5));
  CHECK(b.q3 == doctest::Approx(7.75));
  CHECK(b.whisker_lo == 1);
  CHECK(b.whisker_hi == 9);
  REQUIRE(b.outliers.size() == 1);
  CHECK(b.outliers[0] == 100);

  FigureOptions o;
  o.antialias = false;
  o.ylim = {{0.0, 10.0}};
  const Figure f = render_boxes({{"RAFT", {1, 2, 3, 4, 5, 6, 7, 8, 9}, colors::ours}, {"KLT", {2, 4, 6, 8}, colors::klt}}, o);
  // group 1 at x = 1: median 5 drawn black across the box, the box's fill a light green
  const cv::Point m = f.axes.to_pixel(1.0, 5.0);
  CHECK(is(f.image, static_cast<int>(std::lround(m.y)), static_cast<int>(std::lround(m.x)), colors::black));
  const cv::Point inside = f.axes.to_pixel(1.1, 4.0);  // between q1 = 3 and the median
  CHECK(is(f.image, static_cast<int>(std::lround(inside.y)), static_cast<int>(std::lround(inside.x)), colors::ours.lighter(0.65)));
  const cv::Point above = f.axes.to_pixel(1.1, 8.5);  // above q3 = 7 (and off the grid lines): background
  CHECK(is(f.image, static_cast<int>(std::lround(above.y)), static_cast<int>(std::lround(above.x)), colors::white));
  const cv::Point k = f.axes.to_pixel(2.1, 4.0);  // KLT's box: q1 3.5, q3 6.5
  CHECK(is(f.image, static_cast<int>(std::lround(k.y)), static_cast<int>(std::lround(k.x)), colors::klt.lighter(0.65)));
  CHECK_THROWS_AS(render_boxes({}), roft::Error);
}

TEST_CASE("plot: PNG files are written losslessly; an unwritable path is an error") {
  FigureOptions o;
  o.width = 320, o.height = 240;
  const Figure f = render_errors_over_time({{"RAFT", {0, 1, 2, 3}, {0.1, 0.3, 0.2, 0.4}, colors::ours}}, o);
  const std::string path = tmp("plots/rpe.png");
  std::filesystem::remove(path);
  save_png(path, f.image);
  const cv::Mat back = cv::imread(path, cv::IMREAD_COLOR);
  REQUIRE(!back.empty());
  CHECK(back.size() == f.image.size());
  CHECK(cv::norm(back, f.image, cv::NORM_INF) == 0);
  CHECK(count_near(back, colors::ours, 30) > 100);
  CHECK_THROWS_AS(save_png("/proc/roft_cannot_write_here/x.png", f.image), roft::Error);
  CHECK_THROWS_AS(render_errors_over_time({{"bad", {0, 1}, {0.1}, colors::ours}}), roft::Error);
}
}
