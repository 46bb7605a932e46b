// roft/eval/plot.hpp — PNG figures for trajectory evaluation, drawn with OpenCV (cv::line,
// cv::putText, cv::imwrite): line plots with axes, ticks, labels and a legend, and box plots.
//
//   plot_trajectories(path, gt, {{"RAFT", raft, colors::ours}, {"KLT", klt, colors::klt}})
//       top view (x-y, equal scale) of the ground truth and any number of estimates
//   plot_errors_over_time(path, {{"RAFT", t_s, rpe, colors::ours}, ...})     e.g. RPE over time
//   plot_boxes(path, {{"RAFT", errors, colors::ours}, {"KLT", errors, colors::klt}})
// The paper's colours: ground truth dark gray, ours (RAFT) green, the KLT baseline purple.
//
// Lower level: render_lines / render_boxes return a Figure (the image and the data-to-pixel map of
// its axes, so that callers and tests can find where a value was drawn); save_png writes it.
// Box plots follow matplotlib's defaults: box from the first to the third quartile (numpy's
// linear-interpolation percentiles), the median as a line, whiskers to the most extreme values
// within 1.5 IQR of the box, values beyond drawn as circles.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/measurements.hpp"

namespace roft::eval::plot {

/// An RGB colour.
struct Color {
  std::uint8_t r = 0, g = 0, b = 0;
  cv::Scalar bgr() const { return cv::Scalar(b, g, r); }
  cv::Vec3b vec3b() const { return cv::Vec3b(b, g, r); }
  /// Mixed with white: t = 0 the colour, t = 1 white.
  Color lighter(double t) const {
    auto mix = [t](std::uint8_t c) { return static_cast<std::uint8_t>(std::lround(c + t * (255 - c))); };
    return {mix(r), mix(g), mix(b)};
  }
};

namespace colors {
inline constexpr Color ground_truth{64, 64, 64};  ///< dark gray
inline constexpr Color ours{0, 160, 0};           ///< green: ROFT (RAFT tracker)
inline constexpr Color klt{140, 40, 170};         ///< purple: the KLT baseline
inline constexpr Color blue{31, 119, 180}, orange{255, 127, 14}, red{214, 39, 40}, brown{140, 86, 75},
    cyan{23, 190, 207};
inline constexpr Color black{0, 0, 0}, white{255, 255, 255}, grid{225, 225, 225};
}  // namespace colors

/// A polyline in data coordinates.
struct Series {
  std::string label;                  ///< legend entry ("" = none)
  std::vector<Eigen::Vector2d> xy;    ///< points; non-finite ones break the line
  Color color = colors::blue;
  int width = 2;                      ///< pixels
  bool dashed = false;
};

/// A box of a box plot.
struct BoxGroup {
  std::string label;
  std::vector<double> values;
  Color color = colors::blue;
};

struct FigureOptions {
  int width = 1000, height = 750;  ///< pixels
  std::string title, xlabel, ylabel;
  std::optional<std::pair<double, double>> xlim, ylim;  ///< data limits (default: the data, 4% margin)
  bool equal_aspect = false;       ///< one metre is as many pixels along x as along y
  bool antialias = true;
  bool legend = true;
  bool grid = true;
  double font_scale = 0.55;
};

/// The mapping from data to pixels of a figure's plotting area.
struct Axes {
  cv::Rect area;                    ///< the plotting area in the image
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;  ///< data limits: x0 at area's left, y0 at its bottom
  /// Pixel coordinates (column, row; fractional) of a data point.
  cv::Point2d to_pixel(double x, double y) const {
    return {area.x + (x - x0) / (x1 - x0) * area.width, area.y + (y1 - y) / (y1 - y0) * area.height};
  }
};

struct Figure {
  cv::Mat image;  ///< CV_8UC3, BGR
  Axes axes;
};

namespace internal {

/// A "nice" tick spacing (1, 2 or 5 times a power of ten) for about `target` ticks over `range`.
inline double nice_step(double range, int target) {
  const double raw = range / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / mag;
  return (norm < 1.5 ? 1.0 : norm < 3.0 ? 2.0 : norm < 7.0 ? 5.0 : 10.0) * mag;
}

/// Tick values within [lo, hi].
inline std::vector<double> ticks(double lo, double hi, int target) {
  const double step = nice_step(hi - lo, target);
  std::vector<double> t;
  for (double k = std::ceil(lo / step - 1e-9); k * step <= hi + 1e-9 * step; k += 1) t.push_back(k * step == 0 ? 0 : k * step);
  return t;
}

inline std::string tick_label(double v, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

/// [lo, hi] of finite values, widened to a non-empty interval.
inline std::pair<double, double> range_of(const std::vector<double>& v) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double x : v)
    if (std::isfinite(x)) lo = std::min(lo, x), hi = std::max(hi, x);
  if (!(lo <= hi)) return {0, 1};
  if (hi - lo < 1e-12 * std::max(1.0, std::abs(hi))) {
    const double pad = std::max(0.5, 0.05 * std::abs(hi));
    return {lo - pad, hi + pad};
  }
  return {lo, hi};
}

inline int line_type(const FigureOptions& o) { return o.antialias ? cv::LINE_AA : cv::LINE_8; }

inline void text(cv::Mat& img, const std::string& s, cv::Point org, double scale, Color c, int thickness,
                 const FigureOptions& o) {
  cv::putText(img, s, org, cv::FONT_HERSHEY_SIMPLEX, scale, c.bgr(), thickness, line_type(o));
}

inline cv::Size text_size(const std::string& s, double scale, int thickness) {
  int base = 0;
  return cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &base);
}

