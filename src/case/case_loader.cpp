/// \file case_loader.cpp
/// \brief Strict YAML case loading (see include/cpm/case/case_loader.hpp and cases/README.md).
///
/// Pipeline: bytes -> checks (size, UTF-8, control characters) -> yaml-cpp parse -> our own plain
/// tree (limits on depth / node count, duplicate and non-scalar keys rejected, every node tagged
/// with its origin: the file or the N-th override) -> `-set` overrides -> schema validation into
/// CaseSpec, collecting every error -> to_yaml for the resolved case.
///
/// Nothing here throws out of the public functions; yaml-cpp is only used for parsing.

#include <cpm/case/case_loader.hpp>
#include <cpm/case/flume_geometry.hpp>

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <new>
#include <sstream>
#include <unordered_set>
#include <utility>

namespace cpm::casefile {
namespace {

constexpr std::size_t kMaxBytes = std::size_t(4) << 20; // 4 MiB
constexpr int kMaxDepth = 64;                           // nesting levels of the case tree
constexpr std::size_t kMaxNodes = 1000000;              // after alias expansion
constexpr std::size_t kMaxErrors = 100;                 // further errors are counted only
constexpr std::size_t npos = std::string::npos;

// ------------------------------------------------------------------------------------------------
// Text helpers

/// Offset of the first byte that is not part of a valid (strict) UTF-8 sequence, or npos.
std::size_t utf8_invalid_offset(const std::string &s) {
  const std::size_t n = s.size();
  std::size_t i = 0;
  while (i < n) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      ++i;
      continue;
    }
    std::size_t len;
    std::uint32_t cp;
    if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
      cp = c & 0x1Fu;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      cp = c & 0x0Fu;
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      cp = c & 0x07u;
    } else {
      return i;
    }
    if (i + len > n) return i;
    for (std::size_t k = 1; k < len; ++k) {
      const unsigned char d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xC0) != 0x80) return i;
      cp = (cp << 6) | (d & 0x3Fu);
    }
    if (len == 3 && (cp < 0x800 || (cp >= 0xD800 && cp <= 0xDFFF))) return i;
    if (len == 4 && (cp < 0x10000 || cp > 0x10FFFF)) return i;
    i += len;
  }
  return npos;
}

/// A value made safe for an error message: control characters escaped, long text cut.
std::string show(const std::string &s, std::size_t max = 60) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (out.size() >= max && (c & 0xC0) != 0x80) {
      out += "...";
      break;
    }
    if (c < 0x20 || c == 0x7F) {
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02X", static_cast<unsigned>(c));
      out += b;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

std::string fmt(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

std::string fmt_point(const Point &p) { return "[" + fmt(p[0]) + ", " + fmt(p[1]) + "]"; }

std::string join_list(const std::vector<std::string> &v) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) out += ", ";
    out += v[i];
  }
  return out;
}

std::string join_path(const std::string &path, const std::string &key) {
  return path.empty() ? key : path + "." + key;
}

std::string join_path(const std::string &path, std::size_t index) { return join_path(path, std::to_string(index)); }

bool has_control(const std::string &s, bool allow_newline_tab) {
  for (const char ch : s) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (allow_newline_tab && (c == '\n' || c == '\t')) continue;
    if (c < 0x20 || c == 0x7F) return true;
  }
  return false;
}

bool matches_charset(const std::string &s, const char *extra) {
  if (s.empty()) return false;
  for (const char c : s) {
    const bool alnum = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
    if (!alnum && std::strchr(extra, c) == nullptr) return false;
  }
  return true;
}

// ------------------------------------------------------------------------------------------------
// Number parsing

enum class NumStatus { ok, not_a_number, not_finite, out_of_range };

/// Strict decimal floating point: [+-]? (d+ [. d*]? | . d+) ([eE] [+-]? d+)?
NumStatus parse_double(const std::string &s, double *out) {
  std::size_t i = 0;
  const std::size_t n = s.size();
  if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
  const std::size_t mant = i;
  std::size_t digits = 0;
  while (i < n && s[i] >= '0' && s[i] <= '9') ++i, ++digits;
  if (i < n && s[i] == '.') {
    ++i;
    while (i < n && s[i] >= '0' && s[i] <= '9') ++i, ++digits;
  }
  if (digits == 0) {
    std::string low;
    for (std::size_t k = mant; k < n; ++k) low += static_cast<char>(std::tolower(static_cast<unsigned char>(s[k])));
    if (low == ".inf" || low == "inf" || low == "infinity" || low == ".nan" || low == "nan") return NumStatus::not_finite;
    return NumStatus::not_a_number;
  }
  if (i < n && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
    std::size_t ed = 0;
    while (i < n && s[i] >= '0' && s[i] <= '9') ++i, ++ed;
    if (ed == 0) return NumStatus::not_a_number;
  }
  if (i != n) return NumStatus::not_a_number;
  const char *first = s.data();
  const char *last = s.data() + n;
  if (*first == '+') ++first;
  double v = 0.0;
  const auto r = std::from_chars(first, last, v, std::chars_format::general);
  if (r.ec == std::errc::result_out_of_range) return NumStatus::out_of_range;
  if (r.ec != std::errc() || r.ptr != last) return NumStatus::not_a_number;
  if (!std::isfinite(v)) return NumStatus::out_of_range;
  *out = v;
  return NumStatus::ok;
}

/// Strict integer: [+-]? d+
bool parse_integer(const std::string &s, long long *out, bool *overflow) {
  *overflow = false;
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  if (i == s.size()) return false;
  for (std::size_t k = i; k < s.size(); ++k)
    if (s[k] < '0' || s[k] > '9') return false;
  const char *first = s.data() + (s[0] == '+' ? 1 : 0);
  long long v = 0;
  const auto r = std::from_chars(first, s.data() + s.size(), v);
  if (r.ec == std::errc::result_out_of_range) {
    *overflow = true;
    return false;
  }
  if (r.ec != std::errc() || r.ptr != s.data() + s.size()) return false;
  *out = v;
  return true;
}

std::string num_text(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char b[64];
  const auto r = std::to_chars(b, b + sizeof b, v);
  if (r.ec != std::errc()) {
    std::snprintf(b, sizeof b, "%.17g", v);
    return b;
  }
  return std::string(b, r.ptr);
}

// ------------------------------------------------------------------------------------------------
// Error collection

struct Reporter {
  std::string file;
  const std::vector<std::string> *overrides = nullptr;
  std::vector<std::string> errors;
  std::size_t dropped = 0;

  std::string prefix(int origin) const {
    if (origin >= 0 && overrides && static_cast<std::size_t>(origin) < overrides->size())
      return "-set " + show((*overrides)[origin], 200);
    return file;
  }
  void at(int origin, const std::string &path, const std::string &msg) {
    if (errors.size() >= kMaxErrors) {
      ++dropped;
      return;
    }
    errors.push_back(prefix(origin) + ": " + (path.empty() ? std::string() : show(path, 200) + ": ") + msg);
  }
  void finish() {
    if (dropped) errors.push_back(file + ": ... and " + std::to_string(dropped) + " more errors not shown");
    dropped = 0;
  }
};

// ------------------------------------------------------------------------------------------------
// Our own YAML tree (value semantics, no aliases, origin per node)

struct Node {
  enum class Kind { null, scalar, seq, map } kind = Kind::null;
  std::string text;                 ///< scalar
  std::vector<Node> items;          ///< seq
  std::vector<std::string> keys;    ///< map keys (unique)
  std::vector<Node> values;         ///< map values, parallel to keys
  int origin = -1;                  ///< -1: the file, >= 0: index of the override

  const Node *find(const std::string &key) const {
    for (std::size_t i = 0; i < keys.size(); ++i)
      if (keys[i] == key) return &values[i];
    return nullptr;
  }
  Node *find(const std::string &key) {
    for (std::size_t i = 0; i < keys.size(); ++i)
      if (keys[i] == key) return &values[i];
    return nullptr;
  }
};

std::string describe(const Node &n) {
  switch (n.kind) {
  case Node::Kind::null: return "nothing (null)";
  case Node::Kind::scalar: return "'" + show(n.text) + "'";
  case Node::Kind::seq: return "a list";
  case Node::Kind::map: return "a mapping";
  }
  return "?";
}

class TreeBuilder {
public:
  TreeBuilder(Reporter &r, int origin) : R_(r), origin_(origin) {}
  bool failed() const { return failed_; }

  void build(const YAML::Node &in, Node &out, const std::string &path, int depth) {
    out.origin = origin_;
    if (failed_) return;
    if (++count_ > kMaxNodes) {
      R_.at(origin_, path, "document too large (more than " + std::to_string(kMaxNodes) + " values, check for alias loops)");
      failed_ = true;
      return;
    }
    if (depth > kMaxDepth) {
      R_.at(origin_, path, "nested too deeply (more than " + std::to_string(kMaxDepth) + " levels, check for alias loops)");
      failed_ = true;
      return;
    }
    switch (in.Type()) {
    case YAML::NodeType::Scalar:
      out.kind = Node::Kind::scalar;
      out.text = in.Scalar();
      break;
    case YAML::NodeType::Sequence: {
      out.kind = Node::Kind::seq;
      std::size_t i = 0;
      for (auto it = in.begin(); it != in.end() && !failed_; ++it, ++i) {
        const YAML::Node item = *it;
        out.items.emplace_back();
        build(item, out.items.back(), join_path(path, i), depth + 1);
      }
      break;
    }
    case YAML::NodeType::Map: {
      out.kind = Node::Kind::map;
      std::unordered_set<std::string> seen;
      for (auto it = in.begin(); it != in.end() && !failed_; ++it) {
        const YAML::Node k = it->first;
        const YAML::Node val = it->second;
        if (!k.IsScalar()) {
          R_.at(origin_, path, k.IsNull() ? "empty (null) key" : "keys must be plain names, got a " +
                                                                     std::string(k.IsMap() ? "mapping" : "list") + " as key");
          continue;
        }
        const std::string key = k.Scalar();
        if (key.empty()) {
          R_.at(origin_, path, "empty key");
          continue;
        }
        if (!seen.insert(key).second) {
          R_.at(origin_, join_path(path, key), "duplicate key");
          continue;
        }
        out.keys.push_back(key);
        out.values.emplace_back();
        build(val, out.values.back(), join_path(path, key), depth + 1);
      }
      break;
    }
    default:
      out.kind = Node::Kind::null;
      break;
    }
  }

private:
  Reporter &R_;
  int origin_;
  std::size_t count_ = 0;
  bool failed_ = false;
};

