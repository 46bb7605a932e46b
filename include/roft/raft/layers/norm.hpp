// roft/raft/layers/norm.hpp — the normalisations of RAFT's encoders.
//
// Instance norm (torch.nn.InstanceNorm2d, affine=False): per channel,
//   y = (x - mean) / sqrt(var + eps),  var the biased variance over H*W, eps = 1e-5.
// Batch norm in inference (torch.nn.BatchNorm2d.eval()):
//   y = (x - running_mean) / sqrt(running_var + eps) * weight + bias,
// an affine map per channel, folded into the preceding convolution at load time.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "roft/core/tensor.hpp"
#include "roft/raft/layers/activation.hpp"
#include "roft/raft/layers/conv2d.hpp"

namespace roft::raft {

/// Which normalisation follows a convolution.
enum class Norm { None, Instance, Batch };

inline constexpr float kNormEps = 1e-5f;

/// Instance-normalises every channel of `x` in place (two passes: mean, then the mean of squared
/// deviations), then applies `act`. Sums are Eigen's vectorised reductions in float (16-lane
/// partial sums combined pairwise: relative error ~1e-7 at RAFT's sizes).
inline void instance_norm(Tensor& x, Activation act = Activation::None) {
  const std::ptrdiff_t n = x.plane();
#pragma omp parallel for schedule(static)
  for (int c = 0; c < x.channels(); ++c) {
    float* p = x.channel(c);
    Eigen::Map<Eigen::ArrayXf> a(p, n);
    const float mean = a.sum() / static_cast<float>(n);
    const float var = (a - mean).square().sum() / static_cast<float>(n);
    const float inv = 1.0f / std::sqrt(var + kNormEps);
    a = (a - mean) * inv;
    apply_activation(act, p, n);
  }
}

/// Batch-norm parameters of one layer, as stored in a checkpoint.
struct BatchNormParams {
  std::vector<float> weight, bias, running_mean, running_var;
  explicit BatchNormParams(int channels = 0)
      : weight(channels), bias(channels), running_mean(channels), running_var(channels) {}
};

/// Folds an inference batch norm into `conv`: W'[o] = W[o] * s[o], b'[o] = (b[o] - mean[o]) * s[o] + beta[o],
/// with s = weight / sqrt(running_var + eps). Computed in double.
inline void fold_batch_norm(Conv2d& conv, const BatchNormParams& bn) {
  for (int o = 0; o < conv.spec().out; ++o) {
    const double s = bn.weight[o] / std::sqrt(static_cast<double>(bn.running_var[o]) + kNormEps);
    conv.weight().row(o) = (conv.weight().row(o).cast<double>() * s).cast<float>();
    conv.bias()[o] = static_cast<float>((conv.bias()[o] - static_cast<double>(bn.running_mean[o])) * s + bn.bias[o]);
  }
}

}  // namespace roft::raft
