// roft/io/internal/yaml.hpp — the YAML files roft reads (calibrations, VINS configs), through
// yaml-cpp, as a tree of Node whose accessors (Document) name the file, the field and the line.
//
// Not for users: io/calibration.hpp, io/vins_config.hpp and io/uma_vi.hpp are the interface.
//
// yaml-cpp 0.7 (Debian's libyaml-cpp-dev) reads YAML 1.2, with four additions made here:
//  * OpenCV's "%YAML:1.0" first line (cv::FileStorage writes it; yaml-cpp rejects the colon) is
//    blanked before parsing, keeping the line numbers.
//  * The tree is built from yaml-cpp's parser events (YAML::Parser, an EventHandler), not through
//    YAML::Load/LoadAll: on a stray ',' after a document (",", "- 1\n,") LoadAll never returns and
//    Load drops the rest silently (found by fuzz target calibration).
//  * What yaml-cpp accepts silently and roft refuses: a second document ("---" after content) or
//    content after the first document, a key given twice in one map, a key that is not a scalar, a
//    quoted scalar without its closing quote (yaml-cpp 0.7 reads it to the end of the file), nesting
//    deeper than kMaxDepth and documents that expand to more than kMaxNodes nodes through aliases
//    (an "alias bomb").
//  * Kalibr's block sequences written at their key's indentation, anchors and aliases, block
//    scalars and flow collections over several lines are YAML and read as such.
// Measured before the switch from roft's own YAML-subset parser (issue 20): all 37 YAML files of the
// project and of the source material (EuRoC, Kalibr, camodocal/VINS-Mono/VINS-Fusion, AirVO,
// UMA-VI) gave the same tree, key order, values and quotedness included (docs/architecture.md).
//
// Every error is a roft::Error naming the file and line, e.g.
//   /path/sensor.yaml:20: YAML: end of sequence flow not found
// and the accessors' errors the field as a dotted path from the root ("cam0.intrinsics[1]"):
//   /path/sensor.yaml: field 'intrinsics' has 3 values, expected 4 (fu, fv, cu, cv) (line 17)
#pragma once

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <Eigen/LU>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "roft/core/error.hpp"

namespace roft::io::internal::yaml {

/// One node of a YAML document.
struct Node {
  enum class Kind { Null, Scalar, Sequence, Map };
  Kind kind = Kind::Null;
  std::string value;   ///< Scalar: its text, quotes and escapes resolved
  bool quoted = false; ///< Scalar: written in quotes (so a string, never a number)
  std::string tag;     ///< an explicit tag as yaml-cpp gives it ("tag:yaml.org,2002:opencv-matrix" for !!opencv-matrix), else empty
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


inline std::string fmt_num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

/// Deepest nesting of collections read (yaml-cpp's own guard stops at 2000).
inline constexpr int kMaxDepth = 256;
/// Most nodes a document may expand to (aliases included): calibrations have a few hundred.
inline constexpr std::size_t kMaxNodes = 1'000'000;

namespace detail {

/// "<origin>:<line>: YAML: <what>" (no line if unknown).
[[noreturn]] inline void fail_at(const std::string& origin, int line, const std::string& what) {
  throw Error(origin + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": YAML: " + what);
}

/// OpenCV's "%YAML:1.0" first line, blanked (its newline kept, so line numbers stay), after a
/// UTF-8 byte order mark if there is one.
inline std::string without_opencv_directive(std::string_view text) {
  std::string s(text);
  const std::size_t start = s.rfind("\xEF\xBB\xBF", 0) == 0 ? 3 : 0;
  if (s.compare(start, 6, "%YAML:") == 0) s.erase(start, std::min(s.find('\n', start), s.size()) - start);
  return s;
}

/// Throws unless the quoted scalar that starts at byte `pos` of `text` has its closing quote.
inline void check_closing_quote(std::string_view text, std::ptrdiff_t pos, const std::string& origin, int line) {
  if (pos < 0 || static_cast<std::size_t>(pos) >= text.size()) return;
  const char q = text[static_cast<std::size_t>(pos)];
  if (q != '"' && q != '\'') return;  // a block scalar or an explicit tag
  for (std::size_t i = static_cast<std::size_t>(pos) + 1; i < text.size(); ++i) {
    if (q == '"' && text[i] == '\\') {
      ++i;
    } else if (text[i] == q) {
      if (q == '\'' && i + 1 < text.size() && text[i + 1] == '\'') {
        ++i;  // '' inside single quotes
        continue;
      }
      return;
    }
  }
  fail_at(origin, line, "unterminated quoted string");
}

/// The line of the last "---" marker at or before line `line` (1-based; 0: anywhere), else `line`.
inline int marker_line(std::string_view text, int line) {
  int found = 0, n = 1;
  for (std::size_t i = 0; i < text.size() && (line <= 0 || n <= line); ++n) {
    if (text.substr(i, 3) == "---") found = n;
    const std::size_t e = text.find('\n', i);
    if (e == std::string_view::npos) break;
    i = e + 1;
  }
  return found ? found : line;
}

/// Builds the Node tree from yaml-cpp's parser events (not YAML::Node: yaml-cpp 0.7's LoadAll never
/// returns on a stray ',' after a document, and Load drops what follows it silently), with the checks
/// of the file comment.
class TreeBuilder final : public YAML::EventHandler {
 public:
  TreeBuilder(std::string_view text, const std::string& origin) : text_(text), origin_(origin) {}

