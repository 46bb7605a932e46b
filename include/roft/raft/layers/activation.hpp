// roft/raft/layers/activation.hpp — element-wise activations used by RAFT, applied in place.
#pragma once

#include <Eigen/Core>

namespace roft::raft {

/// Activation applied after a convolution (fused into its bias pass).
enum class Activation { None, ReLU, Tanh, Sigmoid };

/// Applies `act` in place to the `n` floats at `p`. Sigmoid is 1 / (1 + exp(-x)).
inline void apply_activation(Activation act, float* p, Eigen::Index n) {
  Eigen::Map<Eigen::ArrayXf> a(p, n);
  switch (act) {
    case Activation::None: break;
    case Activation::ReLU: a = a.max(0.0f); break;
    case Activation::Tanh: a = a.tanh(); break;
    case Activation::Sigmoid: a = 1.0f / (1.0f + (-a).exp()); break;
  }
}

}  // namespace roft::raft
