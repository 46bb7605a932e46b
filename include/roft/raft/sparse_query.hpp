// roft/raft/sparse_query.hpp — RAFT's flow at sub-pixel query points, without the dense field.
//
// sample_flow(result, points, out) returns, for each point (x, y) of the input image (pixels,
// origin at the centre of the top-left pixel), the bilinear interpolation of the full-resolution
// flow at its four neighbouring pixels, the flow at each pixel being what dense upsampling would
// give there (bilinear x8 for RAFT-small, convex x8 with the mask for RAFT-large; upsample.hpp).
// So it equals dense upsampling followed by bilinear sampling (bilinear_sample below), at a cost of
// 4 upsampled pixels per point instead of H*W. Points are clamped to the image (the border
// replicates), as cv::remap with BORDER_REPLICATE; non-finite points are an error.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <span>
#include <string>

#include "roft/core/error.hpp"
#include "roft/raft/model.hpp"
#include "roft/raft/upsample.hpp"

namespace roft::raft {

namespace internal {
/// Bilinear weights and clamped corner pixels of point (x, y) in an H x W image.
struct Corners {
  int x0, y0, x1, y1;
  float fx, fy;
  Corners(float x, float y, int H, int W) {
    x = std::clamp(x, 0.0f, static_cast<float>(W - 1));
    y = std::clamp(y, 0.0f, static_cast<float>(H - 1));
    x0 = static_cast<int>(std::floor(x));
    y0 = static_cast<int>(std::floor(y));
    fx = x - static_cast<float>(x0);
    fy = y - static_cast<float>(y0);
    x1 = std::min(x0 + 1, W - 1);
    y1 = std::min(y0 + 1, H - 1);
  }
  template <class F>
  Eigen::Vector2f interpolate(F&& at) const {
    return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x1, y0)) + fy * ((1 - fx) * at(x0, y1) + fx * at(x1, y1));
  }
};
inline void check_point(const Eigen::Vector2f& p, std::size_t i) {
  require(std::isfinite(p.x()) && std::isfinite(p.y()), "sample_flow: query point " + std::to_string(i) + " is not finite");
}
}  // namespace internal

/// Flow at `points` (input-image pixels) from a Raft result (dense or not); `out` has one entry per point.
inline void sample_flow(const FlowResult& r, std::span<const Eigen::Vector2f> points, std::span<Eigen::Vector2f> out) {
  require(points.size() == out.size(), "sample_flow: " + std::to_string(points.size()) + " points but " +
                                           std::to_string(out.size()) + " outputs");
  require(r.flow_low.channels() == 2 && r.height > 0, "sample_flow: empty flow result");
  const bool convex = r.up_mask.size() > 0;
  const BilinearScale scale(r.flow_low);
  const int left = r.padder.left, top = r.padder.top;
  auto at = [&](int X, int Y) -> Eigen::Vector2f {  // X, Y in the unpadded image
    return convex ? upsampled_convex_at(r.flow_low, r.up_mask, X + left, Y + top)
                  : upsampled_bilinear_at(r.flow_low, scale, X + left, Y + top);
  };
  for (std::size_t i = 0; i < points.size(); ++i) {
    internal::check_point(points[i], i);
    out[i] = internal::Corners(points[i].x(), points[i].y(), r.height, r.width).interpolate(at);
  }
}

/// Bilinear sampling of a dense flow field [2, H, W] at `points`, same conventions as sample_flow.
inline void bilinear_sample(const Tensor& flow, std::span<const Eigen::Vector2f> points, std::span<Eigen::Vector2f> out) {
  require(flow.channels() == 2 && points.size() == out.size(), "bilinear_sample: flow " + flow.shape_string() +
                                                                     ", expected [2, H, W] and one output per point");
  auto at = [&](int X, int Y) -> Eigen::Vector2f { return {flow(0, Y, X), flow(1, Y, X)}; };
  for (std::size_t i = 0; i < points.size(); ++i) {
    internal::check_point(points[i], i);
    out[i] = internal::Corners(points[i].x(), points[i].y(), flow.height(), flow.width()).interpolate(at);
  }
}

}  // namespace roft::raft
