// roft/io/internal/csv.hpp — the line and field parser under roft's text-file readers (EuRoC/ASL
// CSV, TUM trajectories). Internal: the public API is in roft/io/euroc.hpp.
//
// A file is read whole and split into lines numbered from 1 as an editor numbers them. Accepted
// and ignored: a UTF-8 byte-order mark, CRLF (and CR) line ends, leading and trailing whitespace,
// blank lines and comment lines (first non-blank character '#'). Fields are split on one
// delimiter character (',') or on runs of blanks (' ', '\t'), and trimmed.
//
// Numbers are parsed with std::from_chars (locale-independent; the whole field must be consumed).
// Decimal seconds are converted to integer nanoseconds from the text itself, never through a
// double: "1403636580.838555000" is exactly 1403636580838555000.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "roft/core/error.hpp"

namespace roft::io::internal {

/// One data line of a text file: its 1-based line number and its text, trimmed.
struct TextLine {
  std::size_t number = 0;
  std::string text;
};

inline bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

inline std::string_view trim(std::string_view s) {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

/// "path:line", the prefix of every message about a row.
inline std::string where(const std::string& path, std::size_t line) { return path + ":" + std::to_string(line); }

/// The data lines of `path` (comments and blank lines dropped, line numbers kept).
/// Throws roft::Error naming the path if it is missing, a directory, or unreadable.
inline std::vector<TextLine> read_data_lines(const std::string& path) {
  std::error_code ec;
  require(!std::filesystem::is_directory(path, ec), path + ": is a directory, expected a text file");
  std::ifstream f(path, std::ios::binary);
  require(f.good(), path + ": cannot open file");
  std::string content((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  require(!f.bad(), path + ": read error");
  std::string_view rest(content);
  if (rest.substr(0, 3) == "\xEF\xBB\xBF") rest.remove_prefix(3);
  std::vector<TextLine> lines;
  std::size_t number = 0;
  while (!rest.empty()) {
    ++number;
    std::size_t end = 0;
    while (end < rest.size() && rest[end] != '\n' && rest[end] != '\r') ++end;
    const std::string_view text = trim(rest.substr(0, end));
    // Consume the line end: "\r\n", "\n" or a lone "\r".
    if (end < rest.size() && rest[end] == '\r') ++end;
    if (end < rest.size() && rest[end] == '\n') ++end;
    rest.remove_prefix(end);
    if (text.empty() || text.front() == '#') continue;
    lines.push_back({number, std::string(text)});
  }
  return lines;
}

/// Splits `line` on `delim` (',' etc.), trimming each field; `delim == ' '` splits on runs of
/// blanks instead. An empty line gives no fields.
inline std::vector<std::string_view> split_fields(std::string_view line, char delim) {
  std::vector<std::string_view> out;
  line = trim(line);
  if (line.empty()) return out;
  if (delim == ' ') {
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && is_blank(line[i])) ++i;
      std::size_t j = i;
      while (j < line.size() && !is_blank(line[j])) ++j;
      if (j > i) out.push_back(line.substr(i, j - i));
      i = j;
    }
    return out;
  }
  std::size_t start = 0;
  for (;;) {
    const std::size_t pos = line.find(delim, start);
    out.push_back(trim(line.substr(start, pos == std::string_view::npos ? std::string_view::npos : pos - start)));
    if (pos == std::string_view::npos) break;
    start = pos + 1;
  }
  return out;
}

/// "'text'", the way messages quote a field (cut at 40 characters).
inline std::string quoted(std::string_view s) {
  if (s.size() > 40) return "'" + std::string(s.substr(0, 37)) + "...'";
  return "'" + std::string(s) + "'";
}

/// Parses a finite double from the whole of `s`. Returns "" or what was wrong.
inline std::string parse_double(std::string_view s, double& out) {
  if (s.empty()) return "expected a number, got an empty field";
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, out);
  if (ec == std::errc::result_out_of_range) return "got " + quoted(s) + ", which is out of the range of a double";
  if (ec != std::errc() || p != end) return "expected a number, got " + quoted(s);
  if (!std::isfinite(out)) return "expected a finite number, got " + quoted(s);
  return "";
}

/// Parses a non-negative int64 count of nanoseconds from the whole of `s`. Returns "" or what was wrong.
inline std::string parse_timestamp_ns(std::string_view s, int64_t& out) {
  if (s.empty()) return "expected an integer timestamp in nanoseconds, got an empty field";
  if (s.front() == '-') return "expected a non-negative timestamp in nanoseconds, got " + quoted(s);
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, out);
  if (ec == std::errc::result_out_of_range) return "got " + quoted(s) + ", which overflows int64 nanoseconds";
  if (ec != std::errc() || p != end) return "expected an integer timestamp in nanoseconds, got " + quoted(s);
  return "";
}

