// roft/io/vins_config.hpp — a VINS-Mono / VINS-Fusion configuration YAML (the estimator's settings).
//
// Both dialects are read:
//   camera      VINS-Mono: model_type, image_width/height, distortion_ and projection_parameters
//               in the config itself; VINS-Fusion: cam0_calib naming a camodocal file (relative
//               paths resolved next to the config). image_width/height must agree with it.
//   extrinsic   VINS-Fusion: body_T_cam0 (4x4); VINS-Mono: extrinsicRotation (3x3) and
//               extrinsicTranslation (3x1); !!opencv-matrix or plain lists. Either way T_b_c, the
//               camera's pose in the body (IMU) frame: p_b = T_b_c p_c.
//   IMU         acc_n, gyr_n (white noise densities, m/s^2/sqrt(Hz), rad/s/sqrt(Hz)), acc_w, gyr_w
//               (bias random walks, m/s^3/sqrt(Hz), rad/s^2/sqrt(Hz)), g_norm (m/s^2): required.
//   time        td (s, t_imu = t_cam + td; default 0), estimate_td (default 0).
//   solver      max_solver_time (s, 0.04), max_num_iterations (8), keyframe_parallax (px at focal
//               460, 10), estimate_extrinsic (0 fixed, 1 refined; 2 = calibrate from scratch is
//               not supported and is an error).
//   front end   max_cnt (150), min_dist (30), F_threshold (1), equalize (1), flow_back (0), freq (10).
// Every value is range-checked; errors name the file, the field and its line.
// The camera is read by io/calibration.hpp (the models are camera/'s).
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <system_error>

#include "roft/core/error.hpp"
#include "roft/io/calibration.hpp"

namespace roft::io {

struct VinsConfig {
  std::string path;         ///< the config read
  std::string camera_path;  ///< the file holding the camera (the config itself for VINS-Mono)
  camera::CameraModelKind camera_kind = camera::CameraModelKind::PinholeRadtan;
  int image_width = 0, image_height = 0;
  Eigen::Matrix4d T_b_c = Eigen::Matrix4d::Identity();  ///< camera in the body frame, metres
  double acc_n = 0, gyr_n = 0, acc_w = 0, gyr_w = 0;   ///< IMU noise (see the header comment)
  double g_norm = 9.81;                                ///< m/s^2
  double td = 0;                                       ///< s, t_imu = t_cam + td
  bool estimate_td = false;
  int estimate_extrinsic = 0;       ///< 0 fixed, 1 refined online
  double max_solver_time = 0.04;    ///< s
  int max_num_iterations = 8;
  double keyframe_parallax = 10.0;  ///< px at the virtual focal 460
  double max_speed = 0;             ///< m/s, roft's key (not VINS'): a faster newest state is a failure; 0 = no bound
  double init_max_scale_rel_std = 0.2;  ///< roft's key: estimator::AlignmentParams::max_scale_rel_std (0 = no check)
  double pixel_sigma = 1.5;         ///< roft's key: the feature positions' std, px at the virtual focal 460 (VINS-Mono: 1.5)
  bool keep_imu_chain = false;      ///< roft's key: estimator::EstimatorParams::keep_imu_chain (VINS-Mono: false)
  int max_cnt = 150;
  double min_dist = 30.0;           ///< px
  double F_threshold = 1.0;         ///< px
  bool equalize = true;
  bool flow_back = false;
  double freq = 10.0;               ///< Hz, VINS' publishing rate (informative)

