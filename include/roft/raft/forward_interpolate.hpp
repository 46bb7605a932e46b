// roft/raft/forward_interpolate.hpp — the warm start of RAFT's video evaluation (princeton-vl's
// forward_interpolate): carry the flow of pair (t-1, t) to frame t's grid for pair (t, t+1).
//
// Every pixel p of the [2, H, W] flow moves to p + flow(p); those landing strictly inside the
// image (0 < x < W, 0 < y < H, as the original) keep their flow value, and every grid pixel takes
// the value of the nearest landed point (Euclidean; a 2-D KD-tree, nanoflann). No point lands: zero.
#pragma once

#include <nanoflann.hpp>

#include <vector>

#include "roft/core/tensor.hpp"

namespace roft::raft {

namespace internal {
/// nanoflann dataset adaptor over landed points (x, y) stored interleaved.
struct LandedPoints {
  std::vector<float> xy;
  std::size_t kdtree_get_point_count() const { return xy.size() / 2; }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return xy[2 * i + d]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};
}  // namespace internal

inline Tensor forward_interpolate(const Tensor& flow) {
  require(flow.channels() == 2, "forward_interpolate: flow " + flow.shape_string() + ", expected [2, H, W]");
  const int H = flow.height(), W = flow.width();
  internal::LandedPoints pts;
  std::vector<std::ptrdiff_t> src;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float x1 = x + flow(0, y, x), y1 = y + flow(1, y, x);
      if (x1 > 0 && x1 < W && y1 > 0 && y1 < H) {
        pts.xy.push_back(x1);
        pts.xy.push_back(y1);
        src.push_back(static_cast<std::ptrdiff_t>(y) * W + x);
      }
    }
  Tensor out(2, H, W);
  if (src.empty()) return out;
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, internal::LandedPoints>,
                                                   internal::LandedPoints, 2>;
  const Tree tree(2, pts, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float q[2] = {static_cast<float>(x), static_cast<float>(y)};
      uint32_t idx = 0;
      float d2 = 0;
      tree.knnSearch(q, 1, &idx, &d2);
      out(0, y, x) = flow.channel(0)[src[idx]];
      out(1, y, x) = flow.channel(1)[src[idx]];
    }
  return out;
}

}  // namespace roft::raft
