// tests/fuzz/fuzz_input.hpp — what every libFuzzer target of roft shares.
//
// The readers under test take a path (as a user calls them), so each input is written to a file of
// its own in the temporary directory (one per process, overwritten per input) and read back through
// the public reader. The contract checked is the one the headers document: any input either parses
// or throws roft::Error (a message naming the file). Anything else is a finding: a crash, a
// sanitizer report (the targets are built with ASan + UBSan, every finding fatal), another exception
// type escaping (libFuzzer reports the abort), an allocation above -malloc_limit_mb, or a hang.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "roft/core/error.hpp"

namespace roft::fuzz {

/// Writes `data` to `<tmp>/roft_fuzz_<pid><suffix>` and returns that path (aborts if it cannot:
/// a harness failure, not a finding of the reader). A target passes one suffix: the path is made on
/// the first call, and the file removed at exit.
inline std::string write_input(const std::uint8_t* data, std::size_t size, const std::string& suffix) {
  static const std::string path =
      (std::filesystem::temp_directory_path() / ("roft_fuzz_" + std::to_string(::getpid()) + suffix)).string();
  // Registered after path is built, so it runs before path's destructor.
  static const int remove_at_exit = std::atexit([] { std::remove(path.c_str()); });
  (void)remove_at_exit;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

/// Runs `read()`; roft::Error is the documented answer to a bad input, so it is swallowed.
template <class F>
void expect_parse_or_error(F&& read) {
  try {
    read();
  } catch (const roft::Error&) {
  }
}

}  // namespace roft::fuzz
