// roft/core/error.hpp — the one exception type roft throws.
//
// Every error names where it happened (a file, a line, a field or a tensor) and what was
// expected, so that a user can fix the input without reading roft's source.
#pragma once

#include <stdexcept>
#include <string>

namespace roft {

/// Thrown for bad input (files, shapes, configuration) and violated preconditions.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Throws roft::Error(msg) unless `cond` holds.
inline void require(bool cond, const std::string& msg) {
  if (!cond) throw Error(msg);
}

}  // namespace roft
