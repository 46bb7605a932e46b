// roft/camera/calibration_yaml.hpp — camera calibration files: EuRoC sensor.yaml, Kalibr
// camchain, camodocal / VINS-Mono camera YAML, AirVO stereo YAML.
//
// The files are read with a small YAML reader of our own (namespace roft::camera::yaml below),
// not cv::FileStorage: OpenCV 4.6 rejects files without a "%YAML:1.0" header, and even with one
// it rejects Kalibr's block sequences written at their key's indentation
//     T_cam_imu:
//     - [0.0148655429818, 0.999557249008, -0.0257744366974, 0.0652229826001]
// ("Incorrect indentation"), which is how Kalibr writes every camchain. The reader takes the
// YAML these tools write: block mappings and sequences, flow sequences and mappings (also over
// several lines), plain and quoted scalars, comments, tags (!!opencv-matrix), the OpenCV
// "%YAML:1.0" directive and "---". It rejects what it does not implement (anchors, aliases,
// block scalars, multi-line plain scalars, several documents) instead of misreading it.
//
// Every error is a roft::Error naming the file, the field (dotted path from the root,
// "cam0.intrinsics") and what was expected, e.g.
//   /path/sensor.yaml: field 'intrinsics' has 3 values, expected 4 (fu, fv, cu, cv) (line 17)
//
// Frames: T_b_c is the camera's pose in the body frame, p_b = T_b_c p_c (rotation and
// translation in metres; the body frame is the IMU's in EuRoC, Kalibr and VINS). Transforms are
// checked to be rigid: last row (0, 0, 0, 1), rotation orthonormal to 1e-6, determinant +1.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "roft/camera/camera.hpp"
#include "roft/camera/equidistant.hpp"
#include "roft/camera/pinhole_radtan.hpp"
#include "roft/core/error.hpp"

namespace roft::camera {

// ============================================================================================
// A YAML subset reader (see the file comment for what it accepts).
// ============================================================================================
namespace yaml {

/// One node of a YAML document.
struct Node {
  enum class Kind { Null, Scalar, Sequence, Map };
  Kind kind = Kind::Null;
  std::string value;   ///< Scalar: its text, quotes and escapes resolved
  bool quoted = false; ///< Scalar: written in quotes (so a string, never a number)
  std::string tag;     ///< e.g. "!!opencv-matrix", empty if none
  std::vector<Node> items;                          ///< Sequence
  struct Field;                                     ///< {key, value}: defined below (needs Node complete)
  std::vector<Field> fields;                        ///< Map, in file order
  std::string name;    ///< dotted path from the root ("cam0.T_cam_imu[2]"), for messages
  int line = 0;        ///< 1-based line where the node starts

  bool is_null() const { return kind == Kind::Null; }
  bool is_scalar() const { return kind == Kind::Scalar; }
  bool is_sequence() const { return kind == Kind::Sequence; }
  bool is_map() const { return kind == Kind::Map; }
  /// The value of `key` in a map, nullptr if absent (or if this is not a map).
  const Node* find(std::string_view key) const;
  /// "a scalar ('abc')", "a sequence of 3", "a map", "empty": for messages.
  std::string describe() const {
    switch (kind) {
      case Kind::Null: return "empty";
      case Kind::Scalar: return std::string(quoted ? "a string" : "a scalar") + " ('" + value + "')";
      case Kind::Sequence: return "a sequence of " + std::to_string(items.size());
      case Kind::Map: return "a map";
    }
    return "?";
  }
};

/// One entry of a map. (Not std::pair<std::string, Node>: instantiating the pair inside Node's own
/// definition needs Node complete, which clang with libstdc++ refuses.)
struct Node::Field {
  std::string key;
  Node value;
};

inline const Node* Node::find(std::string_view key) const {
  for (const auto& [k, v] : fields)
    if (k == key) return &v;
  return nullptr;
}

namespace detail {

inline std::string fmt_num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

class Parser {
 public:
  Parser(std::string_view text, std::string origin) : origin_(std::move(origin)) { split(text); }

  Node parse() {
    Node root = parse_block(-1, "");
    if (pos_ < lines_.size()) fail_line(lines_[pos_], "unexpected indentation or content");
    return root;
  }

 private:
  struct Line {
    int indent = 0;
    std::string text;
    int number = 0;
  };

  [[noreturn]] void fail_at(int line, const std::string& msg) const {
    throw Error(origin_ + ":" + std::to_string(line) + ": YAML: " + msg);
  }
  [[noreturn]] void fail_line(const Line& l, const std::string& msg) const { fail_at(l.number, msg); }

  static bool opens_quote(const std::string& s, std::size_t i) {
    if (i == 0) return true;
    const char p = s[i - 1];
    return p == ' ' || p == '[' || p == '{' || p == ',' || p == ':' || p == '-';
  }

  /// Splits into non-blank lines with comments and trailing blanks removed.
  void split(std::string_view text) {
    if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 byte order mark
    std::size_t start = 0;
    int number = 0;
    bool content_seen = false;
    while (start <= text.size()) {
      std::size_t end = text.find('\n', start);
      if (end == std::string_view::npos) end = text.size();
      std::string raw(text.substr(start, end - start));
      start = end + 1;
      ++number;
      if (!raw.empty() && raw.back() == '\r') raw.pop_back();
      // strip the comment: '#' at the start or after a blank, outside quotes
      char quote = 0;
      for (std::size_t i = 0; i < raw.size(); ++i) {
        const char c = raw[i];
        if (quote) {
          if (quote == '"' && c == '\\') ++i;
          else if (c == quote) quote = 0;
        } else if ((c == '"' || c == '\'') && opens_quote(raw, i)) {
          quote = c;
        } else if (c == '#' && (i == 0 || raw[i - 1] == ' ' || raw[i - 1] == '\t')) {
          raw.resize(i);
          break;
        }
      }
      while (!raw.empty() && (raw.back() == ' ' || raw.back() == '\t')) raw.pop_back();
      std::size_t ind = 0;
      while (ind < raw.size() && raw[ind] == ' ') ++ind;
      if (ind == raw.size()) continue;
      if (raw[ind] == '\t') fail_at(number, "tab in indentation (YAML allows only spaces there)");
      std::string body = raw.substr(ind);
      if (ind == 0 && body[0] == '%') {  // directive (%YAML:1.0, %YAML 1.2, %TAG)
        if (content_seen) fail_at(number, "directive after the document's content");
        continue;
      }
      if (ind == 0 && (body == "---" || body.rfind("--- ", 0) == 0)) {
        if (content_seen) fail_at(number, "a second document ('---'); roft reads single-document files");
        body = body.size() > 3 ? body.substr(4) : "";
        while (!body.empty() && body[0] == ' ') body.erase(0, 1);
        if (body.empty()) continue;
      }
      if (ind == 0 && body == "...") break;  // end of the document
      content_seen = true;
      lines_.push_back({static_cast<int>(ind), body, number});
    }
  }

