// roft/raft/encoder.hpp — RAFT's feature and context encoders (BasicEncoder / SmallEncoder),
// one template over the residual block type.
//
//   conv1 7x7/2 (3 -> d0) + norm1 + relu
//   layer1: Block(d0 -> d1, /1), Block(d1 -> d1)     layer2: Block(d1 -> d2, /2), Block(d2 -> d2)
//   layer3: Block(d2 -> d3, /2), Block(d3 -> d3)     conv2 1x1 (d3 -> out_dim)
// Input: a normalised image [3, H, W] (values 2*(I/255)-1, H and W multiples of 8).
// Output: [out_dim, H/8, W/8].
#pragma once

#include <array>
#include <string>
#include <vector>

#include "roft/raft/blocks.hpp"

namespace roft::raft {

template <class Block>
class Encoder {
 public:
  Encoder(const std::array<int, 4>& dims, int out_dim, Norm norm)
      : stem_(ConvSpec::same(3, dims[0], 7, 7, 2), norm), head_(ConvSpec::same(dims[3], out_dim, 1, 1)) {
    const int strides[3] = {1, 2, 2};
    for (int l = 0; l < 3; ++l) {
      blocks_.emplace_back(dims[l], dims[l + 1], strides[l], norm);
      blocks_.emplace_back(dims[l + 1], dims[l + 1], 1, norm);
    }
    block_out_.resize(blocks_.size());
  }

  template <class Visitor>
  void visit(Visitor& v, const std::string& p) {
    stem_.visit(v, p + ".conv1", p + ".norm1");
    for (std::size_t i = 0; i < blocks_.size(); ++i)
      blocks_[i].visit(v, p + ".layer" + std::to_string(i / 2 + 1) + "." + std::to_string(i % 2));
    const int64_t o = head_.spec().out;
    v.tensor(p + ".conv2.weight", head_.weight_shape(), head_.weight().data());
    v.tensor(p + ".conv2.bias", {o}, head_.bias().data());
  }
  void finalize() {
    stem_.finalize();
    for (auto& b : blocks_) b.finalize();
  }

  int out_dim() const { return head_.spec().out; }

  void forward(const Tensor& image, Tensor& out) {
    require(image.channels() == 3 && image.height() % 8 == 0 && image.width() % 8 == 0,
            "Encoder: input " + image.shape_string() + ", expected [3, H, W] with H, W multiples of 8");
    stem_.forward(image, stem_out_, scratch_, Activation::ReLU);
    const Tensor* x = &stem_out_;
    for (std::size_t i = 0; i < blocks_.size(); ++i) {
      blocks_[i].forward(*x, block_out_[i], scratch_);
      x = &block_out_[i];
    }
    head_.forward(*x, out, scratch_, Activation::None);
  }

 private:
  ConvNorm stem_;
  std::vector<Block> blocks_;
  Conv2d head_;
  // One buffer per layer, so that no buffer changes shape (and is reallocated) between calls.
  Tensor stem_out_;
  std::vector<Tensor> block_out_;
  Scratch scratch_;
};

}  // namespace roft::raft
