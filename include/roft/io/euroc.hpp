// roft/io/euroc.hpp — readers for the EuRoC / ASL dataset layout (also TUM-VI's) and for TUM
// trajectory files, and a TUM trajectory writer.
//
// Layout (EuRoC MAV, Burri et al. IJRR 2016; TUM-VI, Schubert et al. IROS 2018, uses the same):
//   <sequence>/mav0/cam0/data.csv      #timestamp [ns],filename          images in cam0/data/
//   <sequence>/mav0/cam1/data.csv      (optional; cam2, ... read too while they exist)
//   <sequence>/mav0/imu0/data.csv      #timestamp [ns],w_RS_S_x..z [rad s^-1],a_RS_S_x..z [m s^-2]
//   <sequence>/mav0/state_groundtruth_estimate0/data.csv   (optional) ASL ground truth:
//       #timestamp, p_RS_R_x..z [m], q_RS_w, q_RS_x..z, v_RS_R_x..z [m s^-1],
//       b_w_RS_S_x..z [rad s^-1], b_a_RS_S_x..z [m s^-2]        (17 columns, quaternion w first)
//     or the 8-column pose-only variant (#timestamp, p_x..z, q_w, q_x..z: EuRoC's vicon0,
//     TUM-VI's mocap0 — read those with read_euroc_groundtruth_csv; their poses are of the
//     marker/sensor frame their sensor.yaml names, so read_euroc does not take them as body poses)
//   <sequence>/groundtruth.tum          (optional, beside mav0) TUM: t[s] x y z qx qy qz qw
// Units and frames: timestamps int64 ns; gyro rad/s and accel m/s^2 in the IMU (= body) frame;
// positions metres in the ground-truth world frame; quaternions Eigen's (Hamilton), body to world,
// normalized on read. See roft/core/measurements.hpp. Text: '#' comment lines, blank lines, CRLF,
// a byte-order mark and whitespace around fields are accepted; TUM seconds become ns exactly, from
// the digits. An image's file name is taken as listed (not checked against its timestamp).
//
// ReadPolicy — what a reader does with imperfect input (defaults first):
//   missing_image    a cam row whose image file does not exist (real EuRoC folders have them)
//                    skip (default: drop the row, warn) | error | keep (do not check the disk)
//   duplicate        a row whose timestamp equals an earlier row's
//                    skip_later (default: keep the first, drop the later row, warn) | error
//   unsorted         a row whose timestamp is earlier than the previous row's
//                    error (default: stop, naming file and line) | sort (stable sort, warn per row)
//   malformed        a row with the wrong number of fields, a field that is not a number, a
//                    negative or int64-overflowing timestamp, a non-finite value, or a quaternion
//                    whose norm is off 1 by more than quaternion_tolerance
//                    error (default) | skip (drop the row, warn)
//   quaternion_tolerance   1e-3: allowed |norm - 1| before normalization
//   on_warning       optional callback, called with each warning as it is raised
// Order of the checks: malformed rows, then order (error or sort), then duplicates, then images.
// Every error is a roft::Error and every warning a string, both starting "file:line: " when they
// concern a row. Warnings go to the `warnings` vector given (EurocDataset::warnings for
// read_euroc) and to on_warning; a free function called with neither prints them to std::cerr.
// A file with no data rows (only a header, or empty) is an error; a file whose rows were all
// skipped gives an empty result (read_euroc then fails for cam0 and imu0, which must be non-empty).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/measurements.hpp"
#include "roft/io/internal/csv.hpp"