/// Ignores every event: used to count the documents in a stream.
struct IgnoreEvents : YAML::EventHandler {
  void OnDocumentStart(const YAML::Mark &) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark &, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark &, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark &, const std::string &, YAML::anchor_t, const std::string &) override {}
  void OnSequenceStart(const YAML::Mark &, const std::string &, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark &, const std::string &, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

/// Parses the first YAML document of `text` into *doc and counts the documents (0, 1 or 2 meaning
/// "more than one"). On a syntax error reports it and returns false.
///
/// YAML::LoadAll is not used on purpose: in yaml-cpp 0.7 it loops forever on some malformed input
/// (e.g. a lone ','; jbeder/yaml-cpp#1040, fixed upstream by #1319). Each HandleNextDocument call
/// terminates, so the documents are counted with at most two calls.
bool parse_yaml(const std::string &text, Reporter &R, int origin, const std::string &what_prefix, YAML::Node *doc,
                int *ndocs) {
  try {
    *doc = YAML::Load(text);
    std::istringstream in(text);
    YAML::Parser parser(in);
    IgnoreEvents ignore;
    int k = 0;
    while (k < 2 && parser.HandleNextDocument(ignore)) ++k;
    *ndocs = k;
    return true;
  } catch (const YAML::ParserException &e) {
    std::string where;
    if (e.mark.line >= 0 && e.mark.column >= 0)
      where = "line " + std::to_string(e.mark.line + 1) + ", column " + std::to_string(e.mark.column + 1) + ": ";
    R.at(origin, what_prefix, where + "YAML syntax error: " + show(e.msg, 200));
  } catch (const YAML::Exception &e) {
    R.at(origin, what_prefix, std::string("YAML error: ") + show(e.what(), 200));
  }
  return false;
}

// ------------------------------------------------------------------------------------------------
// Overrides

void apply_override(Node &root, const std::string &ov, int index, Reporter &R) {
  const std::size_t eq = ov.find('=');
  if (eq == npos) {
    R.at(index, "", "expected key.path=value (no '=' found)");
    return;
  }
  const std::string path = ov.substr(0, eq);
  const std::string value = ov.substr(eq + 1);
  if (path.empty()) {
    R.at(index, "", "empty key path (expected key.path=value)");
    return;
  }
  std::vector<std::string> parts;
  {
    std::size_t start = 0;
    while (true) {
      const std::size_t dot = path.find('.', start);
      parts.push_back(path.substr(start, dot == npos ? npos : dot - start));
      if (dot == npos) break;
      start = dot + 1;
    }
  }
  for (const auto &p : parts) {
    if (p.empty()) {
      R.at(index, path, "empty component in key path (expected key.path=value)");
      return;
    }
  }
  if (utf8_invalid_offset(ov) != npos) {
    R.at(index, path, "not valid UTF-8 (byte offset " + std::to_string(utf8_invalid_offset(ov)) + ")");
    return;
  }
  if (has_control(value, false)) {
    R.at(index, path, "value contains a control character");
    return;
  }
  YAML::Node doc;
  int ndocs = 0;
  if (!parse_yaml(value, R, index, path, &doc, &ndocs)) return;
  Node parsed;
  parsed.origin = index;
  {
    TreeBuilder b(R, index);
    b.build(doc, parsed, path, static_cast<int>(parts.size()));
    if (b.failed()) return;
  }

  Node *cur = &root;
  std::string cur_path;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const std::string &p = parts[i];
    const bool last = i + 1 == parts.size();
    const std::string next_path = join_path(cur_path, p);
    if (cur->kind == Node::Kind::null) { // e.g. "numerics:" with no value: becomes a mapping
      cur->kind = Node::Kind::map;
      cur->origin = index;
    }
    if (cur->kind == Node::Kind::seq) {
      long long idx = -1;
      bool overflow = false;
      const bool digits = !p.empty() && p.find_first_not_of("0123456789") == npos;
      if (!digits || !parse_integer(p, &idx, &overflow)) {
        R.at(index, next_path, "'" + show(p) + "' is not a list index (" + (cur_path.empty() ? "the top level" : cur_path) +
                                   " is a list of " + std::to_string(cur->items.size()) + " elements)");
        return;
      }
      if (idx < 0 || static_cast<unsigned long long>(idx) >= cur->items.size()) {
        R.at(index, next_path, "index " + p + " out of range (" + cur_path + " has " + std::to_string(cur->items.size()) +
                                   (cur->items.size() == 1 ? " element)" : " elements)"));
        return;
      }
      Node &child = cur->items[static_cast<std::size_t>(idx)];
      if (last) {
        child = std::move(parsed);
        return;
      }
      cur = &child;
    } else if (cur->kind == Node::Kind::map) {
      Node *child = cur->find(p);
      if (last) {
        if (child) {
          *child = std::move(parsed);
        } else {
          cur->keys.push_back(p);
          cur->values.push_back(std::move(parsed));
        }
        return;
      }
      if (!child) {
        cur->keys.push_back(p);
        cur->values.emplace_back();
        child = &cur->values.back();
        child->kind = Node::Kind::map;
        child->origin = index;
      }
      cur = child;
    } else {
      R.at(index, cur_path, "is a single value (" + describe(*cur) + "), cannot set '" + show(p) + "' inside it");
      return;
    }
    cur_path = next_path;
  }
}

// ------------------------------------------------------------------------------------------------
// Geometry checks

double cross(const Point &o, const Point &a, const Point &b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

bool on_segment(const Point &a, const Point &b, const Point &p) {
  return std::min(a[0], b[0]) <= p[0] && p[0] <= std::max(a[0], b[0]) && std::min(a[1], b[1]) <= p[1] &&
         p[1] <= std::max(a[1], b[1]);
}

int sign(double v) { return v > 0 ? 1 : (v < 0 ? -1 : 0); }

/// Closed segments [a,b] and [c,d] share at least one point.
bool segments_intersect(const Point &a, const Point &b, const Point &c, const Point &d) {
  const int d1 = sign(cross(c, d, a));
  const int d2 = sign(cross(c, d, b));
  const int d3 = sign(cross(a, b, c));
  const int d4 = sign(cross(a, b, d));
  if (d1 * d2 < 0 && d3 * d4 < 0) return true;
  if (d1 == 0 && on_segment(c, d, a)) return true;
  if (d2 == 0 && on_segment(c, d, b)) return true;
  if (d3 == 0 && on_segment(a, b, c)) return true;
  if (d4 == 0 && on_segment(a, b, d)) return true;
  return false;
}

/// Segments (a,b) and (b,c) run back over each other.
bool folds_back(const Point &a, const Point &b, const Point &c) {
  if (cross(a, b, c) != 0.0) return false;
  const double dot = (b[0] - a[0]) * (c[0] - b[0]) + (b[1] - a[1]) * (c[1] - b[1]);
  return dot < 0.0;
}

/// Checks a chain of segments for self-intersection. `ring`: closing segment last->first included
/// (polygon). For an open chain whose first and last points coincide, the first and last segments
/// count as adjacent (a closed wall). Returns an empty string or the problem.
std::string chain_problem(const std::vector<Point> &p, bool ring, const char *seg_word) {
  const std::size_t n = p.size();
  if (n < 2) return {};
  const std::size_t nseg = ring ? n : n - 1;
  const bool closed = ring || (n >= 4 && p.front() == p.back());
  auto A = [&](std::size_t s) -> const Point & { return p[s]; };
  auto B = [&](std::size_t s) -> const Point & { return p[(s + 1) % n]; };
  auto adjacent = [&](std::size_t i, std::size_t j) { // i < j
    return j == i + 1 || (closed && i == 0 && j == nseg - 1);
  };
  // adjacent segments can only meet in more than their shared point by folding back
  for (std::size_t s = 0; s + 1 < nseg; ++s)
    if (folds_back(A(s), B(s), B(s + 1)))
      return std::string(seg_word) + "s " + std::to_string(s) + " and " + std::to_string(s + 1) + " fold back onto each other";
  if (closed && nseg >= 3 && folds_back(A(nseg - 1), B(nseg - 1), B(0)))
    return std::string(seg_word) + "s " + std::to_string(nseg - 1) + " and 0 fold back onto each other";
  // sweep over x for the non-adjacent pairs
  std::vector<std::size_t> order(nseg);
  for (std::size_t s = 0; s < nseg; ++s) order[s] = s;
  auto xmin = [&](std::size_t s) { return std::min(A(s)[0], B(s)[0]); };
  auto xmax = [&](std::size_t s) { return std::max(A(s)[0], B(s)[0]); };
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const double xa = xmin(a), xb = xmin(b);
    return xa < xb || (xa == xb && a < b);
  });
  for (std::size_t oi = 0; oi < nseg; ++oi) {
    const std::size_t s = order[oi];
    const double sx = xmax(s);
    const double sy0 = std::min(A(s)[1], B(s)[1]), sy1 = std::max(A(s)[1], B(s)[1]);
    for (std::size_t oj = oi + 1; oj < nseg; ++oj) {
      const std::size_t t = order[oj];
      if (!(xmin(t) <= sx)) break;
      const double ty0 = std::min(A(t)[1], B(t)[1]), ty1 = std::max(A(t)[1], B(t)[1]);
      if (ty1 < sy0 || ty0 > sy1) continue;
      const std::size_t i = std::min(s, t), j = std::max(s, t);
      if (adjacent(i, j)) continue;
      if (segments_intersect(A(i), B(i), A(j), B(j)))
        return std::string(seg_word) + " " + std::to_string(i) + " " + fmt_point(A(i)) + "-" + fmt_point(B(i)) +
               " intersects " + seg_word + " " + std::to_string(j) + " " + fmt_point(A(j)) + "-" + fmt_point(B(j));
    }
  }
  return {};
}

double polygon_area(const std::vector<Point> &p) {
  double a = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Point &u = p[i], &v = p[(i + 1) % p.size()];
    a += u[0] * v[1] - v[0] * u[1];
  }
  return 0.5 * a;
}

// ------------------------------------------------------------------------------------------------
// Schema validation

struct Range {
  bool has_lo = false, lo_open = false, has_hi = false, hi_open = false;
  double lo = 0, hi = 0;
  static Range gt(double a) { Range r; r.has_lo = true; r.lo_open = true; r.lo = a; return r; }
  static Range ge(double a) { Range r; r.has_lo = true; r.lo = a; return r; }
  static Range cc(double a, double b) { Range r = ge(a); r.has_hi = true; r.hi = b; return r; }
  static Range oc(double a, double b) { Range r = gt(a); r.has_hi = true; r.hi = b; return r; }
  static Range oo(double a, double b) { Range r = gt(a); r.has_hi = true; r.hi_open = true; r.hi = b; return r; }
  static Range co(double a, double b) { Range r = ge(a); r.has_hi = true; r.hi_open = true; r.hi = b; return r; }
  static Range any() { return Range(); }
  bool contains(double v) const {
    if (has_lo && (lo_open ? !(v > lo) : !(v >= lo))) return false;
    if (has_hi && (hi_open ? !(v < hi) : !(v <= hi))) return false;
    return true;
  }
  std::string text() const {
    if (has_lo && has_hi)
      return std::string("in ") + (lo_open ? "(" : "[") + fmt(lo) + ", " + fmt(hi) + (hi_open ? ")" : "]");
    if (has_lo) return std::string(lo_open ? "> " : ">= ") + fmt(lo);
    if (has_hi) return std::string(hi_open ? "< " : "<= ") + fmt(hi);
    return "finite";
  }
};

struct Fields {
  const Node *map = nullptr;   ///< the mapping (null when absent, empty (null) or of the wrong type)
  const Node *owner = nullptr; ///< whose origin a "missing key" error gets
  std::string path;
  bool bad = false; ///< present but not a mapping: no "missing key" errors below it
  const Node *get(const std::string &key) const { return map ? map->find(key) : nullptr; }
};

