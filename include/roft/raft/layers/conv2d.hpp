// roft/raft/layers/conv2d.hpp — 2-D convolution (cross-correlation, like torch.nn.Conv2d) on a
// CHW tensor, computed as one GEMM: Y[Cout, Ho*Wo] = W[Cout, Cin*kh*kw] * cols + b.
//
// Output size: Ho = (H + 2*pad_h - kh) / stride + 1 (likewise Wo), zero padding. The weight
// layout is PyTorch's [Cout, Cin, kh, kw] row-major, so a checkpoint tensor is copied verbatim.
// A 1x1, stride-1 convolution skips the im2col step and multiplies the input directly.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/internal/aligned_allocator.hpp"
#include "roft/core/tensor.hpp"
#include "roft/raft/internal/packed_conv.hpp"
#include "roft/raft/layers/activation.hpp"

namespace roft::raft {

/// Scratch memory for im2col, reused across calls (grown, never shrunk).
using Scratch = std::vector<float, roft::internal::AlignedAllocator<float>>;

/// Geometry of a convolution: channels, kernel, stride, padding (pixels).
struct ConvSpec {
  int in = 0, out = 0, kh = 1, kw = 1, stride = 1, pad_h = 0, pad_w = 0;
  /// RAFT's convention: padding k/2 on each axis ("same" size at stride 1).
  static ConvSpec same(int in, int out, int kh, int kw, int stride = 1) {
    return {in, out, kh, kw, stride, kh / 2, kw / 2};
  }
  int out_h(int h) const { return (h + 2 * pad_h - kh) / stride + 1; }
  int out_w(int w) const { return (w + 2 * pad_w - kw) / stride + 1; }
  int patch() const { return in * kh * kw; }
};

/// Writes the im2col matrix of `x` to `cols`: row (c*kh + ky)*kw + kx, column oy*Wo + ox holds
/// x[c, oy*stride - pad_h + ky, ox*stride - pad_w + kx] (0 outside). Used by the portable path.
inline void im2col(const ConvSpec& s, const Tensor& x, float* cols) {
  const int H = x.height(), W = x.width();
  const int Ho = s.out_h(H), Wo = s.out_w(W);
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(Ho) * Wo;
  const int rows = s.in * s.kh * s.kw;
#pragma omp parallel for schedule(static)
  for (int row = 0; row < rows; ++row) {
    const int c = row / (s.kh * s.kw);
    const int ky = (row / s.kw) % s.kh;
    const int kx = row % s.kw;
    const float* src = x.channel(c);
    float* dst = cols + row * n;
    for (int oy = 0; oy < Ho; ++oy) {
      const int iy = oy * s.stride - s.pad_h + ky;
      float* d = dst + static_cast<std::ptrdiff_t>(oy) * Wo;
      if (iy < 0 || iy >= H) {
        std::fill(d, d + Wo, 0.0f);
        continue;
      }
      const float* srow = src + static_cast<std::ptrdiff_t>(iy) * W;
      if (s.stride == 1) {
        // Valid output columns: 0 <= ox - pad_w + kx < W.
        const int lo = std::min(Wo, std::max(0, s.pad_w - kx));
        const int hi = std::max(lo, std::min(Wo, W + s.pad_w - kx));
        std::fill(d, d + lo, 0.0f);
        std::copy(srow + lo - s.pad_w + kx, srow + hi - s.pad_w + kx, d + lo);
        std::fill(d + hi, d + Wo, 0.0f);
      } else {
        for (int ox = 0; ox < Wo; ++ox) {
          const int ix = ox * s.stride - s.pad_w + kx;
          d[ox] = (ix >= 0 && ix < W) ? srow[ix] : 0.0f;
        }
      }
    }
  }
}

/// A convolution layer with bias. `weight` is [out, in*kh*kw] (PyTorch order), `bias` [out].
class Conv2d {
 public:
  Conv2d() = default;
  explicit Conv2d(const ConvSpec& spec) : spec_(spec), weight_(spec.out, spec.patch()), bias_(spec.out) {
    weight_.setZero();
    bias_.setZero();
  }