/// Parses decimal seconds ("1403636580.838555", "1.403636579763555527e+09", "12") into integer
/// nanoseconds exactly, from the digits (never through a double). Digits below a nanosecond are
/// rounded to the nearest nanosecond (halves up). Returns "" or what was wrong.
inline std::string parse_seconds_ns(std::string_view s, int64_t& out) {
  const std::string expected = "expected a non-negative time in seconds (digits, '.', optional exponent), got ";
  if (s.empty()) return "expected a time in seconds, got an empty field";
  std::string digits;  // integer and fraction digits, in order
  std::size_t i = 0, frac = 0;
  bool any = false;
  while (i < s.size() && s[i] >= '0' && s[i] <= '9') digits.push_back(s[i++]), any = true;
  if (i < s.size() && s[i] == '.') {
    ++i;
    while (i < s.size() && s[i] >= '0' && s[i] <= '9') digits.push_back(s[i++]), ++frac, any = true;
  }
  if (!any) return expected + quoted(s);
  long exp10 = 0;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    bool neg = false;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) neg = s[i++] == '-';
    if (i == s.size()) return expected + quoted(s);
    while (i < s.size() && s[i] >= '0' && s[i] <= '9') {
      if (exp10 < 100000) exp10 = exp10 * 10 + (s[i] - '0');
      ++i;
    }
    if (neg) exp10 = -exp10;
  }
  if (i != s.size()) return expected + quoted(s);
  // value [ns] = digits * 10^scale
  const long scale = exp10 - static_cast<long>(frac) + 9;
  std::size_t lead = digits.find_first_not_of('0');
  if (lead == std::string::npos) {
    out = 0;
    return "";
  }
  digits.erase(0, lead);
  const std::string overflow = "got " + quoted(s) + ", which overflows int64 nanoseconds";
  constexpr uint64_t max = static_cast<uint64_t>(std::numeric_limits<int64_t>::max());
  auto accumulate = [&](std::size_t n, uint64_t& v) {  // the first n digits; false on overflow
    v = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const uint64_t d = static_cast<uint64_t>(digits[k] - '0');
      if (v > (max - d) / 10) return false;
      v = v * 10 + d;
    }
    return true;
  };
  uint64_t v = 0;
  if (scale >= 0) {
    if (static_cast<long>(digits.size()) + scale > 19) return overflow;
    if (!accumulate(digits.size(), v)) return overflow;
    for (long k = 0; k < scale; ++k) {
      if (v > max / 10) return overflow;
      v *= 10;
    }
  } else {
    const long keep = static_cast<long>(digits.size()) + scale;  // digits at or above 1 ns
    if (keep < 0) {
      v = 0;
    } else {
      if (!accumulate(static_cast<std::size_t>(keep), v)) return overflow;
      if (static_cast<std::size_t>(keep) < digits.size() && digits[static_cast<std::size_t>(keep)] >= '5') {
        if (v == max) return overflow;
        ++v;
      }
    }
  }
  out = static_cast<int64_t>(v);
  return "";
}

/// Nanoseconds as decimal seconds with exactly 9 decimals ("1403636580.838555000"); `ns >= 0`.
inline std::string format_seconds(int64_t ns) {
  std::string frac = std::to_string(ns % 1000000000);
  return std::to_string(ns / 1000000000) + "." + std::string(9 - frac.size(), '0') + frac;
}

/// The shortest text that reads back as exactly `v` (std::to_chars).
inline std::string format_double(double v) {
  char buf[64];
  auto [p, ec] = std::to_chars(buf, buf + sizeof(buf), v);
  return ec == std::errc() ? std::string(buf, p) : std::string("nan");
}

}  // namespace roft::io::internal
