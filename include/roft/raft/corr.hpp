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
#include <concepts>
#include <cstddef>
#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/tensor.hpp"
#include "roft/raft/internal/packed_conv.hpp"

namespace roft::raft {

/// What Raft<Config, Corr> needs of a correlation strategy: built from two feature maps
/// [D, H, W], then looked up at [2, H, W] coordinates into [levels * (2r+1)^2, H, W] features.
/// Implementations: AllPairsCorr (below) and OnDemandCorr (corr_on_demand.hpp).
template <class C>
concept CorrelationPolicy = std::constructible_from<C, int, int> && requires(C c, const C cc, const Tensor& t, Tensor& o) {
  c.build(t, t);
  cc.lookup(t, o);
  { cc.out_channels() } -> std::convertible_to<int>;
  { cc.bytes() } -> std::convertible_to<std::size_t>;
};

namespace internal {
/// Sizes of the `levels` pyramid levels of an h x w map (each level halves, floor); throws if a
/// level would be empty. `who` names the caller in the message.
inline std::vector<std::pair<int, int>> pyramid_dims(int h, int w, int levels, const std::string& who,
                                                     const std::string& shape) {
  std::vector<std::pair<int, int>> dims{{h, w}};
  for (int l = 1; l < levels; ++l) {
    h /= 2;
    w /= 2;
    require(h >= 1 && w >= 1, who + ": feature map " + shape + " too small for " + std::to_string(levels) + " pyramid levels");
    dims.emplace_back(h, w);
  }
  return dims;
}
/// Whether a radius-r window centred at (cx, cy) misses an h x w map entirely (or is not finite);
/// also keeps the float-to-int conversions of the lookups in range.
inline bool window_outside(float cx, float cy, int h, int w, int r) {
  return !std::isfinite(cx) || !std::isfinite(cy) || cx < -r - 1.0f || cy < -r - 1.0f || cx > w + r || cy > h + r;
}
}  // namespace internal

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
    dims_ = internal::pyramid_dims(f2.height(), f2.width(), levels_, "AllPairsCorr", f1.shape_string());
    pyramid_.resize(levels_);
    const Eigen::Index n = f1.plane();
    const float inv_sqrt_d = 1.0f / std::sqrt(static_cast<float>(f1.channels()));
    pyramid_[0].ensure(static_cast<int>(n), f2.height(), f2.width());
    if constexpr (internal::kHavePackedConv) {
      // Level 0 is a 1x1 convolution of f2 whose weight rows are f1's pixels / sqrt(D).
      a_ = f1.matrix().transpose() * inv_sqrt_d;
      packed_a_.pack(a_.data(), static_cast<int>(n), f1.channels());
      zeros_.assign(static_cast<std::size_t>(n), 0.0f);
      internal::packed_gemm_rows(packed_a_, zeros_.data(), f2, pyramid_[0], Activation::None, scratch_);
    } else {
      pyramid_[0].matrix().noalias() = f1.matrix().transpose() * f2.matrix();
      pyramid_[0].matrix() *= inv_sqrt_d;
    }
    for (int l = 1; l < levels_; ++l) {
      const int pw = dims_[l - 1].second;
      const int h = dims_[l].first, w = dims_[l].second;  // not a structured binding: clang 14 cannot capture one in the OpenMP region
      pyramid_[l].ensure(static_cast<int>(n), h, w);
      const Tensor& src = pyramid_[l - 1];
      Tensor& dst = pyramid_[l];
#pragma omp parallel for schedule(static)
      for (Eigen::Index p = 0; p < n; ++p) {
        const float* s = src.channel(static_cast<int>(p));
        float* d = dst.channel(static_cast<int>(p));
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
        const float* map = pyramid_[l].channel(static_cast<int>(p));
        const float scale = 1.0f / static_cast<float>(1 << l);
        const float cx = cx0[p] * scale, cy = cy0[p] * scale;
        float* o = out.data() + static_cast<Eigen::Index>(l) * k * k * n + p;
        if (internal::window_outside(cx, cy, h, w, radius_)) {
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
    for (const auto& m : pyramid_) b += m.size() * sizeof(float);
    return b;
  }

 private:
  int levels_, radius_;
  int h1_ = 0, w1_ = 0;
  std::vector<Tensor> pyramid_;  ///< level l: [H*W, h_l, w_l], one map per query pixel
  RowMatrixXf a_;  ///< f1^T / sqrt(D), kept to avoid a reallocation per build
  internal::PackedWeights packed_a_;
  internal::FloatBuffer zeros_, scratch_;
  std::vector<std::pair<int, int>> dims_;
};

}  // namespace roft::raft
