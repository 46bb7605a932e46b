// roft/io/flow_color.hpp — optical flow as a colour image with the Middlebury colour wheel
// (Baker et al., "A Database and Evaluation Methodology for Optical Flow", IJCV 2011).
//
// The wheel has 55 hues: red->yellow (15), yellow->green (6), green->cyan (4), cyan->blue (11),
// blue->magenta (13), magenta->red (6). A flow (u, v) of radius r = |(u, v)| / max_radius takes the
// hue at angle atan2(-v, -u) (interpolated between neighbouring hues) and is faded towards white
// by r: colour = 1 - r (1 - hue) for r <= 1, and 0.75 * hue beyond. Zero flow is white, unknown
// flow (|u| or |v| > 1e9, or non-finite) is black.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <cmath>

#include "roft/core/error.hpp"
#include "roft/core/tensor.hpp"

namespace roft::io {

namespace internal {
/// The 55 wheel colours, RGB in [0, 1].
inline const std::vector<std::array<float, 3>>& color_wheel() {
  static const std::vector<std::array<float, 3>> wheel = [] {
    std::vector<std::array<float, 3>> w;
    const int seg[6] = {15, 6, 4, 11, 13, 6};
    // Each segment ramps one channel up or down: (channel, rising).
    const int ch[6] = {1, 0, 2, 1, 0, 2};
    const bool up[6] = {true, false, true, false, true, false};
    std::array<float, 3> c{1.0f, 0.0f, 0.0f};  // start at red
    for (int s = 0; s < 6; ++s)
      for (int i = 0; i < seg[s]; ++i) {
        std::array<float, 3> v = c;
        const float t = static_cast<float>(i) / static_cast<float>(seg[s]);
        v[ch[s]] = up[s] ? t : 1.0f - t;
        w.push_back(v);
        if (i + 1 == seg[s]) c[ch[s]] = up[s] ? 1.0f : 0.0f;
      }
    return w;
  }();
  return wheel;
}
}  // namespace internal

inline bool flow_known(float u, float v) {
  return std::isfinite(u) && std::isfinite(v) && std::abs(u) <= 1e9f && std::abs(v) <= 1e9f;
}

/// Colour image (CV_8UC3, BGR for cv::imwrite) of a [2, H, W] flow. `max_radius` <= 0: the largest
/// known flow magnitude in the field.
inline cv::Mat flow_to_color(const Tensor& flow, float max_radius = 0.0f) {
  require(flow.channels() == 2, "flow_to_color: flow " + flow.shape_string() + ", expected [2, H, W]");
  const float* u = flow.channel(0);
  const float* v = flow.channel(1);
  const std::ptrdiff_t n = flow.plane();
  if (max_radius <= 0.0f) {
    for (std::ptrdiff_t i = 0; i < n; ++i)
      if (flow_known(u[i], v[i])) max_radius = std::max(max_radius, std::hypot(u[i], v[i]));
    if (max_radius <= 0.0f) max_radius = 1.0f;
  }
  const auto& wheel = internal::color_wheel();
  const int ncols = static_cast<int>(wheel.size());
  cv::Mat img(flow.height(), flow.width(), CV_8UC3);
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    cv::Vec3b& px = img.at<cv::Vec3b>(static_cast<int>(i / flow.width()), static_cast<int>(i % flow.width()));
    if (!flow_known(u[i], v[i])) {
      px = {0, 0, 0};
      continue;
    }
    const float fu = u[i] / max_radius, fv = v[i] / max_radius;
    const float rad = std::sqrt(fu * fu + fv * fv);
    const float a = std::atan2(-fv, -fu) / static_cast<float>(M_PI);  // [-1, 1]
    const float fk = (a + 1.0f) / 2.0f * static_cast<float>(ncols - 1);
    const int k0 = static_cast<int>(std::floor(fk));
    const int k1 = (k0 + 1) % ncols;
    const float f = fk - static_cast<float>(k0);
    for (int c = 0; c < 3; ++c) {
      float col = (1.0f - f) * wheel[k0][c] + f * wheel[k1][c];
      col = rad <= 1.0f ? 1.0f - rad * (1.0f - col) : col * 0.75f;
      px[2 - c] = static_cast<unsigned char>(std::lround(255.0f * col));
    }
  }
  return img;
}

}  // namespace roft::io
