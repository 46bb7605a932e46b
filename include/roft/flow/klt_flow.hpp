// roft/flow/klt_flow.hpp — the KLT baseline: OpenCV's pyramidal Lucas-Kanade as a Flow policy.
//
// Defaults are VINS-Mono's feature tracker (21x21 window, maxLevel 3, OpenCV's default stopping
// rule of 30 iterations / 0.01 px). VINS-Fusion's optional forward-backward check tracks the result
// back to the previous image (maxLevel 1, starting from the original positions) and keeps a point
// only if it returns within `fb_max_error_px` (0.5 px) of where it started.
#pragma once

#include <opencv2/video/tracking.hpp>

#include <cmath>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/flow/flow_policy.hpp"

namespace roft::flow {

/// Settings of KltFlow.
struct KltParams {
  int window = 21;                ///< search window side (pixels)
  int max_level = 3;              ///< pyramid levels above the image (0 = no pyramid)
  int max_iterations = 30;        ///< per level
  double epsilon = 0.01;          ///< stop when the update is below this (pixels)
  bool forward_backward = false;  ///< VINS-Fusion's flow_back check
  int fb_max_level = 1;           ///< pyramid levels of the backward pass
  double fb_max_error_px = 0.5;   ///< accepted round-trip error (pixels)
};

class KltFlow {
 public:
  KltFlow() : KltFlow(KltParams{}) {}
  explicit KltFlow(const KltParams& params) : p_(params) {
    require(p_.window >= 3 && p_.window % 2 == 1, "KltFlow: window must be odd and >= 3");
    require(p_.max_level >= 0 && p_.fb_max_level >= 0, "KltFlow: pyramid levels must be >= 0");
  }

  void reset(const cv::Mat& first) {
    check_image(first);
    prev_ = first.clone();
  }

  void track(const cv::Mat& next, std::span<const Eigen::Vector2f> queries, std::span<Eigen::Vector2f> flow,
             std::span<std::uint8_t> ok) {
    require(!prev_.empty(), "KltFlow: track() before reset()");
    check_image(next);
    require(next.size() == prev_.size(), "KltFlow: frame size changed within a sequence");
    require(flow.size() == queries.size() && ok.size() == queries.size(),
            "KltFlow: queries, flow and ok must have the same length");
    if (!queries.empty()) {
      const cv::TermCriteria stop(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, p_.max_iterations, p_.epsilon);
      const cv::Size win(p_.window, p_.window);
      prev_pts_.resize(queries.size());
      for (std::size_t i = 0; i < queries.size(); ++i) prev_pts_[i] = {queries[i].x(), queries[i].y()};
      cv::calcOpticalFlowPyrLK(prev_, next, prev_pts_, next_pts_, status_, err_, win, p_.max_level, stop);
      if (p_.forward_backward) {
        back_pts_ = prev_pts_;
        cv::calcOpticalFlowPyrLK(next, prev_, next_pts_, back_pts_, back_status_, err_, win, p_.fb_max_level, stop,
                                 cv::OPTFLOW_USE_INITIAL_FLOW);
      }
      for (std::size_t i = 0; i < queries.size(); ++i) {
        bool good = status_[i] != 0 && std::isfinite(next_pts_[i].x) && std::isfinite(next_pts_[i].y);
        if (good && p_.forward_backward) {
          const cv::Point2f d = back_pts_[i] - prev_pts_[i];
          good = back_status_[i] != 0 && std::hypot(d.x, d.y) <= p_.fb_max_error_px;
        }
        ok[i] = good ? 1 : 0;
        flow[i] = Eigen::Vector2f(next_pts_[i].x - prev_pts_[i].x, next_pts_[i].y - prev_pts_[i].y);
      }
    }
    prev_ = next.clone();
  }

  const KltParams& params() const { return p_; }

 private:
  static void check_image(const cv::Mat& img) {
    require(!img.empty() && img.type() == CV_8UC1,
            "KltFlow: expected a non-empty 8-bit single-channel image, got type " + std::to_string(img.type()));
  }

  KltParams p_;
  cv::Mat prev_;
  std::vector<cv::Point2f> prev_pts_, next_pts_, back_pts_;
  std::vector<std::uint8_t> status_, back_status_;
  std::vector<float> err_;
};

static_assert(FlowPolicy<KltFlow>);

}  // namespace roft::flow
