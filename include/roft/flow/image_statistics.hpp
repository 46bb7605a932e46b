// roft/flow/image_statistics.hpp — what an 8-bit image holds against its noise: the noise's standard
// deviation (estimate_noise_dn) and the contrast above it (image_contrast_dn). The refinement's
// noise-relative gates use the first; FeatureTracker's hold of information-free frames
// (TrackerParams::hold_contrast_dn) uses the second.
#pragma once

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "roft/core/error.hpp"

namespace roft::flow {

/// The noise standard deviation (DN) of an 8-bit image, from the median absolute response to the
/// Laplacian-difference mask [1 -2 1; -2 4 -2; 1 -2 1] (J. Immerkaer, "Fast noise variance
/// estimation", CVIU 1996, with the median for the mean to be robust to edges): for white noise of
/// std sigma the response has std 6 sigma, and median |N(0, s)| = 0.6745 s. Texture finer than the
/// mask counts as noise. Every second row and column is evaluated (a quarter of the pixels).
inline double estimate_noise_dn(const cv::Mat& gray8) {
  require(!gray8.empty() && gray8.type() == CV_8UC1,
          "estimate_noise_dn: expected a non-empty 8-bit single-channel image, got type " + std::to_string(gray8.type()));
  if (gray8.rows < 3 || gray8.cols < 3) return 0.0;
  std::vector<int> hist(4 * 255 * 4 + 1, 0);  // |response| <= 16 * 255
  long count = 0;
  for (int y = 1; y + 1 < gray8.rows; y += 2) {
    const std::uint8_t *a = gray8.ptr<std::uint8_t>(y - 1), *b = gray8.ptr<std::uint8_t>(y), *c = gray8.ptr<std::uint8_t>(y + 1);
    for (int x = 1; x + 1 < gray8.cols; x += 2) {
      const int r = (a[x - 1] - 2 * a[x] + a[x + 1]) - 2 * (b[x - 1] - 2 * b[x] + b[x + 1]) + (c[x - 1] - 2 * c[x] + c[x + 1]);
      ++hist[static_cast<std::size_t>(std::abs(r))];
      ++count;
    }
  }
  long seen = 0;
  std::size_t median = 0;
  while (median < hist.size() && 2 * (seen + hist[median]) < count) seen += hist[median++];
  return static_cast<double>(median) / (0.6745 * 6.0);
}

/// The contrast of an 8-bit image above its noise, DN: sqrt(max(0, s^2 - sigma^2)), with s the standard
/// deviation of all its pixels and sigma = noise_dn (estimate_noise_dn's, or a sensor model's). A frame
/// taken with the lights off is its noise alone (s ~ sigma, contrast ~ 0); a textureless wall under
/// light keeps its shading (the renders' textureless scenes: s 8 DN, sigma 2.3 DN).
inline double image_contrast_dn(const cv::Mat& gray8, double noise_dn) {
  require(!gray8.empty() && gray8.type() == CV_8UC1,
          "image_contrast_dn: expected a non-empty 8-bit single-channel image, got type " + std::to_string(gray8.type()));
  require(std::isfinite(noise_dn) && noise_dn >= 0, "image_contrast_dn: noise_dn must be finite and >= 0");
  cv::Scalar mean, stddev;
  cv::meanStdDev(gray8, mean, stddev);
  return std::sqrt(std::max(0.0, stddev[0] * stddev[0] - noise_dn * noise_dn));
}

}  // namespace roft::flow
