// examples/common/warnings.hpp — a reader's warnings on stderr, one line per file.
//
// The dataset readers warn once per skipped row (a real EuRoC cam1/data.csv names 79 images its
// folder lacks). A program prints each file's first warning in full and counts the rest on the
// same line:
//   roft_track: warning: .../cam1/data.csv:22: image .../x.png does not exist; row skipped (and 19 more in this file)
#pragma once

#include <cstdio>
#include <string>
#include <vector>

namespace roft::examples {

/// The file a warning names: its text up to the first ':' (the readers start every warning with
/// the path, then ':LINE' or ': what').
inline std::string warning_file(const std::string& w) { return w.substr(0, w.find(':')); }

/// Prints `warnings` to stderr as "<program>: warning: <first of a file>[ (and N more in this file)]",
/// one line per file, in the order the files first appear.
inline void print_warnings(const char* program, const std::vector<std::string>& warnings) {
  std::vector<std::string> files;
  std::vector<std::size_t> first, count;
  for (std::size_t i = 0; i < warnings.size(); ++i) {
    const std::string f = warning_file(warnings[i]);
    std::size_t k = 0;
    while (k < files.size() && files[k] != f) ++k;
    if (k == files.size()) files.push_back(f), first.push_back(i), count.push_back(0);
    ++count[k];
  }
  for (std::size_t k = 0; k < files.size(); ++k) {
    const std::string more = count[k] > 1 ? " (and " + std::to_string(count[k] - 1) + " more in this file)" : "";
    std::fprintf(stderr, "%s: warning: %s%s\n", program, warnings[first[k]].c_str(), more.c_str());
  }
}

}  // namespace roft::examples
