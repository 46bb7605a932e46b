// roft/flow/flow_policy.hpp — what a sparse optical-flow backend must provide.
//
// A Flow policy follows one image sequence. reset(first) starts it; each track(next, ...) gives the
// displacement from the previous image to `next` at query pixels of the previous image, then makes
// `next` the previous image. Images are 8-bit single-channel cv::Mat (the camera's raw frame, or its
// CLAHE-equalized version). Pixel convention: (0, 0) is the centre of the top-left pixel.
//
//   reset(const cv::Mat& first)
//   track(const cv::Mat& next, span<const Vector2f> queries, span<Vector2f> flow, span<uint8_t> ok)
//       flow[i] = position in `next` minus queries[i] (pixels); ok[i] = 0 where the backend has no
//       estimate (KLT: the iterations failed or the forward-backward check rejected it).
//
// Implementations: KltFlow (OpenCV's pyramidal Lucas-Kanade, VINS-Mono's baseline) and
// RaftFlow<Model> (roft's CPU RAFT, read at the queries only).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <concepts>
#include <cstdint>
#include <span>

namespace roft::flow {

template <class F>
concept FlowPolicy = requires(F f, const cv::Mat& img, std::span<const Eigen::Vector2f> q,
                              std::span<Eigen::Vector2f> out, std::span<std::uint8_t> ok) {
  { f.reset(img) } -> std::same_as<void>;
  { f.track(img, q, out, ok) } -> std::same_as<void>;
};

}  // namespace roft::flow