  static bool is_seq_item(const std::string& t) { return t[0] == '-' && (t.size() == 1 || t[1] == ' '); }

  /// Position of the ':' that ends a block mapping key in `t` (followed by a blank or the end),
  /// outside quotes; npos if none.
  static std::size_t key_colon(const std::string& t) {
    std::size_t i = 0;
    if (t[0] == '"' || t[0] == '\'') {
      const char q = t[0];
      for (i = 1; i < t.size(); ++i) {
        if (q == '"' && t[i] == '\\') ++i;
        else if (t[i] == q) break;
      }
      if (i >= t.size()) return std::string::npos;
      ++i;
      while (i < t.size() && t[i] == ' ') ++i;
      return i < t.size() && t[i] == ':' && (i + 1 == t.size() || t[i + 1] == ' ') ? i : std::string::npos;
    }
    if (t[0] == '[' || t[0] == '{') return std::string::npos;
    for (; i < t.size(); ++i)
      if (t[i] == ':' && (i + 1 == t.size() || t[i + 1] == ' ')) return i;
    return std::string::npos;
  }

  static std::string join(const std::string& name, const std::string& key) {
    return name.empty() ? key : name + "." + key;
  }

  Node parse_block(int parent_indent, const std::string& name) {
    Node n;
    n.name = name;
    if (pos_ >= lines_.size() || lines_[pos_].indent <= parent_indent) return n;
    const Line& l = lines_[pos_];
    n.line = l.number;
    if (is_seq_item(l.text)) return parse_sequence(l.indent, name);
    if (key_colon(l.text) != std::string::npos) return parse_map(l.indent, name);
    const Line copy = l;
    ++pos_;
    return parse_inline(copy.text, name, copy.number);
  }

  Node parse_sequence(int ind, const std::string& name) {
    Node n;
    n.kind = Node::Kind::Sequence;
    n.name = name;
    n.line = lines_[pos_].number;
    while (pos_ < lines_.size() && lines_[pos_].indent == ind && is_seq_item(lines_[pos_].text)) {
      Line& l = lines_[pos_];
      const std::string item_name = name + "[" + std::to_string(n.items.size()) + "]";
      std::size_t k = 1;
      while (k < l.text.size() && l.text[k] == ' ') ++k;
      Node item;
      if (k == l.text.size()) {  // "-" alone: the item is the block below
        const int line = l.number;
        ++pos_;
        item = parse_block(ind, item_name);
        if (item.line == 0) item.line = line;
      } else {  // "- rest": parse rest as if it were a line of its own, further indented
        l.indent += static_cast<int>(k);
        l.text.erase(0, k);
        item = parse_block(ind, item_name);
      }
      n.items.push_back(std::move(item));
    }
    if (pos_ < lines_.size() && lines_[pos_].indent > ind) fail_line(lines_[pos_], "unexpected indentation");
    return n;
  }

  Node parse_map(int ind, const std::string& name) {
    Node n;
    n.kind = Node::Kind::Map;
    n.name = name;
    n.line = lines_[pos_].number;
    while (pos_ < lines_.size() && lines_[pos_].indent == ind) {
      const Line l = lines_[pos_];
      if (is_seq_item(l.text)) fail_line(l, "sequence item where a 'key: value' line was expected");
      const std::size_t colon = key_colon(l.text);
      if (colon == std::string::npos) fail_line(l, "expected 'key: value', got '" + l.text + "'");
      std::string key = l.text.substr(0, colon);
      while (!key.empty() && key.back() == ' ') key.pop_back();
      if (key[0] == '"' || key[0] == '\'') {
        std::size_t i = 0;
        key = parse_quoted(key, i, l.number);
      }
      if (n.find(key)) fail_line(l, "duplicate key '" + join(name, key) + "'");
      const std::string child = join(name, key);
      std::string rest = l.text.substr(colon + 1);
      while (!rest.empty() && rest[0] == ' ') rest.erase(0, 1);
      std::string tag;
      if (!rest.empty() && rest[0] == '!') {
        const std::size_t sp = rest.find(' ');
        tag = rest.substr(0, sp);
        rest = sp == std::string::npos ? "" : rest.substr(sp + 1);
        while (!rest.empty() && rest[0] == ' ') rest.erase(0, 1);
      }
      ++pos_;
      Node value;
      if (!rest.empty()) {
        value = parse_inline(rest, child, l.number);
      } else if (pos_ < lines_.size() && lines_[pos_].indent > ind) {
        value = parse_block(ind, child);
      } else if (pos_ < lines_.size() && lines_[pos_].indent == ind && is_seq_item(lines_[pos_].text)) {
        value = parse_sequence(ind, child);  // Kalibr's "key:\n- [..]" (sequence at the key's indentation)
      } else {
        value.name = child;
      }
      if (value.line == 0) value.line = l.number;
      value.tag = tag;
      if (pos_ < lines_.size() && lines_[pos_].indent > ind)
        fail_line(lines_[pos_], "unexpected indentation after '" + child +
                                    "' (multi-line plain scalars are not supported)");
      n.fields.push_back(Node::Field{std::move(key), std::move(value)});
    }
    return n;
  }

