// roft/frontend/detector.hpp — new features: goodFeaturesToTrack under a min-distance mask.
//
// Detector policy:  void detect(const cv::Mat& image, const cv::Mat& mask, int wanted,
//                               double min_distance, std::vector<Eigen::Vector2f>& out)
// `mask` (CV_8UC1, image size) is 0 where no new feature may be placed (within min_distance of a
// kept feature, see FeatureTracker); out receives at most `wanted` pixels, min_distance apart.
// The tracker passes its own min_dist, so there is one setting, not two.
//
// GfttDetector is VINS-Mono's: cv::goodFeaturesToTrack(image, wanted, quality 0.01, min_dist 30)
// (Shi-Tomasi score, 3x3 blocks).
#pragma once

#include <Eigen/Core>
#include <opencv2/imgproc.hpp>

#include <concepts>
#include <vector>

#include "roft/core/error.hpp"

namespace roft::frontend {

template <class D>
concept DetectorPolicy = requires(D d, const cv::Mat& img, int n, double min_distance, std::vector<Eigen::Vector2f>& out) {
  { d.detect(img, img, n, min_distance, out) } -> std::same_as<void>;
};

struct GfttParams {
  double quality_level = 0.01;  ///< relative to the image's best corner score
  int block_size = 3;           ///< Shi-Tomasi covariation window
  bool use_harris = false;
  double harris_k = 0.04;
};

class GfttDetector {
 public:
  GfttDetector() : GfttDetector(GfttParams{}) {}
  explicit GfttDetector(const GfttParams& p) : p_(p) {
    require(p_.quality_level > 0 && p_.quality_level < 1, "GfttDetector: quality_level must be in (0, 1)");
    require(p_.block_size >= 1, "GfttDetector: block_size must be >= 1");
  }

  void detect(const cv::Mat& image, const cv::Mat& mask, int wanted, double min_distance,
              std::vector<Eigen::Vector2f>& out) {
    out.clear();
    if (wanted <= 0) return;
    require(min_distance >= 0, "GfttDetector: min_distance must be >= 0");
    require(image.type() == CV_8UC1, "GfttDetector: expected an 8-bit single-channel image");
    require(mask.empty() || (mask.type() == CV_8UC1 && mask.size() == image.size()),
            "GfttDetector: the mask must be CV_8UC1 of the image's size");
    corners_.clear();
    cv::goodFeaturesToTrack(image, corners_, wanted, p_.quality_level, min_distance, mask, p_.block_size,
                            p_.use_harris, p_.harris_k);
    out.reserve(corners_.size());
    for (const auto& c : corners_) out.emplace_back(c.x, c.y);
  }

  const GfttParams& params() const { return p_; }

 private:
  GfttParams p_;
  std::vector<cv::Point2f> corners_;
};

static_assert(DetectorPolicy<GfttDetector>);

}  // namespace roft::frontend