namespace roft::io {

enum class OnMissingImage { skip, error, keep };
enum class OnDuplicate { skip_later, error };
enum class OnUnsorted { error, sort };
enum class OnMalformed { error, skip };

/// What the readers do with imperfect input; the table at the top of this header. Aggregate:
/// `ReadPolicy{.unsorted = OnUnsorted::sort}`.
struct ReadPolicy {
  OnMissingImage missing_image = OnMissingImage::skip;
  OnDuplicate duplicate = OnDuplicate::skip_later;
  OnUnsorted unsorted = OnUnsorted::error;
  OnMalformed malformed = OnMalformed::error;
  double quaternion_tolerance = 1e-3;
  std::function<void(const std::string&)> on_warning;
};

/// One image of a camera stream.
struct ImageEntry {
  int64_t t_ns = 0;   ///< exposure timestamp [ns]
  std::string path;   ///< the image file: <camN>/data/<filename>
};

/// One camera of a sequence: images in timestamp order, strictly increasing.
struct CameraStream {
  std::string name;         ///< "cam0", "cam1", ...
  std::string sensor_yaml;  ///< path of camN/sensor.yaml (intrinsics, T_BS), "" if absent
  std::vector<ImageEntry> images;
};

/// A sequence in the EuRoC/ASL layout. Every vector is sorted by strictly increasing t_ns.
struct EurocDataset {
  std::string root;                          ///< the mav0 folder read
  std::vector<CameraStream> cameras;         ///< cam0 first, then cam1, ... as present
  std::vector<ImuSample> imu;                ///< imu0 [rad/s, m/s^2], IMU = body frame
  std::vector<GroundTruthState> groundtruth;  ///< empty if the sequence has none
  std::string groundtruth_path;              ///< the file groundtruth came from, "" if none
  std::vector<std::string> warnings;         ///< each names file:line (or the file)

  /// The camera called `name` ("cam1"), or nullptr.
  const CameraStream* camera(std::string_view name) const {
    for (const auto& c : cameras)
      if (c.name == name) return &c;
    return nullptr;
  }
};

namespace detail {

/// Delivers warnings to the vector, the callback, or (with neither) std::cerr.
class WarningSink {
 public:
  WarningSink(const ReadPolicy& policy, std::vector<std::string>* out) : policy_(policy), out_(out) {}
  void operator()(const std::string& msg) const {
    if (out_) out_->push_back(msg);
    if (policy_.on_warning) policy_.on_warning(msg);
    if (!out_ && !policy_.on_warning) std::cerr << "roft: warning: " << msg << '\n';
  }

 private:
  const ReadPolicy& policy_;
  std::vector<std::string>* out_;
};

template <class T>
struct Numbered {
  T value;
  std::size_t line;
};

/// Reads the data rows of `path`, parsing each with `parse(line, fields, value)` (which returns ""
/// or what was wrong), applies the malformed/unsorted/duplicate policy and returns the rows kept.
template <class T, class Parse>
std::vector<Numbered<T>> read_rows(const std::string& path, char delim, const char* what, const ReadPolicy& policy,
                                   const WarningSink& warn, Parse&& parse) {
  const std::vector<internal::TextLine> lines = internal::read_data_lines(path);
  require(!lines.empty(), path + ": no " + what + ": the file has no data rows (only a header, comments or nothing)");
  std::vector<Numbered<T>> rows;
  rows.reserve(lines.size());
  for (const auto& line : lines) {
    T value{};
    const std::string err = parse(line, internal::split_fields(line.text, delim), value);
    if (err.empty()) {
      rows.push_back({std::move(value), line.number});
      continue;
    }
    const std::string msg = internal::where(path, line.number) + ": " + err;
    if (policy.malformed == OnMalformed::error) throw Error(msg);
    warn(msg + "; row skipped");
  }
  bool sorted = true;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    if (rows[i].value.t_ns >= rows[i - 1].value.t_ns) continue;
    const std::string msg = internal::where(path, rows[i].line) + ": timestamp " + std::to_string(rows[i].value.t_ns) +
                            " is earlier than " + std::to_string(rows[i - 1].value.t_ns) + " at line " +
                            std::to_string(rows[i - 1].line);
    if (policy.unsorted == OnUnsorted::error) throw Error(msg + "; expected increasing timestamps");
    warn(msg + "; rows sorted by timestamp");
    sorted = false;
  }
  if (!sorted)
    std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.value.t_ns < b.value.t_ns; });
  std::vector<Numbered<T>> kept;
  kept.reserve(rows.size());
  for (auto& r : rows) {
    if (!kept.empty() && kept.back().value.t_ns == r.value.t_ns) {
      const std::string msg = internal::where(path, r.line) + ": duplicate timestamp " + std::to_string(r.value.t_ns) +
                              " (already at line " + std::to_string(kept.back().line) + ")";
      if (policy.duplicate == OnDuplicate::error) throw Error(msg + "; expected strictly increasing timestamps");
      warn(msg + "; later row skipped");
      continue;
    }
    kept.push_back(std::move(r));
  }
  return kept;
}