const std::vector<std::string> kTop = {"case", "fluid", "geometry", "flume", "seawall", "water", "wave", "resolution", "time", "numerics", "balance", "probes", "output", "petsc"};
const std::vector<std::string> kBalance = {"interval", "threshold"};
const std::vector<std::string> kFlume = {"bed", "wall_height"};
const std::vector<std::string> kWater = {"depth"};
const std::vector<std::string> kSeawall = {"type", "slope", "crest", "crest_width", "lee_run", "toe", "toe_level", "points"};
const std::vector<std::string> kWaveTop = {"type", "height", "input_height", "crest_x", "time_origin_x", "calibration"};
const std::vector<std::string> kCalibration = {"gauge", "tolerance", "max_iterations"};
const std::vector<std::string> kCase = {"name", "description"};
const std::vector<std::string> kFluid = {"density", "viscosity", "gravity"};
const std::vector<std::string> kGeometry = {"walls", "fluid", "domain"};
const std::vector<std::string> kWall = {"name", "points", "fluid_side"};
const std::vector<std::string> kRegion = {"box", "polygon", "wave"};
const std::vector<std::string> kWave = {"amplitude", "mode"};
const std::vector<std::string> kResolution = {"l0", "jitter", "seed"};
const std::vector<std::string> kTime = {"end", "mode", "dt", "cfl", "cfl_max", "on_cfl_breach"};
const std::vector<std::string> kNumerics = {"weight", "support_ratio", "density_ratio", "arc_radius_ratio", "wet_sector_shrink_deg",
                                            "source", "density_weight", "artificial_viscosity", "hyperviscosity", "regularisation_dt", "dry_wall_surface", "min_neighbors",
                                            "rcond_min", "stencil_fallback_limit", "shifting", "packing", "collision", "on_penetration", "on_escape", "wall_row",
                                            "clamp_negative_pressure", "wall_min_fluid", "wall_wet", "surface_gradient", "density_kernel",
                                            "sparse_surface_density", "surface_distance_ratio"};
const std::vector<std::string> kShifting = {"enabled", "scaling", "coefficient", "max_fraction", "surface_tangential"};
const std::vector<std::string> kPacking = {"iterations", "tolerance", "volumes"};
const std::vector<std::string> kCollision = {"enabled", "distance_ratio", "restitution", "per_second"};
const std::vector<std::string> kOutput = {"dir", "snapshot_interval", "timeseries_interval", "monitor_every", "fields", "compression", "checkpoint_interval",
                                         "checkpoint_wall_interval"};
const std::vector<std::string> kProbeAll = {"name", "type", "point", "x", "width", "direction", "origin", "face", "fraction", "points", "x_min", "x_max", "mode"};
const std::vector<std::string> kProbeTypes = {"front", "column_height", "pressure", "kinetic_energy", "volume", "gauge", "force", "overtopping", "runup", "surface_mode"};

std::vector<std::string> probe_keys(int type) {
  switch (type) {
  case 0: return {"name", "type", "direction", "origin"};
  case 1: return {"name", "type", "x", "width"};
  case 2: return {"name", "type", "point", "face", "x", "fraction"};
  case 3:
  case 4: return {"name", "type"};
  case 5: return {"name", "type", "x"};
  case 6: return {"name", "type", "face", "points"};
  case 7: return {"name", "type", "x"};
  case 8: return {"name", "type", "x_min", "x_max"};
  case 9: return {"name", "type", "x_min", "x_max", "mode"};
  default: return kProbeAll;
  }
}

bool contains(const std::vector<std::string> &v, const std::string &s) { return std::find(v.begin(), v.end(), s) != v.end(); }

class Validator {
public:
  Validator(Reporter &r) : R(r) {}

  void run(const Node &root, CaseSpec &s) {
    Fields top = open_map(&root, &root, "", kTop);
    if (top.bad) return;
    do_case(top, s);
    do_fluid(top, s);
    const bool flume = top.get("flume") != nullptr;
    if (flume && top.get("geometry")) err(top.get("geometry"), "geometry", "give either 'geometry' or 'flume', not both");
    if (!flume) {
      do_geometry(top, s);
      for (const char *k : {"seawall", "water", "wave"})
        if (const Node *n = top.get(k)) err(n, k, "only allowed together with 'flume' (a wave flume case)");
    }
    do_resolution(top, s);
    if (flume) do_flume(top, s);
    check_size(top, s);
    do_time(top, s);
    do_numerics(top, s);
    do_balance(top, s);
    do_probes(top, s);
    do_output(top, s);
    do_petsc(top, s);
  }

private:
  Reporter &R;

  // state shared between sections
  struct RegionInfo {
    bool ok = false;
    const Node *node = nullptr;
    Point lo{0, 0}, hi{0, 0}; ///< bounding box (box: incl. wave)
    double w = 0, h = 0;      ///< for the l0 check: box size / polygon bounding box
  };
  std::vector<RegionInfo> regions_;
  bool domain_ok_ = false;

  void err(const Node *n, const std::string &path, const std::string &msg) { R.at(n ? n->origin : -1, path, msg); }
  /// An error caused by two values together: named after the override if either came from one.
  void err2(const Node *a, const Node *b, const std::string &path, const std::string &msg) {
    const int oa = a ? a->origin : -1, ob = b ? b->origin : -1;
    R.at(oa >= 0 ? oa : ob, path, msg);
  }
  const Node *domain_node_ = nullptr;

  Fields open_map(const Node *n, const Node *owner, const std::string &path, const std::vector<std::string> &allowed) {
    Fields f;
    f.path = path;
    f.owner = n ? n : owner;
    if (!n || n->kind == Node::Kind::null) return f; // absent or empty: an empty mapping
    if (n->kind != Node::Kind::map) {
      err(n, path, (path.empty() ? "the case file must be a mapping (key: value), got " : "expected a mapping, got ") + describe(*n));
      f.bad = true;
      return f;
    }
    f.map = n;
    for (std::size_t i = 0; i < n->keys.size(); ++i)
      if (!contains(allowed, n->keys[i]))
        err(&n->values[i], join_path(path, n->keys[i]), "unknown key (allowed: " + join_list(allowed) + ")");
    return f;
  }

  const Node *required(const Fields &f, const std::string &key) {
    const Node *v = f.get(key);
    if (!v && !f.bad) err(f.owner, join_path(f.path, key), "missing required key");
    return v;
  }

  /// Items of a list; null counts as an empty list. False (error reported) if not a list.
  bool list(const Node *n, const std::string &path, std::vector<const Node *> *items) {
    items->clear();
    if (n->kind == Node::Kind::null) return true;
    if (n->kind != Node::Kind::seq) {
      err(n, path, "expected a list, got " + describe(*n));
      return false;
    }
    for (const auto &c : n->items) items->push_back(&c);
    return true;
  }

  bool number(const Node *n, const std::string &path, double *out, const Range &r = Range::any()) {
    if (n->kind != Node::Kind::scalar) {
      err(n, path, "expected a number, got " + describe(*n));
      return false;
    }
    double v = 0;
    switch (parse_double(n->text, &v)) {
    case NumStatus::ok: break;
    case NumStatus::not_a_number: err(n, path, "expected a number, got " + describe(*n)); return false;
    case NumStatus::not_finite: err(n, path, "expected a finite number, got " + describe(*n)); return false;
    case NumStatus::out_of_range:
      err(n, path, "number out of range (must be a finite double), got " + describe(*n));
      return false;
    }
    if (!r.contains(v)) {
      err(n, path, "must be " + r.text() + ", got " + show(n->text));
      return false;
    }
    *out = v;
    return true;
  }

  const Node *opt_number(const Fields &f, const std::string &key, double *out, const Range &r, bool *ok = nullptr) {
    const Node *n = f.get(key);
    const bool good = n && number(n, join_path(f.path, key), out, r);
    if (ok) *ok = good;
    return n;
  }

  bool integer(const Node *n, const std::string &path, int *out, long long lo, long long hi) {
    long long v = 0;
    bool overflow = false;
    if (n->kind != Node::Kind::scalar || !parse_integer(n->text, &v, &overflow)) {
      if (overflow)
        err(n, path, "integer out of range, got " + describe(*n));
      else
        err(n, path, "expected an integer, got " + describe(*n));
      return false;
    }
    if (v < lo || v > hi) {
      if (hi == std::numeric_limits<int>::max())
        err(n, path, "must be >= " + std::to_string(lo) + ", got " + show(n->text));
      else
        err(n, path, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + show(n->text));
      return false;
    }
    *out = static_cast<int>(v);
    return true;
  }

  void opt_integer(const Fields &f, const std::string &key, int *out, long long lo, long long hi) {
    if (const Node *n = f.get(key)) integer(n, join_path(f.path, key), out, lo, hi);
  }

  void opt_bool(const Fields &f, const std::string &key, bool *out) {
    const Node *n = f.get(key);
    if (!n) return;
    if (n->kind == Node::Kind::scalar && n->text == "true") {
      *out = true;
    } else if (n->kind == Node::Kind::scalar && n->text == "false") {
      *out = false;
    } else {
      err(n, join_path(f.path, key), "expected a boolean, got " + describe(*n) + " (allowed: true, false)");
    }
  }

  /// Index into `names`, or -1 (error reported).
  int enumeration(const Node *n, const std::string &path, const std::vector<std::string> &names) {
    if (n->kind == Node::Kind::scalar) {
      for (std::size_t i = 0; i < names.size(); ++i)
        if (n->text == names[i]) return static_cast<int>(i);
      err(n, path, "unknown value '" + show(n->text) + "' (allowed: " + join_list(names) + ")");
    } else {
      err(n, path, "expected one of " + join_list(names) + ", got " + describe(*n) + " (allowed: " + join_list(names) + ")");
    }
    return -1;
  }

  template <class E> void opt_enum(const Fields &f, const std::string &key, E *out, const std::vector<std::string> &names) {
    if (const Node *n = f.get(key)) {
      const int i = enumeration(n, join_path(f.path, key), names);
      if (i >= 0) *out = static_cast<E>(i);
    }
  }

  bool str(const Node *n, const std::string &path, std::string *out, bool allow_newline_tab = false) {
    if (n->kind != Node::Kind::scalar) {
      err(n, path, "expected a string, got " + describe(*n));
      return false;
    }
    if (has_control(n->text, allow_newline_tab)) {
      err(n, path, "contains a control character: '" + show(n->text) + "'");
      return false;
    }
    if (utf8_invalid_offset(n->text) != npos) {
      err(n, path, "not valid UTF-8");
      return false;
    }
    *out = n->text;
    return true;
  }

  bool point(const Node *n, const std::string &path, Point *out) {
    if (n->kind != Node::Kind::seq || n->items.size() != 2) {
      std::string got = describe(*n);
      if (n->kind == Node::Kind::seq) got = "a list of " + std::to_string(n->items.size()) + " values";
      err(n, path, "expected a point [x, y], got " + got);
      return false;
    }
    Point p{0, 0};
    const bool okx = number(&n->items[0], join_path(path, std::size_t(0)), &p[0]);
    const bool oky = number(&n->items[1], join_path(path, std::size_t(1)), &p[1]);
    if (!okx || !oky) return false;
    *out = p;
    return true;
  }

  bool points(const Node *n, const std::string &path, std::vector<Point> *out) {
    out->clear();
    if (n->kind != Node::Kind::seq) {
      err(n, path, "expected a list of points [[x, y], ...], got " + describe(*n));
      return false;
    }
    bool ok = true;
    for (std::size_t i = 0; i < n->items.size(); ++i) {
      Point p{0, 0};
      if (point(&n->items[i], join_path(path, i), &p))
        out->push_back(p);
      else
        ok = false;
    }
    return ok;
  }

