// roft/raft/layers/conv_norm.hpp — a convolution followed by an optional normalisation and an
// activation: RAFT's conv -> norm -> relu unit. Batch norm is folded into the convolution by
// `finalize()` (after loading); instance norm runs as its own pass.
#pragma once

#include <string>

#include "roft/raft/layers/conv2d.hpp"
#include "roft/raft/layers/norm.hpp"

namespace roft::raft {

class ConvNorm {
 public:
  ConvNorm() = default;
  ConvNorm(const ConvSpec& spec, Norm norm) : conv_(spec), norm_(norm), bn_(norm == Norm::Batch ? spec.out : 0) {}

  /// Reports the parameters to `v` as `v.tensor(name, shape, dst)`: the conv as `conv_name.weight`
  /// / `.bias`, the batch norm (if any) as `norm_name.weight`, `.bias`, `.running_mean`, `.running_var`.
  template <class Visitor>
  void visit(Visitor& v, const std::string& conv_name, const std::string& norm_name) {
    const int64_t o = conv_.spec().out;
    v.tensor(conv_name + ".weight", conv_.weight_shape(), conv_.weight().data());
    v.tensor(conv_name + ".bias", {o}, conv_.bias().data());
    if (norm_ == Norm::Batch) {
      v.tensor(norm_name + ".weight", {o}, bn_.weight.data());
      v.tensor(norm_name + ".bias", {o}, bn_.bias.data());
      v.tensor(norm_name + ".running_mean", {o}, bn_.running_mean.data());
      v.tensor(norm_name + ".running_var", {o}, bn_.running_var.data());
    }
  }

  /// Folds the loaded batch norm into the convolution. Call once, after loading.
  void finalize() {
    if (norm_ == Norm::Batch) fold_batch_norm(conv_, bn_);
  }

  /// y = act(norm(conv(x))).
  void forward(const Tensor& x, Tensor& y, Scratch& scratch, Activation act) const {
    if (norm_ == Norm::Instance) {
      conv_.forward(x, y, scratch, Activation::None);
      instance_norm(y, act);
    } else {
      conv_.forward(x, y, scratch, act);
    }
  }

  const Conv2d& conv() const { return conv_; }

 private:
  Conv2d conv_;
  Norm norm_ = Norm::None;
  BatchNormParams bn_;
};

}  // namespace roft::raft