  /// The document's root (Null for an empty document).
  Node take_root() { return std::move(root_); }

  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    Node n = start(mark);
    n.kind = Node::Kind::Null;
    if (!stack_.empty() && stack_.back().node.is_map() && stack_.back().has_key)
      n.line = stack_.back().key_line;  // yaml-cpp marks an empty value at the next token
    finish(std::move(n), anchor);
  }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    const auto it = anchors_.find(anchor);
    if (it == anchors_.end()) fail_at(origin_, mark.line + 1, "an alias of an anchor not yet complete (a node containing itself)");
    count(it->second.size, mark);  // the copy's nodes, its root included
    Node n = it->second.node;
    rename(n, name_here());
    finish(std::move(n), YAML::NullAnchor);
  }
  void OnScalar(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor, const std::string& value) override {
    Node n = start(mark);
    n.kind = Node::Kind::Scalar;
    n.value = value;
    n.quoted = tag == "!";
    if (tag != "?" && tag != "!") n.tag = tag;
    if (n.quoted) check_closing_quote(text_, mark.pos, origin_, n.line);
    finish(std::move(n), anchor);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value) override {
    open(mark, tag, anchor, Node::Kind::Sequence);
  }
  void OnSequenceEnd() override { close(); }
  void OnMapStart(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor, YAML::EmitterStyle::value) override {
    open(mark, tag, anchor, Node::Kind::Map);
  }
  void OnMapEnd() override { close(); }

 private:
  struct Open {
    Node node;
    YAML::anchor_t anchor = YAML::NullAnchor;
    bool has_key = false;  ///< a map: its next node is the value of `key`
    std::string key;
    int key_line = 0;
  };
  struct Anchored {
    Node node;
    std::size_t size = 0;  ///< nodes in it
  };

