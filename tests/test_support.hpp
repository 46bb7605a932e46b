// tests/test_support.hpp — paths to the test data and tensor comparison helpers.
#pragma once

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "roft/core/error.hpp"
#include "roft/core/tensor.hpp"
#include "roft/io/safetensors.hpp"

// Whether this binary was built with AddressSanitizer (ROFT_SANITIZE=ON: scripts/test_sanitized.sh). The
// sanitized build runs 5-14x slower, so the heaviest cases then run fewer seeds or frames; each
// case still runs with its assertions unchanged (docs/robustness.md section 4 lists what is shortened).
#if defined(__SANITIZE_ADDRESS__)  // GCC
#define ROFT_TEST_SANITIZED 1
#elif defined(__has_feature)  // clang
#if __has_feature(address_sanitizer)
#define ROFT_TEST_SANITIZED 1
#endif
#endif
#ifndef ROFT_TEST_SANITIZED
#define ROFT_TEST_SANITIZED 0
#endif

namespace roft::test {

/// True in the sanitized build (see ROFT_TEST_SANITIZED above).
inline constexpr bool kSanitized = ROFT_TEST_SANITIZED != 0;

/// tests/data in the source tree (committed inputs and PyTorch references).
inline std::string data_dir() { return ROFT_TEST_DATA_DIR; }
/// weights/ in the source tree.
inline std::string weights_dir() { return ROFT_WEIGHTS_DIR; }
/// References generated at test time by weights_tools/make_reference.py (ctest fixture).
inline std::string generated_dir() { return ROFT_GENERATED_DIR; }

/// A whole file as bytes ("" if it cannot be read).
inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

/// The message of the roft::Error that `f` throws ("" if it throws none).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

/// doctest::Contains for a std::string (it takes doctest::String).
inline doctest::Contains contains(const std::string& s) { return doctest::Contains(s.c_str()); }

/// A [C, H, W] tensor from a reference file (a 2-D [H, W] tensor becomes [1, H, W]).
inline Tensor load_tensor(const io::SafetensorsFile& f, const std::string& name) {
  const io::TensorView& t = f.at(name);
  REQUIRE_MESSAGE((t.shape.size() == 3 || t.shape.size() == 2), name << " has shape " << t.shape_string());
  const int c = t.shape.size() == 3 ? static_cast<int>(t.shape[0]) : 1;
  const int h = static_cast<int>(t.shape[t.shape.size() - 2]);
  const int w = static_cast<int>(t.shape[t.shape.size() - 1]);
  Tensor out(c, h, w);
  const auto v = t.to_floats(f.origin());
  std::copy(v.begin(), v.end(), out.data());
  return out;
}

/// Element-wise difference statistics of `a` against the reference `ref`.
struct Diff {
  double max_abs = 0, mean_abs = 0, ref_max = 0;
  /// max |a - ref| / max |ref|: the tensor-relative error the stage tests bound.
  double relative() const { return ref_max > 0 ? max_abs / ref_max : max_abs; }
};

inline Diff diff(const Tensor& a, const Tensor& ref) {
  REQUIRE_MESSAGE(a.same_shape(ref), "shape " << a.shape_string() << " vs reference " << ref.shape_string());
  Diff d;
  double sum = 0;
  std::size_t bad = a.size();
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double e = std::abs(static_cast<double>(a.data()[i]) - ref.data()[i]);
    if (!std::isfinite(e) && bad == a.size()) bad = i;
    d.max_abs = std::max(d.max_abs, e);
    d.ref_max = std::max(d.ref_max, std::abs(static_cast<double>(ref.data()[i])));
    sum += e;
  }
  REQUIRE_MESSAGE(bad == a.size(), "non-finite value at element " << bad);
  d.mean_abs = a.size() ? sum / static_cast<double>(a.size()) : 0.0;
  return d;
}

/// Prints a diff line (so that CI logs show the tolerances actually reached).
inline void report(const std::string& what, const Diff& d) {
  std::printf("  %-44s max|d| %.3g  mean|d| %.3g  rel %.3g\n", what.c_str(), d.max_abs, d.mean_abs, d.relative());
}

}  // namespace roft::test
