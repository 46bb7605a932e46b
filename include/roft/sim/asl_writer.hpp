// roft/sim/asl_writer.hpp — writes a sequence in the EuRoC/ASL layout, readable unchanged by
// roft::io::read_euroc, VINS-Mono, OpenVINS and the like:
//
//   DIR/mav0/cam0/data/<t_ns>.png          8-bit grey images
//   DIR/mav0/cam0/data.csv                 #timestamp [ns],filename
//   DIR/mav0/cam0/sensor.yaml              EuRoC format: T_BS (= T_b_c), rate_hz, resolution,
//                                          intrinsics, distortion_model and coefficients
//   DIR/mav0/imu0/data.csv                 #timestamp [ns],w_RS_S_x..z [rad s^-1],a_RS_S_x..z [m s^-2]
//   DIR/mav0/imu0/sensor.yaml              T_BS = I, rate_hz, the four noise densities
//   DIR/mav0/state_groundtruth_estimate0/data.csv   17 columns: t, p [m], q (w, x, y, z), v [m/s],
//                                          bg [rad/s], ba [m/s²] (read_euroc_groundtruth_csv's order)
//   DIR/mav0/body.yaml                     the body frame's comment (the IMU frame)
//   DIR/mav0/depth0/data/<t_ns>.png        optional: 16-bit depth, z in cam0 [mm] (0: none),
//   DIR/mav0/depth0/data.csv               same stamps as cam0 (not a camN/, so readers skip it)
// Numbers are written as the shortest text that reads back exactly. Throws roft::Error naming the
// path on any I/O failure.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <type_traits>
#include <vector>

#include "roft/camera/equidistant.hpp"
#include "roft/camera/pinhole_radtan.hpp"
#include "roft/core/error.hpp"
#include "roft/core/measurements.hpp"
#include "roft/estimator/imu_noise.hpp"
#include "roft/io/internal/csv.hpp"

namespace roft::sim {

namespace detail {

inline std::string num(double v) { return io::internal::format_double(v); }

inline void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  require(f.good(), p.string() + ": cannot open for writing");
  f.write(text.data(), static_cast<std::streamsize>(text.size()));
  f.close();
  require(f.good(), p.string() + ": write failed");
}

inline std::string t_bs_block(const Eigen::Matrix4d& T) {
  std::string s = "T_BS:\n  cols: 4\n  rows: 4\n  data: [";
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) s += num(T(r, c)) + (r == 3 && c == 3 ? "]\n" : (c == 3 ? ",\n         " : ", "));
  return s;
}

template <class Camera>
std::string camera_model_lines(const Camera& cam) {
  const auto& p = cam.params();
  std::string s = "resolution: [" + std::to_string(cam.width()) + ", " + std::to_string(cam.height()) + "]\n";
  s += "camera_model: pinhole\n";
  s += "intrinsics: [" + num(p[0]) + ", " + num(p[1]) + ", " + num(p[2]) + ", " + num(p[3]) + "] #fu, fv, cu, cv\n";
  if constexpr (std::is_same_v<Camera, camera::PinholeRadtan<double>>)
    s += "distortion_model: radial-tangential\n";
  else
    s += "distortion_model: equidistant\n";
  s += "distortion_coefficients: [" + num(p[4]) + ", " + num(p[5]) + ", " + num(p[6]) + ", " + num(p[7]) + "]\n";
  return s;
}

}  // namespace detail

/// Writes one sequence; images are added as they are rendered, the CSVs on finish().
class AslWriter {
 public:
  /// Creates DIR/mav0/... (DIR may exist; existing files are overwritten). write_depth: depth0/.
  explicit AslWriter(const std::string& dir, bool write_depth = false) : root_(std::filesystem::path(dir) / "mav0"), depth_(write_depth) {
    namespace fs = std::filesystem;
    std::error_code ec;
    for (const char* sub : {"cam0/data", "imu0", "state_groundtruth_estimate0"}) {
      fs::create_directories(root_ / sub, ec);
      require(!ec && fs::is_directory(root_ / sub), (root_ / sub).string() + ": cannot create the folder (" + ec.message() + ")");
    }
    if (depth_) {
      fs::create_directories(root_ / "depth0" / "data", ec);
      require(!ec, (root_ / "depth0/data").string() + ": cannot create the folder (" + ec.message() + ")");
    }
    cam_csv_ = "#timestamp [ns],filename\n";
    depth_csv_ = cam_csv_;
  }

  const std::filesystem::path& root() const { return root_; }

  /// cam0/sensor.yaml for a PinholeRadtan or Equidistant camera with T_b_c (body = IMU frame).
  template <class Camera>
  void write_camera_yaml(const Camera& cam, const Eigen::Matrix4d& T_b_c, double rate_hz,
                         const std::string& comment = "roft simulated cam0") const {
    std::string s = "%YAML:1.0\n# General sensor definitions.\nsensor_type: camera\ncomment: " + comment +
                    "\n\n# Sensor extrinsics wrt. the body-frame.\n" + detail::t_bs_block(T_b_c) +
                    "\n# Camera specific definitions.\nrate_hz: " + detail::num(rate_hz) + "\n" +
                    detail::camera_model_lines(cam);
    detail::write_text(root_ / "cam0" / "sensor.yaml", s);
  }

