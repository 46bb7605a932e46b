// roft/raft/blocks.hpp — the residual blocks of RAFT's encoders.
//
// ResidualBlock (BasicEncoder, RAFT-large):  y = relu(n2(conv3x3(relu(n1(conv3x3_s(x))))))
// BottleneckBlock (SmallEncoder, RAFT-small): y = relu(n3(conv1x1(relu(n2(conv3x3_s(relu(n1(conv1x1(x)))))))))
//   (inner width out/4). Both return relu(shortcut + y), where the shortcut is x at stride 1 and
//   norm(conv1x1_s(x)) at stride s != 1 (canonical names `downsample.0`, `downsample.1`).
// Shapes: [in, H, W] -> [out, H/s, W/s] for even H, W.
#pragma once

#include <string>
#include <vector>

#include "roft/raft/layers/conv_norm.hpp"

namespace roft::raft {

namespace internal {
/// out = relu(a + b), element-wise.
inline void add_relu(const Tensor& a, const Tensor& b, Tensor& out) {
  require(a.same_shape(b), "residual add: shapes " + a.shape_string() + " and " + b.shape_string() + " differ");
  out.ensure(a.channels(), a.height(), a.width());
  out.array() = (a.array() + b.array()).max(0.0f);
}
}  // namespace internal

class ResidualBlock {
 public:
  ResidualBlock(int in, int out, int stride, Norm norm)
      : conv1_(ConvSpec::same(in, out, 3, 3, stride), norm),
        conv2_(ConvSpec::same(out, out, 3, 3), norm),
        has_downsample_(stride != 1),
        downsample_(ConvSpec{in, out, 1, 1, stride, 0, 0}, norm) {}

  template <class Visitor>
  void visit(Visitor& v, const std::string& p) {
    conv1_.visit(v, p + ".conv1", p + ".norm1");
    conv2_.visit(v, p + ".conv2", p + ".norm2");
    if (has_downsample_) downsample_.visit(v, p + ".downsample.0", p + ".downsample.1");
  }
  void finalize() {
    conv1_.finalize();
    conv2_.finalize();
    if (has_downsample_) downsample_.finalize();
  }

  void forward(const Tensor& x, Tensor& y, Scratch& s) {
    conv1_.forward(x, t1_, s, Activation::ReLU);
    conv2_.forward(t1_, t2_, s, Activation::ReLU);
    if (has_downsample_) {
      downsample_.forward(x, t1_, s, Activation::None);
      internal::add_relu(t1_, t2_, y);
    } else {
      internal::add_relu(x, t2_, y);
    }
  }

 private:
  ConvNorm conv1_, conv2_;
  bool has_downsample_;
  ConvNorm downsample_;
  Tensor t1_, t2_;
};

class BottleneckBlock {
 public:
  BottleneckBlock(int in, int out, int stride, Norm norm)
      : conv1_(ConvSpec::same(in, out / 4, 1, 1), norm),
        conv2_(ConvSpec::same(out / 4, out / 4, 3, 3, stride), norm),
        conv3_(ConvSpec::same(out / 4, out, 1, 1), norm),
        has_downsample_(stride != 1),
        downsample_(ConvSpec{in, out, 1, 1, stride, 0, 0}, norm) {}

  template <class Visitor>
  void visit(Visitor& v, const std::string& p) {
    conv1_.visit(v, p + ".conv1", p + ".norm1");
    conv2_.visit(v, p + ".conv2", p + ".norm2");
    conv3_.visit(v, p + ".conv3", p + ".norm3");
    if (has_downsample_) downsample_.visit(v, p + ".downsample.0", p + ".downsample.1");
  }
  void finalize() {
    conv1_.finalize();
    conv2_.finalize();
    conv3_.finalize();
    if (has_downsample_) downsample_.finalize();
  }

  void forward(const Tensor& x, Tensor& y, Scratch& s) {
    conv1_.forward(x, t1_, s, Activation::ReLU);
    conv2_.forward(t1_, t2_, s, Activation::ReLU);
    conv3_.forward(t2_, t3_, s, Activation::ReLU);
    if (has_downsample_) {
      downsample_.forward(x, t4_, s, Activation::None);
      internal::add_relu(t4_, t3_, y);
    } else {
      internal::add_relu(x, t3_, y);
    }
  }

 private:
  ConvNorm conv1_, conv2_, conv3_;
  bool has_downsample_;
  ConvNorm downsample_;
  Tensor t1_, t2_, t3_, t4_;  // fixed shapes: reused across calls without reallocation
};

}  // namespace roft::raft