  static std::string field_name(const std::string& map, const std::string& key) { return map.empty() ? key : map + "." + key; }
  static std::string item_name(const std::string& seq, std::size_t i) { return seq + "[" + std::to_string(i) + "]"; }
  /// The name of the node that comes next: a map's value, a sequence's item, the root; empty for a key.
  std::string name_here() const {
    if (stack_.empty()) return "";
    const Open& p = stack_.back();
    if (p.node.is_sequence()) return item_name(p.node.name, p.node.items.size());
    return p.has_key ? field_name(p.node.name, p.key) : "";
  }
  /// A new node at `mark`, named for where it goes.
  Node start(const YAML::Mark& mark) {
    count(1, mark);
    Node n;
    n.line = mark.line + 1;
    n.name = name_here();
    return n;
  }
  void open(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor, Node::Kind kind) {
    if (!stack_.empty() && stack_.back().node.is_map() && !stack_.back().has_key)
      fail_at(origin_, mark.line + 1, "a key that is not a scalar" + in(stack_.back().node));
    if (stack_.size() >= static_cast<std::size_t>(kMaxDepth))
      fail_at(origin_, mark.line + 1, "nesting deeper than " + std::to_string(kMaxDepth) + " levels");
    Open o;
    o.node = start(mark);
    o.node.kind = kind;
    if (tag != "?" && tag != "!") o.node.tag = tag;
    o.anchor = anchor;
    stack_.push_back(std::move(o));
  }
  void close() {
    Open o = std::move(stack_.back());
    stack_.pop_back();
    finish(std::move(o.node), o.anchor);
  }
  /// Places a complete node: the root, a sequence's item, a map's key or its value.
  void finish(Node n, YAML::anchor_t anchor) {
    if (anchor != YAML::NullAnchor) anchors_[anchor] = Anchored{n, size_of(n)};
    if (stack_.empty()) {
      root_ = std::move(n);
      return;
    }
    Open& p = stack_.back();
    if (p.node.is_sequence()) {
      p.node.items.push_back(std::move(n));
    } else if (!p.has_key) {
      if (!n.is_scalar()) fail_at(origin_, n.line, "a key that is not a scalar" + in(p.node));
      if (p.node.find(n.value)) fail_at(origin_, n.line, "duplicate key '" + n.value + "'" + in(p.node));
      p.key = n.value;
      p.key_line = n.line;
      p.has_key = true;
    } else {
      p.node.fields.push_back(Node::Field{std::move(p.key), std::move(n)});
      p.has_key = false;
    }
  }
  static std::string in(const Node& m) { return m.name.empty() ? "" : " in '" + m.name + "'"; }
  void count(std::size_t k, const YAML::Mark& mark) {
    nodes_ += k;
    if (nodes_ > kMaxNodes)
      fail_at(origin_, mark.line + 1, "the document expands to more than " + std::to_string(kMaxNodes) +
                                          " nodes (aliases of aliases?)");
  }
  static std::size_t size_of(const Node& n) {
    std::size_t s = 1;
    for (const Node& i : n.items) s += size_of(i);
    for (const auto& f : n.fields) s += size_of(f.value);
    return s;
  }
  static void rename(Node& n, const std::string& name) {
    n.name = name;
    for (std::size_t i = 0; i < n.items.size(); ++i) rename(n.items[i], item_name(name, i));
    for (auto& f : n.fields) rename(f.value, field_name(name, f.key));
  }

  std::string_view text_;
  const std::string& origin_;
  std::vector<Open> stack_;
  Node root_;
  std::map<YAML::anchor_t, Anchored> anchors_;
  std::size_t nodes_ = 0;
};

/// Counts a document's events and nothing else (what follows the first document).
struct EventSink final : YAML::EventHandler {
  int line = 0;  ///< where the document starts, 1-based
  void OnDocumentStart(const YAML::Mark& m) override { line = m.line + 1; }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

}  // namespace detail

/// Parses YAML text (see the file comment) into a Node tree; `origin` names it in messages.
inline Node parse_tree(std::string_view text, const std::string& origin) {
  const std::string source = detail::without_opencv_directive(text);
  std::istringstream in(source);
  detail::TreeBuilder builder(source, origin);
  try {
    YAML::Parser parser(in);
    if (!parser.HandleNextDocument(builder)) return Node{};  // no document
    detail::EventSink rest;
    if (parser.HandleNextDocument(rest))
      detail::fail_at(origin, detail::marker_line(source, rest.line),
                      "a second document ('---'), or content after the first that is not part of it; roft reads "
                      "single-document files");
  } catch (const YAML::DeepRecursion& e) {
    detail::fail_at(origin, e.mark.line + 1, "nesting deeper than yaml-cpp's limit (" + std::to_string(e.depth()) + " levels)");
  } catch (const YAML::Exception& e) {
    detail::fail_at(origin, e.mark.is_null() ? 0 : e.mark.line + 1, e.msg);
  }
  return builder.take_root();
}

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
    d.root_ = parse_tree(text, origin);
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
      fail(n, "is not a rigid transform: last row is [" + fmt_num(last[0]) + ", " + fmt_num(last[1]) +
                  ", " + fmt_num(last[2]) + ", " + fmt_num(last[3]) + "], expected [0, 0, 0, 1]");
    const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
    const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (!(ortho <= 1e-6))
      fail(n, "is not a rigid transform: its rotation is not orthonormal (max |R^T R - I| = " + fmt_num(ortho) +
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

}  // namespace roft::io::internal::yaml
