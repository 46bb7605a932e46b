// roft/raft/padder.hpp — padding to multiples of 8, as princeton-vl's InputPadder.
//
// pad_h = (8 - H % 8) % 8, split top = pad_h / 2, bottom = pad_h - top ("sintel" mode; "kitti"
// mode puts all of it at the bottom); likewise left/right for W. Padding replicates the border.
#pragma once

#include <algorithm>

#include "roft/core/tensor.hpp"

namespace roft::raft {

enum class PadMode { Sintel, Kitti };

struct InputPadder {
  int top = 0, bottom = 0, left = 0, right = 0;

  InputPadder(int h, int w, PadMode mode = PadMode::Sintel) {
    const int ph = (8 - h % 8) % 8, pw = (8 - w % 8) % 8;
    left = pw / 2;
    right = pw - left;
    if (mode == PadMode::Sintel) {
      top = ph / 2;
      bottom = ph - top;
    } else {
      top = 0;
      bottom = ph;
    }
  }

  /// Replicate-pads `in` [C, H, W] into `out` [C, H + top + bottom, W + left + right].
  void pad(const Tensor& in, Tensor& out) const {
    const int H = in.height(), W = in.width();
    const int OH = H + top + bottom, OW = W + left + right;
    out.ensure(in.channels(), OH, OW);
    for (int c = 0; c < in.channels(); ++c)
      for (int y = 0; y < OH; ++y) {
        const int sy = std::clamp(y - top, 0, H - 1);
        for (int x = 0; x < OW; ++x) out(c, y, x) = in(c, sy, std::clamp(x - left, 0, W - 1));
      }
  }

  /// Crops the padding off `in` (padded size) into `out`.
  void unpad(const Tensor& in, Tensor& out) const {
    const int OH = in.height() - top - bottom, OW = in.width() - left - right;
    out.ensure(in.channels(), OH, OW);
    for (int c = 0; c < in.channels(); ++c)
      for (int y = 0; y < OH; ++y)
        std::copy_n(in.channel(c) + static_cast<std::ptrdiff_t>(y + top) * in.width() + left, OW,
                    out.channel(c) + static_cast<std::ptrdiff_t>(y) * OW);
  }
};

}  // namespace roft::raft
