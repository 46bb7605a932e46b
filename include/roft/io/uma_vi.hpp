// roft/io/uma_vi.hpp — the UMA-VI camera/IMU profile (University of Malaga visual-inertial
// dataset, Zuñiga-Noël et al., IJRR 2020).
//
// read_uma_vi_profile reads a VINS-Fusion style config for UMA-VI's cam2 (752x480 pinhole,
// e.g. umavi_parking-eng1_SunOver_hybrid_frontend.yaml) and the camodocal camera file it names
// in cam0_calib (resolved next to the config when relative): the camera, its pose in the IMU
// (body) frame, the IMU noise densities, gravity and the camera-IMU time offset.
// read_uma_vi_bumblebee reads the Bumblebee stereo calibration (AirVO format, 1024x768,
// equidistant).
//
// Note: this io/ header builds on camera/ (the profile holds camera models).
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <string>

#include "roft/camera/equidistant.hpp"
#include "roft/camera/pinhole_radtan.hpp"
#include "roft/core/error.hpp"
#include "roft/io/calibration.hpp"
#include "roft/io/vins_config.hpp"

namespace roft::io {

/// UMA-VI cam2 + IMU as a VINS-Fusion config describes them.
struct UmaViProfile {
  std::string config_path;       ///< the VINS-Fusion config read
  std::string camera_path;       ///< the cam0_calib file, resolved
  camera::PinholeRadtan<double> camera;  ///< cam2 (752x480)
  Eigen::Matrix4d T_b_c;         ///< body_T_cam0: the camera in the IMU frame, p_b = T_b_c p_c (metres)
  double acc_n = 0;  ///< accelerometer white noise density, m/s²/√Hz
  double gyr_n = 0;  ///< gyroscope white noise density, rad/s/√Hz
  double acc_w = 0;  ///< accelerometer bias random walk, m/s³/√Hz
  double gyr_w = 0;  ///< gyroscope bias random walk, rad/s²/√Hz
  double g_norm = 0; ///< gravity magnitude, m/s²
  double td = 0;     ///< camera-IMU clock offset, s: t_imu = t_cam + td (VINS convention)
  // What else the config says (empty where a config leaves it out).
  std::optional<int> estimate_extrinsic{};   ///< VINS: 0 fixed T_b_c, 1 refined online, 2 calibrated from scratch
  std::optional<bool> estimate_td{};         ///< VINS: refine td online
  std::optional<int> num_of_cam{};           ///< cameras used (1: monocular)
  std::optional<std::string> imu_topic{}, image0_topic{};  ///< ROS topics of the bag
  std::optional<int> max_cnt{};              ///< front end: features kept per frame
  std::optional<double> min_dist{};          ///< front end: minimum feature distance, px
  std::optional<double> freq{};              ///< front end: output rate, Hz
  std::optional<double> F_threshold{};       ///< front end: RANSAC threshold of the fundamental matrix, px
  std::optional<double> max_solver_time{};   ///< estimator: solver time budget, s
  std::optional<int> max_num_iterations{};   ///< estimator: solver iterations
  std::optional<double> keyframe_parallax{}; ///< estimator: keyframe parallax threshold, px
};

/// Reads a UMA-VI VINS-Fusion config (see the file comment). Required fields: cam0_calib,
/// image_width, image_height (must match the camera file), body_T_cam0 (!!opencv-matrix 4x4,
/// rigid), acc_n, gyr_n, acc_w, gyr_w (> 0), g_norm (> 0), td. Throws roft::Error naming the file
/// and field otherwise.
inline UmaViProfile read_uma_vi_profile(const std::string& vins_config_path) {
  using internal::yaml::Document;
  using internal::yaml::Node;
  // The VINS config reader does the checking (camera, body_T_cam0, noise, ranges); the profile
  // adds that td is required, that the camera is a pinhole, and records which optional fields
  // the file states.
  const Document doc = Document::read(vins_config_path);
  const Node& root = doc.root();
  doc.at(root, "cam0_calib");
  doc.at(root, "body_T_cam0");
  doc.at(root, "td");
  const VinsConfig c = read_vins_config(vins_config_path);
  UmaViProfile p{.config_path = c.path,
                 .camera_path = c.camera_path,
                 .camera = c.camera<camera::PinholeRadtan<double>>(),
                 .T_b_c = c.T_b_c};
  p.acc_n = c.acc_n, p.gyr_n = c.gyr_n, p.acc_w = c.acc_w, p.gyr_w = c.gyr_w, p.g_norm = c.g_norm, p.td = c.td;
  if (doc.find(root, "estimate_extrinsic")) p.estimate_extrinsic = c.estimate_extrinsic;
  if (doc.find(root, "estimate_td")) p.estimate_td = c.estimate_td;
  if (const Node* n = doc.find(root, "num_of_cam")) p.num_of_cam = doc.get_int(*n);
  if (const Node* n = doc.find(root, "imu_topic")) p.imu_topic = doc.get_string(*n);
  if (const Node* n = doc.find(root, "image0_topic")) p.image0_topic = doc.get_string(*n);
  if (doc.find(root, "max_cnt")) p.max_cnt = c.max_cnt;
  if (doc.find(root, "min_dist")) p.min_dist = c.min_dist;
  if (doc.find(root, "freq")) p.freq = c.freq;
  if (doc.find(root, "F_threshold")) p.F_threshold = c.F_threshold;
  if (doc.find(root, "max_solver_time")) p.max_solver_time = c.max_solver_time;
  if (doc.find(root, "max_num_iterations")) p.max_num_iterations = c.max_num_iterations;
  if (doc.find(root, "keyframe_parallax")) p.keyframe_parallax = c.keyframe_parallax;
  return p;
}

/// UMA-VI's Bumblebee stereo camera `side` ("LEFT" or "RIGHT") from its AirVO calibration
/// (1024x768, equidistant; no extrinsics to the IMU in that file).
inline CameraCalibration<camera::Equidistant<double>> read_uma_vi_bumblebee(const std::string& airvo_path,
                                                                                  const std::string& side = "LEFT") {
  return read_airvo_stereo_yaml<camera::Equidistant<double>>(airvo_path, side);
}

}  // namespace roft::io