/// Text rotated 90 degrees counter-clockwise, centred on `centre`.
inline void vertical_text(cv::Mat& img, const std::string& s, cv::Point centre, double scale, Color c,
                          const FigureOptions& o) {
  if (s.empty()) return;
  const cv::Size sz = text_size(s, scale, 1);
  cv::Mat patch(sz.height + 8, sz.width + 4, CV_8UC3, colors::white.bgr());
  text(patch, s, {2, sz.height + 2}, scale, c, 1, o);
  cv::Mat rotated;
  cv::rotate(patch, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  cv::Rect dst(centre.x - rotated.cols / 2, centre.y - rotated.rows / 2, rotated.cols, rotated.rows);
  dst &= cv::Rect(0, 0, img.cols, img.rows);
  if (dst.area() > 0) rotated(cv::Rect(0, 0, dst.width, dst.height)).copyTo(img(dst));
}

/// A polyline (pixel coordinates relative to `canvas`), broken at non-finite points, dashed or not.
inline void polyline(cv::Mat& canvas, const std::vector<cv::Point2d>& pts, Color c, int width, bool dashed,
                     const FigureOptions& o) {
  constexpr int shift = 4;  // sub-pixel precision of cv::line: coordinates * 16
  auto fixed = [](const cv::Point2d& p) {
    // Far-away points are clamped (cv::line clips to the canvas; int coordinates must not overflow).
    auto c = [](double v) { return static_cast<int>(std::lround(std::clamp(v, -1e5, 1e5) * (1 << shift))); };
    return cv::Point(c(p.x), c(p.y));
  };
  const double on = 12, off = 8;  // dash pattern [px]
  double phase = 0;
  for (std::size_t k = 1; k < pts.size(); ++k) {
    const cv::Point2d a = pts[k - 1], b = pts[k];
    if (!std::isfinite(a.x) || !std::isfinite(a.y) || !std::isfinite(b.x) || !std::isfinite(b.y)) continue;
    if (!dashed) {
      cv::line(canvas, fixed(a), fixed(b), c.bgr(), width, line_type(o), shift);
      continue;
    }
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    double s = 0;
    while (s < len) {
      const double in_pattern = std::fmod(phase + s, on + off);
      const double run = in_pattern < on ? on - in_pattern : on + off - in_pattern;
      const double e = std::min(len, s + run);
      if (in_pattern < on) {
        const cv::Point2d p = a + (b - a) * (s / len), q = a + (b - a) * (e / len);
        cv::line(canvas, fixed(p), fixed(q), c.bgr(), width, line_type(o), shift);
      }
      s = e;
    }
    phase = std::fmod(phase + len, on + off);
  }
}

/// Frame, grid, ticks, tick labels, axis labels and title around `ax.area`.
inline void draw_axes(cv::Mat& img, const Axes& ax, const FigureOptions& o, bool x_ticks = true) {
  const double fs = o.font_scale;
  const cv::Rect& A = ax.area;
  const int tx = std::max(3, A.width / 130), ty = std::max(3, A.height / 110);
  if (x_ticks) {
    const auto xt = ticks(ax.x0, ax.x1, tx);
    const double xs = xt.size() > 1 ? xt[1] - xt[0] : nice_step(ax.x1 - ax.x0, tx);
    for (double v : xt) {
      const int col = static_cast<int>(std::lround(ax.to_pixel(v, ax.y0).x));
      if (o.grid) cv::line(img, {col, A.y}, {col, A.y + A.height}, colors::grid.bgr(), 1);
      cv::line(img, {col, A.y + A.height}, {col, A.y + A.height + 6}, colors::black.bgr(), 1);
      const std::string s = tick_label(v, xs);
      const cv::Size sz = text_size(s, fs, 1);
      text(img, s, {col - sz.width / 2, A.y + A.height + 10 + sz.height}, fs, colors::black, 1, o);
    }
  }
  const auto yt = ticks(ax.y0, ax.y1, ty);
  const double ys = yt.size() > 1 ? yt[1] - yt[0] : nice_step(ax.y1 - ax.y0, ty);
  int widest = 0;
  for (double v : yt) {
    const int row = static_cast<int>(std::lround(ax.to_pixel(ax.x0, v).y));
    if (o.grid) cv::line(img, {A.x, row}, {A.x + A.width, row}, colors::grid.bgr(), 1);
    cv::line(img, {A.x - 6, row}, {A.x, row}, colors::black.bgr(), 1);
    const std::string s = tick_label(v, ys);
    const cv::Size sz = text_size(s, fs, 1);
    widest = std::max(widest, sz.width);
    text(img, s, {A.x - 10 - sz.width, row + sz.height / 2}, fs, colors::black, 1, o);
  }
  cv::rectangle(img, A, colors::black.bgr(), 1);
  if (!o.xlabel.empty()) {
    const cv::Size sz = text_size(o.xlabel, fs * 1.1, 1);
    text(img, o.xlabel, {A.x + A.width / 2 - sz.width / 2, A.y + A.height + 30 + 2 * sz.height}, fs * 1.1, colors::black,
         1, o);
  }
  vertical_text(img, o.ylabel, {std::max(12, A.x - widest - 30), A.y + A.height / 2}, fs * 1.1, colors::black, o);
  if (!o.title.empty()) {
    const cv::Size sz = text_size(o.title, fs * 1.3, 2);
    text(img, o.title, {A.x + A.width / 2 - sz.width / 2, std::max(sz.height + 4, A.y - 14)}, fs * 1.3, colors::black, 2,
         o);
  }
}

/// The plotting area of a figure: margins for tick labels, axis labels and the title.
inline cv::Rect plot_area(const FigureOptions& o) {
  const int left = 95, right = 25, top = o.title.empty() ? 25 : 50, bottom = o.xlabel.empty() ? 45 : 75;
  require(o.width > left + right + 20 && o.height > top + bottom + 20,
          "plot: figure " + std::to_string(o.width) + "x" + std::to_string(o.height) + " px is too small");
  return {left, top, o.width - left - right, o.height - top - bottom};
}

/// The legend in the corner of the plotting area that covers the fewest drawn points.
inline void draw_legend(cv::Mat& img, const Axes& ax, const std::vector<std::pair<std::string, Color>>& entries,
                        const std::vector<cv::Point2d>& occupied, const FigureOptions& o) {
  std::vector<std::pair<std::string, Color>> shown;
  for (const auto& e : entries)
    if (!e.first.empty()) shown.push_back(e);
  if (shown.empty() || !o.legend) return;
  const double fs = o.font_scale;
  int w = 0, h = 0;
  for (const auto& [label, c] : shown) {
    const cv::Size sz = text_size(label, fs, 1);
    w = std::max(w, sz.width);
    h = std::max(h, sz.height);
  }
  const int row_h = h + 12, box_w = w + 60, box_h = static_cast<int>(shown.size()) * row_h + 10;
  const cv::Rect& A = ax.area;
  const std::array<cv::Point, 4> corners = {cv::Point{A.x + A.width - box_w - 10, A.y + 10},
                                            cv::Point{A.x + 10, A.y + 10},
                                            cv::Point{A.x + A.width - box_w - 10, A.y + A.height - box_h - 10},
                                            cv::Point{A.x + 10, A.y + A.height - box_h - 10}};
  std::size_t best = 0, best_count = std::numeric_limits<std::size_t>::max();
  for (std::size_t k = 0; k < corners.size(); ++k) {
    const cv::Rect r(corners[k], cv::Size(box_w, box_h));
    std::size_t n = 0;
    for (const auto& p : occupied) n += r.contains(cv::Point(static_cast<int>(p.x), static_cast<int>(p.y)));
    if (n < best_count) best = k, best_count = n;
  }
  const cv::Rect box(corners[best], cv::Size(box_w, box_h));
  cv::rectangle(img, box, colors::white.bgr(), cv::FILLED);
  cv::rectangle(img, box, cv::Scalar(160, 160, 160), 1);
  for (std::size_t k = 0; k < shown.size(); ++k) {
    const int y = box.y + 5 + static_cast<int>(k) * row_h + row_h / 2;
    cv::line(img, {box.x + 10, y}, {box.x + 45, y}, shown[k].second.bgr(), 3, line_type(o));
    text(img, shown[k].first, {box.x + 52, y + h / 2}, fs, colors::black, 1, o);
  }
}

/// numpy.percentile(v, q) (linear interpolation) of sorted values.
inline double percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double pos = q / 100.0 * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (pos - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

}  // namespace internal

/// The box-plot numbers of a group (matplotlib's defaults; see the top of this header).
struct BoxStats {
  double q1 = 0, median = 0, q3 = 0, whisker_lo = 0, whisker_hi = 0;
  std::vector<double> outliers;
};

inline BoxStats box_stats(std::vector<double> v) {
  std::erase_if(v, [](double x) { return !std::isfinite(x); });
  require(!v.empty(), "plot: a box-plot group has no finite values");
  std::sort(v.begin(), v.end());
  BoxStats b;
  b.q1 = internal::percentile(v, 25);
  b.median = internal::percentile(v, 50);
  b.q3 = internal::percentile(v, 75);
  const double iqr = b.q3 - b.q1, lo = b.q1 - 1.5 * iqr, hi = b.q3 + 1.5 * iqr;
  b.whisker_lo = b.q1;
  b.whisker_hi = b.q3;
  for (double x : v) {
    if (x >= lo) b.whisker_lo = std::min(b.whisker_lo, x);
    if (x <= hi) b.whisker_hi = std::max(b.whisker_hi, x);
    if (x < lo || x > hi) b.outliers.push_back(x);
  }
  return b;
}

/// Line plot of `series`.
inline Figure render_lines(const std::vector<Series>& series, const FigureOptions& o = {}) {
  Figure f;
  f.image = cv::Mat(o.height, o.width, CV_8UC3, colors::white.bgr());
  f.axes.area = internal::plot_area(o);
  std::vector<double> xs, ys;
  for (const auto& s : series)
    for (const auto& p : s.xy)
      if (p.allFinite()) xs.push_back(p.x()), ys.push_back(p.y());
  auto [x0, x1] = o.xlim ? *o.xlim : internal::range_of(xs);
  auto [y0, y1] = o.ylim ? *o.ylim : internal::range_of(ys);
  require(x1 > x0 && y1 > y0, "plot: empty axis limits");
  if (!o.xlim) {
    const double m = 0.04 * (x1 - x0);
    x0 -= m, x1 += m;
  }
  if (!o.ylim) {
    const double m = 0.04 * (y1 - y0);
    y0 -= m, y1 += m;
  }
  if (o.equal_aspect) {  // widen the axis with fewer metres per pixel
    const double ux = (x1 - x0) / f.axes.area.width, uy = (y1 - y0) / f.axes.area.height;
    if (ux > uy) {
      const double c = 0.5 * (y0 + y1), half = 0.5 * ux * f.axes.area.height;
      y0 = c - half, y1 = c + half;
    } else {
      const double c = 0.5 * (x0 + x1), half = 0.5 * uy * f.axes.area.width;
      x0 = c - half, x1 = c + half;
    }
  }
  f.axes.x0 = x0, f.axes.x1 = x1, f.axes.y0 = y0, f.axes.y1 = y1;
  internal::draw_axes(f.image, f.axes, o);
  cv::Mat canvas = f.image(f.axes.area);  // drawing into the area clips at its border
  std::vector<cv::Point2d> occupied;
  std::vector<std::pair<std::string, Color>> legend;
  for (const auto& s : series) {
    std::vector<cv::Point2d> px;
    px.reserve(s.xy.size());
    for (const auto& p : s.xy) {
      const cv::Point2d q = p.allFinite() ? f.axes.to_pixel(p.x(), p.y())
                                          : cv::Point2d(std::numeric_limits<double>::quiet_NaN(), 0);
      occupied.push_back(q);
      px.push_back(q - cv::Point2d(f.axes.area.x, f.axes.area.y));
    }
    if (px.size() == 1) px.push_back(px.front());  // a single point is drawn as a dot
    internal::polyline(canvas, px, s.color, s.width, s.dashed, o);
    legend.emplace_back(s.label, s.color);
  }
  cv::rectangle(f.image, f.axes.area, colors::black.bgr(), 1);
  internal::draw_legend(f.image, f.axes, legend, occupied, o);
  return f;
}

/// Box plot, one box per group, labelled below; x of group k is k + 1 in data units.
inline Figure render_boxes(const std::vector<BoxGroup>& groups, const FigureOptions& o = {}) {
  require(!groups.empty(), "plot: a box plot needs at least one group");
  Figure f;
  f.image = cv::Mat(o.height, o.width, CV_8UC3, colors::white.bgr());
  f.axes.area = internal::plot_area(o);
  std::vector<BoxStats> stats;
  std::vector<double> all;
  for (const auto& g : groups) {
    stats.push_back(box_stats(g.values));
    for (double v : g.values)
      if (std::isfinite(v)) all.push_back(v);
  }
  auto [y0, y1] = o.ylim ? *o.ylim : internal::range_of(all);
  if (!o.ylim) {
    const double m = 0.06 * (y1 - y0);
    y0 = y0 >= 0 ? std::max(0.0, y0 - m) : y0 - m;  // errors: do not go below 0 without need
    y1 += m;
  }
  f.axes.x0 = 0.5, f.axes.x1 = static_cast<double>(groups.size()) + 0.5, f.axes.y0 = y0, f.axes.y1 = y1;
  internal::draw_axes(f.image, f.axes, o, /*x_ticks=*/false);
  const double box_half = 0.25;
  for (std::size_t k = 0; k < groups.size(); ++k) {
    const double x = static_cast<double>(k) + 1;
    const BoxStats& b = stats[k];
    const Color c = groups[k].color;
    auto P = [&](double xx, double yy) {
      const cv::Point2d p = f.axes.to_pixel(xx, yy);
      return cv::Point(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
    };
    cv::line(f.image, P(x, b.whisker_lo), P(x, b.q1), c.bgr(), 2, internal::line_type(o));
    cv::line(f.image, P(x, b.q3), P(x, b.whisker_hi), c.bgr(), 2, internal::line_type(o));
    for (double w : {b.whisker_lo, b.whisker_hi})
      cv::line(f.image, P(x - box_half / 2, w), P(x + box_half / 2, w), c.bgr(), 2, internal::line_type(o));
    const cv::Rect box(P(x - box_half, b.q3), P(x + box_half, b.q1));
    cv::rectangle(f.image, box, c.lighter(0.65).bgr(), cv::FILLED);
    cv::rectangle(f.image, box, c.bgr(), 2, internal::line_type(o));
    cv::line(f.image, P(x - box_half, b.median), P(x + box_half, b.median), colors::black.bgr(), 2,
             internal::line_type(o));
    for (double v : b.outliers) cv::circle(f.image, P(x, v), 4, c.bgr(), 1, internal::line_type(o));
    const cv::Size sz = internal::text_size(groups[k].label, o.font_scale, 1);
    const cv::Point base = P(x, f.axes.y0);
    internal::text(f.image, groups[k].label, {base.x - sz.width / 2, base.y + 12 + sz.height}, o.font_scale,
                   colors::black, 1, o);
  }
  cv::rectangle(f.image, f.axes.area, colors::black.bgr(), 1);
  return f;
}

/// Writes `image` as PNG, creating the parent folder. Throws roft::Error on failure.
inline void save_png(const std::string& path, const cv::Mat& image) {
  const std::filesystem::path p(path);
  std::error_code ec;
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path(), ec);
  bool ok = false;
  try {
    ok = cv::imwrite(path, image);
  } catch (const cv::Exception& e) {
    throw Error(path + ": cannot write PNG: " + e.what());
  }
  require(ok, path + ": cannot write PNG (check that the folder exists and is writable)");
}

// --- the paper's figures --------------------------------------------------------------------

/// An estimated trajectory of one method.
struct TrajectorySeries {
  std::string label;
  std::vector<StampedPose> poses;  ///< in the ground truth's frame (aligned)
  Color color = colors::ours;
};

/// Top view (x-y, equal scale) of the ground truth and the estimates.
inline Figure render_trajectories(const std::vector<StampedPose>& gt, const std::vector<TrajectorySeries>& estimates,
                                  FigureOptions o = {}) {
  if (o.xlabel.empty()) o.xlabel = "x [m]";
  if (o.ylabel.empty()) o.ylabel = "y [m]";
  o.equal_aspect = true;
  auto xy = [](const std::vector<StampedPose>& poses) {
    std::vector<Eigen::Vector2d> v;
    v.reserve(poses.size());
    for (const auto& p : poses) v.emplace_back(p.p_w_b.x(), p.p_w_b.y());
    return v;
  };
  std::vector<Series> series;
  if (!gt.empty()) series.push_back({"ground truth", xy(gt), colors::ground_truth, 2, false});
  for (const auto& e : estimates) series.push_back({e.label, xy(e.poses), e.color, 2, false});
  return render_lines(series, o);
}

inline void plot_trajectories(const std::string& path, const std::vector<StampedPose>& gt,
                              const std::vector<TrajectorySeries>& estimates, const FigureOptions& o = {}) {
  save_png(path, render_trajectories(gt, estimates, o).image);
}

/// Errors over time of one method (e.g. the RPE of each pair at its second pose's time).
struct ErrorSeries {
  std::string label;
  std::vector<double> t_s;     ///< seconds (e.g. from the first matched pose)
  std::vector<double> values;  ///< same length
  Color color = colors::ours;
};

inline Figure render_errors_over_time(const std::vector<ErrorSeries>& series, FigureOptions o = {}) {
  if (o.xlabel.empty()) o.xlabel = "t [s]";
  std::vector<Series> lines;
  for (const auto& s : series) {
    require(s.t_s.size() == s.values.size(), "plot: series '" + s.label + "' has " + std::to_string(s.t_s.size()) +
                                                 " times but " + std::to_string(s.values.size()) + " values");
    Series l{s.label, {}, s.color, 2, false};
    for (std::size_t k = 0; k < s.t_s.size(); ++k) l.xy.emplace_back(s.t_s[k], s.values[k]);
    lines.push_back(std::move(l));
  }
  return render_lines(lines, o);
}

inline void plot_errors_over_time(const std::string& path, const std::vector<ErrorSeries>& series,
                                  const FigureOptions& o = {}) {
  save_png(path, render_errors_over_time(series, o).image);
}

inline void plot_boxes(const std::string& path, const std::vector<BoxGroup>& groups, const FigureOptions& o = {}) {
  save_png(path, render_boxes(groups, o).image);
}

}  // namespace roft::eval::plot
