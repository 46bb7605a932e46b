// examples/common/stop_signal.hpp — a program's orderly stop on SIGINT (Ctrl-C) or SIGTERM.
//
// StopSignal installs handlers for both that only record the signal; the program's loop asks
// requested() between frames, stops reading input, and writes what it has (roft_vio: every file,
// metrics.json saying "interrupted"), then exits with 128 + the signal (130 for SIGINT, 143 for
// SIGTERM, as a shell reports a process the signal ended). Each handler is installed with
// SA_RESETHAND: a second SIGINT (or a second SIGTERM) ends the program at once (the default action).
// The first signal is the one recorded. The flag is a lock-free std::atomic, safe to set from a
// handler running on any thread (OpenMP's included). One StopSignal per process; the previous
// handlers are restored when it is destroyed.
#pragma once

#include <atomic>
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
  static int received() { return received_.load(); }
  static bool requested() { return received_.load() != 0; }
  /// "SIGINT", "SIGTERM" or "" (none).
  static const char* name() {
    const int r = received_.load();
    return r == SIGINT ? "SIGINT" : r == SIGTERM ? "SIGTERM" : "";
  }

 private:
  static void handle(int sig) {
    int none = 0;
    received_.compare_exchange_strong(none, sig);  // the first signal stays recorded
  }
  static_assert(std::atomic<int>::is_always_lock_free, "StopSignal: a signal handler needs a lock-free atomic");
  static inline std::atomic<int> received_{0};
  struct sigaction old_int_ {}, old_term_ {};
};

}  // namespace roft::examples
