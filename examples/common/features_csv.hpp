// examples/common/features_csv.hpp — the feature message as CSV (roft_track's and roft_vio's
// features.csv): one row per feature per frame, read by bench/track_vs_truth.py and by
// roft_vio --replay (the estimator alone on a recorded tracker's messages). Values are written
// with 17 significant digits, so a replay hands the estimator the same doubles the tracker did.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "roft/core/error.hpp"
#include "roft/frontend/feature_frame.hpp"
#include "roft/io/internal/csv.hpp"

namespace roft::examples {

inline constexpr const char* kFeaturesCsvHeader = "timestamp_ns,id,u,v,x,y,vx,vy,track_count\n";

/// Appends frame `f` (taken at t_ns) to `csv`: pixel, normalized point, velocity, track length.
inline void write_feature_rows(std::ostream& csv, std::int64_t t_ns, const frontend::FeatureFrame& f) {
  char line[256];
  for (const auto& o : f.features) {
    std::snprintf(line, sizeof line, "%lld,%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%d\n", static_cast<long long>(t_ns), o.id,
                  o.uv.x(), o.uv.y(), o.xyz1.x(), o.xyz1.y(), o.velocity.x(), o.velocity.y(), o.track_count);
    csv << line;
  }
}

/// Reads a features.csv (kFeaturesCsvHeader's columns) into its frames by timestamp, rows in file order.
/// A frame in which the tracker had no feature has no row (and is absent here). Parsed with io's CSV
/// helpers (io/internal/csv.hpp: blank and '#' lines skipped). Throws roft::Error naming the file and
/// line: a wrong header, a row with other than 9 fields or a field that is not a number, an id or
/// track_count outside int's range, timestamps going backwards, an id twice in one frame.
inline std::map<std::int64_t, frontend::FeatureFrame> read_feature_csv(const std::string& path) {
  namespace csv = io::internal;
  const std::vector<csv::TextLine> lines = csv::read_data_lines(path);
  const std::string header = std::string(kFeaturesCsvHeader).substr(0, std::string(kFeaturesCsvHeader).size() - 1);
  require(!lines.empty() && lines.front().text == header,
          csv::where(path, lines.empty() ? 1 : lines.front().number) + ": expected the header '" + header + "'");
  static const char* names[9] = {"timestamp_ns", "id", "u", "v", "x", "y", "vx", "vy", "track_count"};
  std::map<std::int64_t, frontend::FeatureFrame> frames;
  std::int64_t last_t = 0;
  for (std::size_t l = 1; l < lines.size(); ++l) {
    const std::string where = csv::where(path, lines[l].number) + ": ";
    const std::vector<std::string_view> fields = csv::split_fields(lines[l].text, ',');
    require(fields.size() == 9, where + "expected 9 fields, got " + std::to_string(fields.size()));
    std::int64_t t = 0;
    double f[9];
    for (int k = 0; k < 9; ++k) {
      const std::string err = k == 0 ? csv::parse_timestamp_ns(fields[0], t) : csv::parse_double(fields[k], f[k]);
      require(err.empty(), where + "field " + std::to_string(k + 1) + " (" + names[k] + ") is not a number (" + err + ")");
    }
    const auto is_int = [](double v, double lo) { return v >= lo && v <= 2147483647.0 && v == std::floor(v); };
    require(is_int(f[1], 0), where + "id must be an integer in [0, 2^31)");
    require(is_int(f[8], 1), where + "track_count must be an integer in [1, 2^31)");
    require(frames.empty() || t >= last_t, where + "timestamp " + std::to_string(t) + " is before the previous row's");
    last_t = t;
    frontend::FeatureFrame& fr = frames[t];
    fr.timestamp_ns = t;
    frontend::FeatureObservation o;
    o.id = static_cast<int>(f[1]);
    for (const auto& prev : fr.features) require(prev.id != o.id, where + "feature id " + std::to_string(o.id) + " twice in one frame");
    o.uv = {f[2], f[3]};
    o.xyz1 = {f[4], f[5], 1.0};
    o.velocity = {f[6], f[7]};
    o.track_count = static_cast<int>(f[8]);
    fr.features.push_back(o);
  }
  return frames;
}

}  // namespace roft::examples
