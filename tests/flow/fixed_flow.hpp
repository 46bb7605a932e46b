// tests/flow/fixed_flow.hpp — a Flow policy test double for the refinement tests.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <span>

namespace roft::test {

/// Returns the same displacement d at every query (the "Base" whose estimate a refinement corrects).
struct FixedFlow {
  Eigen::Vector2f d{0, 0};
  void reset(const cv::Mat&) {}
  void track(const cv::Mat&, std::span<const Eigen::Vector2f> q, std::span<Eigen::Vector2f> out, std::span<std::uint8_t> ok) {
    for (std::size_t i = 0; i < q.size(); ++i) out[i] = d, ok[i] = 1;
  }
};

}  // namespace roft::test
