// examples/common/stop_signal.hpp — a program's orderly stop on SIGINT (Ctrl-C) or SIGTERM.
//
// StopSignal installs handlers for both that only record the signal; the program's loop asks
// requested() between frames, stops reading input, and writes what it has (roft_vio: every file,
// metrics.json saying "interrupted"), then exits with 128 + the signal (130 for SIGINT, 143 for
// SIGTERM, as a shell reports a process the signal ended). The handler is installed with
// SA_RESETHAND: a second signal of the same kind ends the program at once (the default action).
// One StopSignal per process; the previous handlers are restored when it is destroyed.
#pragma once

#include <csignal>

namespace roft::examples {

class StopSignal {
 public:
  StopSignal() {
    received_ = 0;
    struct sigaction sa {};
    sa.sa_handler = &StopSignal::handle;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND;
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~StopSignal() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopSignal(const StopSignal&) = delete;
  StopSignal& operator=(const StopSignal&) = delete;

  /// The signal received (SIGINT or SIGTERM), 0 while none.
  static int received() { return received_; }
  static bool requested() { return received_ != 0; }
  /// "SIGINT", "SIGTERM" or "" (none).
  static const char* name() { return received_ == SIGINT ? "SIGINT" : received_ == SIGTERM ? "SIGTERM" : ""; }

 private:
  static void handle(int sig) { received_ = sig; }
  static inline volatile std::sig_atomic_t received_ = 0;
  struct sigaction old_int_ {}, old_term_ {};
};

}  // namespace roft::examples