  /// The camera, as the compile-time model Camera (throws if the file holds the other model).
  template <class Camera>
  Camera camera() const {
    return read_vins_camera_yaml<Camera>(camera_path).camera;
  }
};

/// Reads a VINS-Mono or VINS-Fusion config (see the header comment).
inline VinsConfig read_vins_config(const std::string& path) {
  using internal::yaml::Document;
  using internal::yaml::Node;
  const Document doc = Document::read(path);
  const Node& root = doc.root();
  VinsConfig c;
  c.path = path;

  // Camera: inline (model_type here) or in cam0_calib.
  if (doc.find(root, "model_type")) {
    c.camera_path = path;
  } else if (const Node* calib = doc.find(root, "cam0_calib")) {
    std::filesystem::path p = doc.get_string(*calib);
    if (p.is_relative()) p = std::filesystem::path(path).parent_path() / p;
    std::error_code ec;  // exists() throws on a name the system refuses (too long, ...): a message instead
    if (!std::filesystem::exists(p, ec))
      doc.fail(*calib, "names '" + calib->value + "', but " + p.string() + (ec ? " cannot be looked up: " + ec.message() : " does not exist"));
    c.camera_path = p.string();
  } else {
    doc.fail(root, "has neither 'model_type' (VINS-Mono: the camera inline) nor 'cam0_calib' (VINS-Fusion: a camera file)");
  }
  c.camera_kind = detect_camera_model(c.camera_path);
  if (c.camera_kind == camera::CameraModelKind::PinholeRadtan) {
    const auto cam = c.camera<camera::PinholeRadtan<double>>();
    c.image_width = cam.width(), c.image_height = cam.height();
  } else {
    const auto cam = c.camera<camera::Equidistant<double>>();
    c.image_width = cam.width(), c.image_height = cam.height();
  }
  for (auto [key, expect] : {std::pair<const char*, int>{"image_width", c.image_width}, {"image_height", c.image_height}}) {
    const Node& n = doc.at(root, key);
    if (doc.get_int(n) != expect)
      doc.fail(n, "is " + n.value + ", but the camera (" + c.camera_path + ") has " + std::to_string(expect));
  }

  // Extrinsic.
  if (const Node* bT = doc.find(root, "body_T_cam0")) {
    c.T_b_c = doc.get_rigid_transform(*bT);
  } else {
    const Node& Rn = doc.at(root, "extrinsicRotation");
    const Node& tn = doc.at(root, "extrinsicTranslation");
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = doc.get_matrix(Rn, 3, 3);
    T.topRightCorner<3, 1>() = doc.get_matrix(tn, 3, 1);
    const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
    if (!((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-6 && R.determinant() > 0))
      doc.fail(Rn, "is not a rotation (R^T R != I or det R < 0)");
    c.T_b_c = T;
  }

  const auto positive = [&](const char* key) {
    const Node& n = doc.at(root, key);
    const double v = doc.get_double(n);
    if (!(v > 0)) doc.fail(n, "is " + n.value + ", expected a positive value");
    return v;
  };
  c.acc_n = positive("acc_n");
  c.gyr_n = positive("gyr_n");
  c.acc_w = positive("acc_w");
  c.gyr_w = positive("gyr_w");
  c.g_norm = positive("g_norm");
  const auto optional_double = [&](const char* key, double& out, double lo, double hi) {
    if (const Node* n = doc.find(root, key)) {
      out = doc.get_double(*n);
      if (!(out >= lo && out <= hi))
        doc.fail(*n, "is " + n->value + ", expected a value in [" + internal::yaml::fmt_num(lo) + ", " +
                         internal::yaml::fmt_num(hi) + "]");
    }
  };
  const auto optional_int = [&](const char* key, int& out, int lo, int hi) {
    if (const Node* n = doc.find(root, key)) {
      out = doc.get_int(*n);
      if (out < lo || out > hi)
        doc.fail(*n, "is " + n->value + ", expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
  };
  const auto optional_bool = [&](const char* key, bool& out) {
    if (const Node* n = doc.find(root, key)) out = doc.get_bool(*n);
  };
  optional_double("td", c.td, -1.0, 1.0);
  optional_bool("estimate_td", c.estimate_td);
  optional_int("estimate_extrinsic", c.estimate_extrinsic, 0, 2);
  if (c.estimate_extrinsic == 2)
    doc.fail(doc.at(root, "estimate_extrinsic"),
             "is 2 (calibrate the extrinsic from scratch), which roft does not support; give body_T_cam0 and use 0 or 1");
  optional_double("max_solver_time", c.max_solver_time, 1e-4, 10.0);
  optional_int("max_num_iterations", c.max_num_iterations, 1, 1000);
  optional_double("keyframe_parallax", c.keyframe_parallax, 0.0, 1000.0);
  optional_double("max_speed", c.max_speed, 0.0, 1e4);
  optional_double("init_max_scale_rel_std", c.init_max_scale_rel_std, 0.0, 1e6);
  optional_double("pixel_sigma", c.pixel_sigma, 0.01, 100.0);
  optional_bool("keep_imu_chain", c.keep_imu_chain);
  optional_int("max_cnt", c.max_cnt, 1, 100000);
  optional_double("min_dist", c.min_dist, 0.0, 1000.0);
  optional_double("F_threshold", c.F_threshold, 1e-6, 100.0);
  optional_bool("equalize", c.equalize);
  optional_bool("flow_back", c.flow_back);
  optional_double("freq", c.freq, 0.0, 1000.0);
  return c;
}

}  // namespace roft::io
