// roft/raft/upsample.hpp — from RAFT's 1/8-resolution flow to full resolution.
//
// Bilinear (RAFT-small): out = 8 * bilinear_resize(flow, 8H x 8W), align_corners=True, i.e. output
//   pixel (Y, X) reads the input at (Y * (H-1)/(8H-1), X * (W-1)/(8W-1)).
// Convex (RAFT-large): out[c, 8h+i, 8w+j] = sum_k softmax_k(mask[k*64 + i*8 + j, h, w]) *
//   8 * flow[c, h + ky - 1, w + kx - 1], k = 3*ky + kx over the 3x3 neighbourhood (zero outside).
// Shapes: flow [2, H, W] (1/8-res pixels) -> [2, 8H, 8W] (full-res pixels); mask [576, H, W].
// The per-pixel functions are what both the dense upsampling and the sparse queries
// (sparse_query.hpp) evaluate, so the two agree to the last bit at every full-resolution pixel.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

#include "roft/core/error.hpp"
#include "roft/core/tensor.hpp"

namespace roft::raft {

/// Source-position scales of the x8 bilinear upsampling (align_corners=True, as PyTorch: float).
struct BilinearScale {
  float sh, sw;
  explicit BilinearScale(const Tensor& flow)
      : sh(flow.height() > 1 ? static_cast<float>(flow.height() - 1) / static_cast<float>(8 * flow.height() - 1) : 0.0f),
        sw(flow.width() > 1 ? static_cast<float>(flow.width() - 1) / static_cast<float>(8 * flow.width() - 1) : 0.0f) {}
};

/// Bilinearly upsampled flow (x8, times 8) at full-resolution pixel (X, Y).
inline Eigen::Vector2f upsampled_bilinear_at(const Tensor& flow, const BilinearScale& s, int X, int Y) {
  const int H = flow.height(), W = flow.width();
  const float ry = s.sh * static_cast<float>(Y);
  const int y0 = static_cast<int>(ry);
  const int dy = y0 < H - 1 ? 1 : 0;
  const float ly1 = ry - static_cast<float>(y0), ly0 = 1.0f - ly1;
  const float rx = s.sw * static_cast<float>(X);
  const int x0 = static_cast<int>(rx);
  const int dx = x0 < W - 1 ? 1 : 0;
  const float lx1 = rx - static_cast<float>(x0), lx0 = 1.0f - lx1;
  Eigen::Vector2f out;
  for (int c = 0; c < 2; ++c) {
    const float* r0 = flow.channel(c) + static_cast<std::ptrdiff_t>(y0) * W;
    const float* r1 = r0 + dy * W;
    const float v = ly0 * (lx0 * r0[x0] + lx1 * r0[x0 + dx]) + ly1 * (lx0 * r1[x0] + lx1 * r1[x0 + dx]);
    out[c] = 8.0f * v;
  }
  return out;
}

/// Convex-upsampled flow at full-resolution pixel (X, Y).
inline Eigen::Vector2f upsampled_convex_at(const Tensor& flow, const Tensor& mask, int X, int Y) {
  const int H = flow.height(), W = flow.width();
  const int h = Y / 8, i = Y % 8, w = X / 8, j = X % 8;
  const std::ptrdiff_t n = flow.plane(), p = static_cast<std::ptrdiff_t>(h) * W + w;
  const int ij = i * 8 + j;
  float e[9], m = -INFINITY;
  for (int k = 0; k < 9; ++k) m = std::max(m, e[k] = mask.data()[(k * 64 + ij) * n + p]);
  float sum = 0.0f;
  for (int k = 0; k < 9; ++k) sum += (e[k] = std::exp(e[k] - m));
  float u = 0.0f, v = 0.0f;
  for (int k = 0; k < 9; ++k) {
    const int y = h + k / 3 - 1, x = w + k % 3 - 1;
    const bool in = y >= 0 && y < H && x >= 0 && x < W;
    const float wk = e[k] / sum;
    u += wk * (in ? 8.0f * flow(0, y, x) : 0.0f);
    v += wk * (in ? 8.0f * flow(1, y, x) : 0.0f);
  }
  return {u, v};
}

inline void upsample_bilinear8(const Tensor& flow, Tensor& out) {
  const int OH = 8 * flow.height(), OW = 8 * flow.width();
  out.ensure(2, OH, OW);
  const BilinearScale s(flow);
#pragma omp parallel for schedule(static)
  for (int Y = 0; Y < OH; ++Y)
    for (int X = 0; X < OW; ++X) {
      const Eigen::Vector2f f = upsampled_bilinear_at(flow, s, X, Y);
      out(0, Y, X) = f[0];
      out(1, Y, X) = f[1];
    }
}

inline void upsample_convex8(const Tensor& flow, const Tensor& mask, Tensor& out) {
  const int H = flow.height(), W = flow.width();
  require(flow.channels() == 2 && mask.channels() == 576 && mask.height() == H && mask.width() == W,
          "upsample_convex8: flow " + flow.shape_string() + " and mask " + mask.shape_string() +
              ", expected [2, H, W] and [576, H, W]");
  out.ensure(2, 8 * H, 8 * W);
#pragma omp parallel for schedule(static)
  for (int Y = 0; Y < 8 * H; ++Y)
    for (int X = 0; X < 8 * W; ++X) {
      const Eigen::Vector2f f = upsampled_convex_at(flow, mask, X, Y);
      out(0, Y, X) = f[0];
      out(1, Y, X) = f[1];
    }
}

}  // namespace roft::raft