  /// [[x0, y0], [x1, y1]] with x1 > x0, y1 > y0.
  bool box(const Node *n, const std::string &path, Point *lo, Point *hi) {
    if (n->kind != Node::Kind::seq || n->items.size() != 2) {
      std::string got = describe(*n);
      if (n->kind == Node::Kind::seq) got = "a list of " + std::to_string(n->items.size()) + " values";
      err(n, path, "expected a box [[x0, y0], [x1, y1]], got " + got);
      return false;
    }
    Point a{0, 0}, b{0, 0};
    const bool oka = point(&n->items[0], join_path(path, std::size_t(0)), &a);
    const bool okb = point(&n->items[1], join_path(path, std::size_t(1)), &b);
    if (!oka || !okb) return false;
    bool ok = true;
    if (!(b[0] > a[0])) {
      err(n, path, "x1 must be > x0, got x0 = " + fmt(a[0]) + ", x1 = " + fmt(b[0]) + " (expected [[x0, y0], [x1, y1]])");
      ok = false;
    }
    if (!(b[1] > a[1])) {
      err(n, path, "y1 must be > y0, got y0 = " + fmt(a[1]) + ", y1 = " + fmt(b[1]) + " (expected [[x0, y0], [x1, y1]])");
      ok = false;
    }
    if (ok) {
      *lo = a;
      *hi = b;
    }
    return ok;
  }

  // ---- sections ----------------------------------------------------------------------------------

  void do_case(const Fields &top, CaseSpec &s) {
    const Node *c = top.get("case");
    if (!c) {
      err(top.owner, "case.name", "missing required key");
      return;
    }
    Fields f = open_map(c, top.owner, "case", kCase);
    if (const Node *n = required(f, "name")) {
      std::string name;
      if (str(n, "case.name", &name)) {
        if (!matches_charset(name, "_.-"))
          err(n, "case.name", "invalid name '" + show(name) + "' (allowed characters: A-Z a-z 0-9 _ . -)");
        else
          s.name = name;
      }
    }
    if (const Node *n = f.get("description")) str(n, "case.description", &s.description, true);
  }

  void do_fluid(const Fields &top, CaseSpec &s) {
    Fields f = open_map(top.get("fluid"), top.owner, "fluid", kFluid);
    opt_number(f, "density", &s.fluid.density, Range::gt(0));
    opt_number(f, "viscosity", &s.fluid.viscosity, Range::ge(0));
    if (const Node *n = f.get("gravity")) point(n, "fluid.gravity", &s.fluid.gravity);
  }

  void do_geometry(const Fields &top, CaseSpec &s) {
    const Node *g = required(top, "geometry");
    if (!g) return;
    Fields f = open_map(g, top.owner, "geometry", kGeometry);
    if (f.bad) return;
    bool all_ok = true;

    // walls
    if (const Node *wn = required(f, "walls")) {
      std::vector<const Node *> items;
      if (list(wn, "geometry.walls", &items)) {
        if (items.empty()) {
          err(wn, "geometry.walls", "needs at least 1 wall");
          all_ok = false;
        }
        std::map<std::string, std::size_t> names;
        for (std::size_t i = 0; i < items.size(); ++i) {
          const std::string p = join_path("geometry.walls", i);
          WallSpec w;
          if (!wall(items[i], wn, p, &w, &names, i)) all_ok = false;
          s.geometry.walls.push_back(std::move(w));
        }
      } else {
        all_ok = false;
      }
    } else {
      all_ok = false;
    }

    // fluid regions
    if (const Node *fn = required(f, "fluid")) {
      std::vector<const Node *> items;
      if (list(fn, "geometry.fluid", &items)) {
        if (items.empty()) {
          err(fn, "geometry.fluid", "needs at least 1 fluid region");
          all_ok = false;
        }
        for (std::size_t i = 0; i < items.size(); ++i) {
          FluidRegionSpec r;
          RegionInfo info;
          region(items[i], fn, join_path("geometry.fluid", i), &r, &info);
          if (!info.ok) all_ok = false;
          s.geometry.fluid.push_back(std::move(r));
          regions_.push_back(info);
        }
      } else {
        all_ok = false;
      }
    } else {
      all_ok = false;
    }

    // domain
    if (const Node *dn = f.get("domain")) {
      Point lo{0, 0}, hi{0, 0};
      if (box(dn, "geometry.domain", &lo, &hi)) {
        s.geometry.domain_lo = lo;
        s.geometry.domain_hi = hi;
        s.geometry.domain_given = true;
        domain_ok_ = true;
        domain_node_ = dn;
        for (std::size_t i = 0; i < regions_.size(); ++i) {
          const RegionInfo &ri = regions_[i];
          if (!ri.ok) continue;
          if (ri.lo[0] < lo[0] || ri.lo[1] < lo[1] || ri.hi[0] > hi[0] || ri.hi[1] > hi[1])
            err2(ri.node, dn, join_path("geometry.fluid", i),
                "fluid region " + std::to_string(i) + " (" + fmt_point(ri.lo) + " to " + fmt_point(ri.hi) +
                    ") does not lie inside geometry.domain [" + fmt_point(lo) + ", " + fmt_point(hi) + "]");
        }
      } else {
        all_ok = false;
      }
    }
    (void)all_ok;
  }

  bool wall(const Node *n, const Node *owner, const std::string &p, WallSpec *w, std::map<std::string, std::size_t> *names,
            std::size_t index) {
    Fields f = open_map(n, owner, p, kWall);
    if (f.bad) return false;
    bool ok = true;
    if (const Node *nn = required(f, "name")) {
      if (str(nn, p + ".name", &w->name)) {
        if (w->name.empty()) {
          err(nn, p + ".name", "must not be empty");
          ok = false;
        } else {
          auto ins = names->emplace(w->name, index);
          if (!ins.second) {
            err(nn, p + ".name", "duplicate wall name '" + show(w->name) + "' (also geometry.walls." + std::to_string(ins.first->second) + ")");
            ok = false;
          }
        }
      } else {
        ok = false;
      }
    } else {
      ok = false;
    }
    if (const Node *pn = required(f, "points")) {
      if (points(pn, p + ".points", &w->points)) {
        if (w->points.size() < 2) {
          err(pn, p + ".points", "needs at least 2 points, got " + std::to_string(w->points.size()));
          ok = false;
        } else {
          bool distinct = true;
          for (std::size_t k = 1; k < w->points.size(); ++k) {
            if (w->points[k] == w->points[k - 1]) {
              err(pn, join_path(p + ".points", k),
                  "point " + fmt_point(w->points[k]) + " repeats the previous point (consecutive points must be distinct)");
              distinct = false;
            }
          }
          if (!distinct) {
            ok = false;
          } else {
            const std::string prob = chain_problem(w->points, false, "segment");
            if (!prob.empty()) {
              err(pn, p + ".points", "the polyline intersects itself: " + prob);
              ok = false;
            }
          }
        }
      } else {
        ok = false;
      }
    } else {
      ok = false;
    }
    if (const Node *sn = f.get("fluid_side")) {
      const int i = enumeration(sn, p + ".fluid_side", {"left", "right"});
      if (i >= 0)
        w->fluid_side = static_cast<WallSpec::Side>(i);
      else
        ok = false;
    }
    return ok;
  }

  void region(const Node *n, const Node *owner, const std::string &p, FluidRegionSpec *r, RegionInfo *info) {
    info->node = n ? n : owner;
    Fields f = open_map(n, owner, p, kRegion);
    if (f.bad) return;
    const Node *bn = f.get("box");
    const Node *pn = f.get("polygon");
    const Node *wn = f.get("wave");
    if (bn && pn) {
      err(f.owner, p, "give either 'box' or 'polygon', not both");
      return;
    }
    if (!bn && !pn) {
      err(f.owner, p, "missing 'box' or 'polygon' (each fluid region needs exactly one of them)");
      return;
    }
    bool ok = true;
    if (bn) {
      r->shape = FluidRegionSpec::Shape::box;
      if (box(bn, p + ".box", &r->lo, &r->hi)) {
        info->lo = r->lo;
        info->hi = r->hi;
        info->w = r->hi[0] - r->lo[0];
        info->h = r->hi[1] - r->lo[1];
      } else {
        ok = false;
      }
      if (wn) {
        Fields wf = open_map(wn, f.owner, p + ".wave", kWave);
        if (wf.bad) ok = false;
        bool amp_ok = true;
        const Node *an = opt_number(wf, "amplitude", &r->wave_amplitude, Range::any(), &amp_ok);
        if (an && !amp_ok) ok = false;
        if (an && amp_ok && ok && !(std::fabs(r->wave_amplitude) < info->h)) {
          err(an, p + ".wave.amplitude", "|amplitude| must be < the box height " + fmt(info->h) + ", got " + show(an->text));
          ok = false;
        }
        if (const Node *mn = wf.get("mode"))
          if (!integer(mn, p + ".wave.mode", &r->wave_mode, 1, std::numeric_limits<int>::max())) ok = false;
        if (ok) info->hi[1] += std::fabs(r->wave_amplitude);
      }
    } else {
      r->shape = FluidRegionSpec::Shape::polygon;
      if (wn) {
        err(wn, p + ".wave", "only allowed for a 'box' region");
        ok = false;
      }
      if (points(pn, p + ".polygon", &r->polygon)) {
        const auto &q = r->polygon;
        if (q.size() < 3) {
          err(pn, p + ".polygon", "needs at least 3 points, got " + std::to_string(q.size()));
          ok = false;
        } else {
          bool distinct = true;
          for (std::size_t k = 0; k < q.size(); ++k) {
            const std::size_t next = (k + 1) % q.size();
            if (q[k] == q[next]) {
              err(pn, join_path(p + ".polygon", next),
                  next == 0 ? "the last point repeats the first (the polygon closes itself; do not repeat the first point)"
                            : "point " + fmt_point(q[next]) + " repeats the previous point (consecutive points must be distinct)");
              distinct = false;
            }
          }
          if (!distinct) {
            ok = false;
          } else {
            const std::string prob = chain_problem(q, true, "edge");
            if (!prob.empty()) {
              err(pn, p + ".polygon", "the polygon is self-intersecting: " + prob);
              ok = false;
            } else if (!(std::fabs(polygon_area(q)) > 0.0)) {
              err(pn, p + ".polygon", "the polygon has zero area");
              ok = false;
            }
          }
          if (ok) {
            Point lo = q[0], hi = q[0];
            for (const auto &pt : q) {
              lo[0] = std::min(lo[0], pt[0]);
              lo[1] = std::min(lo[1], pt[1]);
              hi[0] = std::max(hi[0], pt[0]);
              hi[1] = std::max(hi[1], pt[1]);
            }
            info->lo = lo;
            info->hi = hi;
            info->w = hi[0] - lo[0];
            info->h = hi[1] - lo[1];
          }
        }
      } else {
        ok = false;
      }
    }
    info->ok = ok;
  }

