// roft/core/tensor.hpp — a dense, 64-byte aligned, channel-major (CHW) float tensor.
//
// Element (c, y, x) lives at data()[(c * h + y) * w + x], as in a contiguous PyTorch tensor of
// shape [C, H, W] (batch size 1). `matrix()` views it as a row-major C x (H*W) Eigen matrix,
// which is how convolutions and correlations consume it.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cstddef>
#include <string>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/internal/aligned_allocator.hpp"

namespace roft {

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

class Tensor {
 public:
  Tensor() = default;
  /// A zero-filled tensor of shape [c, h, w].
  Tensor(int c, int h, int w) { resize(c, h, w); }

  /// Reshapes to [c, h, w]; contents are zero-filled.
  void resize(int c, int h, int w) {
    require(c >= 0 && h >= 0 && w >= 0, "Tensor: negative shape [" + std::to_string(c) + ", " +
                                            std::to_string(h) + ", " + std::to_string(w) + "]");
    c_ = c;
    h_ = h;
    w_ = w;
    data_.assign(static_cast<std::size_t>(c) * h * w, 0.0f);
  }

  /// Reshapes to [c, h, w] only if the shape differs (then zero-filled); otherwise keeps the contents.
  void ensure(int c, int h, int w) {
    if (c != c_ || h != h_ || w != w_) resize(c, h, w);
  }

  int channels() const { return c_; }
  int height() const { return h_; }
  int width() const { return w_; }
  /// Number of pixels of one channel, H*W.
  std::ptrdiff_t plane() const { return static_cast<std::ptrdiff_t>(h_) * w_; }
  std::size_t size() const { return data_.size(); }
  bool same_shape(const Tensor& o) const { return c_ == o.c_ && h_ == o.h_ && w_ == o.w_; }
  std::string shape_string() const {
    return "[" + std::to_string(c_) + ", " + std::to_string(h_) + ", " + std::to_string(w_) + "]";
  }

  float* data() { return data_.data(); }
  const float* data() const { return data_.data(); }
  float* channel(int c) { return data_.data() + c * plane(); }
  const float* channel(int c) const { return data_.data() + c * plane(); }
  float& operator()(int c, int y, int x) { return data_[(static_cast<std::size_t>(c) * h_ + y) * w_ + x]; }
  float operator()(int c, int y, int x) const {
    return data_[(static_cast<std::size_t>(c) * h_ + y) * w_ + x];
  }

  /// Row-major view of shape [C, H*W].
  Eigen::Map<RowMatrixXf, Eigen::Aligned64> matrix() {
    return {data_.data(), c_, static_cast<Eigen::Index>(plane())};
  }
  Eigen::Map<const RowMatrixXf, Eigen::Aligned64> matrix() const {
    return {data_.data(), c_, static_cast<Eigen::Index>(plane())};
  }
  /// View of the whole buffer as a flat array (for element-wise arithmetic).
  Eigen::Map<Eigen::ArrayXf, Eigen::Aligned64> array() {
    return {data_.data(), static_cast<Eigen::Index>(data_.size())};
  }
  Eigen::Map<const Eigen::ArrayXf, Eigen::Aligned64> array() const {
    return {data_.data(), static_cast<Eigen::Index>(data_.size())};
  }

 private:
  int c_ = 0, h_ = 0, w_ = 0;
  std::vector<float, internal::AlignedAllocator<float>> data_;
};

}  // namespace roft