  /// A value written after "key:" or "- ": a flow collection (maybe continued on the following
  /// lines) or a scalar.
  Node parse_inline(const std::string& text, const std::string& name, int line) {
    const char c0 = text[0];
    if (c0 == '&' || c0 == '*') fail_at(line, "anchors and aliases are not supported ('" + name + "')");
    if (c0 == '|' || c0 == '>') fail_at(line, "block scalars are not supported ('" + name + "')");
    std::string buf = text;
    if (c0 == '[' || c0 == '{') {
      while (flow_depth(buf, line) > 0) {
        if (pos_ >= lines_.size()) fail_at(line, "unterminated '" + std::string(1, c0) + "' in '" + name + "'");
        buf += " " + lines_[pos_].text;
        ++pos_;
      }
    }
    std::size_t i = 0;
    Node n = parse_flow(buf, i, name, line, false);
    skip_blanks(buf, i);
    if (i != buf.size()) fail_at(line, "unexpected '" + buf.substr(i) + "' after the value of '" + name + "'");
    return n;
  }

  int flow_depth(const std::string& s, int line) const {
    int depth = 0;
    char quote = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const char c = s[i];
      if (quote) {
        if (quote == '"' && c == '\\') ++i;
        else if (c == quote) quote = 0;
      } else if ((c == '"' || c == '\'') && opens_quote(s, i)) {
        quote = c;
      } else if (c == '[' || c == '{') {
        ++depth;
      } else if (c == ']' || c == '}') {
        if (--depth < 0) fail_at(line, "unbalanced '" + std::string(1, c) + "'");
      }
    }
    return depth;
  }

  static void skip_blanks(const std::string& s, std::size_t& i) {
    while (i < s.size() && s[i] == ' ') ++i;
  }

  std::string parse_quoted(const std::string& s, std::size_t& i, int line) const {
    const char q = s[i++];
    std::string out;
    for (; i < s.size(); ++i) {
      const char c = s[i];
      if (q == '\'' && c == '\'') {
        if (i + 1 < s.size() && s[i + 1] == '\'') {
          out += '\'';
          ++i;
          continue;
        }
        ++i;
        return out;
      }
      if (q == '"' && c == '"') {
        ++i;
        return out;
      }
      if (q == '"' && c == '\\') {
        if (++i >= s.size()) break;
        switch (s[i]) {
          case '\\': out += '\\'; break;
          case '"': out += '"'; break;
          case '/': out += '/'; break;
          case 'n': out += '\n'; break;
          case 't': out += '\t'; break;
          case 'r': out += '\r'; break;
          default: fail_at(line, std::string("unsupported escape '\\") + s[i] + "' in a quoted string");
        }
        continue;
      }
      out += c;
    }
    fail_at(line, "unterminated quoted string");
  }

  /// A flow node starting at s[i]; `in_flow`: inside [...] or {...} (',', ']', '}' end scalars).
  Node parse_flow(const std::string& s, std::size_t& i, const std::string& name, int line, bool in_flow) {
    skip_blanks(s, i);
    Node n;
    n.name = name;
    n.line = line;
    if (i >= s.size()) return n;
    if (s[i] == '[') {
      n.kind = Node::Kind::Sequence;
      ++i;
      for (;;) {
        skip_blanks(s, i);
        if (i < s.size() && s[i] == ']') {
          ++i;
          return n;
        }
        n.items.push_back(parse_flow(s, i, name + "[" + std::to_string(n.items.size()) + "]", line, true));
        if (n.items.back().is_null()) fail_at(line, "empty entry in the sequence '" + name + "'");
        skip_blanks(s, i);
        if (i < s.size() && s[i] == ',') {
          ++i;
          continue;
        }
        if (i < s.size() && s[i] == ']') {
          ++i;
          return n;
        }
        fail_at(line, "expected ',' or ']' in the sequence '" + name + "'");
      }
    }
    if (s[i] == '{') {
      n.kind = Node::Kind::Map;
      ++i;
      for (;;) {
        skip_blanks(s, i);
        if (i < s.size() && s[i] == '}') {
          ++i;
          return n;
        }
        std::string key;
        if (i < s.size() && (s[i] == '"' || s[i] == '\'')) {
          key = parse_quoted(s, i, line);
        } else {
          const std::size_t b = i;
          while (i < s.size() && s[i] != ':' && s[i] != ',' && s[i] != '}') ++i;
          key = s.substr(b, i - b);
          while (!key.empty() && key.back() == ' ') key.pop_back();
        }
        skip_blanks(s, i);
        if (key.empty() || i >= s.size() || s[i] != ':') fail_at(line, "expected 'key: value' in the map '" + name + "'");
        ++i;
        if (n.find(key)) fail_at(line, "duplicate key '" + join(name, key) + "'");
        Node v = parse_flow(s, i, join(name, key), line, true);
        n.fields.push_back(Node::Field{key, std::move(v)});
        skip_blanks(s, i);
        if (i < s.size() && s[i] == ',') {
          ++i;
          continue;
        }
        if (i < s.size() && s[i] == '}') {
          ++i;
          return n;
        }
        fail_at(line, "expected ',' or '}' in the map '" + name + "'");
      }
    }
    n.kind = Node::Kind::Scalar;
    if (s[i] == '"' || s[i] == '\'') {
      n.value = parse_quoted(s, i, line);
      n.quoted = true;
      return n;
    }
    const std::size_t b = i;
    if (in_flow) {
      while (i < s.size() && s[i] != ',' && s[i] != ']' && s[i] != '}') ++i;
    } else {
      i = s.size();
    }
    n.value = s.substr(b, i - b);
    while (!n.value.empty() && n.value.back() == ' ') n.value.pop_back();
    if (n.value.empty()) {
      n.kind = Node::Kind::Null;
    } else if (!in_flow && n.value.find(": ") != std::string::npos) {
      fail_at(line, "unexpected ': ' in the value of '" + name + "'");
    } else if (n.value == "~" || n.value == "null") {
      n.kind = Node::Kind::Null;
      n.value.clear();
    }
    return n;
  }

