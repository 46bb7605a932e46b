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

/// Instance-normalises every channel of `x` in place (statistics accumulated in double), then
/// applies `act`.
inline void instance_norm(Tensor& x, Activation act = Activation::None) {
  const std::ptrdiff_t n = x.plane();
#pragma omp parallel for schedule(static)
  for (int c = 0; c < x.channels(); ++c) {
    float* p = x.channel(c);
    double sum = 0.0;
    for (std::ptrdiff_t i = 0; i < n; ++i) sum += p[i];
    const double mean = sum / static_cast<double>(n);
    double sq = 0.0;
    for (std::ptrdiff_t i = 0; i < n; ++i) sq += (p[i] - mean) * (p[i] - mean);
    const double var = sq / static_cast<double>(n);
    const float inv = static_cast<float>(1.0 / std::sqrt(var + kNormEps));
    const float m = static_cast<float>(mean);
    Eigen::Map<Eigen::ArrayXf> a(p, n);
    a = (a - m) * inv;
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
