// roft/raft/model.hpp — RAFT (Teed & Deng, ECCV 2020) on the CPU: Raft<Config, Corr> for
// Config = RaftSmallConfig or RaftLargeConfig (config.hpp) and Corr = AllPairsCorr (the
// precomputed pyramid, corr.hpp) or OnDemandCorr (window dot products, corr_on_demand.hpp).
//
// compute(image1, image2, iters):
//   1. pad both images to multiples of 8 (InputPadder: replicate, centred), normalise 2*(I/255)-1
//      (a 1-channel image is replicated to 3 channels, so grayscale input works);
//   2. fmap_i = fnet(image_i) [feature_dim, H/8, W/8]; the correlation pyramid of (fmap1, fmap2);
//   3. net, inp = split(cnet(image1)); net = tanh(net), inp = relu(inp);
//   4. coords1 = coords0 (+ flow_init); `iters` times: corr = lookup(coords1),
//      net, delta = update(net, inp, corr, coords1 - coords0); coords1 += delta;
//   5. upsample coords1 - coords0 (bilinear for small, convex with the last mask for large), unpad.
// Units: flow in pixels, (x, y) = (right, down), from image 1 to image 2: image1(p) ~ image2(p + flow(p)).
//
// A Raft object holds its buffers (sized by the first call at a resolution, then reused), so one
// object must not run compute() from two threads at once; use one object per thread.
#pragma once

#include <string>

#include "roft/core/error.hpp"
#include "roft/core/tensor.hpp"
#include "roft/io/safetensors.hpp"
#include "roft/raft/config.hpp"
#include "roft/raft/corr.hpp"
#include "roft/raft/corr_on_demand.hpp"
#include "roft/raft/encoder.hpp"
#include "roft/raft/padder.hpp"
#include "roft/raft/update.hpp"
#include "roft/raft/upsample.hpp"
#include "roft/raft/weights.hpp"

namespace roft::raft {

/// Output of Raft::compute.
struct FlowResult {
  Tensor flow;      ///< [2, H, W], pixels, at the input resolution (empty unless RaftOptions::dense)
  Tensor flow_low;  ///< [2, Hp/8, Wp/8], 1/8-resolution pixels of the padded image (warm-start input)
  Tensor up_mask;   ///< [576, Hp/8, Wp/8] convex-upsampling logits (RAFT-large), else empty
  InputPadder padder{0, 0};
  int height = 0, width = 0;  ///< input image size
};

/// How Raft::compute runs.
struct RaftOptions {
  int iters = 12;                     ///< refinement iterations (>= 1)
  PadMode pad_mode = PadMode::Sintel;  ///< where the padding to multiples of 8 goes
  bool dense = true;                  ///< upsample to a full-resolution field (false: read points with
                                      ///< sample_flow(), sparse_query.hpp)
};

template <class Config, CorrelationPolicy Corr = AllPairsCorr>
class Raft {
 public:
  using config_type = Config;
  using corr_type = Corr;

  /// Loads and checks weights from a safetensors file (see weights.hpp).
  explicit Raft(const std::string& weights_path) : Raft(io::SafetensorsFile::read(weights_path)) {}
  explicit Raft(const io::SafetensorsFile& weights) : Raft(Unloaded{}) {
    WeightLoader loader(weights, Config::name);
    visit(loader);
    loader.finish();
    fnet_.finalize();
    cnet_.finalize();
    update_.finalize();
  }

  /// Reports every parameter (canonical name, shape, storage) to `v.tensor(name, shape, float*)`.
  template <class Visitor>
  void visit(Visitor& v) {
    fnet_.visit(v, "fnet");
    cnet_.visit(v, "cnet");
    update_.visit(v, "update_block");
  }

  /// The parameter list of the architecture (names and shapes), without loading anything.
  static ParameterList parameters() {
    Raft r{Unloaded{}};
    ParameterList list;
    r.visit(list);
    return list;
  }

