// roft/frontend/rejector.hpp — the outlier-rejection policy of the feature tracker.
//
// Rejector policy:  void reject(const MotionPairs& m, std::span<std::uint8_t> inlier)
// `inlier` is in/out: on entry 1 for each candidate, 0 for features already dropped (they are
// neither judged nor used as evidence); the rejector clears the entries it finds to be outliers and
// never sets one. Composition is therefore a sequence (Both<A, B>).
#pragma once

#include <Eigen/Core>

#include <concepts>
#include <cstdint>
#include <span>

#include "roft/core/error.hpp"

namespace roft::frontend {

/// One frame pair's correspondences, index-aligned.
struct MotionPairs {
  std::span<const Eigen::Vector2f> prev_px;  ///< pixel in the previous image
  std::span<const Eigen::Vector2f> cur_px;   ///< pixel in the current image
  std::span<const Eigen::Vector2d> prev_xy;  ///< undistorted normalized point, previous image
  std::span<const Eigen::Vector2d> cur_xy;   ///< undistorted normalized point, current image

  std::size_t size() const { return prev_px.size(); }
  void check(std::size_t n_inlier) const {
    require(cur_px.size() == size() && prev_xy.size() == size() && cur_xy.size() == size() && n_inlier == size(),
            "MotionPairs: prev_px, cur_px, prev_xy, cur_xy and inlier must have the same length");
  }
};

template <class R>
concept RejectorPolicy = requires(R r, const MotionPairs& m, std::span<std::uint8_t> inlier) {
  { r.reject(m, inlier) } -> std::same_as<void>;
};

/// Keeps every feature (for ablations).
struct NoRejection {
  void reject(const MotionPairs& m, std::span<std::uint8_t> inlier) { m.check(inlier.size()); }
};

/// A then B: B judges only what A kept.
template <RejectorPolicy A, RejectorPolicy B>
struct Both {
  A first;
  B second;
  void reject(const MotionPairs& m, std::span<std::uint8_t> inlier) {
    first.reject(m, inlier);
    second.reject(m, inlier);
  }
};

static_assert(RejectorPolicy<NoRejection>);

}  // namespace roft::frontend