  void do_flume(const Fields &top, CaseSpec &s) {
    FlumeSpec &fl = s.flume;
    fl.enabled = true;
    Fields f = open_map(top.get("flume"), top.owner, "flume", kFlume);
    bool ok = !f.bad;
    if (const Node *bn = required(f, "bed")) {
      if (points(bn, "flume.bed", &fl.bed)) {
        if (fl.bed.size() < 2) {
          err(bn, "flume.bed", "needs at least 2 points, got " + std::to_string(fl.bed.size()));
          ok = false;
        }
        for (std::size_t k = 1; k < fl.bed.size() && ok; ++k)
          if (!(fl.bed[k][0] > fl.bed[k - 1][0])) {
            err(bn, join_path("flume.bed", k), "x must increase strictly along the bed (from the paddle to the end wall), got " + fmt(fl.bed[k][0]) +
                                                   " after " + fmt(fl.bed[k - 1][0]));
            ok = false;
          }
      } else {
        ok = false;
      }
    } else {
      ok = false;
    }
    bool h_ok = true;
    if (!opt_number(f, "wall_height", &fl.wall_height, Range::gt(0), &h_ok)) h_ok = true; // absent: the default
    // water
    Fields w = open_map(top.get("water"), top.owner, "water", kWater);
    const Node *dn = required(w, "depth");
    if (!dn || !number(dn, "water.depth", &fl.depth, Range::gt(0))) ok = false;
    // seawall
    const Node *swn = top.get("seawall");
    Fields sw = open_map(swn, top.owner, "seawall", kSeawall);
    SeawallSpec &wall = fl.seawall;
    if (swn && swn->kind == Node::Kind::map) wall.type = SeawallSpec::Type::section;
    opt_enum(sw, "type", &wall.type, {"none", "section", "polyline"});
    if (const Node *n = sw.get("slope")) {
      if (n->kind == Node::Kind::scalar && n->text == "vertical")
        wall.vertical = true;
      else if (n->kind == Node::Kind::scalar && parse_double(n->text, &wall.slope) == NumStatus::ok && wall.slope > 0)
        wall.vertical = false;
      else {
        err(n, "seawall.slope", "expected a positive number (rise/run: S1 = 0.25, S2 = 0.5, S3 = 1, S4 = 2) or 'vertical' (S5), got " + describe(*n));
        ok = false;
      }
    }
    if (const Node *n = sw.get("crest"))
      if (!point(n, "seawall.crest", &wall.crest)) ok = false;
    opt_number(sw, "crest_width", &wall.crest_width, Range::ge(0));
    opt_number(sw, "lee_run", &wall.lee_run, Range::gt(0));
    opt_enum(sw, "toe", &wall.toe, {"bed", "level"});
    opt_number(sw, "toe_level", &wall.toe_level, Range::any());
    if (const Node *n = sw.get("points")) {
      if (wall.type != SeawallSpec::Type::polyline) {
        err(n, "seawall.points", "only used with seawall.type: polyline");
        ok = false;
      } else if (!points(n, "seawall.points", &wall.points) || wall.points.size() < 2) {
        if (wall.points.size() < 2) err(n, "seawall.points", "needs at least 2 points (toe ... heel)");
        ok = false;
      }
    } else if (wall.type == SeawallSpec::Type::polyline) {
      err(sw.owner, "seawall.points", "missing required key (seawall.type is polyline)");
      ok = false;
    }
    // wave
    Fields wv = open_map(top.get("wave"), top.owner, "wave", kWaveTop);
    WaveSpec &wave = s.wave;
    opt_enum(wv, "type", &wave.type, {"none", "paddle", "solitary"});
    const Node *hn = wv.get("height");
    if (wave.type != WaveSpec::Type::none) {
      if (!hn) {
        err(wv.owner, "wave.height", "missing required key (wave.type is " + std::string(wave.type == WaveSpec::Type::paddle ? "paddle" : "solitary") + ")");
        ok = false;
      } else if (!number(hn, "wave.height", &wave.height, Range::gt(0))) {
        ok = false;
      } else if (dn && fl.depth > 0 && !fl.bed.empty() && !(wave.height <= 0.8 * (fl.depth - fl.bed.front()[1]))) {
        err2(hn, dn, "wave.height", "H/h must be <= 0.8 (a solitary wave breaks near 0.78), got H = " + fmt(wave.height) + " at h = " + fmt(fl.depth - fl.bed.front()[1]));
        ok = false;
      }
    } else if (hn) {
      number(hn, "wave.height", &wave.height, Range::ge(0));
    }
    opt_number(wv, "input_height", &wave.input_height, Range::ge(0));
    if (wave.input_height == 0) wave.input_height = wave.height;
    const Node *cxn = wv.get("crest_x");
    if (wave.type == WaveSpec::Type::solitary) {
      if (!cxn) {
        err(wv.owner, "wave.crest_x", "missing required key (wave.type is solitary: where the crest starts)");
        ok = false;
      } else if (!number(cxn, "wave.crest_x", &wave.crest_x)) {
        ok = false;
      }
    } else if (cxn) {
      err(cxn, "wave.crest_x", "only used with wave.type: solitary");
    }
    bool to_ok = true;
    if (opt_number(wv, "time_origin_x", &wave.time_origin_x, Range::any(), &to_ok) && to_ok) wave.has_time_origin = true;
    if (const Node *cn = wv.get("calibration")) {
      Fields c = open_map(cn, wv.owner, "wave.calibration", kCalibration);
      wave.calibration.enabled = true;
      if (wave.type != WaveSpec::Type::paddle) err(cn, "wave.calibration", "only used with wave.type: paddle");
      if (const Node *gn = required(c, "gauge")) str(gn, "wave.calibration.gauge", &wave.calibration.gauge);
      opt_number(c, "tolerance", &wave.calibration.tolerance, Range::oo(0, 0.5));
      opt_integer(c, "max_iterations", &wave.calibration.max_iterations, 1, 20);
    }
    if (!ok || !h_ok || R.errors.size()) return;
    std::string why;
    if (!expand_flume(s, &why)) {
      err(f.owner, "flume", why);
      return;
    }
    domain_ok_ = true;
    domain_node_ = f.owner;
    if (wave.type == WaveSpec::Type::paddle) {
      const double stroke = std::sqrt(16.0 * wave.input_height * (fl.depth - fl.bed.front()[1]) / 3.0);
      const double xs = shoreline_x(fl.profile, fl.depth, fl.bed.front()[0]);
      if (fl.bed.front()[0] + stroke + 4 * s.resolution.l0 > xs)
        err(hn, "wave.height", "the paddle stroke " + fmt(stroke) + " m would reach the shoreline at x = " + fmt(xs));
    }
  }

  /// PETSc here indexes with 32-bit integers: the PPE cannot have 2^31 rows, whatever the machine,
  /// and a run must not start generating particles it can never hold.
  void check_size(const Fields &top, const CaseSpec &s) {
    const double l0 = s.resolution.l0;
    if (!(l0 > 0)) return;
    double area = 0;
    for (const auto &r : s.geometry.fluid) {
      if (r.shape == FluidRegionSpec::Shape::box) {
        area += (r.hi[0] - r.lo[0]) * (r.hi[1] - r.lo[1]);
      } else if (!r.polygon.empty()) {
        double xlo = 1e300, xhi = -1e300, ylo = 1e300, yhi = -1e300;
        for (const auto &p : r.polygon) xlo = std::min(xlo, p[0]), xhi = std::max(xhi, p[0]), ylo = std::min(ylo, p[1]), yhi = std::max(yhi, p[1]);
        area += (xhi - xlo) * (yhi - ylo);
      }
    }
    const double n = area / (l0 * l0);
    if (n > kMaxFluidParticles) {
      const Fields f = open_map(top.get("resolution"), top.owner, "resolution", kResolution);
      err(f.get("l0") ? f.get("l0") : top.owner, "resolution.l0",
          "about " + fmt(n) + " fluid particles at l0 = " + fmt(l0) + " (bounding boxes of the fluid): more than the 2^31 - 1 rows PETSc's 32-bit indices allow");
    }
  }

  void do_resolution(const Fields &top, CaseSpec &s) {
    Fields f = open_map(top.get("resolution"), top.owner, "resolution", kResolution);
    opt_number(f, "jitter", &s.resolution.jitter, Range::cc(0, 0.45));
    opt_integer(f, "seed", &s.resolution.seed, 0, 2147483647);
    const Node *n = required(f, "l0");
    if (!n || !number(n, "resolution.l0", &s.resolution.l0, Range::gt(0))) return;
    const double l0 = s.resolution.l0;
    for (std::size_t i = 0; i < regions_.size(); ++i) {
      const RegionInfo &ri = regions_[i];
      if (!ri.ok) continue;
      const double m = std::min(ri.w, ri.h);
      if (!(l0 < 0.5 * m))
        err(n, "resolution.l0",
            "l0 too large for the geometry: fluid region " + std::to_string(i) + " is " + fmt(ri.w) + " x " + fmt(ri.h) +
                " m (l0 must be < " + fmt(0.5 * m) + "), got " + show(n->text));
    }
  }

  void do_time(const Fields &top, CaseSpec &s) {
    Fields f = open_map(top.get("time"), top.owner, "time", kTime);
    TimeSpec &t = s.time;
    const Node *en = required(f, "end");
    const bool end_ok = en && number(en, "time.end", &t.end, Range::gt(0));
    opt_enum(f, "mode", &t.mode, {"fixed", "adaptive"});
    bool dt_ok = true;
    const Node *dn = opt_number(f, "dt", &t.dt, Range::gt(0), &dt_ok);
    if (!dn) dt_ok = true; // default
    opt_number(f, "cfl", &t.cfl, Range::oc(0, 1));
    opt_number(f, "cfl_max", &t.cfl_max, Range::oc(0, 1));
    opt_enum(f, "on_cfl_breach", &t.on_cfl_breach, {"warn", "stop"});
    if (end_ok && dt_ok && t.dt > t.end)
      err2(dn, en, "time.dt",
          "must be <= time.end (" + fmt(t.end) + "), got " + (dn ? show(dn->text) : fmt(t.dt) + " (the default; set time.dt)"));
  }

  void do_numerics(const Fields &top, CaseSpec &s) {
    Fields f = open_map(top.get("numerics"), top.owner, "numerics", kNumerics);
    NumericsSpec &m = s.numerics;
    opt_enum(f, "weight", &m.weight, {"mps", "quartic"});
    bool sr_ok = true;
    const Node *srn = opt_number(f, "support_ratio", &m.support_ratio, Range::cc(2.0, 4.0), &sr_ok);
    if (!srn) sr_ok = true;
    bool dr_ok = true;
    const Node *drn = opt_number(f, "density_ratio", &m.density_ratio, Range::cc(1.5, 4.0), &dr_ok);
    if (!drn) dr_ok = true;
    if (sr_ok && dr_ok && m.density_ratio > m.support_ratio)
      err2(drn, srn, "numerics.density_ratio",
          "must be in [1.5, support_ratio = " + fmt(m.support_ratio) + "], got " + (drn ? show(drn->text) : fmt(m.density_ratio)));
    opt_number(f, "arc_radius_ratio", &m.arc_radius_ratio, Range::cc(0.5, 1.5));
    opt_number(f, "wet_sector_shrink_deg", &m.wet_sector_shrink_deg, Range::cc(0, 45));
    opt_enum(f, "source", &m.source, {"divergence", "density", "mixed"});
    opt_number(f, "density_weight", &m.density_weight, Range::ge(0));
    opt_number(f, "artificial_viscosity", &m.artificial_viscosity, Range::ge(0));
    opt_number(f, "hyperviscosity", &m.hyperviscosity, Range::cc(0, 0.01));
    opt_number(f, "regularisation_dt", &m.regularisation_dt, Range::ge(0));
    opt_bool(f, "dry_wall_surface", &m.dry_wall_surface);
    opt_integer(f, "min_neighbors", &m.min_neighbors, 5, 60);
    opt_number(f, "rcond_min", &m.rcond_min, Range::oo(0, 1));
    opt_number(f, "stencil_fallback_limit", &m.stencil_fallback_limit, Range::cc(0, 1));
    {
      Fields g = open_map(f.get("shifting"), f.owner, "numerics.shifting", kShifting);
      opt_bool(g, "enabled", &m.shifting.enabled);
      opt_enum(g, "scaling", &m.shifting.scaling, {"step", "velocity"});
      opt_number(g, "coefficient", &m.shifting.coefficient, Range::ge(0));
      opt_number(g, "max_fraction", &m.shifting.max_fraction, Range::cc(0, 0.5));
      opt_bool(g, "surface_tangential", &m.shifting.surface_tangential);
    }
    {
      Fields g = open_map(f.get("packing"), f.owner, "numerics.packing", kPacking);
      opt_integer(g, "iterations", &m.packing.iterations, 0, 1000000);
      opt_number(g, "tolerance", &m.packing.tolerance, Range::oo(0, 1));
      opt_bool(g, "volumes", &m.packing.volumes);
    }
    {
      Fields g = open_map(f.get("collision"), f.owner, "numerics.collision", kCollision);
      opt_bool(g, "enabled", &m.collision.enabled);
      opt_number(g, "distance_ratio", &m.collision.distance_ratio, Range::oo(0, 1));
      opt_number(g, "restitution", &m.collision.restitution, Range::cc(0, 1));
      opt_bool(g, "per_second", &m.collision.per_second);
    }
    opt_enum(f, "on_penetration", &m.on_penetration, {"stop", "reflect"});
    opt_enum(f, "on_escape", &m.on_escape, {"remove", "stop"});
    opt_enum(f, "wall_row", &m.wall_row, {"laplacian", "extrapolation"});
    opt_bool(f, "clamp_negative_pressure", &m.clamp_negative_pressure);
    opt_enum(f, "wall_wet", &m.wall_wet, {"arc", "proximity"});
    opt_enum(f, "surface_gradient", &m.surface_gradient, {"second", "first"});
    opt_enum(f, "density_kernel", &m.density_kernel, {"mps", "wendland"});
    opt_integer(f, "wall_min_fluid", &m.wall_min_fluid, 0, 12);
    opt_number(f, "sparse_surface_density", &m.sparse_surface_density, Range::co(0, 1));
    opt_number(f, "surface_distance_ratio", &m.surface_distance_ratio, Range::cc(0, 1));
    if (m.packing.iterations > 0 && m.packing.volumes && m.density_kernel != NumericsSpec::DensityKernel::wendland)
      err(f.get("packing"), "numerics.packing.volumes", "fitted volumes need numerics.density_kernel: wendland (the MPS weight is infinite at r = 0, where a "
                                                       "particle's own volume enters); set volumes: false or the Wendland kernel");
  }

