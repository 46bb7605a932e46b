// roft/raft/corr.hpp — RAFT's all-pairs correlation pyramid and its radius-r lookup.
//
// Level 0: C0[p, q] = <f1[:, p], f2[:, q]> / sqrt(D) for every pixel p of image 1 and q of image 2
// (feature maps [D, H, W] at 1/8 resolution), stored per query p as an H x W map. Level l+1 is a
// 2x2 average pooling (stride 2, floor) of each map of level l, for `levels` levels.
//
// Lookup at coordinates (x, y) of image 2 (level-0 pixels, one per pixel of image 1): for each level
// l, centre (x, y) / 2^l, and for a, b in [0, 2r] it samples the level's map bilinearly at
//   (x / 2^l + a - r, y / 2^l + b - r)
// (align_corners=True pixel coordinates, corners outside the map count as 0) into channel
//   l * (2r+1)^2 + a * (2r+1) + b.
// That is RAFT's channel order: the *first* window index moves x (princeton-vl builds the window
// with meshgrid(dy, dx) and adds it to (x, y)). Output: [levels * (2r+1)^2, H, W].
// Non-finite coordinates read as outside the map (zeros).
#pragma once

#include <cmath>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/tensor.hpp"

namespace roft::raft {

class AllPairsCorr {
 public:
  AllPairsCorr(int levels, int radius) : levels_(levels), radius_(radius) {
    require(levels >= 1 && radius >= 0, "AllPairsCorr: need levels >= 1 and radius >= 0");
  }

  int levels() const { return levels_; }
  int radius() const { return radius_; }
  /// Channels of a lookup: levels * (2r+1)^2.
  int out_channels() const { return levels_ * (2 * radius_ + 1) * (2 * radius_ + 1); }

  /// Builds the pyramid from feature maps f1, f2 of equal shape [D, H, W].
  void build(const Tensor& f1, const Tensor& f2) {
    require(f1.same_shape(f2), "AllPairsCorr: feature maps " + f1.shape_string() + " and " + f2.shape_string() +
                                   " differ");
    h1_ = f1.height();
    w1_ = f1.width();
    pyramid_.resize(levels_);
    dims_.resize(levels_);
    const Eigen::Index n = f1.plane();
    pyramid_[0].resize(n, n);
    pyramid_[0].noalias() = f1.matrix().transpose() * f2.matrix();
    pyramid_[0] *= 1.0f / std::sqrt(static_cast<float>(f1.channels()));
    dims_[0] = {f2.height(), f2.width()};
    for (int l = 1; l < levels_; ++l) {
      const auto [ph, pw] = dims_[l - 1];
      const int h = ph / 2, w = pw / 2;
      require(h >= 1 && w >= 1, "AllPairsCorr: feature map " + f1.shape_string() + " too small for " +
                                    std::to_string(levels_) + " pyramid levels");
      dims_[l] = {h, w};
      pyramid_[l].resize(n, static_cast<Eigen::Index>(h) * w);
      const RowMatrixXf& src = pyramid_[l - 1];
      RowMatrixXf& dst = pyramid_[l];
#pragma omp parallel for schedule(static)
      for (Eigen::Index p = 0; p < n; ++p) {
        const float* s = src.data() + p * src.cols();
        float* d = dst.data() + p * dst.cols();
        for (int y = 0; y < h; ++y)
          for (int x = 0; x < w; ++x) {
            const float* r0 = s + (2 * y) * pw + 2 * x;
            const float* r1 = r0 + pw;
            d[y * w + x] = (r0[0] + r0[1] + r1[0] + r1[1]) * 0.25f;
          }
      }
    }
  }

  /// Samples the pyramid around `coords` ([2, H, W]: x then y, level-0 pixels) into `out`.
  void lookup(const Tensor& coords, Tensor& out) const {
    require(!pyramid_.empty(), "AllPairsCorr: lookup before build");
    require(coords.channels() == 2 && coords.height() == h1_ && coords.width() == w1_,
            "AllPairsCorr: coords " + coords.shape_string() + ", expected [2, " + std::to_string(h1_) + ", " +
                std::to_string(w1_) + "]");
    out.ensure(out_channels(), h1_, w1_);
    const Eigen::Index n = static_cast<Eigen::Index>(h1_) * w1_;
    const int k = 2 * radius_ + 1;
    const float* cx0 = coords.channel(0);
    const float* cy0 = coords.channel(1);
#pragma omp parallel for schedule(static)
    for (Eigen::Index p = 0; p < n; ++p) {
      for (int l = 0; l < levels_; ++l) {
        const auto [h, w] = dims_[l];
        const float* map = pyramid_[l].data() + p * pyramid_[l].cols();
        const float scale = 1.0f / static_cast<float>(1 << l);
        const float cx = cx0[p] * scale, cy = cy0[p] * scale;
        float* o = out.data() + static_cast<Eigen::Index>(l) * k * k * n + p;
        const bool finite = std::isfinite(cx) && std::isfinite(cy);
        // Whole window outside the map (or non-finite): zeros, and no float-to-int overflow below.
        if (!finite || cx < -radius_ - 1.0f || cy < -radius_ - 1.0f || cx > w + radius_ || cy > h + radius_) {
          for (int c = 0; c < k * k; ++c) o[c * n] = 0.0f;
          continue;
        }
        for (int a = 0; a < k; ++a) {
          const float sx = cx + static_cast<float>(a - radius_);
          const float fx0 = std::floor(sx);
          const int x0 = static_cast<int>(fx0);
          const float wx1 = sx - fx0, wx0 = 1.0f - wx1;
          const bool in_x0 = x0 >= 0 && x0 < w, in_x1 = x0 + 1 >= 0 && x0 + 1 < w;
          for (int b = 0; b < k; ++b) {
            const float sy = cy + static_cast<float>(b - radius_);
            const float fy0 = std::floor(sy);
            const int y0 = static_cast<int>(fy0);
            const float wy1 = sy - fy0, wy0 = 1.0f - wy1;
            float v = 0.0f;
            if (y0 >= 0 && y0 < h) {
              const float* row = map + static_cast<std::ptrdiff_t>(y0) * w;
              if (in_x0) v += wx0 * wy0 * row[x0];
              if (in_x1) v += wx1 * wy0 * row[x0 + 1];
            }
            if (y0 + 1 >= 0 && y0 + 1 < h) {
              const float* row = map + static_cast<std::ptrdiff_t>(y0 + 1) * w;
              if (in_x0) v += wx0 * wy1 * row[x0];
              if (in_x1) v += wx1 * wy1 * row[x0 + 1];
            }
            o[(a * k + b) * n] = v;
          }
        }
      }
    }
  }

  /// Bytes held by the pyramid.
  std::size_t bytes() const {
    std::size_t b = 0;
    for (const auto& m : pyramid_) b += static_cast<std::size_t>(m.size()) * sizeof(float);
    return b;
  }

 private:
  int levels_, radius_;
  int h1_ = 0, w1_ = 0;
  std::vector<RowMatrixXf> pyramid_;
  std::vector<std::pair<int, int>> dims_;
};

}  // namespace roft::raft