  /// Flow from image1 to image2 ([1 or 3, H, W], values 0..255, RGB). `flow_init` (optional) is a
  /// low-resolution flow [2, Hp/8, Wp/8] to start from, e.g. a previous result's flow_low.
  FlowResult compute(const Tensor& image1, const Tensor& image2, int iters = 12, const Tensor* flow_init = nullptr) {
    RaftOptions o;
    o.iters = iters;
    return compute(image1, image2, o, flow_init);
  }
  FlowResult compute(const Tensor& image1, const Tensor& image2, const RaftOptions& options,
                     const Tensor* flow_init = nullptr) {
    require(image1.same_shape(image2), "Raft: images have different shapes " + image1.shape_string() + " and " +
                                           image2.shape_string());
    encode_frame(image2, frame2_, false, options.pad_mode);
    encode_frame(image1, frame1_, true, options.pad_mode);
    return compute_from(frame1_, frame2_, options, flow_init);
  }

  /// One image's encoder outputs, reusable across image pairs (a video encodes each frame once).
  struct Frame {
    Tensor fmap;      ///< feature map [feature_dim, Hp/8, Wp/8]
    Tensor net, inp;  ///< context (hidden state init, context features); empty unless encoded with context
    InputPadder padder{0, 0};
    int height = 0, width = 0;
  };

  /// Pads, normalises and encodes `image` ([1 or 3, H, W], 0..255): features, and the context too if
  /// `with_context` (needed when the frame is the first of a pair).
  void encode_frame(const Tensor& image, Frame& f, bool with_context, PadMode pad_mode = PadMode::Sintel) {
    require(image.channels() == 1 || image.channels() == 3,
            "Raft: images have " + std::to_string(image.channels()) + " channels, expected 1 or 3");
    f.padder = InputPadder(image.height(), image.width(), pad_mode);
    f.height = image.height();
    f.width = image.width();
    f.padder.pad(image, padded_);
    normalize(padded_, image_);
    encode_features(image_, f.fmap);
    if (with_context) encode_context(image_, f.net, f.inp);
  }

  /// Flow from frame `a` (encoded with context) to frame `b`: correlation, refinement, upsampling.
  FlowResult compute_from(const Frame& a, const Frame& b, const RaftOptions& options, const Tensor* flow_init = nullptr) {
    const int iters = options.iters;
    require(iters >= 1, "Raft: iterations must be >= 1, got " + std::to_string(iters));
    require(a.fmap.same_shape(b.fmap) && a.height == b.height && a.width == b.width,
            "Raft: frames of different sizes " + std::to_string(a.width) + "x" + std::to_string(a.height) + " and " +
                std::to_string(b.width) + "x" + std::to_string(b.height));
    require(a.net.channels() == Config::hidden_dim, "Raft: the first frame of a pair needs its context (encode_frame with_context)");
    corr_.build(a.fmap, b.fmap);
    net_ = a.net;
    const int h = a.fmap.height(), w = a.fmap.width();
    coords_grid(h, w, coords0_);
    coords1_ = coords0_;
    if (flow_init) {
      require(flow_init->channels() == 2 && flow_init->height() == h && flow_init->width() == w,
              "Raft: flow_init " + flow_init->shape_string() + ", expected [2, " + std::to_string(h) + ", " +
                  std::to_string(w) + "]");
      coords1_.array() += flow_init->array();
    }
    for (int it = 0; it < iters; ++it) {
      corr_.lookup(coords1_, corr_feat_);
      flow_.ensure(2, h, w);
      flow_.array() = coords1_.array() - coords0_.array();
      const bool last = it + 1 == iters;
      update_.step(net_, a.inp, corr_feat_, flow_, delta_, (Config::convex_upsampling && last) ? &mask_ : nullptr);
      coords1_.array() += delta_.array();
    }
    FlowResult out;
    out.padder = a.padder;
    out.height = a.height;
    out.width = a.width;
    out.flow_low.ensure(2, h, w);
    out.flow_low.array() = coords1_.array() - coords0_.array();
    if constexpr (Config::convex_upsampling) out.up_mask = mask_;
    if (options.dense) {
      upsample(out.flow_low, Config::convex_upsampling ? &mask_ : nullptr, flow_up_);
      a.padder.unpad(flow_up_, out.flow);
    }
    return out;
  }