  /// imu0/sensor.yaml (EuRoC's keys, densities of `noise`) and body.yaml.
  void write_imu_yaml(const estimator::ImuNoise& noise, double rate_hz) const {
    std::string s = "%YAML:1.0\n#Default imu sensor yaml file\nsensor_type: imu\ncomment: roft simulated IMU\n\n"
                    "# Sensor extrinsics wrt. the body-frame.\n" +
                    detail::t_bs_block(Eigen::Matrix4d::Identity()) + "rate_hz: " + detail::num(rate_hz) +
                    "\n\n# inertial sensor noise model parameters (static)\n"
                    "gyroscope_noise_density: " + detail::num(noise.gyr_n) + "     # [ rad / s / sqrt(Hz) ]   ( gyro \"white noise\" )\n"
                    "gyroscope_random_walk: " + detail::num(noise.gyr_w) + "       # [ rad / s^2 / sqrt(Hz) ] ( gyro bias diffusion )\n"
                    "accelerometer_noise_density: " + detail::num(noise.acc_n) + "  # [ m / s^2 / sqrt(Hz) ]   ( accel \"white noise\" )\n"
                    "accelerometer_random_walk: " + detail::num(noise.acc_w) + "    # [ m / s^3 / sqrt(Hz) ].  ( accel bias diffusion )\n";
    detail::write_text(root_ / "imu0" / "sensor.yaml", s);
    detail::write_text(root_ / "body.yaml",
                       "%YAML:1.0\n# The body frame is the IMU frame (imu0's T_BS is the identity); roft simulation.\n"
                       "comment: 'roft simulated body = IMU frame'\n");
  }

  /// Writes cam0/data/<t_ns>.png (CV_8UC1) and records it.
  void add_image(int64_t t_ns, const cv::Mat& gray) {
    require(gray.type() == CV_8UC1, "AslWriter::add_image: expected an 8-bit grey image");
    require(t_ns > last_image_ns_, "AslWriter::add_image: stamp " + std::to_string(t_ns) + " not after the previous one");
    last_image_ns_ = t_ns;
    const std::string name = std::to_string(t_ns) + ".png";
    const std::filesystem::path p = root_ / "cam0" / "data" / name;
    require(cv::imwrite(p.string(), gray), p.string() + ": cannot write the image");
    cam_csv_ += std::to_string(t_ns) + "," + name + "\n";
  }

  /// Writes depth0/data/<t_ns>.png: z [m] (CV_32FC1) as 16-bit millimetres (0: none; > 65.535 m clamps).
  void add_depth(int64_t t_ns, const cv::Mat& depth_m) {
    require(depth_, "AslWriter::add_depth: the writer was made without depth");
    require(depth_m.type() == CV_32FC1, "AslWriter::add_depth: expected a CV_32FC1 depth image [m]");
    cv::Mat mm;
    depth_m.convertTo(mm, CV_16UC1, 1000.0);
    const std::string name = std::to_string(t_ns) + ".png";
    const std::filesystem::path p = root_ / "depth0" / "data" / name;
    require(cv::imwrite(p.string(), mm), p.string() + ": cannot write the depth image");
    depth_csv_ += std::to_string(t_ns) + "," + name + "\n";
  }

  /// imu0/data.csv.
  void write_imu(const std::vector<ImuSample>& imu) const {
    std::string s = "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
                    "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
    for (const ImuSample& m : imu) {
      s += std::to_string(m.t_ns);
      for (double v : {m.gyro.x(), m.gyro.y(), m.gyro.z(), m.acc.x(), m.acc.y(), m.acc.z()}) s += "," + detail::num(v);
      s += "\n";
    }
    detail::write_text(root_ / "imu0" / "data.csv", s);
  }

  /// state_groundtruth_estimate0/data.csv (17 columns).
  void write_groundtruth(const std::vector<GroundTruthState>& gt) const {
    std::string s = "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
                    "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
                    "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n";
    for (const GroundTruthState& g : gt) {
      Eigen::Quaterniond q = g.q_w_b.normalized();
      if (q.w() < 0) q.coeffs() = -q.coeffs();
      s += std::to_string(g.t_ns);
      for (double v : {g.p_w_b.x(), g.p_w_b.y(), g.p_w_b.z(), q.w(), q.x(), q.y(), q.z(), g.v_w_b.x(), g.v_w_b.y(),
                       g.v_w_b.z(), g.bg.x(), g.bg.y(), g.bg.z(), g.ba.x(), g.ba.y(), g.ba.z()})
        s += "," + detail::num(v);
      s += "\n";
    }
    detail::write_text(root_ / "state_groundtruth_estimate0" / "data.csv", s);
  }

  /// Any extra file under mav0/ (e.g. the scenario used).
  void write_file(const std::string& relative, const std::string& text) const { detail::write_text(root_ / relative, text); }

  /// Writes the image lists (cam0/data.csv, depth0/data.csv).
  void finish() const {
    detail::write_text(root_ / "cam0" / "data.csv", cam_csv_);
    if (depth_) detail::write_text(root_ / "depth0" / "data.csv", depth_csv_);
  }

 private:
  std::filesystem::path root_;
  bool depth_;
  std::string cam_csv_, depth_csv_;
  int64_t last_image_ns_ = -1;
};

}  // namespace roft::sim
