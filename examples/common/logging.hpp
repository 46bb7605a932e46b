// examples/common/logging.hpp — glog (Ceres' logger) set up for a command-line program.
//
// Ceres warns through glog on every failed linear-solver step ("Linear solver failure ..."), which
// the estimator's initialization meets as an expected outcome and already reports as an event with
// its reason; glog also prints "Logging before InitGoogleLogging()" once when nobody set it up.
// init_logging() sets glog up to log to stderr only (no log files) at ERROR and above; a user who
// wants Ceres' warnings back runs the program with GLOG_minloglevel=0 (or 1).
#pragma once

#include <glog/logging.h>

#include <cstdlib>

namespace roft::examples {

inline void init_logging(const char* argv0) {
  FLAGS_logtostderr = true;
  if (!std::getenv("GLOG_minloglevel")) FLAGS_minloglevel = google::GLOG_ERROR;
  google::InitGoogleLogging(argv0);
}

}  // namespace roft::examples