  // --- the stages, for tests and for users who write their own loop --------------------------

  /// [1 or 3, H, W] in 0..255 -> [3, H, W] in [-1, 1]: 2 * (I / 255) - 1.
  static void normalize(const Tensor& image, Tensor& out) {
    out.ensure(3, image.height(), image.width());
    const std::ptrdiff_t n = image.plane();
    for (int c = 0; c < 3; ++c) {
      const float* s = image.channel(image.channels() == 1 ? 0 : c);
      float* d = out.channel(c);
      for (std::ptrdiff_t i = 0; i < n; ++i) d[i] = 2.0f * (s[i] / 255.0f) - 1.0f;
    }
  }
  /// Feature encoder: normalised [3, H, W] -> [feature_dim, H/8, W/8].
  void encode_features(const Tensor& normalized, Tensor& fmap) { fnet_.forward(normalized, fmap); }
  /// Context encoder: normalised [3, H, W] -> net = tanh(first hidden_dim channels),
  /// inp = relu(last context_dim channels); `raw` (optional) receives the encoder output itself.
  void encode_context(const Tensor& normalized, Tensor& net, Tensor& inp, Tensor* raw = nullptr) {
    cnet_.forward(normalized, cnet_out_);
    if (raw) *raw = cnet_out_;
    const int hd = Config::hidden_dim, cd = Config::context_dim;
    net.ensure(hd, cnet_out_.height(), cnet_out_.width());
    inp.ensure(cd, cnet_out_.height(), cnet_out_.width());
    const Eigen::Index n = cnet_out_.plane();
    net.array() = Eigen::Map<const Eigen::ArrayXf>(cnet_out_.data(), hd * n).tanh();
    inp.array() = Eigen::Map<const Eigen::ArrayXf>(cnet_out_.channel(hd), cd * n).max(0.0f);
  }
  Corr& corr() { return corr_; }
  UpdateBlock<Config>& update_block() { return update_; }
  /// 1/8-resolution flow [2, H, W] (and, for RAFT-large, the mask [576, H, W]) -> [2, 8H, 8W].
  static void upsample(const Tensor& flow_low, const Tensor* mask, Tensor& out) {
    if constexpr (Config::convex_upsampling) {
      require(mask != nullptr, "Raft: convex upsampling needs the mask");
      upsample_convex8(flow_low, *mask, out);
    } else {
      upsample_bilinear8(flow_low, out);
    }
  }
  /// coords[0] = x, coords[1] = y at every pixel of an h x w grid.
  static void coords_grid(int h, int w, Tensor& coords) {
    coords.ensure(2, h, w);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        coords(0, y, x) = static_cast<float>(x);
        coords(1, y, x) = static_cast<float>(y);
      }
  }

 private:
  struct Unloaded {};
  explicit Raft(Unloaded)
      : fnet_(Config::encoder_dims, Config::feature_dim, Config::feature_norm),
        cnet_(Config::encoder_dims, Config::hidden_dim + Config::context_dim, Config::context_norm),
        corr_(Config::corr_levels, Config::corr_radius) {}

  Encoder<typename Config::Block> fnet_, cnet_;
  Corr corr_;
  UpdateBlock<Config> update_;
  Frame frame1_, frame2_;
  Tensor padded_, image_, cnet_out_, net_, coords0_, coords1_, flow_, corr_feat_, delta_, mask_, flow_up_;
};

using RaftSmall = Raft<RaftSmallConfig>;
using RaftLarge = Raft<RaftLargeConfig>;
using RaftSmallOnDemand = Raft<RaftSmallConfig, OnDemandCorr>;
using RaftLargeOnDemand = Raft<RaftLargeConfig, OnDemandCorr>;

}  // namespace roft::raft
