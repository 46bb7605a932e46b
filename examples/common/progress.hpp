// examples/common/progress.hpp — a one-line progress bar on stderr with frames per second.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>
#include <unistd.h>

namespace roft::examples {

class ProgressBar {
 public:
  ProgressBar(std::string label, int total) : label_(std::move(label)), total_(total), tty_(isatty(2) != 0) {}
  /// Call after each item; redraws at most ~10 times a second (always on the last item).
  void tick(int done) {
    const auto now = std::chrono::steady_clock::now();
    const double secs = std::chrono::duration<double>(now - start_).count();
    if (done < total_ && std::chrono::duration<double>(now - last_).count() < (tty_ ? 0.1 : 5.0)) return;
    last_ = now;
    const int width = 30;
    const int filled = total_ > 0 ? width * done / total_ : width;
    std::string bar(static_cast<std::size_t>(filled), '=');
    bar.resize(width, ' ');
    std::fprintf(stderr, "%s%s [%s] %d/%d frames, %.1f frames/s%s", tty_ ? "\r" : "", label_.c_str(), bar.c_str(), done,
                 total_, secs > 0 ? done / secs : 0.0, tty_ && done < total_ ? "" : "\n");
    std::fflush(stderr);
  }

 private:
  std::string label_;
  int total_;
  bool tty_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now(), last_{};
};

}  // namespace roft::examples