  void do_probes(const Fields &top, CaseSpec &s) {
    const Node *pn = top.get("probes");
    if (!pn) return;
    std::vector<const Node *> items;
    if (!list(pn, "probes", &items)) return;
    std::map<std::string, std::size_t> names;
    for (std::size_t i = 0; i < items.size(); ++i) {
      const std::string p = join_path("probes", i);
      const Node *n = items[i];
      ProbeSpec pr;
      if (n->kind != Node::Kind::map) {
        err(n, p, "expected a mapping {name: ..., type: ...}, got " + describe(*n));
        continue;
      }
      int type = -1;
      if (const Node *tn = n->find("type"))
        type = enumeration(tn, p + ".type", kProbeTypes);
      else
        err(n, p + ".type", "missing required key (allowed: " + join_list(kProbeTypes) + ")");
      const std::vector<std::string> allowed = probe_keys(type);
      for (std::size_t k = 0; k < n->keys.size(); ++k) {
        const std::string &key = n->keys[k];
        if (contains(allowed, key)) continue;
        if (contains(kProbeAll, key))
          err(&n->values[k], join_path(p, key), "not used by probe type '" + kProbeTypes[type] + "' (allowed: " + join_list(allowed) + ")");
        else
          err(&n->values[k], join_path(p, key), "unknown key (allowed: " + join_list(allowed) + ")");
      }
      Fields f;
      f.map = n;
      f.owner = n;
      f.path = p;
      if (type >= 0) pr.type = static_cast<ProbeSpec::Type>(type);
      if (const Node *nn = required(f, "name")) {
        if (str(nn, p + ".name", &pr.name)) {
          if (!matches_charset(pr.name, "_")) {
            err(nn, p + ".name", "invalid probe name '" + show(pr.name) + "' (allowed characters: A-Z a-z 0-9 _)");
          } else {
            auto ins = names.emplace(pr.name, i);
            if (!ins.second)
              err(nn, p + ".name", "duplicate probe name '" + pr.name + "' (also probes." + std::to_string(ins.first->second) + ")");
          }
        }
      }
      const auto &dlo = s.geometry.domain_lo;
      const auto &dhi = s.geometry.domain_hi;
      const std::string dom = "[" + fmt_point(dlo) + ", " + fmt_point(dhi) + "]";
      switch (type) {
      case 0: // front
        if (const Node *dn = f.get("direction")) {
          const int d = enumeration(dn, p + ".direction", {"+x", "-x"});
          if (d >= 0) pr.direction = static_cast<ProbeSpec::Direction>(d);
        }
        opt_number(f, "origin", &pr.origin, Range::any());
        break;
      case 1: { // column_height
        if (const Node *xn = required(f, "x")) {
          if (number(xn, p + ".x", &pr.x) && domain_ok_ && (pr.x < dlo[0] || pr.x > dhi[0]))
            err2(xn, domain_node_, p + ".x", "probe '" + show(pr.name) + "' lies outside the domain " + dom);
        }
        opt_number(f, "width", &pr.width, Range::ge(0));
        break;
      }
      case 2: // pressure
        if (const Node *fn = f.get("face")) {
          if (f.get("point")) err(fn, p + ".face", "give either 'point' or 'face' with 'x' or 'fraction', not both");
          const FaceSpec *face = lookup_face(fn, p + ".face", s, &pr.face);
          const Node *xn = f.get("x"), *frn = f.get("fraction");
          if (!!xn == !!frn) {
            err(fn, p, "a sensor on a face needs exactly one of 'x' or 'fraction' (position along the face, 0 at its seaward end, 1 at its landward end)");
          } else if (face) {
            if (frn && number(frn, p + ".fraction", &pr.fraction, Range::cc(0, 1))) pr.point = point_at_fraction(face->points, pr.fraction);
            if (xn && number(xn, p + ".x", &pr.x)) {
              const double a = face->points.front()[0], b = face->points.back()[0];
              if (!(pr.x >= a && pr.x <= b) || a == b)
                err(xn, p + ".x", "x = " + fmt(pr.x) + " is not on face '" + pr.face + "' (x from " + fmt(a) + " to " + fmt(b) + "); place the sensor by 'fraction' instead");
              else
                pr.point = {pr.x, profile_height(face->points, pr.x)};
            }
          }
        } else if (const Node *ptn = required(f, "point")) {
          for (const char *k : {"x", "fraction"})
            if (const Node *kn = f.get(k)) err(kn, join_path(p, k), "only used with 'face'");
          if (point(ptn, p + ".point", &pr.point) && domain_ok_ &&
              (pr.point[0] < dlo[0] || pr.point[0] > dhi[0] || pr.point[1] < dlo[1] || pr.point[1] > dhi[1]))
            err2(ptn, domain_node_, p + ".point", "probe '" + show(pr.name) + "' lies outside the domain " + dom);
        }
        break;
      case 5: // gauge
        if (const Node *xn = required(f, "x")) {
          if (number(xn, p + ".x", &pr.x) && domain_ok_ && (pr.x < dlo[0] || pr.x > dhi[0]))
            err2(xn, domain_node_, p + ".x", "gauge '" + show(pr.name) + "' lies outside the domain " + dom);
        }
        break;
      case 6: { // force
        const Node *fn = f.get("face"), *ptn = f.get("points");
        if (!!fn == !!ptn) {
          err(n, p, "a force probe needs exactly one of 'face' (a flume face: " + face_names(s) + ") or 'points' (a polyline along the wall)");
        } else if (fn) {
          if (const FaceSpec *face = lookup_face(fn, p + ".face", s, &pr.face)) pr.points = face->points;
        } else if (points(ptn, p + ".points", &pr.points) && pr.points.size() < 2) {
          err(ptn, p + ".points", "needs at least 2 points");
        }
        break;
      }
      case 7: { // overtopping
        const FaceSpec *crest = nullptr;
        for (const auto &fc : s.geometry.faces)
          if (fc.name == "crest") crest = &fc;
        if (const Node *xn = f.get("x")) {
          if (number(xn, p + ".x", &pr.x) && domain_ok_ && (pr.x < dlo[0] || pr.x > dhi[0]))
            err2(xn, domain_node_, p + ".x", "overtopping line '" + show(pr.name) + "' lies outside the domain " + dom);
        } else if (crest) {
          pr.x = crest->points.back()[0]; // the landward crest edge P4
        } else {
          err(n, p + ".x", "missing required key (no seawall to take the landward crest edge from)");
        }
        break;
      }
      case 8: { // runup
        const bool fl = s.flume.enabled && !s.flume.profile.empty();
        // default range: from the foot of the bed segment that holds the still shoreline to the end
        pr.x_min = dlo[0];
        if (fl) {
          const auto &prof = s.flume.profile;
          const double xs = shoreline_x(prof, s.flume.depth, prof.front()[0]);
          for (std::size_t k = 0; k + 1 < prof.size(); ++k)
            if (prof[k][0] <= xs && xs <= prof[k + 1][0]) pr.x_min = prof[k][0];
        }
        pr.x_max = fl ? s.flume.profile.back()[0] : dhi[0];
        opt_number(f, "x_min", &pr.x_min, Range::any());
        opt_number(f, "x_max", &pr.x_max, Range::any());
        if (!(pr.x_max > pr.x_min)) err(n, p + ".x_max", "must be > x_min (" + fmt(pr.x_min) + "), got " + fmt(pr.x_max));
        break;
      }
      case 9: { // surface_mode
        const Node *lo = required(f, "x_min"), *hi = required(f, "x_max");
        const bool ok = lo && hi && number(lo, p + ".x_min", &pr.x_min) && number(hi, p + ".x_max", &pr.x_max);
        if (ok && !(pr.x_max > pr.x_min)) err(hi, p + ".x_max", "must be > x_min (" + fmt(pr.x_min) + "), got " + fmt(pr.x_max));
        opt_integer(f, "mode", &pr.mode, 1, ProbeSpec::max_mode);
        break;
      }
      default: break;
      }
      if (s.flume.enabled && !s.flume.profile.empty()) {
        pr.level = s.flume.depth, pr.has_level = true;
      }
      s.probes.push_back(pr);
    }
  }

  static std::string face_names(const CaseSpec &s) {
    std::vector<std::string> v;
    for (const auto &f : s.geometry.faces) v.push_back(f.name);
    return v.empty() ? std::string("none: this case has no seawall") : join_list(v);
  }

  const FaceSpec *lookup_face(const Node *n, const std::string &path, const CaseSpec &s, std::string *name) {
    if (!str(n, path, name)) return nullptr;
    for (const auto &f : s.geometry.faces)
      if (f.name == *name) return &f;
    err(n, path, "unknown face '" + show(*name) + "' (allowed: " + face_names(s) + ")");
    return nullptr;
  }