template <class T>
std::vector<T> values(std::vector<Numbered<T>>&& rows) {
  std::vector<T> out;
  out.reserve(rows.size());
  for (auto& r : rows) out.push_back(std::move(r.value));
  return out;
}

/// "7 comma-separated numbers (timestamp_ns, w_x, ...)".
inline std::string describe(std::size_t n, const char* kind, const char* const* names) {
  std::string s = std::to_string(n) + " " + kind + " (";
  for (std::size_t i = 0; i < n; ++i) s += (i ? ", " : "") + std::string(names[i]);
  return s + ")";
}

/// Parses fields [1, n) as finite doubles into v[0..n-1); "" or "field k (name): ...".
inline std::string parse_numbers(const std::vector<std::string_view>& f, std::size_t n, const char* const* names,
                                 double* v) {
  for (std::size_t i = 1; i < n; ++i) {
    const std::string err = internal::parse_double(f[i], v[i - 1]);
    if (!err.empty()) return "field " + std::to_string(i + 1) + " (" + names[i] + "): " + err;
  }
  return "";
}

/// A unit quaternion from (w, x, y, z), normalized; "" or why it is not one.
inline std::string unit_quaternion(double w, double x, double y, double z, double tol, Eigen::Quaterniond& q) {
  q = Eigen::Quaterniond(w, x, y, z);
  const double n = q.norm();
  if (!(std::abs(n - 1.0) <= tol))
    return "quaternion (w, x, y, z) = (" + internal::format_double(w) + ", " + internal::format_double(x) + ", " +
           internal::format_double(y) + ", " + internal::format_double(z) + ") has norm " + internal::format_double(n) +
           ", expected 1 (within " + internal::format_double(tol) + ")";
  q.coeffs() /= n;
  return "";
}

inline std::string field_ts(const std::vector<std::string_view>& f, int64_t& t) {
  const std::string err = internal::parse_timestamp_ns(f[0], t);
  return err.empty() ? err : "field 1 (timestamp_ns): " + err;
}

}  // namespace detail

/// Reads a camera's data.csv (`timestamp_ns,filename` rows): images as `images_dir/filename`, with
/// existence checked per policy.missing_image. Warnings go to `warnings` (see the header's top).
inline std::vector<ImageEntry> read_image_list(const std::string& csv_path, const std::string& images_dir,
                                               const ReadPolicy& policy = {},
                                               std::vector<std::string>* warnings = nullptr) {
  const detail::WarningSink warn(policy, warnings);
  static const char* const names[] = {"timestamp_ns", "filename"};
  auto rows = detail::read_rows<ImageEntry>(
      csv_path, ',', "images", policy, warn,
      [&](const internal::TextLine&, const std::vector<std::string_view>& f, ImageEntry& e) -> std::string {
        if (f.size() != 2)
          return "expected " + detail::describe(2, "comma-separated fields", names) + ", got " + std::to_string(f.size());
        if (auto err = detail::field_ts(f, e.t_ns); !err.empty()) return err;
        if (f[1].empty()) return "field 2 (filename): expected an image file name, got an empty field";
        e.path = (std::filesystem::path(images_dir) / std::string(f[1])).string();
        return "";
      });
  if (policy.missing_image == OnMissingImage::keep) return detail::values(std::move(rows));
  std::vector<ImageEntry> out;
  out.reserve(rows.size());
  for (auto& r : rows) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(r.value.path, ec)) {
      out.push_back(std::move(r.value));
      continue;
    }
    const std::string msg = internal::where(csv_path, r.line) + ": image " + r.value.path + " does not exist";
    if (policy.missing_image == OnMissingImage::error) throw Error(msg);
    warn(msg + "; row skipped");
  }
  return out;
}

/// Reads imu0/data.csv: `timestamp_ns, w_x, w_y, w_z [rad/s], a_x, a_y, a_z [m/s^2]`, IMU frame.
inline std::vector<ImuSample> read_imu_csv(const std::string& path, const ReadPolicy& policy = {},
                                           std::vector<std::string>* warnings = nullptr) {
  const detail::WarningSink warn(policy, warnings);
  static const char* const names[] = {"timestamp_ns", "w_x", "w_y", "w_z", "a_x", "a_y", "a_z"};
  return detail::values(detail::read_rows<ImuSample>(
      path, ',', "IMU samples", policy, warn,
      [&](const internal::TextLine&, const std::vector<std::string_view>& f, ImuSample& s) -> std::string {
        if (f.size() != 7)
          return "expected " + detail::describe(7, "comma-separated numbers", names) + ", got " + std::to_string(f.size());
        if (auto err = detail::field_ts(f, s.t_ns); !err.empty()) return err;
        double v[6];
        if (auto err = detail::parse_numbers(f, 7, names, v); !err.empty()) return err;
        s.gyro = Eigen::Vector3d(v[0], v[1], v[2]);
        s.acc = Eigen::Vector3d(v[3], v[4], v[5]);
        return "";
      }));
}

