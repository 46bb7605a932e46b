// roft/frontend/feature_frame.hpp — the message from any tracker to any estimator.
//
// One frame of VINS-Mono's feature message: for every feature tracked in the frame, its id, its
// pixel, its undistorted point on the normalized image plane of the camera and its velocity there.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace roft::frontend {

struct FeatureObservation {
  int id = -1;                 ///< unique within a tracker's lifetime, never reused
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  ///< pixel in the raw (distorted) image, (0,0) = centre of the top-left pixel
  Eigen::Vector3d xyz1 = Eigen::Vector3d::UnitZ();  ///< undistorted normalized point (x, y, 1) in the camera frame
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  ///< d(x, y)/dt on the normalized plane, 1/s; zero in a track's first frame
  int track_count = 0;         ///< frames this feature has been seen in, including this one (>= 1)
};

struct FeatureFrame {
  std::int64_t timestamp_ns = 0;
  std::vector<FeatureObservation> features;
};

}  // namespace roft::frontend