  static Point point_at_fraction(const std::vector<Point> &pts, double fraction) {
    double total = 0;
    for (std::size_t i = 0; i + 1 < pts.size(); ++i) total += std::hypot(pts[i + 1][0] - pts[i][0], pts[i + 1][1] - pts[i][1]);
    double want = fraction * total;
    for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
      const double L = std::hypot(pts[i + 1][0] - pts[i][0], pts[i + 1][1] - pts[i][1]);
      if (want <= L || i + 2 == pts.size()) {
        const double t = L > 0 ? std::min(want / L, 1.0) : 0.0;
        return {pts[i][0] + t * (pts[i + 1][0] - pts[i][0]), pts[i][1] + t * (pts[i + 1][1] - pts[i][1])};
      }
      want -= L;
    }
    return pts.back();
  }

  void do_balance(const Fields &top, CaseSpec &s) {
    Fields f = open_map(top.get("balance"), top.owner, "balance", kBalance);
    opt_integer(f, "interval", &s.balance.interval, 0, std::numeric_limits<int>::max());
    opt_number(f, "threshold", &s.balance.threshold, Range::ge(1));
  }

  void do_output(const Fields &top, CaseSpec &s) {
    Fields f = open_map(top.get("output"), top.owner, "output", kOutput);
    if (const Node *n = f.get("dir")) {
      std::string d;
      if (str(n, "output.dir", &d)) {
        if (d.empty())
          err(n, "output.dir", "must not be empty");
        else
          s.output.dir = d;
      }
    }
    opt_number(f, "snapshot_interval", &s.output.snapshot_interval, Range::ge(0));
    opt_number(f, "timeseries_interval", &s.output.timeseries_interval, Range::ge(0));
    opt_integer(f, "monitor_every", &s.output.monitor_every, 0, std::numeric_limits<int>::max());
    opt_integer(f, "compression", &s.output.compression, 0, 9);
    opt_number(f, "checkpoint_interval", &s.output.checkpoint_interval, Range::ge(0));
    opt_number(f, "checkpoint_wall_interval", &s.output.checkpoint_wall_interval, Range::ge(0));
    if (const Node *n = f.get("fields")) {
      const auto &allowed = snapshot_field_names();
      if (n->kind != Node::Kind::seq) {
        err(n, "output.fields", "expected a list of field names, got " + describe(*n) + " (allowed: " + join_list(allowed) + ")");
      } else {
        s.output.fields.clear();
        for (std::size_t k = 0; k < n->items.size(); ++k) {
          const std::string path = "output.fields[" + std::to_string(k) + "]";
          const int i = enumeration(&n->items[k], path, allowed);
          if (i < 0) continue;
          if (std::find(s.output.fields.begin(), s.output.fields.end(), allowed[i]) != s.output.fields.end())
            err(&n->items[k], path, "'" + allowed[i] + "' is listed twice");
          else
            s.output.fields.push_back(allowed[i]);
        }
      }
    }
  }

  void do_petsc(const Fields &top, CaseSpec &s) {
    const Node *n = top.get("petsc");
    if (!n || n->kind == Node::Kind::null) return;
    if (n->kind != Node::Kind::map) {
      err(n, "petsc", "expected a mapping of PETSc options, got " + describe(*n));
      return;
    }
    std::map<std::string, std::string> seen;
    flatten(*n, "", "petsc", s, &seen);
  }

  void flatten(const Node &m, const std::string &prefix, const std::string &path, CaseSpec &s,
               std::map<std::string, std::string> *seen) {
    for (std::size_t i = 0; i < m.keys.size(); ++i) {
      std::string key = m.keys[i];
      const Node &v = m.values[i];
      const std::string p = join_path(path, key);
      if (prefix.empty() && key.size() > 1 && key[0] == '-') key.erase(0, 1);
      if (!matches_charset(key, "_")) {
        err(&v, p, "invalid PETSc option name '" + show(key) + "' (allowed characters: A-Z a-z 0-9 _)");
        continue;
      }
      const std::string name = prefix.empty() ? key : prefix + "_" + key;
      switch (v.kind) {
      case Node::Kind::map: flatten(v, name, p, s, seen); break;
      case Node::Kind::seq:
        err(&v, p, "a list is not allowed here (PETSc option values are single values; use a scalar or a nested mapping)");
        break;
      case Node::Kind::null:
      case Node::Kind::scalar: {
        std::string text = v.kind == Node::Kind::null ? std::string() : v.text;
        if (text == "True" || text == "TRUE") text = "true";
        if (text == "False" || text == "FALSE") text = "false";
        if (has_control(text, false)) {
          err(&v, p, "contains a control character: '" + show(text) + "'");
          break;
        }
        auto ins = seen->emplace(name, p);
        if (!ins.second) {
          err(&v, p, "option -" + name + " is given twice (also as " + ins.first->second + ")");
          break;
        }
        s.petsc_options.emplace_back("-" + name, text);
        break;
      }
      }
    }
  }
};

