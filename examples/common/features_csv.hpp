// examples/common/features_csv.hpp — the feature message as CSV (roft_track's and roft_vio's
// features.csv): one row per feature per frame, read by bench/track_vs_truth.py and by
// roft_vio --replay (the estimator alone on a recorded tracker's messages). Values are written
// with 17 significant digits, so a replay hands the estimator the same doubles the tracker did.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <ostream>
#include <string>

#include "roft/core/error.hpp"
#include "roft/frontend/feature_frame.hpp"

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
/// A frame in which the tracker had no feature has no row (and is absent here). Throws roft::Error
/// naming the file and line: a wrong header, a row with other than 9 fields or a field that is not
/// a number, a track_count < 1, timestamps going backwards, an id twice in one frame.
inline std::map<std::int64_t, frontend::FeatureFrame> read_feature_csv(const std::string& path) {
  std::ifstream in(path);
  require(static_cast<bool>(in), path + ": cannot open the features file");
  std::string line;
  const std::string header = std::string(kFeaturesCsvHeader).substr(0, std::string(kFeaturesCsvHeader).size() - 1);
  require(static_cast<bool>(std::getline(in, line)) && line == header,
          path + ":1: expected the header '" + header + "'");
  std::map<std::int64_t, frontend::FeatureFrame> frames;
  std::int64_t last_t = 0;
  for (int ln = 2; std::getline(in, line); ++ln) {
    if (line.empty()) continue;
    const std::string where = path + ":" + std::to_string(ln) + ": ";
    static const char* names[9] = {"timestamp_ns", "id", "u", "v", "x", "y", "vx", "vy", "track_count"};
    double f[9];
    std::int64_t t = 0;
    const char* c = line.c_str();
    for (int k = 0; k < 9; ++k) {
      char* end = nullptr;
      if (k == 0) t = std::strtoll(c, &end, 10);
      else f[k] = std::strtod(c, &end);
      require(end != c && (*end == ',' ? k < 8 : (*end == '\0' || *end == '\r') && k == 8),
              where + "field " + std::to_string(k + 1) + " (" + names[k] + ") is not a number or the row does not have 9 fields");
      c = end + (*end == ',');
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