  std::string origin_;
  std::vector<Line> lines_;
  std::size_t pos_ = 0;
};

}  // namespace detail

/// A parsed YAML file with typed accessors whose errors name the file, the field and the line.
class Document {
 public:
  /// Reads and parses `path`; throws roft::Error if it cannot be opened or is malformed.
  static Document read(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    require(f.good(), path + ": cannot open file");
    std::stringstream ss;
    ss << f.rdbuf();
    return parse(ss.str(), path);
  }
  /// Parses YAML text; `origin` names it in messages.
  static Document parse(std::string_view text, const std::string& origin) {
    Document d;
    d.origin_ = origin;
    d.root_ = detail::Parser(text, origin).parse();
    return d;
  }

  const std::string& origin() const { return origin_; }
  const Node& root() const { return root_; }

  /// Throws "<file>: field '<name>' <what> (line N)".
  [[noreturn]] void fail(const Node& n, const std::string& what) const {
    throw Error(origin_ + ": field '" + n.name + "' " + what + (n.line ? " (line " + std::to_string(n.line) + ")" : ""));
  }

  /// The value of `key` in the map `m`, or nullptr.
  const Node* find(const Node& m, std::string_view key) const { return m.is_map() ? m.find(key) : nullptr; }
  /// The value of `key` in the map `m`; throws "<file>: missing field '<m.key>'" if absent.
  const Node& at(const Node& m, std::string_view key) const {
    if (!m.is_map()) {
      if (m.name.empty()) throw Error(origin_ + ": expected a map of fields at the top level, got " + m.describe());
      fail(m, "is " + m.describe() + ", expected a map with field '" + std::string(key) + "'");
    }
    const Node* n = m.find(key);
    if (!n) {
      const std::string full = m.name.empty() ? std::string(key) : m.name + "." + std::string(key);
      throw Error(origin_ + ": missing field '" + full + "'");
    }
    return *n;
  }

  std::string get_string(const Node& n) const {
    if (!n.is_scalar()) fail(n, "is " + n.describe() + ", expected a string");
    return n.value;
  }
  /// A finite number.
  double get_double(const Node& n) const {
    if (!n.is_scalar() || n.quoted) fail(n, "is " + n.describe() + ", expected a number");
    double v = 0;
    if (!parse_number(n.value, v)) fail(n, "is '" + n.value + "', expected a number");
    if (!std::isfinite(v)) fail(n, "is '" + n.value + "', expected a finite number");
    return v;
  }
  int get_int(const Node& n) const {
    if (!n.is_scalar() || n.quoted) fail(n, "is " + n.describe() + ", expected an integer");
    std::string_view t = n.value;
    if (!t.empty() && t[0] == '+') t.remove_prefix(1);
    int v = 0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (t.empty() || r.ec != std::errc() || r.ptr != t.data() + t.size())
      fail(n, "is '" + n.value + "', expected an integer");
    return v;
  }
  /// A boolean: 0/1 (OpenCV, VINS) or true/false.
  bool get_bool(const Node& n) const {
    if (n.is_scalar() && !n.quoted) {
      if (n.value == "1" || n.value == "true" || n.value == "True") return true;
      if (n.value == "0" || n.value == "false" || n.value == "False") return false;
    }
    fail(n, "is " + n.describe() + ", expected 0 or 1 (or true / false)");
  }

  /// A flat sequence of numbers; `expected` values if not 0; `meaning` names them, e.g.
  /// "(fu, fv, cu, cv)".
  std::vector<double> get_doubles(const Node& n, std::size_t expected = 0, const std::string& meaning = "") const {
    const std::string want = expected ? std::to_string(expected) + " numbers" + (meaning.empty() ? "" : " " + meaning)
                                      : "numbers";
    if (!n.is_sequence()) fail(n, "is " + n.describe() + ", expected a sequence of " + want);
    if (expected && n.items.size() != expected)
      fail(n, "has " + std::to_string(n.items.size()) + " values, expected " + std::to_string(expected) +
                  (meaning.empty() ? "" : " " + meaning));
    std::vector<double> v;
    for (const Node& it : n.items) v.push_back(get_double(it));
    return v;
  }

  /// A rows x cols matrix written as a sequence of row sequences (Kalibr) or as a map
  /// {rows, cols, data} with data row-major (EuRoC, OpenCV's !!opencv-matrix, whose dt is ignored).
  Eigen::MatrixXd get_matrix(const Node& n, int rows, int cols) const {
    const std::string shape = std::to_string(rows) + "x" + std::to_string(cols);
    Eigen::MatrixXd m(rows, cols);
    if (n.is_map()) {
      const int r = get_int(at(n, "rows")), c = get_int(at(n, "cols"));
      if (r != rows || c != cols)
        fail(n, "is a " + std::to_string(r) + "x" + std::to_string(c) + " matrix, expected " + shape);
      const std::vector<double> d = get_doubles(at(n, "data"), static_cast<std::size_t>(rows * cols),
                                                "(" + shape + ", row-major)");
      for (int i = 0; i < rows; ++i)
        for (int j = 0; j < cols; ++j) m(i, j) = d[static_cast<std::size_t>(i * cols + j)];
      return m;
    }
    if (n.is_sequence() && !n.items.empty() && n.items[0].is_sequence()) {
      if (n.items.size() != static_cast<std::size_t>(rows))
        fail(n, "has " + std::to_string(n.items.size()) + " rows, expected " + std::to_string(rows) + " (" + shape + ")");
      for (int i = 0; i < rows; ++i) {
        const std::vector<double> row = get_doubles(n.items[static_cast<std::size_t>(i)], static_cast<std::size_t>(cols));
        for (int j = 0; j < cols; ++j) m(i, j) = row[static_cast<std::size_t>(j)];
      }
      return m;
    }
    fail(n, "is " + n.describe() + ", expected a " + shape + " matrix (a sequence of rows, or rows/cols/data)");
  }