/// The default domain: bounding box of the walls and fluid regions (incl. wave crests), grown by 4 l0.
void fill_default_domain(CaseSpec &s) {
  GeometrySpec &g = s.geometry;
  if (g.domain_given) return;
  double lo[2] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  double hi[2] = {-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  auto add = [&](const Point &p) {
    for (int k = 0; k < 2; ++k) {
      lo[k] = std::min(lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
  };
  for (const auto &w : g.walls)
    for (const auto &p : w.points) add(p);
  for (const auto &r : g.fluid) {
    if (r.shape == FluidRegionSpec::Shape::box) {
      add(r.lo);
      add({r.hi[0], r.hi[1] + std::fabs(r.wave_amplitude)});
    } else {
      for (const auto &p : r.polygon) add(p);
    }
  }
  if (!(lo[0] <= hi[0]) || !(lo[1] <= hi[1])) return;
  const double grow = 4.0 * s.resolution.l0;
  g.domain_lo = {lo[0] - grow, lo[1] - grow};
  g.domain_hi = {hi[0] + grow, hi[1] + grow};
}

void load_impl(const std::string &text, const std::string &file, const std::vector<std::string> &overrides, Reporter &R,
               CaseSpec &spec) {
  if (text.size() > kMaxBytes) {
    R.at(-1, "", "case text too large (" + std::to_string(text.size()) + " bytes, limit 4 MiB)");
    return;
  }
  if (const std::size_t bad = utf8_invalid_offset(text); bad != npos) {
    R.at(-1, "", "not valid UTF-8 (byte offset " + std::to_string(bad) + ")");
    return;
  }
  {
    std::size_t line = 1, col = 1;
    for (const char ch : text) {
      const unsigned char c = static_cast<unsigned char>(ch);
      if (c == '\n') {
        ++line;
        col = 1;
        continue;
      }
      if (c < 0x20 && c != '\t' && c != '\r') {
        char b[16];
        std::snprintf(b, sizeof b, "0x%02X", static_cast<unsigned>(c));
        R.at(-1, "", "line " + std::to_string(line) + ", column " + std::to_string(col) + ": control character " + b +
                         " is not allowed in a case file");
        return;
      }
      if ((c & 0xC0) != 0x80) ++col;
    }
  }
  YAML::Node doc;
  int ndocs = 0;
  if (!parse_yaml(text, R, -1, "", &doc, &ndocs)) return;
  if (ndocs == 0 || doc.IsNull()) {
    R.at(-1, "", "the case file has no content (expected a mapping with at least case, geometry, resolution and time)");
    return;
  }
  if (ndocs > 1) {
    R.at(-1, "", "contains more than one YAML document (separated by '---'); expected exactly one");
    return;
  }
  Node root;
  {
    TreeBuilder b(R, -1);
    b.build(doc, root, "", 0);
    if (b.failed()) return;
  }
  doc = YAML::Node();
  if (root.kind != Node::Kind::map) {
    R.at(-1, "", "the case file must be a mapping (key: value) at the top level, got " + describe(root));
    return;
  }
  for (std::size_t i = 0; i < overrides.size(); ++i) apply_override(root, overrides[i], static_cast<int>(i), R);
  Validator v(R);
  v.run(root, spec);
  if (!R.errors.empty()) return;
  spec.source_file = file;
  fill_default_domain(spec);
}

// ------------------------------------------------------------------------------------------------
// Emitting

std::string quoted(const std::string &s) {
  std::string out = "\"";
  for (const char ch : s) {
    const unsigned char c = static_cast<unsigned char>(ch);
    switch (c) {
    case '"': out += "\\\""; break;
    case '\\': out += "\\\\"; break;
    case '\n': out += "\\n"; break;
    case '\t': out += "\\t"; break;
    case '\r': out += "\\r"; break;
    default:
      if (c < 0x20 || c == 0x7F) {
        char b[8];
        std::snprintf(b, sizeof b, "\\x%02X", static_cast<unsigned>(c));
        out += b;
      } else {
        out += static_cast<char>(c);
      }
    }
  }
  return out + "\"";
}

std::string pt(const Point &p) { return "[" + num_text(p[0]) + ", " + num_text(p[1]) + "]"; }

std::string pts(const std::vector<Point> &v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + pt(v[i]);
  return out + "]";
}

const char *b2s(bool b) { return b ? "true" : "false"; }

template <class E> const char *ename(E e, std::initializer_list<const char *> names) {
  const auto i = static_cast<std::size_t>(e);
  return i < names.size() ? names.begin()[i] : "?";
}

} // namespace

// ------------------------------------------------------------------------------------------------
// Public functions

bool read_case_file(const std::string &path, std::string *text, std::string *error) {
  auto fail = [&](const std::string &m) {
    try {
      if (error) *error = m;
    } catch (...) {
    }
    return false;
  };
  try {
    if (text) text->clear();
    struct stat st;
    if (::stat(path.c_str(), &st) != 0) return fail("cannot read case file '" + path + "': " + std::strerror(errno));
    if (S_ISDIR(st.st_mode)) return fail("cannot read case file '" + path + "': " + std::strerror(EISDIR));
    std::FILE *f = std::fopen(path.c_str(), "rb");
    if (!f) return fail("cannot read case file '" + path + "': " + std::strerror(errno));
    std::string buf;
    std::vector<char> chunk(1 << 16);
    bool too_large = false;
    while (true) {
      const std::size_t n = std::fread(chunk.data(), 1, chunk.size(), f);
      if (n == 0) break;
      buf.append(chunk.data(), n);
      if (buf.size() > kMaxBytes) {
        too_large = true;
        break;
      }
    }
    const bool read_error = std::ferror(f) != 0;
    const int e = errno;
    std::fclose(f);
    if (too_large) return fail("case file '" + path + "' is too large (more than 4 MiB)");
    if (read_error) return fail("cannot read case file '" + path + "': " + std::strerror(e));
    if (buf.empty()) return fail("case file '" + path + "' is empty");
    if (const std::size_t bad = utf8_invalid_offset(buf); bad != npos)
      return fail("case file '" + path + "' is not valid UTF-8 (byte offset " + std::to_string(bad) + ")");
    if (text) *text = std::move(buf);
    return true;
  } catch (const std::bad_alloc &) {
    return fail("cannot read case file '" + path + "': out of memory");
  } catch (...) {
    return fail("cannot read case file '" + path + "': unexpected error");
  }
}

LoadResult load_case_text(const std::string &yaml_text, const std::string &file_name, const std::vector<std::string> &overrides) {
  LoadResult res;
  try {
    Reporter R;
    R.file = file_name;
    R.overrides = &overrides;
    CaseSpec spec;
    try {
      load_impl(yaml_text, file_name, overrides, R, spec);
    } catch (const std::bad_alloc &) {
      R.at(-1, "", "out of memory while loading the case");
    } catch (const std::exception &e) {
      R.at(-1, "", std::string("internal error while loading the case: ") + show(e.what(), 200));
    } catch (...) {
      R.at(-1, "", "internal error while loading the case");
    }
    R.finish();
    if (R.errors.empty()) {
      res.resolved_yaml = to_yaml(spec);
      res.spec = std::move(spec);
      res.ok = true;
    } else {
      res.errors = std::move(R.errors);
    }
  } catch (...) {
    res = LoadResult();
    try {
      res.errors.push_back(file_name + ": internal error while loading the case");
    } catch (...) {
    }
  }
  return res;
}

std::string to_yaml(const CaseSpec &s) {
  try {
    std::ostringstream o;
    o << "# Resolved case: every key with its value (defaults included).\n";
    if (!s.source_file.empty()) o << "# Loaded from: " << show(s.source_file, 500) << "\n";
    o << "case:\n";
    o << "  name: " << quoted(s.name) << "\n";
    o << "  description: " << quoted(s.description) << "\n";
    o << "fluid:\n";
    o << "  density: " << num_text(s.fluid.density) << "\n";
    o << "  viscosity: " << num_text(s.fluid.viscosity) << "\n";
    o << "  gravity: " << pt(s.fluid.gravity) << "\n";
    const GeometrySpec &g = s.geometry;
    if (s.flume.enabled) {
      const FlumeSpec &fl = s.flume;
      o << "# flume: expanded into walls 'bed'" << (s.wave.type == WaveSpec::Type::paddle ? " and 'paddle'" : "") << ", one fluid region and the domain ["
        << pt(g.domain_lo) << ", " << pt(g.domain_hi) << "]\n";
      o << "# bed with the seawall: " << pts(fl.profile) << "\n";
      o << "flume:\n  bed: " << pts(fl.bed) << "\n  wall_height: " << num_text(fl.wall_height) << "\n";
      o << "water:\n  depth: " << num_text(fl.depth) << "\n";
      const SeawallSpec &sw = fl.seawall;
      o << "seawall:\n  type: " << ename(sw.type, {"none", "section", "polyline"}) << "\n";
      o << "  slope: " << (sw.vertical ? std::string("vertical") : num_text(sw.slope)) << "\n";
      o << "  crest: " << pt(sw.crest) << "\n  crest_width: " << num_text(sw.crest_width) << "\n  lee_run: " << num_text(sw.lee_run) << "\n";
      o << "  toe: " << ename(sw.toe, {"bed", "level"}) << "\n  toe_level: " << num_text(sw.toe_level) << "\n";
      if (sw.type == SeawallSpec::Type::polyline) o << "  points: " << pts(sw.points) << "\n";
      const WaveSpec &w = s.wave;
      o << "wave:\n  type: " << ename(w.type, {"none", "paddle", "solitary"}) << "\n  height: " << num_text(w.height) << "\n";
      o << "  input_height: " << num_text(w.input_height) << "\n";
      if (w.type == WaveSpec::Type::solitary) o << "  crest_x: " << num_text(w.crest_x) << "\n";
      if (w.has_time_origin) o << "  time_origin_x: " << num_text(w.time_origin_x) << "\n";
      if (w.calibration.enabled)
        o << "  calibration:\n    gauge: " << quoted(w.calibration.gauge) << "\n    tolerance: " << num_text(w.calibration.tolerance)
          << "\n    max_iterations: " << w.calibration.max_iterations << "\n";
    } else {
    o << "geometry:\n";
    o << "  walls:" << (g.walls.empty() ? " []" : "") << "\n";
    for (const auto &w : g.walls) {
      o << "    - name: " << quoted(w.name) << "\n";
      o << "      points: " << pts(w.points) << "\n";
      o << "      fluid_side: " << ename(w.fluid_side, {"left", "right"}) << "\n";
    }
    o << "  fluid:" << (g.fluid.empty() ? " []" : "") << "\n";
    for (const auto &r : g.fluid) {
      if (r.shape == FluidRegionSpec::Shape::box) {
        o << "    - box: [" << pt(r.lo) << ", " << pt(r.hi) << "]\n";
        o << "      wave:\n";
        o << "        amplitude: " << num_text(r.wave_amplitude) << "\n";
        o << "        mode: " << r.wave_mode << "\n";
      } else {
        o << "    - polygon: " << pts(r.polygon) << "\n";
      }
    }
    if (g.domain_given)
      o << "  domain: [" << pt(g.domain_lo) << ", " << pt(g.domain_hi) << "]\n";
    else
      o << "  # domain not given: the bounding box of walls and fluid grown by 4 l0, here [" << pt(g.domain_lo) << ", "
        << pt(g.domain_hi) << "]\n";
    }
    o << "resolution:\n";
    o << "  l0: " << num_text(s.resolution.l0) << "\n";
    o << "  jitter: " << num_text(s.resolution.jitter) << "\n";
    o << "  seed: " << s.resolution.seed << "\n";
    const TimeSpec &t = s.time;
    o << "time:\n";
    o << "  end: " << num_text(t.end) << "\n";
    o << "  mode: " << ename(t.mode, {"fixed", "adaptive"}) << "\n";
    o << "  dt: " << num_text(t.dt) << "\n";
    o << "  cfl: " << num_text(t.cfl) << "\n";
    o << "  cfl_max: " << num_text(t.cfl_max) << "\n";
    o << "  on_cfl_breach: " << ename(t.on_cfl_breach, {"warn", "stop"}) << "\n";
    const NumericsSpec &m = s.numerics;
    o << "numerics:\n";
    o << "  weight: " << ename(m.weight, {"mps", "quartic"}) << "\n";
    o << "  support_ratio: " << num_text(m.support_ratio) << "\n";
    o << "  density_ratio: " << num_text(m.density_ratio) << "\n";
    o << "  arc_radius_ratio: " << num_text(m.arc_radius_ratio) << "\n";
    o << "  wet_sector_shrink_deg: " << num_text(m.wet_sector_shrink_deg) << "\n";
    o << "  source: " << ename(m.source, {"divergence", "density", "mixed"}) << "\n";
    o << "  density_weight: " << num_text(m.density_weight) << "\n";
    o << "  artificial_viscosity: " << num_text(m.artificial_viscosity) << "\n";
    o << "  hyperviscosity: " << num_text(m.hyperviscosity) << "\n";
    o << "  regularisation_dt: " << num_text(m.regularisation_dt) << "\n";
    o << "  dry_wall_surface: " << b2s(m.dry_wall_surface) << "\n";
    o << "  min_neighbors: " << m.min_neighbors << "\n";
    o << "  rcond_min: " << num_text(m.rcond_min) << "\n";
    o << "  stencil_fallback_limit: " << num_text(m.stencil_fallback_limit) << "\n";
    o << "  shifting:\n";
    o << "    enabled: " << b2s(m.shifting.enabled) << "\n";
    o << "    scaling: " << ename(m.shifting.scaling, {"step", "velocity"}) << "\n";
    o << "    coefficient: " << num_text(m.shifting.coefficient) << "\n";
    o << "    max_fraction: " << num_text(m.shifting.max_fraction) << "\n";
    o << "    surface_tangential: " << b2s(m.shifting.surface_tangential) << "\n";
    o << "  packing:\n";
    o << "    iterations: " << m.packing.iterations << "\n";
    o << "    tolerance: " << num_text(m.packing.tolerance) << "\n";
    o << "    volumes: " << b2s(m.packing.volumes) << "\n";
    o << "  collision:\n";
    o << "    enabled: " << b2s(m.collision.enabled) << "\n";
    o << "    distance_ratio: " << num_text(m.collision.distance_ratio) << "\n";
    o << "    restitution: " << num_text(m.collision.restitution) << "\n";
    o << "    per_second: " << b2s(m.collision.per_second) << "\n";
    o << "  on_penetration: " << ename(m.on_penetration, {"stop", "reflect"}) << "\n";
    o << "  on_escape: " << ename(m.on_escape, {"remove", "stop"}) << "\n";
    o << "  wall_row: " << ename(m.wall_row, {"laplacian", "extrapolation"}) << "\n";
    o << "  clamp_negative_pressure: " << b2s(m.clamp_negative_pressure) << "\n";
    o << "  wall_wet: " << ename(m.wall_wet, {"arc", "proximity"}) << "\n";
    o << "  surface_gradient: " << ename(m.surface_gradient, {"second", "first"}) << "\n";
    o << "  density_kernel: " << ename(m.density_kernel, {"mps", "wendland"}) << "\n";
    o << "  wall_min_fluid: " << m.wall_min_fluid << "\n";
    o << "  sparse_surface_density: " << num_text(m.sparse_surface_density) << "\n";
    o << "  surface_distance_ratio: " << num_text(m.surface_distance_ratio) << "\n";
    o << "probes:" << (s.probes.empty() ? " []" : "") << "\n";
    for (const auto &p : s.probes) {
      o << "  - name: " << quoted(p.name) << "\n";
      o << "    type: " << ename(p.type, {"front", "column_height", "pressure", "kinetic_energy", "volume", "gauge", "force", "overtopping", "runup", "surface_mode"}) << "\n";
      switch (p.type) {
      case ProbeSpec::Type::front:
        o << "    direction: \"" << ename(p.direction, {"+x", "-x"}) << "\"\n";
        o << "    origin: " << num_text(p.origin) << "\n";
        break;
      case ProbeSpec::Type::column_height:
        o << "    x: " << num_text(p.x) << "\n";
        o << "    width: " << num_text(p.width) << "\n";
        break;
      case ProbeSpec::Type::pressure:
        if (p.face.empty())
          o << "    point: " << pt(p.point) << "\n";
        else
          o << "    face: " << quoted(p.face) << "\n    " << (p.fraction >= 0 ? "fraction: " + num_text(p.fraction) : "x: " + num_text(p.x))
            << "  # at " << pt(p.point) << "\n";
        break;
      case ProbeSpec::Type::gauge:
      case ProbeSpec::Type::overtopping: o << "    x: " << num_text(p.x) << "\n"; break;
      case ProbeSpec::Type::force:
        if (p.face.empty())
          o << "    points: " << pts(p.points) << "\n";
        else
          o << "    face: " << quoted(p.face) << "  # " << pts(p.points) << "\n";
        break;
      case ProbeSpec::Type::runup: o << "    x_min: " << num_text(p.x_min) << "\n    x_max: " << num_text(p.x_max) << "\n"; break;
      case ProbeSpec::Type::surface_mode:
        o << "    x_min: " << num_text(p.x_min) << "\n    x_max: " << num_text(p.x_max) << "\n    mode: " << p.mode << "\n";
        break;
      default: break;
      }
    }
    o << "balance:\n";
    o << "  interval: " << s.balance.interval << "\n";
    o << "  threshold: " << num_text(s.balance.threshold) << "\n";
    o << "output:\n";
    o << "  dir: " << quoted(s.output.dir) << "\n";
    o << "  snapshot_interval: " << num_text(s.output.snapshot_interval) << "\n";
    o << "  timeseries_interval: " << num_text(s.output.timeseries_interval) << "\n";
    o << "  monitor_every: " << s.output.monitor_every << "\n";
    o << "  fields: [";
    for (std::size_t k = 0; k < s.output.fields.size(); ++k) o << (k ? ", " : "") << s.output.fields[k];
    o << "]\n";
    o << "  compression: " << s.output.compression << "\n";
    o << "  checkpoint_interval: " << num_text(s.output.checkpoint_interval) << "\n";
    o << "  checkpoint_wall_interval: " << num_text(s.output.checkpoint_wall_interval) << "\n";
    o << "petsc:" << (s.petsc_options.empty() ? " {}" : "") << "\n";
    for (const auto &kv : s.petsc_options) {
      std::string k = kv.first;
      if (!k.empty() && k[0] == '-') k.erase(0, 1);
      o << "  " << quoted(k) << ": " << quoted(kv.second) << "\n";
    }
    return o.str();
  } catch (...) {
    return std::string();
  }
}

} // namespace cpm::casefile
