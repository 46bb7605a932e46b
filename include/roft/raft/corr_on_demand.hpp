// roft/raft/corr_on_demand.hpp — RAFT's correlation lookup without the all-pairs volume
// (princeton-vl's "alternate" correlation): dot products are computed only inside each lookup window.
//
// Same output as AllPairsCorr (corr.hpp), by linearity of the pooling: level l of the pyramid is
//   C_l[p, q] = <f1[:, p], pool_l(f2)[:, q]> / sqrt(D),
// with pool_l the l-fold 2x2 average pooling (floor) of the feature map f2. For a query at level
// centre (cx, cy) the (2r+2) x (2r+2) integer grid around floor(cx, cy) is correlated (dot
// products of length D), then interpolated bilinearly exactly as AllPairsCorr samples its maps.
// Memory: the two feature maps and f2's pyramid, 2.3 * H*W*D floats, instead of (H*W)^2 * 1.33.
// Cost per lookup: levels * (2r+2)^2 * D multiply-adds per pixel, every iteration.
#pragma once

#include <cmath>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/tensor.hpp"
#include "roft/raft/corr.hpp"

namespace roft::raft {

class OnDemandCorr {
 public:
  static constexpr int kMaxRadius = 8;
  OnDemandCorr(int levels, int radius) : levels_(levels), radius_(radius) {
    require(levels >= 1 && radius >= 0 && radius <= kMaxRadius, "OnDemandCorr: need levels >= 1 and 0 <= radius <= 8");
  }

  int levels() const { return levels_; }
  int radius() const { return radius_; }
  int out_channels() const { return levels_ * (2 * radius_ + 1) * (2 * radius_ + 1); }

  /// Keeps f1 and the average-pooled pyramid of f2 (both pixel-major, [pixels, D]).
  void build(const Tensor& f1, const Tensor& f2) {
    require(f1.same_shape(f2), "OnDemandCorr: feature maps " + f1.shape_string() + " and " + f2.shape_string() +
                                   " differ");
    d_ = f1.channels();
    h1_ = f1.height();
    w1_ = f1.width();
    f1_ = f1.matrix().transpose();
    dims_ = internal::pyramid_dims(f2.height(), f2.width(), levels_, "OnDemandCorr", f1.shape_string());
    levels2_.resize(levels_);
    levels2_[0] = f2.matrix().transpose();
    for (int l = 1; l < levels_; ++l) {
      const int pw = dims_[l - 1].second;
      const auto [h, w] = dims_[l];
      const RowMatrixXf& src = levels2_[l - 1];
      RowMatrixXf& dst = levels2_[l];
      dst.resize(static_cast<Eigen::Index>(h) * w, d_);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          dst.row(y * w + x) = (src.row((2 * y) * pw + 2 * x) + src.row((2 * y) * pw + 2 * x + 1) +
                                src.row((2 * y + 1) * pw + 2 * x) + src.row((2 * y + 1) * pw + 2 * x + 1)) *
                               0.25f;
    }
  }

  /// As AllPairsCorr::lookup: `coords` [2, H, W] (x, y, level-0 pixels) -> `out` [levels*(2r+1)^2, H, W].
  void lookup(const Tensor& coords, Tensor& out) const {
    require(!levels2_.empty(), "OnDemandCorr: lookup before build");
    require(coords.channels() == 2 && coords.height() == h1_ && coords.width() == w1_,
            "OnDemandCorr: coords " + coords.shape_string() + ", expected [2, " + std::to_string(h1_) + ", " +
                std::to_string(w1_) + "]");
    out.ensure(out_channels(), h1_, w1_);
    const Eigen::Index n = static_cast<Eigen::Index>(h1_) * w1_;
    const int k = 2 * radius_ + 1, g = k + 1;
    const float inv_sqrt_d = 1.0f / std::sqrt(static_cast<float>(d_));
#pragma omp parallel for schedule(static)
    for (Eigen::Index p = 0; p < n; ++p) {
      float grid[(2 * kMaxRadius + 2) * (2 * kMaxRadius + 2)];
      const auto q = f1_.row(p);
      for (int l = 0; l < levels_; ++l) {
        const auto [h, w] = dims_[l];
        const float scale = 1.0f / static_cast<float>(1 << l);
        const float cx = coords.channel(0)[p] * scale, cy = coords.channel(1)[p] * scale;
        float* o = out.data() + static_cast<Eigen::Index>(l) * k * k * n + p;
        if (internal::window_outside(cx, cy, h, w, radius_)) {
          for (int c = 0; c < k * k; ++c) o[c * n] = 0.0f;
          continue;
        }
        const float fx0 = std::floor(cx), fy0 = std::floor(cy);
        const float wx1 = cx - fx0, wx0 = 1.0f - wx1, wy1 = cy - fy0, wy0 = 1.0f - wy1;
        const int gx0 = static_cast<int>(fx0) - radius_, gy0 = static_cast<int>(fy0) - radius_;
        // Correlations on the integer grid [gx0, gx0 + g) x [gy0, gy0 + g), zero outside the map.
        const RowMatrixXf& f2 = levels2_[l];
        const int xa = std::max(gx0, 0), xb = std::min(gx0 + g, w);
        for (int j = 0; j < g; ++j) {
          float* row = grid + j * g;
          std::fill(row, row + g, 0.0f);
          const int y = gy0 + j;
          if (y < 0 || y >= h || xa >= xb) continue;
          Eigen::Map<Eigen::VectorXf> dots(row + (xa - gx0), xb - xa);
          dots.noalias() = f2.middleRows(static_cast<Eigen::Index>(y) * w + xa, xb - xa) * q.transpose();
        }
        for (int a = 0; a < k; ++a)
          for (int b = 0; b < k; ++b) {
            const float* r0 = grid + b * g + a;
            const float* r1 = r0 + g;
            const float v = wx0 * wy0 * r0[0] + wx1 * wy0 * r0[1] + wx0 * wy1 * r1[0] + wx1 * wy1 * r1[1];
            o[(a * k + b) * n] = v * inv_sqrt_d;
          }
      }
    }
  }

  /// Bytes held (feature maps and the pooled pyramid).
  std::size_t bytes() const {
    std::size_t b = static_cast<std::size_t>(f1_.size()) * sizeof(float);
    for (const auto& m : levels2_) b += static_cast<std::size_t>(m.size()) * sizeof(float);
    return b;
  }

 private:
  int levels_, radius_;
  int d_ = 0, h1_ = 0, w1_ = 0;
  RowMatrixXf f1_;
  std::vector<RowMatrixXf> levels2_;
  std::vector<std::pair<int, int>> dims_;
};

}  // namespace roft::raft
