// roft/raft/update.hpp — RAFT's update block: motion encoder, convolutional GRU, flow head and
// (RAFT-large) upsampling-mask head, one template over the architecture's Config.
//
// One step, all tensors at 1/8 resolution [C, H, W]:
//   cor = relu(convc_k(... relu(convc1(corr))))            (Config::corr_layers)
//   flo = relu(convf2(relu(convf1(flow))))                 (Config::flow_layers)
//   motion = [relu(conv([cor, flo])), flow]                 (motion_dim + 2 channels)
//   x = [inp, motion]
//   per GRU pass (kernel kh x kw):  hx = [h, x]
//     z = sigmoid(convz(hx)), r = sigmoid(convr(hx)), q = tanh(convq([r*h, x])), h = (1-z) h + z q
//   delta = conv2(relu(conv1(h)))                           (flow head, [2, H, W], 1/8-res pixels)
//   mask = 0.25 * mask.2(relu(mask.0(h)))                   (RAFT-large only, [576, H, W])
// z and r share one convolution (their weights are stacked).
#pragma once

#include <cstring>
#include <string>
#include <vector>

#include "roft/raft/config.hpp"
#include "roft/raft/layers/conv2d.hpp"

namespace roft::raft {

namespace internal {
/// Copies all channels of `src` into channels [c0, c0 + src.channels()) of `dst` (same H, W).
inline void copy_channels(const Tensor& src, Tensor& dst, int c0) {
  require(src.height() == dst.height() && src.width() == dst.width() && c0 + src.channels() <= dst.channels(),
          "copy_channels: " + src.shape_string() + " does not fit into " + dst.shape_string());
  std::memcpy(dst.channel(c0), src.data(), src.size() * sizeof(float));
}
}  // namespace internal

template <class Config>
class UpdateBlock {
 public:
  static constexpr int kHidden = Config::hidden_dim;
  static constexpr int kCorr = Config::corr_levels * (2 * Config::corr_radius + 1) * (2 * Config::corr_radius + 1);
  static constexpr int kX = Config::context_dim + Config::motion_dim + 2;  ///< GRU input channels

  UpdateBlock() {
    int in = kCorr;
    for (const auto& s : Config::corr_layers) {
      convc_.emplace_back(ConvSpec::same(in, s.out, s.kernel, s.kernel));
      in = s.out;
    }
    const int cor_dim = in;
    in = 2;
    for (const auto& s : Config::flow_layers) {
      convf_.emplace_back(ConvSpec::same(in, s.out, s.kernel, s.kernel));
      in = s.out;
    }
    conv_ = Conv2d(ConvSpec::same(cor_dim + in, Config::motion_dim, 3, 3));
    for (const auto& g : Config::gru_passes) {
      gru_zr_.emplace_back(ConvSpec::same(kHidden + kX, 2 * kHidden, g.kh, g.kw));
      gru_q_.emplace_back(ConvSpec::same(kHidden + kX, kHidden, g.kh, g.kw));
    }
    head1_ = Conv2d(ConvSpec::same(kHidden, Config::flow_head_dim, 3, 3));
    head2_ = Conv2d(ConvSpec::same(Config::flow_head_dim, 2, 3, 3));
    if constexpr (Config::convex_upsampling) {
      mask1_ = Conv2d(ConvSpec::same(kHidden, Config::mask_dim, 3, 3));
      mask2_ = Conv2d(ConvSpec::same(Config::mask_dim, 64 * 9, 1, 1));
    }
  }

  template <class Visitor>
  void visit(Visitor& v, const std::string& p) {
    auto conv = [&](Conv2d& c, const std::string& name) {
      v.tensor(name + ".weight", c.weight_shape(), c.weight().data());
      v.tensor(name + ".bias", {c.spec().out}, c.bias().data());
    };
    for (std::size_t i = 0; i < convc_.size(); ++i) conv(convc_[i], p + ".encoder.convc" + std::to_string(i + 1));
    for (std::size_t i = 0; i < convf_.size(); ++i) conv(convf_[i], p + ".encoder.convf" + std::to_string(i + 1));
    conv(conv_, p + ".encoder.conv");
    for (std::size_t i = 0; i < gru_zr_.size(); ++i) {
      const std::string g = p + ".gru.conv", s = Config::gru_passes[i].suffix;
      Conv2d& zr = gru_zr_[i];
      const std::vector<int64_t> wshape{kHidden, zr.spec().in, zr.spec().kh, zr.spec().kw};
      const std::ptrdiff_t half = static_cast<std::ptrdiff_t>(kHidden) * zr.spec().patch();
      v.tensor(g + "z" + s + ".weight", wshape, zr.weight().data());
      v.tensor(g + "z" + s + ".bias", {kHidden}, zr.bias().data());
      v.tensor(g + "r" + s + ".weight", wshape, zr.weight().data() + half);
      v.tensor(g + "r" + s + ".bias", {kHidden}, zr.bias().data() + kHidden);
      conv(gru_q_[i], g + "q" + s);
    }
    conv(head1_, p + ".flow_head.conv1");
    conv(head2_, p + ".flow_head.conv2");
    if constexpr (Config::convex_upsampling) {
      conv(mask1_, p + ".mask.0");
      conv(mask2_, p + ".mask.2");
    }
  }