/// Reads ASL ground truth (state_groundtruth_estimate0/data.csv): 17 columns `timestamp_ns, p_x..z
/// [m], q_w, q_x..z, v_x..z [m/s], bg_x..z [rad/s], ba_x..z [m/s^2]` (quaternion w first), or the
/// 8-column pose-only variant (`timestamp_ns, p_x..z, q_w, q_x..z`; has_velocity_bias false). The
/// first data row fixes which; every row must then have that many columns.
inline std::vector<GroundTruthState> read_euroc_groundtruth_csv(const std::string& path, const ReadPolicy& policy = {},
                                                                std::vector<std::string>* warnings = nullptr) {
  const detail::WarningSink warn(policy, warnings);
  static const char* const names[] = {"timestamp_ns", "p_x",  "p_y",  "p_z",  "q_w",  "q_x",
                                      "q_y",          "q_z",  "v_x",  "v_y",  "v_z",  "bg_x",
                                      "bg_y",         "bg_z", "ba_x", "ba_y", "ba_z"};
  std::size_t columns = 0, columns_line = 0;
  return detail::values(detail::read_rows<GroundTruthState>(
      path, ',', "ground-truth rows", policy, warn,
      [&](const internal::TextLine& line, const std::vector<std::string_view>& f, GroundTruthState& g) -> std::string {
        if (columns == 0 && f.size() != 17 && f.size() != 8)
          return "expected " + detail::describe(17, "comma-separated numbers", names) + " or " +
                 detail::describe(8, "for the pose-only variant", names) + ", got " + std::to_string(f.size());
        if (columns != 0 && f.size() != columns)
          return "expected " + detail::describe(columns, "comma-separated numbers", names) + " as at line " +
                 std::to_string(columns_line) + ", got " + std::to_string(f.size());
        if (auto err = detail::field_ts(f, g.t_ns); !err.empty()) return err;
        double v[16];
        if (auto err = detail::parse_numbers(f, f.size(), names, v); !err.empty()) return err;
        if (auto err = detail::unit_quaternion(v[3], v[4], v[5], v[6], policy.quaternion_tolerance, g.q_w_b); !err.empty())
          return "fields 5-8 (q_w, q_x, q_y, q_z): " + err;
        g.p_w_b = Eigen::Vector3d(v[0], v[1], v[2]);
        g.has_velocity_bias = f.size() == 17;
        if (g.has_velocity_bias) {
          g.v_w_b = Eigen::Vector3d(v[7], v[8], v[9]);
          g.bg = Eigen::Vector3d(v[10], v[11], v[12]);
          g.ba = Eigen::Vector3d(v[13], v[14], v[15]);
        }
        if (columns == 0) columns = f.size(), columns_line = line.number;
        return "";
      }));
}

/// Reads a TUM trajectory: rows `t x y z qx qy qz qw` separated by blanks, t in decimal seconds
/// (exponent allowed) converted to ns exactly from the text, rounded to the nearest ns below that.
inline std::vector<StampedPose> read_tum_trajectory(const std::string& path, const ReadPolicy& policy = {},
                                                    std::vector<std::string>* warnings = nullptr) {
  const detail::WarningSink warn(policy, warnings);
  static const char* const names[] = {"t [s]", "x", "y", "z", "qx", "qy", "qz", "qw"};
  return detail::values(detail::read_rows<StampedPose>(
      path, ' ', "poses", policy, warn,
      [&](const internal::TextLine&, const std::vector<std::string_view>& f, StampedPose& p) -> std::string {
        if (f.size() != 8)
          return "expected " + detail::describe(8, "space-separated numbers", names) + ", got " + std::to_string(f.size());
        if (auto err = internal::parse_seconds_ns(f[0], p.t_ns); !err.empty()) return "field 1 (t [s]): " + err;
        double v[7];
        if (auto err = detail::parse_numbers(f, 8, names, v); !err.empty()) return err;
        if (auto err = detail::unit_quaternion(v[6], v[3], v[4], v[5], policy.quaternion_tolerance, p.q_w_b); !err.empty())
          return "fields 5-8 (qx, qy, qz, qw): " + err;
        p.p_w_b = Eigen::Vector3d(v[0], v[1], v[2]);
        return "";
      }));
}

