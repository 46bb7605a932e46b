// roft/raft/video.hpp — RAFT on a video, with the real-time settings.
//
// VideoFlow<Model> keeps the previous frame's encoder outputs, so each frame is encoded once
// (features and context) instead of RAFT's three encoder passes per pair, and it can
//  * downscale the input by `scale` (area interpolation), the flow being returned in input pixels;
//  * run fewer refinement iterations;
//  * warm-start each pair from the previous pair's low-resolution flow, forward-interpolated
//    (forward_interpolate.hpp), as RAFT's video evaluation does.
// track() returns the flow from the previous frame to the new one at query points (pixels of the
// previous frame), through the sparse evaluator: the full-resolution field is never formed.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <span>

#include "roft/io/image.hpp"
#include "roft/raft/forward_interpolate.hpp"
#include "roft/raft/model.hpp"
#include "roft/raft/sparse_query.hpp"

namespace roft::raft {

/// Settings of VideoFlow. The defaults are RAFT's own (full resolution, 12 iterations, warm start).
struct VideoOptions {
  float scale = 1.0f;      ///< input downscale factor, (0, 1]
  int iters = 12;          ///< refinement iterations per frame pair
  bool warm_start = true;  ///< start from the previous pair's flow, forward-interpolated
};

template <class Model>
class VideoFlow {
 public:
  VideoFlow(Model& model, const VideoOptions& options) : model_(model), options_(options) {
    require(options.scale > 0.0f && options.scale <= 1.0f, "VideoFlow: scale must be in (0, 1]");
    require(options.iters >= 1, "VideoFlow: iters must be >= 1");
  }

  /// Starts a sequence at `first` ([1 or 3, H, W], 0..255).
  void reset(const Tensor& first) {
    model_.encode_frame(scaled(first), prev_, true);
    has_init_ = false;
    width_ = first.width();
    height_ = first.height();
  }

  /// Flow from the previous frame to `image` at `points` (previous-frame pixels) into `out` (pixels).
  void track(const Tensor& image, std::span<const Eigen::Vector2f> points, std::span<Eigen::Vector2f> out) {
    require(width_ > 0, "VideoFlow: track() before reset()");
    require(image.width() == width_ && image.height() == height_,
            "VideoFlow: frame is " + std::to_string(image.width()) + "x" + std::to_string(image.height()) +
                ", the sequence is " + std::to_string(width_) + "x" + std::to_string(height_));
    model_.encode_frame(scaled(image), next_, true);
    RaftOptions o;
    o.iters = options_.iters;
    o.dense = false;
    last_ = model_.compute_from(prev_, next_, o, has_init_ ? &init_ : nullptr);
    if (options_.warm_start) {
      init_ = forward_interpolate(last_.flow_low);
      has_init_ = true;
    }
    std::swap(prev_, next_);
    // Pixel centres map as x_s = (x + 0.5) * s_x - 0.5, with the per-axis factor of the actual
    // resized size; displacements scale by s_x, s_y.
    const Eigen::Array2f s(static_cast<float>(last_.width) / static_cast<float>(width_),
                           static_cast<float>(last_.height) / static_cast<float>(height_));
    scaled_points_.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i)
      scaled_points_[i] = ((points[i].array() + 0.5f) * s - 0.5f).matrix();
    sample_flow(last_, scaled_points_, out);
    for (auto& f : out) f = (f.array() / s).matrix();
  }

  /// The last pair's result (at the working resolution).
  const FlowResult& last() const { return last_; }

 private:
  Tensor scaled(const Tensor& image) const {
    if (options_.scale == 1.0f) return image;
    const int w = std::max(1, static_cast<int>(std::lround(image.width() * options_.scale)));
    const int h = std::max(1, static_cast<int>(std::lround(image.height() * options_.scale)));
    return io::resize_area(image, h, w);
  }

  Model& model_;
  VideoOptions options_;
  typename Model::Frame prev_, next_;
  FlowResult last_;
  Tensor init_;
  bool has_init_ = false;
  int width_ = 0, height_ = 0;
  std::vector<Eigen::Vector2f> scaled_points_;
};

}  // namespace roft::raft
