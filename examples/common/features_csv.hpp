// examples/common/features_csv.hpp — the feature message as CSV (roft_track's and roft_vio's
// features.csv): one row per feature per frame, read by bench/track_vs_truth.py.
#pragma once

#include <cstdint>
#include <cstdio>
#include <ostream>

#include "roft/frontend/feature_frame.hpp"

namespace roft::examples {

inline constexpr const char* kFeaturesCsvHeader = "timestamp_ns,id,u,v,x,y,vx,vy,track_count\n";

/// Appends frame `f` (taken at t_ns) to `csv`: pixel, normalized point, velocity, track length.
inline void write_feature_rows(std::ostream& csv, std::int64_t t_ns, const frontend::FeatureFrame& f) {
  char line[256];
  for (const auto& o : f.features) {
    std::snprintf(line, sizeof line, "%lld,%d,%.4f,%.4f,%.8f,%.8f,%.8f,%.8f,%d\n", static_cast<long long>(t_ns), o.id,
                  o.uv.x(), o.uv.y(), o.xyz1.x(), o.xyz1.y(), o.velocity.x(), o.velocity.y(), o.track_count);
    csv << line;
  }
}

}  // namespace roft::examples