namespace detail {
inline constexpr const char* kTumHeader = "# timestamp(s) tx ty tz qx qy qz qw\n";
/// One TUM row of pose `i` (t as seconds with 9 decimals, the rest as the shortest exact text); throws
/// roft::Error naming `path` and the pose for a negative time or a non-finite value.
inline std::string tum_row(const std::string& path, std::size_t i, const StampedPose& p) {
  require(p.t_ns >= 0, path + ": pose " + std::to_string(i) + " has negative timestamp " + std::to_string(p.t_ns) +
                           " ns, expected >= 0");
  require(p.p_w_b.allFinite() && p.q_w_b.coeffs().allFinite(),
          path + ": pose " + std::to_string(i) + " (t = " + std::to_string(p.t_ns) + " ns) has a non-finite value");
  std::string row = internal::format_seconds(p.t_ns);
  for (double v : {p.p_w_b.x(), p.p_w_b.y(), p.p_w_b.z(), p.q_w_b.x(), p.q_w_b.y(), p.q_w_b.z(), p.q_w_b.w()})
    row += " " + internal::format_double(v);
  return row + "\n";
}
}  // namespace detail

/// Writes `text` to `path` atomically: to `path`.tmp, then renamed over `path`, so that a reader (or a
/// process killed meanwhile) sees the old file or the whole new one, never a part. Throws roft::Error
/// naming the file on I/O failure.
inline void write_file_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    require(f.good(), tmp + ": cannot open for writing");
    f.write(text.data(), static_cast<std::streamsize>(text.size()));
    f.close();
    require(f.good(), tmp + ": write failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  require(!ec, tmp + ": cannot rename to " + path + " (" + ec.message() + ")");
}

/// Writes a TUM trajectory (`# timestamp(s) tx ty tz qx qy qz qw` header, then one row per pose):
/// t as seconds with 9 decimals (nanosecond-exact), the rest as the shortest text that reads back
/// exactly; atomically (write_file_atomically). Throws roft::Error if a pose has a negative time or a
/// non-finite value, or on I/O failure.
inline void write_tum_trajectory(const std::string& path, const std::vector<StampedPose>& poses) {
  std::string text = detail::kTumHeader;
  for (std::size_t i = 0; i < poses.size(); ++i) text += detail::tum_row(path, i, poses[i]);
  write_file_atomically(path, text);
}

/// A TUM trajectory written one pose at a time, in write_tum_trajectory's format, each row flushed as
/// it is appended: a process killed at any point leaves a valid file of every pose appended so far
/// (at most the row being written is missing). Throws roft::Error naming the file on I/O failure or
/// a bad pose (write_tum_trajectory's checks).
class TumTrajectoryStream {
 public:
  explicit TumTrajectoryStream(std::string path) : path_(std::move(path)), f_(path_, std::ios::binary | std::ios::trunc) {
    require(f_.good(), path_ + ": cannot open for writing");
    write(detail::kTumHeader);
  }
  void append(const StampedPose& p) {
    write(detail::tum_row(path_, n_, p));
    ++n_;
  }
  std::size_t size() const { return n_; }  ///< poses appended

 private:
  void write(const std::string& row) {
    f_.write(row.data(), static_cast<std::streamsize>(row.size()));
    f_.flush();
    require(f_.good(), path_ + ": write failed");
  }
  std::string path_;
  std::ofstream f_;
  std::size_t n_ = 0;
};

