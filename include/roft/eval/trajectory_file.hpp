// roft/eval/trajectory_file.hpp — reading a trajectory for evaluation, the format detected as
// evo's `evo_ape tum` / `evo_ape euroc` would be chosen:
//   * EuRoC/ASL CSV (`timestamp_ns, p_x, p_y, p_z, q_w, q_x, q_y, q_z[, v, bg, ba]`, 17 or 8
//     comma-separated columns: roft::io::read_euroc_groundtruth_csv) when the name ends in .csv
//     or the first data line holds a comma;
//   * TUM (`t[s] x y z qx qy qz qw`, blank-separated: roft::io::read_tum_trajectory) otherwise.
// Every row is validated by roft's readers (errors name file:line and what was expected; rows out
// of time order are an error).
//
// Duplicated timestamps (evo's own test estimate V102.txt repeats 4): evo keeps every row, so
// each copy is associated (with the same ground-truth pose) and counted in the ATE, and the RPE
// has a pair between the two copies (zero reference motion). `Duplicates::keep` (the default, evo's
// behaviour) does the same; `Duplicates::first` keeps the first row of each timestamp (roft's
// readers' default). Either way the duplicates are reported in `warnings`.
#pragma once

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/core/measurements.hpp"
#include "roft/eval/association.hpp"
#include "roft/io/euroc.hpp"
#include "roft/io/internal/csv.hpp"

namespace roft::eval {

enum class TrajectoryFormat { tum, euroc_csv };
enum class Duplicates { keep, first };

inline const char* to_string(TrajectoryFormat f) { return f == TrajectoryFormat::tum ? "tum" : "euroc"; }

struct TrajectoryFile {
  std::string path;
  TrajectoryFormat format = TrajectoryFormat::tum;
  std::vector<StampedPose> poses;      ///< in file order (time order; duplicates per the policy)
  std::size_t duplicate_rows = 0;      ///< rows whose timestamp equals the previous row's
  std::vector<std::string> warnings;   ///< each "file:line: ..."
};

/// The format of `path` (see the top of this header). Throws roft::Error if it cannot be read.
inline TrajectoryFormat detect_trajectory_format(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".csv") return TrajectoryFormat::euroc_csv;
  const std::vector<io::internal::TextLine> lines = io::internal::read_data_lines(path);
  require(!lines.empty(), path + ": no poses: the file has no data rows (only a header, comments or nothing); expected "
                                 "TUM rows 't x y z qx qy qz qw' or EuRoC CSV rows 'timestamp_ns,p_x,p_y,p_z,q_w,q_x,q_y,q_z,...'");
  return lines.front().text.find(',') != std::string::npos ? TrajectoryFormat::euroc_csv : TrajectoryFormat::tum;
}

namespace detail {

/// Re-reads every data row of a file the roft reader has already validated (so nothing can fail
/// here), keeping rows with repeated timestamps.
inline std::vector<StampedPose> reread_keeping_duplicates(const std::string& path, TrajectoryFormat format) {
  std::vector<StampedPose> out;
  for (const auto& line : io::internal::read_data_lines(path)) {
    const auto f = io::internal::split_fields(line.text, format == TrajectoryFormat::tum ? ' ' : ',');
    StampedPose p;
    double v[7] = {};
    const std::string err = format == TrajectoryFormat::tum ? io::internal::parse_seconds_ns(f[0], p.t_ns)
                                                            : io::internal::parse_timestamp_ns(f[0], p.t_ns);
    require(err.empty() && f.size() >= 8, io::internal::where(path, line.number) + ": changed while being read");
    for (int k = 0; k < 7; ++k)
      require(io::internal::parse_double(f[static_cast<std::size_t>(k) + 1], v[k]).empty(),
              io::internal::where(path, line.number) + ": changed while being read");
    p.p_w_b = Eigen::Vector3d(v[0], v[1], v[2]);
    p.q_w_b = format == TrajectoryFormat::tum ? Eigen::Quaterniond(v[6], v[3], v[4], v[5])
                                              : Eigen::Quaterniond(v[3], v[4], v[5], v[6]);
    p.q_w_b.normalize();
    out.push_back(p);
  }
  return out;
}

}  // namespace detail

/// Reads a TUM or EuRoC CSV trajectory (format detected). Throws roft::Error naming file and line
/// for a missing file, a malformed row, out-of-order timestamps, or a file without poses.
inline TrajectoryFile read_trajectory(const std::string& path, Duplicates duplicates = Duplicates::keep) {
  TrajectoryFile tf;
  tf.path = path;
  tf.format = detect_trajectory_format(path);
  io::ReadPolicy policy;  // malformed: error, unsorted: error, duplicate: skip the later row (warned)
  std::vector<std::string> warnings;
  if (tf.format == TrajectoryFormat::tum) {
    tf.poses = io::read_tum_trajectory(path, policy, &warnings);
  } else {
    tf.poses = to_stamped_poses(io::read_euroc_groundtruth_csv(path, policy, &warnings));
  }
  for (const auto& w : warnings) {
    if (w.find("duplicate timestamp") != std::string::npos) ++tf.duplicate_rows;
    tf.warnings.push_back(duplicates == Duplicates::keep && w.find("duplicate timestamp") != std::string::npos
                              ? w.substr(0, w.rfind(';')) + "; kept (as evo does)"
                              : w);
  }
  if (tf.duplicate_rows > 0 && duplicates == Duplicates::keep) tf.poses = detail::reread_keeping_duplicates(path, tf.format);
  require(!tf.poses.empty(), path + ": no poses left after reading");
  return tf;
}

}  // namespace roft::eval
