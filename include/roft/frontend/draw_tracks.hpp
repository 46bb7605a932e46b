// roft/frontend/draw_tracks.hpp — the tracking image of VINS-Mono (and the paper's Fig. 10-11).
//
// Each feature is a filled circle coloured by its track count from blue (new) to red (seen in
// `saturation` frames or more; VINS-Mono: 20):  len = min(1, count / saturation),
// colour (B, G, R) = (255 (1 - len), 0, 255 len). Optionally a line to where it was in the previous
// frame (pixels at the previous frame, matched by id).
#pragma once

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <unordered_map>

#include "roft/frontend/feature_frame.hpp"

namespace roft::frontend {

struct DrawParams {
  int saturation = 20;   ///< track count drawn fully red
  int radius = 2;        ///< circle radius, pixels
  bool motion_lines = true;
};

/// The BGR colour of a track of `count` frames.
inline cv::Scalar track_colour(int count, int saturation = 20) {
  const double len = std::min(1.0, static_cast<double>(count) / std::max(1, saturation));
  return cv::Scalar(255.0 * (1.0 - len), 0.0, 255.0 * len);
}

/// A BGR copy of `gray` with the frame's features drawn; `previous` (optional) gives motion lines.
inline cv::Mat draw_tracks(const cv::Mat& gray, const FeatureFrame& frame, const FeatureFrame* previous = nullptr,
                           const DrawParams& p = {}) {
  cv::Mat bgr;
  if (gray.channels() == 1)
    cv::cvtColor(gray, bgr, cv::COLOR_GRAY2BGR);
  else
    bgr = gray.clone();
  std::unordered_map<int, Eigen::Vector2d> before;
  if (previous && p.motion_lines)
    for (const auto& f : previous->features) before.emplace(f.id, f.uv);
  for (const auto& f : frame.features) {
    const cv::Point2d c(f.uv.x(), f.uv.y());
    const cv::Scalar col = track_colour(f.track_count, p.saturation);
    if (auto it = before.find(f.id); it != before.end())
      cv::line(bgr, cv::Point2d(it->second.x(), it->second.y()), c, cv::Scalar(0, 255, 0), 1, cv::LINE_AA);
    cv::circle(bgr, c, p.radius, col, -1, cv::LINE_AA);
  }
  return bgr;
}

}  // namespace roft::frontend
