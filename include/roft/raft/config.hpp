// roft/raft/config.hpp — the two RAFT architectures as traits structs. Raft<Config> (model.hpp)
// is written once over these; the numbers are those of princeton-vl/RAFT (and torchvision).
//
//                        RaftSmallConfig            RaftLargeConfig
//   encoders             SmallEncoder (bottleneck)  BasicEncoder (residual)
//   encoder widths       32, 32, 64, 96             64, 64, 96, 128
//   feature dim          128 (instance norm)        256 (instance norm)
//   context encoder      no norm, 96 + 64           batch norm, 128 + 128
//   hidden / context     96 / 64                    128 / 128
//   correlation          4 levels, radius 3         4 levels, radius 4
//   motion encoder corr  1x1 96                     1x1 256, 3x3 192
//   motion encoder flow  7x7 64, 3x3 32             7x7 128, 3x3 64
//   motion encoder out   80 (+2 flow)               126 (+2 flow)
//   GRU                  ConvGRU 3x3                SepConvGRU 1x5 then 5x1
//   flow head hidden     128                        256
//   upsampling           bilinear x8                convex x8 (mask head 256, 576)
#pragma once

#include <array>

#include "roft/raft/blocks.hpp"
#include "roft/raft/layers/norm.hpp"

namespace roft::raft {

/// A convolution of the motion encoder: output channels and (square) kernel size.
struct LayerSpec {
  int out, kernel;
};
/// One pass of the GRU: kernel height/width and the suffix of its tensor names (convz1, ...).
struct GruPass {
  int kh, kw;
  const char* suffix;
};

struct RaftSmallConfig {
  static constexpr const char* name = "raft-small";
  using Block = BottleneckBlock;
  static constexpr std::array<int, 4> encoder_dims{32, 32, 64, 96};
  static constexpr int feature_dim = 128;
  static constexpr Norm feature_norm = Norm::Instance;
  static constexpr Norm context_norm = Norm::None;
  static constexpr int hidden_dim = 96, context_dim = 64;
  static constexpr int corr_levels = 4, corr_radius = 3;
  static constexpr std::array corr_layers{LayerSpec{96, 1}};
  static constexpr std::array flow_layers{LayerSpec{64, 7}, LayerSpec{32, 3}};
  static constexpr int motion_dim = 80;
  static constexpr std::array gru_passes{GruPass{3, 3, ""}};
  static constexpr int flow_head_dim = 128;
  static constexpr bool convex_upsampling = false;
  static constexpr int mask_dim = 0;
};

struct RaftLargeConfig {
  static constexpr const char* name = "raft-large";
  using Block = ResidualBlock;
  static constexpr std::array<int, 4> encoder_dims{64, 64, 96, 128};
  static constexpr int feature_dim = 256;
  static constexpr Norm feature_norm = Norm::Instance;
  static constexpr Norm context_norm = Norm::Batch;
  static constexpr int hidden_dim = 128, context_dim = 128;
  static constexpr int corr_levels = 4, corr_radius = 4;
  static constexpr std::array corr_layers{LayerSpec{256, 1}, LayerSpec{192, 3}};
  static constexpr std::array flow_layers{LayerSpec{128, 7}, LayerSpec{64, 3}};
  static constexpr int motion_dim = 126;
  static constexpr std::array gru_passes{GruPass{1, 5, "1"}, GruPass{5, 1, "2"}};
  static constexpr int flow_head_dim = 256;
  static constexpr bool convex_upsampling = true;
  static constexpr int mask_dim = 256;
};

}  // namespace roft::raft
