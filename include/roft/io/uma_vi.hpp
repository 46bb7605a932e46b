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

#include "roft/camera/calibration_yaml.hpp"
#include "roft/camera/equidistant.hpp"
#include "roft/camera/pinhole_radtan.hpp"
#include "roft/core/error.hpp"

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
  using camera::yaml::Document;
  using camera::yaml::Node;
  const Document doc = Document::read(vins_config_path);
  const Node& root = doc.root();
  const Node& calib = doc.at(root, "cam0_calib");
  std::filesystem::path cam_path = doc.get_string(calib);
  if (cam_path.is_relative()) cam_path = std::filesystem::path(vins_config_path).parent_path() / cam_path;
  if (!std::filesystem::exists(cam_path))
    doc.fail(calib, "names '" + calib.value + "', but " + cam_path.string() + " does not exist");
  camera::CameraCalibration<camera::PinholeRadtan<double>> cam =
      camera::read_vins_camera_yaml<camera::PinholeRadtan<double>>(cam_path.string());

  const Node& wn = doc.at(root, "image_width");
  const Node& hn = doc.at(root, "image_height");
  if (doc.get_int(wn) != cam.camera.width())
    doc.fail(wn, "is " + wn.value + ", but " + cam_path.string() + " has image_width " + std::to_string(cam.camera.width()));
  if (doc.get_int(hn) != cam.camera.height())
    doc.fail(hn, "is " + hn.value + ", but " + cam_path.string() + " has image_height " +
                     std::to_string(cam.camera.height()));

  UmaViProfile p{.config_path = vins_config_path,
                 .camera_path = cam_path.string(),
                 .camera = cam.camera,
                 .T_b_c = doc.get_rigid_transform(doc.at(root, "body_T_cam0"))};
  const auto positive = [&](const char* key) {
    const Node& n = doc.at(root, key);
    const double v = doc.get_double(n);
    if (!(v > 0)) doc.fail(n, "is " + n.value + ", expected a positive value");
    return v;
  };
  p.acc_n = positive("acc_n");
  p.gyr_n = positive("gyr_n");
  p.acc_w = positive("acc_w");
  p.gyr_w = positive("gyr_w");
  p.g_norm = positive("g_norm");
  p.td = doc.get_double(doc.at(root, "td"));
  if (const Node* n = doc.find(root, "estimate_extrinsic")) p.estimate_extrinsic = doc.get_int(*n);
  if (const Node* n = doc.find(root, "estimate_td")) p.estimate_td = doc.get_bool(*n);
  if (const Node* n = doc.find(root, "num_of_cam")) p.num_of_cam = doc.get_int(*n);
  if (const Node* n = doc.find(root, "imu_topic")) p.imu_topic = doc.get_string(*n);
  if (const Node* n = doc.find(root, "image0_topic")) p.image0_topic = doc.get_string(*n);
  if (const Node* n = doc.find(root, "max_cnt")) p.max_cnt = doc.get_int(*n);
  if (const Node* n = doc.find(root, "min_dist")) p.min_dist = doc.get_double(*n);
  if (const Node* n = doc.find(root, "freq")) p.freq = doc.get_double(*n);
  if (const Node* n = doc.find(root, "F_threshold")) p.F_threshold = doc.get_double(*n);
  if (const Node* n = doc.find(root, "max_solver_time")) p.max_solver_time = doc.get_double(*n);
  if (const Node* n = doc.find(root, "max_num_iterations")) p.max_num_iterations = doc.get_int(*n);
  if (const Node* n = doc.find(root, "keyframe_parallax")) p.keyframe_parallax = doc.get_double(*n);
  return p;
}

/// UMA-VI's Bumblebee stereo camera `side` ("LEFT" or "RIGHT") from its AirVO calibration
/// (1024x768, equidistant; no extrinsics to the IMU in that file).
inline camera::CameraCalibration<camera::Equidistant<double>> read_uma_vi_bumblebee(const std::string& airvo_path,
                                                                                  const std::string& side = "LEFT") {
  return camera::read_airvo_stereo_yaml<camera::Equidistant<double>>(airvo_path, side);
}

}  // namespace roft::io