  /// A 4x4 rigid transform (see check_rigid).
  Eigen::Matrix4d get_rigid_transform(const Node& n) const {
    const Eigen::Matrix4d T = get_matrix(n, 4, 4);
    check_rigid(T, n);
    return T;
  }
  /// Throws unless T's last row is (0, 0, 0, 1) (to 1e-9), its rotation orthonormal
  /// (max |R^T R - I| <= 1e-6) and det R = +1.
  void check_rigid(const Eigen::Matrix4d& T, const Node& n) const {
    const Eigen::RowVector4d last = T.row(3);
    if ((last - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
      fail(n, "is not a rigid transform: last row is [" + detail::fmt_num(last[0]) + ", " + detail::fmt_num(last[1]) +
                  ", " + detail::fmt_num(last[2]) + ", " + detail::fmt_num(last[3]) + "], expected [0, 0, 0, 1]");
    const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
    const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (!(ortho <= 1e-6))
      fail(n, "is not a rigid transform: its rotation is not orthonormal (max |R^T R - I| = " + detail::fmt_num(ortho) +
                  ", tolerance 1e-6)");
    if (R.determinant() < 0) fail(n, "is not a rigid transform: its rotation has determinant -1 (a reflection)");
  }

  /// Parses a whole string as a number (decimal or exponent notation; a leading '+' allowed).
  static bool parse_number(std::string_view t, double& v) {
    if (!t.empty() && t[0] == '+') t.remove_prefix(1);
    if (t.empty()) return false;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    return r.ec == std::errc() && r.ptr == t.data() + t.size();
  }

 private:
  std::string origin_;
  Node root_;
};

}  // namespace yaml

// ============================================================================================
// Calibration results and readers.
// ============================================================================================

/// A camera read from a calibration file, with what the file says about its place and timing.
template <class Camera>
struct CameraCalibration {
  Camera camera;
  std::optional<Eigen::Matrix4d> T_b_c;  ///< camera pose in the body (IMU) frame: p_b = T_b_c p_c, metres
  std::optional<double> rate_hz;         ///< frame rate, Hz
  std::optional<double> td_s;            ///< clock offset, seconds: t_imu = t_cam + td (Kalibr timeshift_cam_imu)
  std::string source;                    ///< the file it was read from
};

/// The calibration file formats the readers below understand.
enum class CalibrationFormat {
  EurocSensor,     ///< EuRoC mav0/camN/sensor.yaml (read_euroc_sensor_yaml)
  KalibrCamchain,  ///< Kalibr camchain / OpenVINS kalibr_imucam_chain.yaml (read_kalibr_camchain)
  VinsCamera,      ///< camodocal / VINS-Mono camera YAML with model_type (read_vins_camera_yaml)
  AirvoStereo,     ///< AirVO stereo YAML with LEFT.K, LEFT.D, distortion_type (read_airvo_stereo_yaml)
};

inline const char* to_string(CalibrationFormat f) {
  switch (f) {
    case CalibrationFormat::EurocSensor: return "EuRoC sensor.yaml";
    case CalibrationFormat::KalibrCamchain: return "Kalibr camchain";
    case CalibrationFormat::VinsCamera: return "camodocal/VINS camera";
    case CalibrationFormat::AirvoStereo: return "AirVO stereo";
  }
  return "?";
}

/// The cameras the readers produce: the double-precision models.
template <class C>
concept CalibratedCamera = std::same_as<C, PinholeRadtan<double>> || std::same_as<C, Equidistant<double>>;

namespace detail {

/// Builds the camera after checking the model and the values; `model_node` is the field that
/// named the model (for the message when it is not Camera's).
/// Throws unless the file's model `found` (named by the field `model_node`) is Camera's.
template <CalibratedCamera Camera>
void check_kind(const yaml::Document& doc, CameraModelKind found, const yaml::Node& model_node) {
  if (found != Camera::kind)
    doc.fail(model_node, "is '" + model_node.value + "' (" + to_string(found) + "), this reader expects " +
                             to_string(Camera::kind) + " (read it as the " + to_string(found) +
                             " model; detect_camera_model tells which)");
}

template <CalibratedCamera Camera>
Camera make_camera(const yaml::Document& doc, CameraModelKind found, const yaml::Node& model_node, int width,
                   int height, const yaml::Node& size_node, const std::vector<double>& intrinsics,
                   const yaml::Node& intrinsics_node, std::vector<double> dist, const yaml::Node& dist_node) {
  check_kind<Camera>(doc, found, model_node);
  if (width <= 0 || height <= 0)
    doc.fail(size_node, "is " + std::to_string(width) + "x" + std::to_string(height) + ", expected a positive image size");
  if (!(intrinsics[0] > 0) || !(intrinsics[1] > 0))
    doc.fail(intrinsics_node, "has focal lengths " + yaml::detail::fmt_num(intrinsics[0]) + ", " +
                                  yaml::detail::fmt_num(intrinsics[1]) + ", expected both > 0 pixels");
  if (Camera::kind == CameraModelKind::PinholeRadtan && dist.size() == 5) {
    if (dist[4] != 0.0)
      doc.fail(dist_node, "has k3 = " + yaml::detail::fmt_num(dist[4]) +
                              "; roft's radial-tangential model has k1, k2, p1, p2 only (k3 must be 0)");
    dist.pop_back();
  }
  const char* names = Camera::kind == CameraModelKind::PinholeRadtan ? "(k1, k2, p1, p2)" : "(k1, k2, k3, k4)";
  if (dist.size() != 4)
    doc.fail(dist_node, "has " + std::to_string(dist.size()) + " values, expected 4 " + names);
  typename Camera::VecP p;
  p << intrinsics[0], intrinsics[1], intrinsics[2], intrinsics[3], dist[0], dist[1], dist[2], dist[3];
  return Camera(width, height, p);
}

/// Two integers [width, height].
inline std::pair<int, int> get_resolution(const yaml::Document& doc, const yaml::Node& n) {
  if (!n.is_sequence() || n.items.size() != 2)
    doc.fail(n, (n.is_sequence() ? "has " + std::to_string(n.items.size()) + " values" : "is " + n.describe()) +
                    ", expected 2 integers (width, height)");
  return {doc.get_int(n.items[0]), doc.get_int(n.items[1])};
}

inline CameraModelKind euroc_kind(const yaml::Document& doc, const yaml::Node& root) {
  const yaml::Node& cm = doc.at(root, "camera_model");
  if (doc.get_string(cm) != "pinhole")
    doc.fail(cm, "is '" + cm.value + "', expected 'pinhole' (the only camera_model of EuRoC's sensor.yaml)");
  const yaml::Node& dm = doc.at(root, "distortion_model");
  const std::string d = doc.get_string(dm);
  if (d == "radial-tangential" || d == "radtan") return CameraModelKind::PinholeRadtan;
  if (d == "equidistant") return CameraModelKind::Equidistant;
  doc.fail(dm, "is '" + d + "', expected 'radial-tangential' or 'equidistant'");
}

template <CalibratedCamera Camera>
CameraCalibration<Camera> read_euroc(const yaml::Document& doc) {
  const yaml::Node& root = doc.root();
  if (const yaml::Node* st = doc.find(root, "sensor_type"); st && doc.get_string(*st) != "camera")
    doc.fail(*st, "is '" + st->value + "', expected 'camera' (is this a camera's sensor.yaml?)");
  const CameraModelKind kind = euroc_kind(doc, root);
  check_kind<Camera>(doc, kind, doc.at(root, "distortion_model"));
  const yaml::Node& res = doc.at(root, "resolution");
  const auto [w, h] = get_resolution(doc, res);
  const yaml::Node& in = doc.at(root, "intrinsics");
  const std::vector<double> intr = doc.get_doubles(in, 4, "(fu, fv, cu, cv)");
  const yaml::Node& dc = doc.at(root, "distortion_coefficients");
  const std::vector<double> dist = doc.get_doubles(dc);
  CameraCalibration<Camera> out{make_camera<Camera>(doc, kind, doc.at(root, "distortion_model"), w, h, res, intr, in,
                                                    dist, dc),
                                doc.get_rigid_transform(doc.at(root, "T_BS")), std::nullopt, std::nullopt, doc.origin()};
  if (const yaml::Node* r = doc.find(root, "rate_hz")) {
    out.rate_hz = doc.get_double(*r);
    if (!(*out.rate_hz > 0)) doc.fail(*r, "is " + r->value + ", expected a positive rate (Hz)");
  }
  return out;
}

inline const yaml::Node& kalibr_camera(const yaml::Document& doc, const std::string& camera) {
  const yaml::Node& root = doc.root();
  if (!root.is_map()) throw Error(doc.origin() + ": expected a map of cameras (cam0, cam1, ...), got " + root.describe());
  if (const yaml::Node* c = root.find(camera)) return *c;
  std::string names;
  for (const auto& [k, v] : root.fields) names += (names.empty() ? "" : ", ") + k;
  throw Error(doc.origin() + ": missing field '" + camera + "' (the file has " + (names.empty() ? "no cameras" : names) + ")");
}

inline CameraModelKind kalibr_kind(const yaml::Document& doc, const yaml::Node& cam) {
  const yaml::Node& cm = doc.at(cam, "camera_model");
  if (doc.get_string(cm) != "pinhole")
    doc.fail(cm, "is '" + cm.value + "', expected 'pinhole' (roft has no omni, ds or eucm model)");
  const yaml::Node& dm = doc.at(cam, "distortion_model");
  const std::string d = doc.get_string(dm);
  if (d == "radtan" || d == "none") return CameraModelKind::PinholeRadtan;
  if (d == "equidistant") return CameraModelKind::Equidistant;
  doc.fail(dm, "is '" + d + "', expected 'radtan', 'equidistant' or 'none' (roft has no 'fov' model)");
}

template <CalibratedCamera Camera>
CameraCalibration<Camera> read_kalibr(const yaml::Document& doc, const std::string& camera) {
  const yaml::Node& cam = kalibr_camera(doc, camera);
  const CameraModelKind kind = kalibr_kind(doc, cam);
  const yaml::Node& dm = doc.at(cam, "distortion_model");
  check_kind<Camera>(doc, kind, dm);
  const yaml::Node& res = doc.at(cam, "resolution");
  const auto [w, h] = get_resolution(doc, res);
  const yaml::Node& in = doc.at(cam, "intrinsics");
  const std::vector<double> intr = doc.get_doubles(in, 4, "(fu, fv, pu, pv)");
  std::vector<double> dist(4, 0.0);
  const yaml::Node* dc = doc.find(cam, "distortion_coeffs");
  if (dm.value == "none") {
    if (dc && !(dc->is_sequence() && dc->items.empty())) {
      dist = doc.get_doubles(*dc);
      for (double d : dist)
        if (d != 0.0) doc.fail(*dc, "is not zero, but distortion_model is 'none'");
    }
    dist.assign(4, 0.0);
  } else {
    dist = doc.get_doubles(doc.at(cam, "distortion_coeffs"));
  }
  CameraCalibration<Camera> out{make_camera<Camera>(doc, kind, dm, w, h, res, intr, in, dist, dc ? *dc : dm),
                                std::nullopt, std::nullopt, std::nullopt, doc.origin()};
  // Kalibr writes T_cam_imu (IMU -> camera: p_c = T_cam_imu p_imu); OpenVINS' copies write
  // T_imu_cam (camera -> IMU, p_imu = T_imu_cam p_c). T_b_c is the latter.
  const yaml::Node* t_ci = doc.find(cam, "T_cam_imu");
  const yaml::Node* t_ic = doc.find(cam, "T_imu_cam");
  if (t_ci) {
    Eigen::Matrix4d T = doc.get_rigid_transform(*t_ci).inverse();
    T.row(3) << 0, 0, 0, 1;  // exact (the inverse may write -0)
    out.T_b_c = T;
  }
  if (t_ic) {
    const Eigen::Matrix4d T = doc.get_rigid_transform(*t_ic);
    if (out.T_b_c) {
      double d = 0;  // max |T - T_b_c| (a plain loop: GCC 12 warns falsely on Eigen's AVX-512 max reduction)
      for (int i = 0; i < 16; ++i) d = std::max(d, std::abs(T.data()[i] - out.T_b_c->data()[i]));
      if (d > 1e-6)
        doc.fail(*t_ic, "is not the inverse of T_cam_imu (they differ by " + yaml::detail::fmt_num(d) +
                            ", tolerance 1e-6)");
    }
    out.T_b_c = T;
  }
  if (const yaml::Node* ts = doc.find(cam, "timeshift_cam_imu")) out.td_s = doc.get_double(*ts);
  return out;
}

inline CameraModelKind vins_kind(const yaml::Document& doc) {
  const yaml::Node& mt = doc.at(doc.root(), "model_type");
  const std::string m = doc.get_string(mt);
  if (m == "PINHOLE") return CameraModelKind::PinholeRadtan;
  if (m == "KANNALA_BRANDT") return CameraModelKind::Equidistant;
  doc.fail(mt, "is '" + m + "', expected 'PINHOLE' or 'KANNALA_BRANDT' (roft has no MEI or SCARAMUZZA model)");
}

template <CalibratedCamera Camera>
CameraCalibration<Camera> read_vins(const yaml::Document& doc) {
  const yaml::Node& root = doc.root();
  const CameraModelKind kind = vins_kind(doc);
  const yaml::Node& mt = doc.at(root, "model_type");
  check_kind<Camera>(doc, kind, mt);
  const yaml::Node& wn = doc.at(root, "image_width");
  const int w = doc.get_int(wn), h = doc.get_int(doc.at(root, "image_height"));
  const auto get = [&](const yaml::Node& m, const char* k) { return doc.get_double(doc.at(m, k)); };
  std::vector<double> intr, dist;
  const yaml::Node& proj = doc.at(root, "projection_parameters");
  const yaml::Node* dist_node = &proj;
  if (kind == CameraModelKind::PinholeRadtan) {
    intr = {get(proj, "fx"), get(proj, "fy"), get(proj, "cx"), get(proj, "cy")};
    const yaml::Node& d = doc.at(root, "distortion_parameters");
    dist = {get(d, "k1"), get(d, "k2"), get(d, "p1"), get(d, "p2")};
    dist_node = &d;
  } else {  // camodocal's k2..k5 multiply θ³..θ⁹: OpenCV's k1..k4
    intr = {get(proj, "mu"), get(proj, "mv"), get(proj, "u0"), get(proj, "v0")};
    dist = {get(proj, "k2"), get(proj, "k3"), get(proj, "k4"), get(proj, "k5")};
  }
  return {make_camera<Camera>(doc, kind, mt, w, h, wn, intr, proj, dist, *dist_node), std::nullopt, std::nullopt,
          std::nullopt, doc.origin()};
}

inline CameraModelKind airvo_kind(const yaml::Document& doc) {
  const yaml::Node& dt = doc.at(doc.root(), "distortion_type");
  const int t = doc.get_int(dt);
  if (t == 0) return CameraModelKind::PinholeRadtan;
  if (t == 1) return CameraModelKind::Equidistant;
  doc.fail(dt, "is " + std::to_string(t) + ", expected 0 (radial-tangential) or 1 (equidistant)");
}

template <CalibratedCamera Camera>
CameraCalibration<Camera> read_airvo(const yaml::Document& doc, const std::string& side) {
  if (side != "LEFT" && side != "RIGHT")
    throw Error(doc.origin() + ": camera '" + side + "' requested, expected 'LEFT' or 'RIGHT'");
  const yaml::Node& root = doc.root();
  const CameraModelKind kind = airvo_kind(doc);
  const yaml::Node& dt = doc.at(root, "distortion_type");
  check_kind<Camera>(doc, kind, dt);
  const yaml::Node& wn = doc.at(root, "image_width");
  const int w = doc.get_int(wn), h = doc.get_int(doc.at(root, "image_height"));
  const yaml::Node& kn = doc.at(root, side + ".K");
  const Eigen::Matrix3d K = doc.get_matrix(kn, 3, 3);
  if (K(0, 1) != 0.0) doc.fail(kn, "has skew K[0][1] = " + yaml::detail::fmt_num(K(0, 1)) + "; roft's models have none");
  if (K(1, 0) != 0.0 || K(2, 0) != 0.0 || K(2, 1) != 0.0 || K(2, 2) != 1.0)
    doc.fail(kn, "is not a camera matrix [fx 0 cx; 0 fy cy; 0 0 1]");
  const yaml::Node& dn = doc.at(root, side + ".D");
  std::vector<double> dist;
  if (dn.is_map()) {
    const int r = doc.get_int(doc.at(dn, "rows")), c = doc.get_int(doc.at(dn, "cols"));
    if (r != 1 && c != 1) doc.fail(dn, "is a " + std::to_string(r) + "x" + std::to_string(c) + " matrix, expected a vector");
    const Eigen::MatrixXd D = doc.get_matrix(dn, r, c);
    dist.assign(D.data(), D.data() + D.size());
  } else {
    dist = doc.get_doubles(dn);
  }
  return {make_camera<Camera>(doc, kind, dt, w, h, wn, {K(0, 0), K(1, 1), K(0, 2), K(1, 2)}, kn, dist, dn),
          std::nullopt, std::nullopt, std::nullopt, doc.origin()};
}

inline CalibrationFormat detect_format(const yaml::Document& doc) {
  const yaml::Node& root = doc.root();
  if (root.is_map()) {
    if (root.find("model_type")) return CalibrationFormat::VinsCamera;
    if (root.find("distortion_type") && (root.find("LEFT.K") || root.find("RIGHT.K")))
      return CalibrationFormat::AirvoStereo;
    if (root.find("T_BS") || root.find("distortion_coefficients")) return CalibrationFormat::EurocSensor;
    bool kalibr = !root.fields.empty();
    for (const auto& [k, v] : root.fields) kalibr = kalibr && v.is_map() && v.find("intrinsics") && v.find("camera_model");
    if (kalibr) return CalibrationFormat::KalibrCamchain;
    if (root.find("cam0_calib"))
      throw Error(doc.origin() + ": a VINS-Fusion config, not a camera calibration: its camera is the file named by "
                                 "'cam0_calib' (see roft::io::read_uma_vi_profile)");
  }
  throw Error(doc.origin() + ": not a camera calibration roft knows (EuRoC sensor.yaml with T_BS, Kalibr camchain "
                             "with cam0.intrinsics, camodocal/VINS camera with model_type, AirVO stereo with LEFT.K)");
}

}  // namespace detail

/// EuRoC mav0/camN/sensor.yaml: T_BS {rows, cols, data} (the camera in the body frame, T_b_c),
/// rate_hz, resolution [w, h], camera_model pinhole, intrinsics [fu, fv, cu, cv],
/// distortion_model radial-tangential | equidistant, distortion_coefficients (4).
template <CalibratedCamera Camera = PinholeRadtan<double>>
CameraCalibration<Camera> read_euroc_sensor_yaml(const std::string& path) {
  return detail::read_euroc<Camera>(yaml::Document::read(path));
}

/// Kalibr camchain (or OpenVINS' kalibr_imucam_chain.yaml), camera `camera` ("cam0", ...):
/// camera_model pinhole, distortion_model radtan | equidistant | none, intrinsics [fu, fv, pu, pv],
/// distortion_coeffs, resolution [w, h], T_cam_imu (IMU -> camera: T_b_c is its inverse) or
/// T_imu_cam (= T_b_c), optional timeshift_cam_imu (td_s). No T is fine (T_b_c empty).
template <CalibratedCamera Camera = PinholeRadtan<double>>
CameraCalibration<Camera> read_kalibr_camchain(const std::string& path, const std::string& camera = "cam0") {
  return detail::read_kalibr<Camera>(yaml::Document::read(path), camera);
}

/// camodocal / VINS-Mono camera YAML: model_type PINHOLE (distortion_parameters k1 k2 p1 p2,
/// projection_parameters fx fy cx cy) or KANNALA_BRANDT (projection_parameters k2 k3 k4 k5
/// mu mv u0 v0), image_width, image_height. No extrinsics (T_b_c empty).
template <CalibratedCamera Camera = PinholeRadtan<double>>
CameraCalibration<Camera> read_vins_camera_yaml(const std::string& path) {
  return detail::read_vins<Camera>(yaml::Document::read(path));
}

/// AirVO stereo YAML, camera `side` ("LEFT" or "RIGHT"): SIDE.K (3x3), SIDE.D (4 values),
/// distortion_type 0 (radial-tangential) or 1 (equidistant), image_width, image_height. The
/// rectification (SIDE.R, SIDE.P) is not read; no extrinsics (T_b_c empty).
template <CalibratedCamera Camera = Equidistant<double>>
CameraCalibration<Camera> read_airvo_stereo_yaml(const std::string& path, const std::string& side = "LEFT") {
  return detail::read_airvo<Camera>(yaml::Document::read(path), side);
}

/// Which of the formats above `path` is (throws if none).
inline CalibrationFormat detect_calibration_format(const std::string& path) {
  return detail::detect_format(yaml::Document::read(path));
}

/// Which camera model `path` describes, in any of the formats above; `camera` names the camera
/// of a Kalibr camchain ("cam0" if empty) and is ignored otherwise.
inline CameraModelKind detect_camera_model(const std::string& path, const std::string& camera = "") {
  const yaml::Document doc = yaml::Document::read(path);
  switch (detail::detect_format(doc)) {
    case CalibrationFormat::EurocSensor: return detail::euroc_kind(doc, doc.root());
    case CalibrationFormat::KalibrCamchain:
      return detail::kalibr_kind(doc, detail::kalibr_camera(doc, camera.empty() ? "cam0" : camera));
    case CalibrationFormat::VinsCamera: return detail::vins_kind(doc);
    case CalibrationFormat::AirvoStereo: return detail::airvo_kind(doc);
  }
  throw Error(path + ": unknown calibration format");
}

/// Reads `path` in whichever format it is, as model Camera (throws if the file has another);
/// `camera`: the Kalibr camera ("cam0" if empty) or the AirVO side ("LEFT" if empty).
template <CalibratedCamera Camera>
CameraCalibration<Camera> read_camera_calibration(const std::string& path, const std::string& camera = "") {
  const yaml::Document doc = yaml::Document::read(path);
  switch (detail::detect_format(doc)) {
    case CalibrationFormat::EurocSensor: return detail::read_euroc<Camera>(doc);
    case CalibrationFormat::KalibrCamchain: return detail::read_kalibr<Camera>(doc, camera.empty() ? "cam0" : camera);
    case CalibrationFormat::VinsCamera: return detail::read_vins<Camera>(doc);
    case CalibrationFormat::AirvoStereo: return detail::read_airvo<Camera>(doc, camera.empty() ? "LEFT" : camera);
  }
  throw Error(path + ": unknown calibration format");
}

/// Run-time dispatch to compile-time models: reads `path` with the model it describes and
/// calls f(CameraCalibration<PinholeRadtan<double>>) or f(CameraCalibration<Equidistant<double>>);
/// returns what f returns (both calls must return the same type).
template <class F>
decltype(auto) visit_camera_calibration(const std::string& path, const std::string& camera, F&& f) {
  if (detect_camera_model(path, camera) == CameraModelKind::PinholeRadtan)
    return std::forward<F>(f)(read_camera_calibration<PinholeRadtan<double>>(path, camera));
  return std::forward<F>(f)(read_camera_calibration<Equidistant<double>>(path, camera));
}

}  // namespace roft::camera
