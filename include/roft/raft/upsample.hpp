// roft/raft/upsample.hpp — from RAFT's 1/8-resolution flow to full resolution.
//
// Bilinear (RAFT-small): out = 8 * bilinear_resize(flow, 8H x 8W), align_corners=True, i.e. output
//   pixel (Y, X) reads the input at (Y * (H-1)/(8H-1), X * (W-1)/(8W-1)).
// Convex (RAFT-large): out[c, 8h+i, 8w+j] = sum_k softmax_k(mask[k*64 + i*8 + j, h, w]) *
//   8 * flow[c, h + ky - 1, w + kx - 1], k = 3*ky + kx over the 3x3 neighbourhood (zero outside).
// Shapes: flow [2, H, W] (1/8-res pixels) -> [2, 8H, 8W] (full-res pixels); mask [576, H, W].
#pragma once

#include <algorithm>
#include <cmath>

#include "roft/core/error.hpp"
#include "roft/core/tensor.hpp"

namespace roft::raft {

inline void upsample_bilinear8(const Tensor& flow, Tensor& out) {
  const int H = flow.height(), W = flow.width(), C = flow.channels();
  const int OH = 8 * H, OW = 8 * W;
  out.ensure(C, OH, OW);
  // As PyTorch's upsample_bilinear2d (align_corners=True): float scale, source = scale * dst.
  const float sh = OH > 1 ? static_cast<float>(H - 1) / static_cast<float>(OH - 1) : 0.0f;
  const float sw = OW > 1 ? static_cast<float>(W - 1) / static_cast<float>(OW - 1) : 0.0f;
#pragma omp parallel for schedule(static)
  for (int oy = 0; oy < OH; ++oy) {
    const float ry = sh * static_cast<float>(oy);
    const int y0 = static_cast<int>(ry);
    const int dy = y0 < H - 1 ? 1 : 0;
    const float ly1 = ry - static_cast<float>(y0), ly0 = 1.0f - ly1;
    for (int c = 0; c < C; ++c) {
      const float* r0 = flow.channel(c) + static_cast<std::ptrdiff_t>(y0) * W;
      const float* r1 = r0 + dy * W;
      float* o = out.channel(c) + static_cast<std::ptrdiff_t>(oy) * OW;
      for (int ox = 0; ox < OW; ++ox) {
        const float rx = sw * static_cast<float>(ox);
        const int x0 = static_cast<int>(rx);
        const int dx = x0 < W - 1 ? 1 : 0;
        const float lx1 = rx - static_cast<float>(x0), lx0 = 1.0f - lx1;
        const float v = ly0 * (lx0 * r0[x0] + lx1 * r0[x0 + dx]) + ly1 * (lx0 * r1[x0] + lx1 * r1[x0 + dx]);
        o[ox] = 8.0f * v;
      }
    }
  }
}

inline void upsample_convex8(const Tensor& flow, const Tensor& mask, Tensor& out) {
  const int H = flow.height(), W = flow.width();
  require(flow.channels() == 2 && mask.channels() == 576 && mask.height() == H && mask.width() == W,
          "upsample_convex8: flow " + flow.shape_string() + " and mask " + mask.shape_string() +
              ", expected [2, H, W] and [576, H, W]");
  out.ensure(2, 8 * H, 8 * W);
  const std::ptrdiff_t n = flow.plane();
#pragma omp parallel for schedule(static)
  for (int h = 0; h < H; ++h) {
    for (int w = 0; w < W; ++w) {
      float nb[2][9];
      for (int k = 0; k < 9; ++k) {
        const int y = h + k / 3 - 1, x = w + k % 3 - 1;
        const bool in = y >= 0 && y < H && x >= 0 && x < W;
        nb[0][k] = in ? 8.0f * flow(0, y, x) : 0.0f;
        nb[1][k] = in ? 8.0f * flow(1, y, x) : 0.0f;
      }
      const std::ptrdiff_t p = static_cast<std::ptrdiff_t>(h) * W + w;
      for (int ij = 0; ij < 64; ++ij) {
        float e[9], m = -INFINITY;
        for (int k = 0; k < 9; ++k) m = std::max(m, e[k] = mask.data()[(k * 64 + ij) * n + p]);
        float sum = 0.0f;
        for (int k = 0; k < 9; ++k) sum += (e[k] = std::exp(e[k] - m));
        float u = 0.0f, v = 0.0f;
        for (int k = 0; k < 9; ++k) {
          const float wk = e[k] / sum;
          u += wk * nb[0][k];
          v += wk * nb[1][k];
        }
        const int i = ij / 8, j = ij % 8;
        out(0, 8 * h + i, 8 * w + j) = u;
        out(1, 8 * h + i, 8 * w + j) = v;
      }
    }
  }
}

}  // namespace roft::raft
