// roft/io/calibration.hpp — camera calibration files: EuRoC sensor.yaml, Kalibr camchain,
// camodocal / VINS-Mono camera YAML, AirVO stereo YAML; the camera models they hold are camera/'s.
//
// The files are read through yaml-cpp (io/internal/yaml.hpp: OpenCV's "%YAML:1.0" header
// accepted; duplicate keys, second documents and unterminated quotes refused). cv::FileStorage is
// not used: OpenCV 4.6 rejects files without a "%YAML:1.0" header, and even with one it rejects
// Kalibr's block sequences written at their key's indentation
//     T_cam_imu:
//     - [0.0148655429818, 0.999557249008, -0.0257744366974, 0.0652229826001]
// ("Incorrect indentation"), which is how Kalibr writes every camchain.
//
// Every error is a roft::Error naming the file, the field (dotted path from the root,
// "cam0.intrinsics") and what was expected, e.g.
//   /path/sensor.yaml: field 'intrinsics' has 3 values, expected 4 (fu, fv, cu, cv) (line 17)
//
// Frames: T_b_c is the camera's pose in the body frame, p_b = T_b_c p_c (rotation and
// translation in metres; the body frame is the IMU's in EuRoC, Kalibr and VINS). Transforms are
// checked to be rigid: last row (0, 0, 0, 1), rotation orthonormal to 1e-6, determinant +1.
#pragma once

#include <Eigen/Core>

#include <concepts>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "roft/camera/camera.hpp"
#include "roft/camera/equidistant.hpp"
#include "roft/camera/pinhole_radtan.hpp"
#include "roft/core/error.hpp"
#include "roft/io/internal/yaml.hpp"