  /// Folds RAFT's constant 0.25 mask scale into the last mask conv (exact: a power of two).
  void finalize() {
    if constexpr (Config::convex_upsampling) {
      mask2_.weight() *= 0.25f;
      mask2_.bias() *= 0.25f;
    }
  }

  /// One refinement step. `net` [hidden, H, W] is updated in place; `inp` [context, H, W];
  /// `corr` [kCorr, H, W]; `flow` [2, H, W]. Writes `delta` [2, H, W] and, for RAFT-large, `mask`
  /// [576, H, W] (pass nullptr to skip it, e.g. before the last iteration).
  void step(Tensor& net, const Tensor& inp, const Tensor& corr, const Tensor& flow, Tensor& delta, Tensor* mask) {
    const int H = net.height(), W = net.width();
    require(net.channels() == kHidden && inp.channels() == Config::context_dim && corr.channels() == kCorr &&
                flow.channels() == 2,
            "UpdateBlock: unexpected input channels (net " + net.shape_string() + ", inp " + inp.shape_string() +
                ", corr " + corr.shape_string() + ", flow " + flow.shape_string() + ")");
    // Motion encoder.
    const Tensor* c = &corr;
    for (std::size_t i = 0; i < convc_.size(); ++i) {
      convc_[i].forward(*c, cor_[i % 2], scratch_, Activation::ReLU);
      c = &cor_[i % 2];
    }
    const Tensor* f = &flow;
    for (std::size_t i = 0; i < convf_.size(); ++i) {
      convf_[i].forward(*f, flo_[i % 2], scratch_, Activation::ReLU);
      f = &flo_[i % 2];
    }
    const Tensor& flo = *f;
    cat_.ensure(c->channels() + flo.channels(), H, W);
    internal::copy_channels(*c, cat_, 0);
    internal::copy_channels(flo, cat_, c->channels());
    conv_.forward(cat_, motion_, scratch_, Activation::ReLU);
    // GRU input hx = [h, inp, motion, flow].
    hx_.ensure(kHidden + kX, H, W);
    internal::copy_channels(inp, hx_, kHidden);
    internal::copy_channels(motion_, hx_, kHidden + Config::context_dim);
    internal::copy_channels(flow, hx_, kHidden + Config::context_dim + Config::motion_dim);
    for (std::size_t i = 0; i < gru_zr_.size(); ++i) gru_pass(i, net);
    head1_.forward(net, fh_, scratch_, Activation::ReLU);
    head2_.forward(fh_, delta, scratch_, Activation::None);
    if constexpr (Config::convex_upsampling) {
      if (mask) {
        mask1_.forward(net, fh_, scratch_, Activation::ReLU);
        mask2_.forward(fh_, *mask, scratch_, Activation::None);
      }
    }
  }

 private:
  void gru_pass(std::size_t i, Tensor& net) {
    internal::copy_channels(net, hx_, 0);
    gru_zr_[i].forward(hx_, zr_, scratch_, Activation::Sigmoid);
    // q = tanh(convq([r*h, x])): r*h replaces h in the first channels of hx.
    Eigen::Map<Eigen::ArrayXf> rh(hx_.data(), net.size());
    rh = Eigen::Map<const Eigen::ArrayXf>(zr_.channel(kHidden), net.size()) * net.array();
    gru_q_[i].forward(hx_, q_, scratch_, Activation::Tanh);
    Eigen::Map<const Eigen::ArrayXf> z(zr_.data(), net.size());
    net.array() = (1.0f - z) * net.array() + z * q_.array();
  }

  std::vector<Conv2d> convc_, convf_;
  Conv2d conv_;
  std::vector<Conv2d> gru_zr_, gru_q_;
  Conv2d head1_, head2_, mask1_, mask2_;
  // Buffers, sized on first use and reused.
  Tensor cor_[2], flo_[2], cat_, motion_, hx_, zr_, q_, fh_;
  Scratch scratch_;
};

}  // namespace roft::raft
