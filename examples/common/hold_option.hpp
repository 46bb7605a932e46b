// examples/common/hold_option.hpp — `--hold-contrast DN` (frontend::TrackerParams::hold_contrast_dn),
// parsed and defaulted the same way by roft_vio and roft_track.
#pragma once

#include <string>

#include "cli.hpp"
#include "roft/pipeline/tracker_choice.hpp"

namespace roft::examples {

struct HoldOption {
  double dn = -1;  ///< as given; < 0: not given

  /// Parses `--hold-contrast DN` (a usage error outside [0, 255]); false for any other option.
  template <class Value>
  bool parse(const Cli& cli, const std::string& opt, Value&& value) {
    if (opt != "--hold-contrast") return false;
    dn = cli.number<double>(opt, value(), 0.0, 255.0, "a contrast in DN in [0, 255]");
    return true;
  }
  bool given() const { return dn >= 0; }
  /// The tracker's value: as given, else pipeline::default_hold_contrast_dn (2 DN with RAFT, 0 with KLT).
  double resolve(bool raft) const {
    using Flow = pipeline::TrackerChoice::Flow;
    return given() ? dn : pipeline::default_hold_contrast_dn(raft ? Flow::raft : Flow::klt);
  }
};

}  // namespace roft::examples