namespace roft::io {

// ============================================================================================
// Calibration results and readers.
// ============================================================================================

/// A camera read from a calibration file, with what the file says about its place and timing.
template <class Camera>
struct CameraCalibration {
  Camera camera;
  std::optional<Eigen::Matrix4d> T_b_c;  ///< camera pose in the body (IMU) frame: p_b = T_b_c p_c, metres
  std::optional<double> rate_hz;         ///< frame rate, Hz
  std::optional<double> td_s;            ///< clock offset, seconds: t_imu = t_cam + td (Kalibr timeshift_cam_imu)
  std::string source;                    ///< the file it was read from
};

/// The calibration file formats the readers below understand.
enum class CalibrationFormat {
  EurocSensor,     ///< EuRoC mav0/camN/sensor.yaml (read_euroc_sensor_yaml)
  KalibrCamchain,  ///< Kalibr camchain / OpenVINS kalibr_imucam_chain.yaml (read_kalibr_camchain)
  VinsCamera,      ///< camodocal / VINS-Mono camera YAML with model_type (read_vins_camera_yaml)
  AirvoStereo,     ///< AirVO stereo YAML with LEFT.K, LEFT.D, distortion_type (read_airvo_stereo_yaml)
};

inline const char* to_string(CalibrationFormat f) {
  switch (f) {
    case CalibrationFormat::EurocSensor: return "EuRoC sensor.yaml";
    case CalibrationFormat::KalibrCamchain: return "Kalibr camchain";
    case CalibrationFormat::VinsCamera: return "camodocal/VINS camera";
    case CalibrationFormat::AirvoStereo: return "AirVO stereo";
  }
  return "?";
}

/// The cameras the readers produce: the double-precision models.
template <class C>
concept CalibratedCamera = std::same_as<C, camera::PinholeRadtan<double>> || std::same_as<C, camera::Equidistant<double>>;

namespace detail {

/// Builds the camera after checking the model and the values; `model_node` is the field that
/// named the model (for the message when it is not Camera's).
/// Throws unless the file's model `found` (named by the field `model_node`) is Camera's.
template <CalibratedCamera Camera>
void check_kind(const internal::yaml::Document& doc, camera::CameraModelKind found, const internal::yaml::Node& model_node) {
  if (found != Camera::kind)
    doc.fail(model_node, "is '" + model_node.value + "' (" + to_string(found) + "), this reader expects " +
                             to_string(Camera::kind) + " (read it as the " + to_string(found) +
                             " model; detect_camera_model tells which)");
}

template <CalibratedCamera Camera>
Camera make_camera(const internal::yaml::Document& doc, camera::CameraModelKind found, const internal::yaml::Node& model_node, int width,
                   int height, const internal::yaml::Node& size_node, const std::vector<double>& intrinsics,
                   const internal::yaml::Node& intrinsics_node, std::vector<double> dist, const internal::yaml::Node& dist_node) {
  check_kind<Camera>(doc, found, model_node);
  if (width <= 0 || height <= 0)
    doc.fail(size_node, "is " + std::to_string(width) + "x" + std::to_string(height) + ", expected a positive image size");
  if (!(intrinsics[0] > 0) || !(intrinsics[1] > 0))
    doc.fail(intrinsics_node, "has focal lengths " + internal::yaml::fmt_num(intrinsics[0]) + ", " +
                                  internal::yaml::fmt_num(intrinsics[1]) + ", expected both > 0 pixels");
  if (Camera::kind == camera::CameraModelKind::PinholeRadtan && dist.size() == 5) {
    if (dist[4] != 0.0)
      doc.fail(dist_node, "has k3 = " + internal::yaml::fmt_num(dist[4]) +
                              "; roft's radial-tangential model has k1, k2, p1, p2 only (k3 must be 0)");
    dist.pop_back();
  }
  const char* names = Camera::kind == camera::CameraModelKind::PinholeRadtan ? "(k1, k2, p1, p2)" : "(k1, k2, k3, k4)";
  if (dist.size() != 4)
    doc.fail(dist_node, "has " + std::to_string(dist.size()) + " values, expected 4 " + names);
  typename Camera::VecP p;
  p << intrinsics[0], intrinsics[1], intrinsics[2], intrinsics[3], dist[0], dist[1], dist[2], dist[3];
  return Camera(width, height, p);
}

/// Two integers [width, height].
inline std::pair<int, int> get_resolution(const internal::yaml::Document& doc, const internal::yaml::Node& n) {
  if (!n.is_sequence() || n.items.size() != 2)
    doc.fail(n, (n.is_sequence() ? "has " + std::to_string(n.items.size()) + " values" : "is " + n.describe()) +
                    ", expected 2 integers (width, height)");
  return {doc.get_int(n.items[0]), doc.get_int(n.items[1])};
}

inline camera::CameraModelKind euroc_kind(const internal::yaml::Document& doc, const internal::yaml::Node& root) {
  const internal::yaml::Node& cm = doc.at(root, "camera_model");
  if (doc.get_string(cm) != "pinhole")
    doc.fail(cm, "is '" + cm.value + "', expected 'pinhole' (the only camera_model of EuRoC's sensor.yaml)");
  const internal::yaml::Node& dm = doc.at(root, "distortion_model");
  const std::string d = doc.get_string(dm);
  if (d == "radial-tangential" || d == "radtan") return camera::CameraModelKind::PinholeRadtan;
  if (d == "equidistant") return camera::CameraModelKind::Equidistant;
  doc.fail(dm, "is '" + d + "', expected 'radial-tangential' or 'equidistant'");
}

template <CalibratedCamera Camera>
CameraCalibration<Camera> read_euroc(const internal::yaml::Document& doc) {
  const internal::yaml::Node& root = doc.root();
  if (const internal::yaml::Node* st = doc.find(root, "sensor_type"); st && doc.get_string(*st) != "camera")
    doc.fail(*st, "is '" + st->value + "', expected 'camera' (is this a camera's sensor.yaml?)");
  const camera::CameraModelKind kind = euroc_kind(doc, root);
  check_kind<Camera>(doc, kind, doc.at(root, "distortion_model"));
  const internal::yaml::Node& res = doc.at(root, "resolution");
  const auto [w, h] = get_resolution(doc, res);
  const internal::yaml::Node& in = doc.at(root, "intrinsics");
  const std::vector<double> intr = doc.get_doubles(in, 4, "(fu, fv, cu, cv)");
  const internal::yaml::Node& dc = doc.at(root, "distortion_coefficients");
  const std::vector<double> dist = doc.get_doubles(dc);
  CameraCalibration<Camera> out{make_camera<Camera>(doc, kind, doc.at(root, "distortion_model"), w, h, res, intr, in,
                                                    dist, dc),
                                doc.get_rigid_transform(doc.at(root, "T_BS")), std::nullopt, std::nullopt, doc.origin()};
  if (const internal::yaml::Node* r = doc.find(root, "rate_hz")) {
    out.rate_hz = doc.get_double(*r);
    if (!(*out.rate_hz > 0)) doc.fail(*r, "is " + r->value + ", expected a positive rate (Hz)");
  }
  return out;
}

inline const internal::yaml::Node& kalibr_camera(const internal::yaml::Document& doc, const std::string& camera) {
  const internal::yaml::Node& root = doc.root();
  if (!root.is_map()) throw Error(doc.origin() + ": expected a map of cameras (cam0, cam1, ...), got " + root.describe());
  if (const internal::yaml::Node* c = root.find(camera)) return *c;
  std::string names;
  for (const auto& [k, v] : root.fields) names += (names.empty() ? "" : ", ") + k;
  throw Error(doc.origin() + ": missing field '" + camera + "' (the file has " + (names.empty() ? "no cameras" : names) + ")");
}

inline camera::CameraModelKind kalibr_kind(const internal::yaml::Document& doc, const internal::yaml::Node& cam) {
  const internal::yaml::Node& cm = doc.at(cam, "camera_model");
  if (doc.get_string(cm) != "pinhole")
    doc.fail(cm, "is '" + cm.value + "', expected 'pinhole' (roft has no omni, ds or eucm model)");
  const internal::yaml::Node& dm = doc.at(cam, "distortion_model");
  const std::string d = doc.get_string(dm);
  if (d == "radtan" || d == "none") return camera::CameraModelKind::PinholeRadtan;
  if (d == "equidistant") return camera::CameraModelKind::Equidistant;
  doc.fail(dm, "is '" + d + "', expected 'radtan', 'equidistant' or 'none' (roft has no 'fov' model)");
}

template <CalibratedCamera Camera>
CameraCalibration<Camera> read_kalibr(const internal::yaml::Document& doc, const std::string& camera) {
  const internal::yaml::Node& cam = kalibr_camera(doc, camera);
  const camera::CameraModelKind kind = kalibr_kind(doc, cam);
  const internal::yaml::Node& dm = doc.at(cam, "distortion_model");
  check_kind<Camera>(doc, kind, dm);
  const internal::yaml::Node& res = doc.at(cam, "resolution");
  const auto [w, h] = get_resolution(doc, res);
  const internal::yaml::Node& in = doc.at(cam, "intrinsics");
  const std::vector<double> intr = doc.get_doubles(in, 4, "(fu, fv, pu, pv)");
  std::vector<double> dist(4, 0.0);
  const internal::yaml::Node* dc = doc.find(cam, "distortion_coeffs");
  if (dm.value == "none") {
    if (dc && !(dc->is_sequence() && dc->items.empty())) {
      dist = doc.get_doubles(*dc);
      for (double d : dist)
        if (d != 0.0) doc.fail(*dc, "is not zero, but distortion_model is 'none'");
    }
    dist.assign(4, 0.0);
  } else {
    dist = doc.get_doubles(doc.at(cam, "distortion_coeffs"));
  }
  CameraCalibration<Camera> out{make_camera<Camera>(doc, kind, dm, w, h, res, intr, in, dist, dc ? *dc : dm),
                                std::nullopt, std::nullopt, std::nullopt, doc.origin()};
  // Kalibr writes T_cam_imu (IMU -> camera: p_c = T_cam_imu p_imu); OpenVINS' copies write
  // T_imu_cam (camera -> IMU, p_imu = T_imu_cam p_c). T_b_c is the latter.
  const internal::yaml::Node* t_ci = doc.find(cam, "T_cam_imu");
  const internal::yaml::Node* t_ic = doc.find(cam, "T_imu_cam");
  if (t_ci) {
    Eigen::Matrix4d T = doc.get_rigid_transform(*t_ci).inverse();
    T.row(3) << 0, 0, 0, 1;  // exact (the inverse may write -0)
    out.T_b_c = T;
  }
  if (t_ic) {
    const Eigen::Matrix4d T = doc.get_rigid_transform(*t_ic);
    if (out.T_b_c) {
      double d = 0;  // max |T - T_b_c| (a plain loop: GCC 12 warns falsely on Eigen's AVX-512 max reduction)
      for (int i = 0; i < 16; ++i) d = std::max(d, std::abs(T.data()[i] - out.T_b_c->data()[i]));
      if (d > 1e-6)
        doc.fail(*t_ic, "is not the inverse of T_cam_imu (they differ by " + internal::yaml::fmt_num(d) +
                            ", tolerance 1e-6)");
    }
    out.T_b_c = T;
  }
  if (const internal::yaml::Node* ts = doc.find(cam, "timeshift_cam_imu")) out.td_s = doc.get_double(*ts);
  return out;
}

inline camera::CameraModelKind vins_kind(const internal::yaml::Document& doc) {
  const internal::yaml::Node& mt = doc.at(doc.root(), "model_type");
  const std::string m = doc.get_string(mt);
  if (m == "PINHOLE") return camera::CameraModelKind::PinholeRadtan;
  if (m == "KANNALA_BRANDT") return camera::CameraModelKind::Equidistant;
  doc.fail(mt, "is '" + m + "', expected 'PINHOLE' or 'KANNALA_BRANDT' (roft has no MEI or SCARAMUZZA model)");
}

template <CalibratedCamera Camera>
CameraCalibration<Camera> read_vins(const internal::yaml::Document& doc) {
  const internal::yaml::Node& root = doc.root();
  const camera::CameraModelKind kind = vins_kind(doc);
  const internal::yaml::Node& mt = doc.at(root, "model_type");
  check_kind<Camera>(doc, kind, mt);
  const internal::yaml::Node& wn = doc.at(root, "image_width");
  const int w = doc.get_int(wn), h = doc.get_int(doc.at(root, "image_height"));
  const auto get = [&](const internal::yaml::Node& m, const char* k) { return doc.get_double(doc.at(m, k)); };
  std::vector<double> intr, dist;
  const internal::yaml::Node& proj = doc.at(root, "projection_parameters");
  const internal::yaml::Node* dist_node = &proj;
  if (kind == camera::CameraModelKind::PinholeRadtan) {
    intr = {get(proj, "fx"), get(proj, "fy"), get(proj, "cx"), get(proj, "cy")};
    const internal::yaml::Node& d = doc.at(root, "distortion_parameters");
    dist = {get(d, "k1"), get(d, "k2"), get(d, "p1"), get(d, "p2")};
    dist_node = &d;
  } else {  // camodocal's k2..k5 multiply θ³..θ⁹: OpenCV's k1..k4
    intr = {get(proj, "mu"), get(proj, "mv"), get(proj, "u0"), get(proj, "v0")};
    dist = {get(proj, "k2"), get(proj, "k3"), get(proj, "k4"), get(proj, "k5")};
  }
  return {make_camera<Camera>(doc, kind, mt, w, h, wn, intr, proj, dist, *dist_node), std::nullopt, std::nullopt,
          std::nullopt, doc.origin()};
}

inline camera::CameraModelKind airvo_kind(const internal::yaml::Document& doc) {
  const internal::yaml::Node& dt = doc.at(doc.root(), "distortion_type");
  const int t = doc.get_int(dt);
  if (t == 0) return camera::CameraModelKind::PinholeRadtan;
  if (t == 1) return camera::CameraModelKind::Equidistant;
  doc.fail(dt, "is " + std::to_string(t) + ", expected 0 (radial-tangential) or 1 (equidistant)");
}

template <CalibratedCamera Camera>
CameraCalibration<Camera> read_airvo(const internal::yaml::Document& doc, const std::string& side) {
  if (side != "LEFT" && side != "RIGHT")
    throw Error(doc.origin() + ": camera '" + side + "' requested, expected 'LEFT' or 'RIGHT'");
  const internal::yaml::Node& root = doc.root();
  const camera::CameraModelKind kind = airvo_kind(doc);
  const internal::yaml::Node& dt = doc.at(root, "distortion_type");
  check_kind<Camera>(doc, kind, dt);
  const internal::yaml::Node& wn = doc.at(root, "image_width");
  const int w = doc.get_int(wn), h = doc.get_int(doc.at(root, "image_height"));
  const internal::yaml::Node& kn = doc.at(root, side + ".K");
  const Eigen::Matrix3d K = doc.get_matrix(kn, 3, 3);
  if (K(0, 1) != 0.0) doc.fail(kn, "has skew K[0][1] = " + internal::yaml::fmt_num(K(0, 1)) + "; roft's models have none");
  if (K(1, 0) != 0.0 || K(2, 0) != 0.0 || K(2, 1) != 0.0 || K(2, 2) != 1.0)
    doc.fail(kn, "is not a camera matrix [fx 0 cx; 0 fy cy; 0 0 1]");
  const internal::yaml::Node& dn = doc.at(root, side + ".D");
  std::vector<double> dist;
  if (dn.is_map()) {
    const int r = doc.get_int(doc.at(dn, "rows")), c = doc.get_int(doc.at(dn, "cols"));
    if (r != 1 && c != 1) doc.fail(dn, "is a " + std::to_string(r) + "x" + std::to_string(c) + " matrix, expected a vector");
    const Eigen::MatrixXd D = doc.get_matrix(dn, r, c);
    dist.assign(D.data(), D.data() + D.size());
  } else {
    dist = doc.get_doubles(dn);
  }
  return {make_camera<Camera>(doc, kind, dt, w, h, wn, {K(0, 0), K(1, 1), K(0, 2), K(1, 2)}, kn, dist, dn),
          std::nullopt, std::nullopt, std::nullopt, doc.origin()};
}

inline CalibrationFormat detect_format(const internal::yaml::Document& doc) {
  const internal::yaml::Node& root = doc.root();
  if (root.is_map()) {
    if (root.find("model_type")) return CalibrationFormat::VinsCamera;
    if (root.find("distortion_type") && (root.find("LEFT.K") || root.find("RIGHT.K")))
      return CalibrationFormat::AirvoStereo;
    if (root.find("T_BS") || root.find("distortion_coefficients")) return CalibrationFormat::EurocSensor;
    bool kalibr = !root.fields.empty();
    for (const auto& [k, v] : root.fields) kalibr = kalibr && v.is_map() && v.find("intrinsics") && v.find("camera_model");
    if (kalibr) return CalibrationFormat::KalibrCamchain;
    if (root.find("cam0_calib"))
      throw Error(doc.origin() + ": a VINS-Fusion config, not a camera calibration: its camera is the file named by "
                                 "'cam0_calib' (see roft::io::read_uma_vi_profile)");
  }
  throw Error(doc.origin() + ": not a camera calibration roft knows (EuRoC sensor.yaml with T_BS, Kalibr camchain "
                             "with cam0.intrinsics, camodocal/VINS camera with model_type, AirVO stereo with LEFT.K)");
}

}  // namespace detail

/// EuRoC mav0/camN/sensor.yaml: T_BS {rows, cols, data} (the camera in the body frame, T_b_c),
/// rate_hz, resolution [w, h], camera_model pinhole, intrinsics [fu, fv, cu, cv],
/// distortion_model radial-tangential | equidistant, distortion_coefficients (4).
template <CalibratedCamera Camera = camera::PinholeRadtan<double>>
CameraCalibration<Camera> read_euroc_sensor_yaml(const std::string& path) {
  return detail::read_euroc<Camera>(internal::yaml::Document::read(path));
}

/// Kalibr camchain (or OpenVINS' kalibr_imucam_chain.yaml), camera `camera` ("cam0", ...):
/// camera_model pinhole, distortion_model radtan | equidistant | none, intrinsics [fu, fv, pu, pv],
/// distortion_coeffs, resolution [w, h], T_cam_imu (IMU -> camera: T_b_c is its inverse) or
/// T_imu_cam (= T_b_c), optional timeshift_cam_imu (td_s). No T is fine (T_b_c empty).
template <CalibratedCamera Camera = camera::PinholeRadtan<double>>
CameraCalibration<Camera> read_kalibr_camchain(const std::string& path, const std::string& camera = "cam0") {
  return detail::read_kalibr<Camera>(internal::yaml::Document::read(path), camera);
}

/// camodocal / VINS-Mono camera YAML: model_type PINHOLE (distortion_parameters k1 k2 p1 p2,
/// projection_parameters fx fy cx cy) or KANNALA_BRANDT (projection_parameters k2 k3 k4 k5
/// mu mv u0 v0), image_width, image_height. No extrinsics (T_b_c empty).
template <CalibratedCamera Camera = camera::PinholeRadtan<double>>
CameraCalibration<Camera> read_vins_camera_yaml(const std::string& path) {
  return detail::read_vins<Camera>(internal::yaml::Document::read(path));
}

/// AirVO stereo YAML, camera `side` ("LEFT" or "RIGHT"): SIDE.K (3x3), SIDE.D (4 values),
/// distortion_type 0 (radial-tangential) or 1 (equidistant), image_width, image_height. The
/// rectification (SIDE.R, SIDE.P) is not read; no extrinsics (T_b_c empty).
template <CalibratedCamera Camera = camera::Equidistant<double>>
CameraCalibration<Camera> read_airvo_stereo_yaml(const std::string& path, const std::string& side = "LEFT") {
  return detail::read_airvo<Camera>(internal::yaml::Document::read(path), side);
}

/// Which of the formats above `path` is (throws if none).
inline CalibrationFormat detect_calibration_format(const std::string& path) {
  return detail::detect_format(internal::yaml::Document::read(path));
}

/// Which camera model `path` describes, in any of the formats above; `camera` names the camera
/// of a Kalibr camchain ("cam0" if empty) and is ignored otherwise.
inline camera::CameraModelKind detect_camera_model(const std::string& path, const std::string& camera = "") {
  const internal::yaml::Document doc = internal::yaml::Document::read(path);
  switch (detail::detect_format(doc)) {
    case CalibrationFormat::EurocSensor: return detail::euroc_kind(doc, doc.root());
    case CalibrationFormat::KalibrCamchain:
      return detail::kalibr_kind(doc, detail::kalibr_camera(doc, camera.empty() ? "cam0" : camera));
    case CalibrationFormat::VinsCamera: return detail::vins_kind(doc);
    case CalibrationFormat::AirvoStereo: return detail::airvo_kind(doc);
  }
  throw Error(path + ": unknown calibration format");
}

/// Reads `path` in whichever format it is, as model Camera (throws if the file has another);
/// `camera`: the Kalibr camera ("cam0" if empty) or the AirVO side ("LEFT" if empty).
template <CalibratedCamera Camera>
CameraCalibration<Camera> read_camera_calibration(const std::string& path, const std::string& camera = "") {
  const internal::yaml::Document doc = internal::yaml::Document::read(path);
  switch (detail::detect_format(doc)) {
    case CalibrationFormat::EurocSensor: return detail::read_euroc<Camera>(doc);
    case CalibrationFormat::KalibrCamchain: return detail::read_kalibr<Camera>(doc, camera.empty() ? "cam0" : camera);
    case CalibrationFormat::VinsCamera: return detail::read_vins<Camera>(doc);
    case CalibrationFormat::AirvoStereo: return detail::read_airvo<Camera>(doc, camera.empty() ? "LEFT" : camera);
  }
  throw Error(path + ": unknown calibration format");
}

/// Run-time dispatch to compile-time models: reads `path` with the model it describes and
/// calls f(CameraCalibration<camera::PinholeRadtan<double>>) or f(CameraCalibration<camera::Equidistant<double>>);
/// returns what f returns (both calls must return the same type).
template <class F>
decltype(auto) visit_camera_calibration(const std::string& path, const std::string& camera, F&& f) {
  if (detect_camera_model(path, camera) == camera::CameraModelKind::PinholeRadtan)
    return std::forward<F>(f)(read_camera_calibration<camera::PinholeRadtan<double>>(path, camera));
  return std::forward<F>(f)(read_camera_calibration<camera::Equidistant<double>>(path, camera));
}
}  // namespace roft::io
