// roft/io/image.hpp — images between OpenCV and roft's CHW tensors.
//
// Tensors hold pixel values 0..255 as float, channels in RGB order (RAFT was trained on RGB);
// grayscale images stay 1-channel (Raft replicates them to 3 channels).
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <filesystem>
#include <string>
#include <system_error>

#include "roft/core/error.hpp"
#include "roft/core/tensor.hpp"

namespace roft::io {

/// An 8-bit cv::Mat (CV_8UC1, BGR CV_8UC3 or BGRA CV_8UC4) as a [1 or 3, H, W] tensor (RGB).
inline Tensor mat_to_tensor(const cv::Mat& m) {
  require(!m.empty(), "mat_to_tensor: empty image");
  require(m.depth() == CV_8U, "mat_to_tensor: expected an 8-bit image, got depth " + std::to_string(m.depth()));
  cv::Mat src = m;
  if (m.channels() == 4) cv::cvtColor(m, src, cv::COLOR_BGRA2BGR);
  require(src.channels() == 1 || src.channels() == 3,
          "mat_to_tensor: expected 1, 3 or 4 channels, got " + std::to_string(m.channels()));
  const int C = src.channels();
  Tensor t(C, src.rows, src.cols);
  for (int y = 0; y < src.rows; ++y) {
    const unsigned char* row = src.ptr<unsigned char>(y);
    for (int x = 0; x < src.cols; ++x)
      for (int c = 0; c < C; ++c) t(C == 3 ? 2 - c : 0, y, x) = row[x * C + c];  // BGR -> RGB
  }
  return t;
}

/// A 3-channel copy of a 1-channel image (a 3-channel one is returned unchanged).
inline Tensor to_rgb(const Tensor& t) {
  if (t.channels() == 3) return t;
  require(t.channels() == 1, "to_rgb: image " + t.shape_string() + ", expected 1 or 3 channels");
  Tensor rgb(3, t.height(), t.width());
  for (int c = 0; c < 3; ++c) std::copy_n(t.data(), t.plane(), rgb.channel(c));
  return rgb;
}

/// `t` resized to h x w per channel with OpenCV's area interpolation (INTER_AREA: the mean over each
/// output pixel's footprint when shrinking).
inline Tensor resize_area(const Tensor& t, int h, int w) {
  require(h > 0 && w > 0, "resize_area: target size must be positive");
  Tensor out(t.channels(), h, w);
  for (int c = 0; c < t.channels(); ++c) {
    const cv::Mat src(t.height(), t.width(), CV_32F, const_cast<float*>(t.channel(c)));
    cv::Mat dst(h, w, CV_32F, out.channel(c));
    cv::resize(src, dst, dst.size(), 0, 0, cv::INTER_AREA);
  }
  return out;
}

/// Reads an image file as 8-bit grayscale (`gray`) or colour (RGB); throws roft::Error naming the
/// file if it is missing or cannot be decoded.
inline Tensor read_image(const std::string& path, bool gray = false) {
  std::error_code ec;  // exists() would throw on a name the system refuses (too long, ...)
  if (!std::filesystem::exists(path, ec)) throw Error(path + (ec ? ": cannot look up the image file: " + ec.message() : ": no such image file"));
  cv::Mat m = cv::imread(path, gray ? cv::IMREAD_GRAYSCALE : cv::IMREAD_UNCHANGED);
  require(!m.empty(), path + ": cannot decode image (not a PNG/JPEG/... file OpenCV can read)");
  if (m.depth() != CV_8U) {
    cv::Mat m8;
    m.convertTo(m8, CV_8U, m.depth() == CV_16U ? 1.0 / 257.0 : 1.0);
    m = m8;
  }
  return mat_to_tensor(m);
}

}  // namespace roft::io