/// Reads a sequence in the EuRoC/ASL (or TUM-VI) layout; `dir` is the sequence folder holding
/// mav0/, or mav0 itself. Reads cam0 (mandatory), cam1, cam2, ... (while the folders exist), imu0
/// (mandatory), and ground truth from the first of mav0/state_groundtruth_estimate0/data.csv and
/// <dir>/groundtruth.tum that exists (a second one present is noted in warnings, not read). With
/// neither, a mocap0/ (TUM-VI), vicon0/ or leica0/ data.csv is noted in warnings, not read.
/// Throws roft::Error naming the path if a mandatory part is missing or ends up empty.
inline EurocDataset read_euroc(const std::string& dir, const ReadPolicy& policy = {}) {
  namespace fs = std::filesystem;
  std::error_code ec;
  require(fs::is_directory(dir, ec), dir + ": no such directory (expected an EuRoC/ASL sequence folder)");
  fs::path d(dir);
  if (!d.has_filename() && d.has_parent_path()) d = d.parent_path();  // "seq/" -> "seq"
  fs::path root = d / "mav0";
  if (!fs::is_directory(root, ec)) {
    require(d.filename() == "mav0" || fs::is_directory(d / "cam0", ec),
            dir + ": no mav0/ folder (expected the EuRoC/ASL layout " + root.string() + "/cam0/data.csv, " +
                root.string() + "/imu0/data.csv)");
    root = d;  // dir is mav0 itself (under any name)
  }
  EurocDataset ds;
  ds.root = root.string();
  const detail::WarningSink warn(policy, &ds.warnings);

  for (int k = 0;; ++k) {
    const std::string name = "cam" + std::to_string(k);
    const fs::path cam = root / name;
    if (!fs::is_directory(cam, ec)) {
      require(k > 0, cam.string() + ": missing (cam0 is mandatory)");
      break;
    }
    const fs::path csv = cam / "data.csv";
    if (!fs::exists(csv, ec)) {
      require(k > 0, csv.string() + ": missing (cam0 is mandatory)");
      warn(csv.string() + ": missing; " + name + " not read");
      continue;
    }
    CameraStream stream;
    stream.name = name;
    if (fs::is_regular_file(cam / "sensor.yaml", ec)) stream.sensor_yaml = (cam / "sensor.yaml").string();
    const std::size_t before = ds.warnings.size();
    stream.images = read_image_list(csv.string(), (cam / "data").string(), policy, &ds.warnings);
    if (stream.images.empty()) {
      const std::string first = before < ds.warnings.size() ? " (the first: " + ds.warnings[before] + ")" : "";
      require(k > 0, csv.string() + ": no images left, every row was skipped" + first);
      warn(csv.string() + ": no images left, every row was skipped; " + name + " is empty");
    }
    ds.cameras.push_back(std::move(stream));
  }

  const fs::path imu = root / "imu0" / "data.csv";
  require(fs::exists(imu, ec), imu.string() + ": missing (imu0 is mandatory)");
  {
    const std::size_t before = ds.warnings.size();
    ds.imu = read_imu_csv(imu.string(), policy, &ds.warnings);
    const std::string first = before < ds.warnings.size() ? " (the first: " + ds.warnings[before] + ")" : "";
    require(!ds.imu.empty(), imu.string() + ": no IMU samples left, every row was skipped" + first);
  }

  const fs::path asl = root / "state_groundtruth_estimate0" / "data.csv";
  const bool up = !root.has_parent_path() || root.filename() == "." || root.filename() == "..";
  const fs::path tum = (up ? root / ".." : root.parent_path()) / "groundtruth.tum";
  const bool has_asl = fs::is_regular_file(asl, ec), has_tum = fs::is_regular_file(tum, ec);
  if (has_asl) {
    ds.groundtruth = read_euroc_groundtruth_csv(asl.string(), policy, &ds.warnings);
    ds.groundtruth_path = asl.string();
    if (has_tum) warn(tum.string() + ": present but not read (ground truth taken from " + asl.string() + ")");
  } else if (has_tum) {
    for (const StampedPose& s : read_tum_trajectory(tum.string(), policy, &ds.warnings)) {
      GroundTruthState g;
      g.t_ns = s.t_ns;
      g.p_w_b = s.p_w_b;
      g.q_w_b = s.q_w_b;
      ds.groundtruth.push_back(g);
    }
    ds.groundtruth_path = tum.string();
  } else {
    for (const char* other : {"mocap0", "vicon0", "leica0"})
      if (fs::is_regular_file(root / other / "data.csv", ec))
        warn((root / other / "data.csv").string() +
             ": present but not read as ground truth (it is the pose of the frame its sensor.yaml names; "
             "read_euroc_groundtruth_csv reads it)");
  }
  return ds;
}

}  // namespace roft::io