  const ConvSpec& spec() const { return spec_; }
  /// Mutable access marks the packed copy stale (it is rebuilt on the next forward).
  RowMatrixXf& weight() {
    stale_ = true;
    return weight_;
  }
  const RowMatrixXf& weight() const { return weight_; }
  Eigen::VectorXf& bias() {
    stale_ = true;
    return bias_;
  }
  const Eigen::VectorXf& bias() const { return bias_; }
  /// PyTorch shape of the weight tensor, [out, in, kh, kw].
  std::vector<int64_t> weight_shape() const { return {spec_.out, spec_.in, spec_.kh, spec_.kw}; }

  /// y = act(conv(x) + b). `y` is resized to [out, Ho, Wo]; `scratch` holds packed columns (or
  /// the im2col matrix). Not to be called from two threads at once (it may repack the weights).
  void forward(const Tensor& x, Tensor& y, Scratch& scratch, Activation act = Activation::None) const {
    check_input(x);
    const int Ho = spec_.out_h(x.height()), Wo = spec_.out_w(x.width());
    y.ensure(spec_.out, Ho, Wo);
    if constexpr (internal::kHavePackedConv) {
      if (stale_) {
        packed_.pack(weight_.data(), spec_.out, spec_.patch());
        stale_ = false;
      }
      const internal::ConvGeometry g{spec_.in, spec_.kh, spec_.kw, spec_.stride, spec_.pad_h, spec_.pad_w};
      if (spec_.stride == 1 && !is_pointwise()) {
        // Copy into a zero-bordered buffer once, then read the im2col rows in place.
        padded_.assign(x, spec_.pad_h, spec_.pad_w);
        internal::direct_conv(g, packed_, bias_.data(), padded_, y, act, offsets_);
      } else {
        internal::packed_conv(g, packed_, bias_.data(), x, y, act, scratch);
      }
      return;
    }
    const Eigen::Index n = static_cast<Eigen::Index>(Ho) * Wo;
    if (is_pointwise()) {
      y.matrix().noalias() = weight_ * x.matrix();
    } else {
      if (scratch.size() < static_cast<std::size_t>(spec_.patch()) * n) scratch.resize(spec_.patch() * n);
      im2col(spec_, x, scratch.data());
      Eigen::Map<const RowMatrixXf> cols(scratch.data(), spec_.patch(), n);
      y.matrix().noalias() = weight_ * cols;
    }
    bias_activation(y, act);
  }

  bool is_pointwise() const { return spec_.kh == 1 && spec_.kw == 1 && spec_.stride == 1; }

  /// Adds the bias to every channel and applies `act`, one pass over `y`.
  void bias_activation(Tensor& y, Activation act) const {
    const std::ptrdiff_t n = y.plane();
#pragma omp parallel for schedule(static)
    for (int c = 0; c < y.channels(); ++c) {
      float* p = y.channel(c);
      Eigen::Map<Eigen::ArrayXf> a(p, n);
      a += bias_[c];
      apply_activation(act, p, n);
    }
  }

 private:
  void check_input(const Tensor& x) const {
    require(x.channels() == spec_.in, "Conv2d: input has " + std::to_string(x.channels()) +
                                          " channels, expected " + std::to_string(spec_.in));
    require(spec_.out_h(x.height()) > 0 && spec_.out_w(x.width()) > 0,
            "Conv2d: input " + x.shape_string() + " is smaller than the kernel");
  }

  ConvSpec spec_;
  RowMatrixXf weight_;
  Eigen::VectorXf bias_;
  mutable internal::PackedWeights packed_;
  mutable bool stale_ = true;
  mutable internal::PaddedInput padded_;
  mutable std::vector<int> offsets_;
};

}  // namespace roft::raft
