// roft/frontend/fundamental_ransac_rejector.hpp — VINS-Mono's epipolar outlier rejection.
//
// The undistorted normalized points of both images are mapped to a virtual pinhole camera of focal
// `virtual_focal` (VINS-Mono: 460 px, so the threshold means the same for every camera) and
// cv::findFundamentalMat(FM_RANSAC, F_threshold 1 px, confidence 0.99) keeps the features whose
// epipolar distance is under the threshold. Fewer than 8 candidates: nothing is rejected (the
// 8-point model needs 8). With 8-14 candidates OpenCV 4.6 switches to LMedS, which ignores the
// threshold (VINS-Mono behaves the same). If no model is found, nothing is rejected and
// failures() counts it. OpenCV's RANSAC uses a fixed seed, so the result is deterministic.
#pragma once

#include <opencv2/calib3d.hpp>

#include <vector>

#include "roft/frontend/rejector.hpp"

namespace roft::frontend {

struct FundamentalRansacParams {
  double virtual_focal = 460.0;  ///< pixels of the virtual camera the threshold refers to
  double threshold_px = 1.0;     ///< VINS-Mono's F_threshold
  double confidence = 0.99;
};

class FundamentalRansacRejector {
 public:
  FundamentalRansacRejector() : FundamentalRansacRejector(FundamentalRansacParams{}) {}
  explicit FundamentalRansacRejector(const FundamentalRansacParams& p) : p_(p) {
    require(p_.virtual_focal > 0 && p_.threshold_px > 0 && p_.confidence > 0 && p_.confidence < 1,
            "FundamentalRansacRejector: virtual_focal > 0, threshold_px > 0, confidence in (0, 1)");
  }

  void reject(const MotionPairs& m, std::span<std::uint8_t> inlier) {
    m.check(inlier.size());
    a_.clear();
    b_.clear();
    index_.clear();
    const double f = p_.virtual_focal;
    for (std::size_t i = 0; i < m.size(); ++i)
      if (inlier[i]) {
        a_.emplace_back(static_cast<float>(f * m.prev_xy[i].x()), static_cast<float>(f * m.prev_xy[i].y()));
        b_.emplace_back(static_cast<float>(f * m.cur_xy[i].x()), static_cast<float>(f * m.cur_xy[i].y()));
        index_.push_back(i);
      }
    if (index_.size() < 8) return;
    status_.clear();
    const cv::Mat F = cv::findFundamentalMat(a_, b_, cv::FM_RANSAC, p_.threshold_px, p_.confidence, status_);
    // On failure OpenCV returns an empty F and leaves the mask uninitialised: no verdict.
    if (F.empty() || status_.size() != index_.size()) {
      ++failures_;
      return;
    }
    for (std::size_t t = 0; t < index_.size(); ++t)
      if (!status_[t]) inlier[index_[t]] = 0;
  }

  const FundamentalRansacParams& params() const { return p_; }
  /// Calls in which no fundamental matrix was found (nothing was rejected then).
  long failures() const { return failures_; }

 private:
  FundamentalRansacParams p_;
  std::vector<cv::Point2f> a_, b_;
  std::vector<std::size_t> index_;
  std::vector<std::uint8_t> status_;
  long failures_ = 0;
};

static_assert(RejectorPolicy<FundamentalRansacRejector>);

}  // namespace roft::frontend
