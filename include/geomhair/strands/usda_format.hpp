#pragma once
/// \file usda_format.hpp
/// Strands as a USD BasisCurves prim in a text `.usda` layer: written so that Blender, Houdini
/// and Unreal import it, and read back (what geomhair writes, and simple files like it).
///
/// Written: stage metadata `upAxis` and `metersPerUnit` (from the set, default "Y" and 1), one
/// `def BasisCurves "hair"` with `uniform token type = "linear"`, `int[] curveVertexCounts`,
/// `point3f[] points`, `float[] widths` (per vertex from the thickness, or one constant
/// width when the set has none), `float3[] extent`, and when present
/// `color3f[] primvars:displayColor` (vertex), `float[] primvars:transparency` (vertex) and
/// `texCoord2f[] primvars:st` (uniform: the root UV of each curve). Numbers are float32 in
/// their shortest exact form.
///
/// Read: every `BasisCurves` prim of the layer (their curves concatenated), the attributes
/// above, and the stage's upAxis / metersPerUnit. Time samples are refused.

#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/file_io.hpp"
#include "strand_set.hpp"

namespace geomhair {

namespace detail {

struct token {
  enum kind_t { end, word, string, number, punct } kind = end;
  std::string_view text;
  std::size_t line = 1;
};

class lexer {
 public:
  lexer(std::string_view text, const std::string& path) : text_(text), path_(path) {}

  token next() {
    skip();
    token t;
    t.line = line_;
    if (pos_ >= text_.size()) return t;
    const char c = text_[pos_];
    const std::size_t start = pos_;
    if (c == '"' || c == '\'') {
      // Strings, including USD's triple-quoted ones.
      const bool triple = text_.substr(pos_, 3) == std::string(3, c);
      const std::string close = triple ? std::string(3, c) : std::string(1, c);
      pos_ += close.size();
      const std::size_t stop = text_.find(close, pos_);
      if (stop == std::string_view::npos) fail("unterminated string", t.line);
      for (std::size_t i = pos_; i < stop; ++i)
        if (text_[i] == '\n') ++line_;
      t.kind = token::string;
      t.text = text_.substr(pos_, stop - pos_);
      pos_ = stop + close.size();
      return t;
    }
    if (std::string_view("()[]{}=,<>@").find(c) != std::string_view::npos) {
      ++pos_;
      t.kind = token::punct;
      t.text = text_.substr(start, 1);
      return t;
    }
    while (pos_ < text_.size()) {
      const char d = text_[pos_];
      if (d == ' ' || d == '\t' || d == '\r' || d == '\n' ||
          std::string_view("()[]{}=,<>@\"'#").find(d) != std::string_view::npos)
        break;
      ++pos_;
    }
    // Array types ("int[]", "point3f[]") are one word.
    if (text_.substr(pos_, 2) == "[]") pos_ += 2;
    t.text = text_.substr(start, pos_ - start);
    const char f = t.text[0];
    t.kind = (f == '-' || f == '+' || f == '.' || (f >= '0' && f <= '9')) ? token::number : token::word;
    if (t.text == "nan" || t.text == "inf" || t.text == "-inf") t.kind = token::number;
    return t;
  }
  token peek() {
    const std::size_t p = pos_, l = line_;
    token t = next();
    pos_ = p;
    line_ = l;
    return t;
  }
  token expect(std::string_view punct) {
    token t = next();
    if (t.kind != token::punct || t.text != punct)
      fail("expected '" + std::string(punct) + "', found '" + std::string(t.text) + "'", t.line);
    return t;
  }
  [[noreturn]] void fail(const std::string& message, std::size_t line) const {
    throw error(message, error::at_line(path_, line));
  }
  const std::string& path() const { return path_; }

 private:
  void skip() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n') {
        ++line_;
        ++pos_;
      } else if (c == ' ' || c == '\t' || c == '\r') {
        ++pos_;
      } else if (c == '#') {
        while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
      } else {
        break;
      }
    }
  }
  std::string_view text_;
  std::string path_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
};

// float32 attributes are parsed as float (`as_float`) so that a shortest float text reads back
// exactly; counts as double.
inline double to_number(lexer& lex, const token& t, bool as_float = true) {
  if (t.kind != token::number) lex.fail("expected a number, found '" + std::string(t.text) + "'", t.line);
  std::string_view s = t.text;
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  if (!as_float) {
    double value = 0;
    if (!text_cursor::parse_number(s, value))
      lex.fail("expected a number, found '" + std::string(t.text) + "'", t.line);
    if (!std::isfinite(value)) lex.fail("a number is not finite ('" + std::string(t.text) + "')", t.line);
    return value;
  }
  float value = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), value);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size())
    lex.fail("expected a number, found '" + std::string(t.text) + "'", t.line);
  if (!std::isfinite(value)) lex.fail("a number is not finite ('" + std::string(t.text) + "')", t.line);
  return double(value);
}

// Skips one value: a number, word, string, tuple, list, or path <...>.
inline void skip_value(lexer& lex) {
  token t = lex.next();
  if (t.kind == token::end) lex.fail("unexpected end of file", t.line);
  if (t.kind != token::punct) return;
  const char open = t.text[0];
  const char close = open == '(' ? ')' : open == '[' ? ']' : open == '{' ? '}' : open == '<' ? '>' : 0;
  if (!close) lex.fail("unexpected '" + std::string(t.text) + "'", t.line);
  if (open == '<') {
    // A path: everything up to '>'.
    do {
      t = lex.next();
      if (t.kind == token::end) lex.fail("unexpected end of file inside a path", t.line);
    } while (!(t.kind == token::punct && t.text == ">"));
    return;
  }
  int depth = 1;
  while (depth > 0) {
    t = lex.next();
    if (t.kind == token::end) lex.fail("unexpected end of file inside brackets", t.line);
    if (t.kind == token::punct && (t.text[0] == '(' || t.text[0] == '[' || t.text[0] == '{')) ++depth;
    if (t.kind == token::punct && (t.text[0] == ')' || t.text[0] == ']' || t.text[0] == '}')) --depth;
  }
}

// Parses a list of numbers or of tuples of `width` numbers into `out`.
inline void number_list(lexer& lex, int width, std::vector<double>& out, bool as_float = true) {
  lex.expect("[");
  token t = lex.peek();
  if (t.kind == token::punct && t.text == "]") {
    lex.next();
    return;
  }
  for (;;) {
    if (width > 1) {
      lex.expect("(");
      for (int k = 0; k < width; ++k) {
        out.push_back(to_number(lex, lex.next(), as_float));
        if (k + 1 < width) lex.expect(",");
      }
      lex.expect(")");
    } else {
      out.push_back(to_number(lex, lex.next(), as_float));
    }
    t = lex.next();
    if (t.kind == token::punct && t.text == "]") return;
    if (t.kind != token::punct || t.text != ",") lex.fail("expected ',' or ']' in a list", t.line);
  }
}

// Parses "( interpolation = "vertex" ... )" after an attribute, returning the interpolation.
inline std::string attribute_metadata(lexer& lex) {
  std::string interpolation;
  token t = lex.peek();
  if (!(t.kind == token::punct && t.text == "(")) return interpolation;
  lex.next();
  for (;;) {
    t = lex.next();
    if (t.kind == token::punct && t.text == ")") return interpolation;
    if (t.kind == token::end) lex.fail("unexpected end of file in attribute metadata", t.line);
    if (t.kind == token::word && t.text == "interpolation") {
      lex.expect("=");
      const token v = lex.next();
      interpolation = std::string(v.text);
    } else if (t.kind == token::word) {
      lex.expect("=");
      skip_value(lex);
    }
  }
}

struct curves {
  std::vector<double> points, widths, colors, transparency, st;
  std::vector<long long> counts;
  std::string widths_interpolation, st_interpolation;
  std::size_t line = 0, points_line = 0;
};

inline void prim_body(lexer& lex, bool is_curves, std::vector<curves>& found, std::size_t depth);

inline void prim(lexer& lex, std::vector<curves>& found, std::size_t depth = 1) {
  // Nested prims recurse: a depth limit keeps a hostile file from overflowing the stack.
  if (depth > limits::max_nesting_depth())
    lex.fail("prims nested deeper than the limit of " + std::to_string(limits::max_nesting_depth()) +
                 " levels (set GEOMHAIR_MAX_NESTING_DEPTH to raise it)",
             lex.peek().line);
  // After "def"/"over"/"class": optional type name, then the prim name string.
  token t = lex.next();
  bool is_curves = false;
  if (t.kind == token::word) {
    is_curves = t.text == "BasisCurves";
    t = lex.next();
  }
  if (t.kind != token::string) lex.fail("expected a prim name", t.line);
  t = lex.peek();
  if (t.kind == token::punct && t.text == "(") skip_value(lex);
  lex.expect("{");
  if (is_curves) {
    found.emplace_back();
    found.back().line = t.line;
  }
  prim_body(lex, is_curves, found, depth);
}

inline void prim_body(lexer& lex, bool is_curves, std::vector<curves>& found, std::size_t depth) {
  const std::size_t mine = found.size() - (is_curves ? 1 : 0);
  for (;;) {
    token t = lex.next();
    if (t.kind == token::end) lex.fail("unexpected end of file: a prim is not closed", t.line);
    if (t.kind == token::punct && t.text == "}") return;
    if (t.kind == token::word && (t.text == "def" || t.text == "over" || t.text == "class")) {
      prim(lex, found, depth + 1);
      continue;
    }
    // An attribute or relationship: [custom] [uniform|varying] type name [= value] [(metadata)]
    std::vector<token> words;
    while (t.kind == token::word) {
      words.push_back(t);
      const token p = lex.peek();
      if (p.kind != token::word) break;
      t = lex.next();
    }
    if (words.empty()) lex.fail("unexpected '" + std::string(t.text) + "' in a prim", t.line);
    const std::string_view name = words.back().text;
    const std::string_view type = words.size() >= 2 ? words[words.size() - 2].text : std::string_view();
    if (name.size() > 12 && name.substr(name.size() - 12) == ".timeSamples")
      lex.fail("time-sampled attributes are not supported", t.line);
    token p = lex.peek();
    if (!(p.kind == token::punct && p.text == "=")) {
      attribute_metadata(lex);
      continue;
    }
    lex.next();
    if (!is_curves) {
      skip_value(lex);
      attribute_metadata(lex);
      continue;
    }
    curves& c = found[mine];
    if (name == "points" && type == "point3f[]") {
      c.points_line = p.line;
      number_list(lex, 3, c.points);
    } else if (name == "curveVertexCounts") {
      std::vector<double> counts;
      number_list(lex, 1, counts, false);
      for (double v : counts) {
        if (v < 0 || v != std::floor(v) || v > 2147483647.0) lex.fail("a curve vertex count is not a count", p.line);
        c.counts.push_back((long long)v);
      }
    } else if (name == "widths") {
      number_list(lex, 1, c.widths);
      c.widths_interpolation = attribute_metadata(lex);
      continue;
    } else if (name == "primvars:displayColor") {
      number_list(lex, 3, c.colors);
    } else if (name == "primvars:transparency") {
      number_list(lex, 1, c.transparency);
    } else if (name == "primvars:st") {
      number_list(lex, 2, c.st);
      c.st_interpolation = attribute_metadata(lex);
      continue;
    } else if (name == "type") {
      const token v = lex.next();
      if (v.text != "linear")
        lex.fail("only linear BasisCurves are supported (type = \"" + std::string(v.text) + "\")", v.line);
    } else {
      skip_value(lex);
    }
    attribute_metadata(lex);
  }
}

inline void put_float(std::string& out, double v) { append_number(out, float(v)); }

}  // namespace detail

/// Parses `.usda` text (see the file comment); `path` names it in errors.
inline strand_set read_usda_strands_text(std::string_view text, const std::string& path) {
  using namespace detail;
  if (text.substr(0, 5) != "#usda") throw error("not a text USD layer (no \"#usda\" header)", error::at_line(path, 1));
  lexer lex(text, path);
  strand_set set;
  std::vector<curves> found;
  token t = lex.peek();
  if (t.kind == token::punct && t.text == "(") {
    lex.next();
    for (;;) {
      t = lex.next();
      if (t.kind == token::punct && t.text == ")") break;
      if (t.kind == token::end) lex.fail("unexpected end of file in the layer metadata", t.line);
      if (t.kind == token::string) continue;  // the layer's doc string
      if (t.kind != token::word) lex.fail("unexpected '" + std::string(t.text) + "' in the layer metadata", t.line);
      const std::string_view key = t.text;
      lex.expect("=");
      if (key == "upAxis") {
        const token v = lex.next();
        if (v.text == "Y") set.up_axis = 'y';
        else if (v.text == "Z") set.up_axis = 'z';
        else lex.fail("upAxis must be \"Y\" or \"Z\"", v.line);
      } else if (key == "metersPerUnit") {
        const token v = lex.next();
        set.meters_per_unit = to_number(lex, v);
        if (!(set.meters_per_unit > 0)) lex.fail("metersPerUnit must be positive", v.line);
      } else {
        skip_value(lex);
      }
    }
  }
  for (;;) {
    t = lex.next();
    if (t.kind == token::end) break;
    if (t.kind == token::word && (t.text == "def" || t.text == "over" || t.text == "class")) {
      prim(lex, found);
    } else {
      lex.fail("unexpected '" + std::string(t.text) + "' at the top level", t.line);
    }
  }
  if (found.empty()) throw error("no BasisCurves prim in the layer", path);
  bool all_widths = true, all_colors = true, all_transparency = true, all_st = true;
  std::size_t total = 0;
  for (const curves& c : found) {
    long long sum = 0;
    for (long long n : c.counts) sum += n;
    if (std::uint64_t(sum) * 3 != c.points.size())
      throw error("curveVertexCounts sum to " + std::to_string(sum) + " but there are " +
                      std::to_string(c.points.size() / 3) + " points",
                  error::at_line(path, c.points_line ? c.points_line : c.line));
    const std::size_t n = std::size_t(sum);
    total += n;
    const bool vertex_widths =
        c.widths.size() == n && c.widths_interpolation != "constant" && c.widths_interpolation != "uniform" && n > 0;
    if (!c.widths.empty() && !vertex_widths && c.widths.size() != 1 && c.widths.size() != c.counts.size())
      throw error("widths has " + std::to_string(c.widths.size()) + " values for " + std::to_string(n) + " points",
                  error::at_line(path, c.line));
    all_widths = all_widths && vertex_widths;
    if (!c.colors.empty() && c.colors.size() != 3 * n)
      throw error("primvars:displayColor must have one colour per point", error::at_line(path, c.line));
    all_colors = all_colors && !c.colors.empty();
    if (!c.transparency.empty() && c.transparency.size() != n)
      throw error("primvars:transparency must have one value per point", error::at_line(path, c.line));
    all_transparency = all_transparency && !c.transparency.empty();
    if (!c.st.empty() && c.st.size() != 2 * c.counts.size())
      throw error("primvars:st must have one UV per curve", error::at_line(path, c.line));
    all_st = all_st && !c.st.empty();
  }
  limits::check_strand_points(total, path);
  set.points.resize(Eigen::Index(total), 3);
  if (all_widths) set.thickness.resize(Eigen::Index(total));
  if (all_colors) set.colors.resize(Eigen::Index(total), 3);
  if (all_transparency) set.transparency.resize(Eigen::Index(total));
  std::size_t strands = 0;
  for (const curves& c : found) strands += c.counts.size();
  if (all_st) set.root_uv.resize(Eigen::Index(strands), 2);
  Eigen::Index row = 0, curve = 0;
  for (const curves& c : found) {
    const std::size_t n = c.points.size() / 3;
    for (std::size_t i = 0; i < n; ++i, ++row) {
      for (int k = 0; k < 3; ++k) set.points(row, k) = c.points[3 * i + std::size_t(k)];
      if (all_widths) set.thickness[row] = c.widths[i];
      if (all_colors)
        for (int k = 0; k < 3; ++k) set.colors(row, k) = c.colors[3 * i + std::size_t(k)];
      if (all_transparency) set.transparency[row] = c.transparency[i];
    }
    for (std::size_t s = 0; s < c.counts.size(); ++s, ++curve) {
      set.counts.push_back(int(c.counts[s]));
      if (all_st) set.root_uv.row(curve) << c.st[2 * s], c.st[2 * s + 1];
    }
  }
  return set;
}

/// Reads a `.usda` file of BasisCurves; throws `error` naming the file and line.
inline strand_set read_usda_strands(const std::string& path) { return read_usda_strands_text(read_file(path), path); }

/// Width written when the set has no thickness: 80 micrometres (a human hair) in file units.
inline double usda_default_width(const strand_set& set) {
  const double mpu = set.meters_per_unit > 0 ? set.meters_per_unit : 1.0;
  return 80e-6 / mpu;
}

/// `.usda` text of `set` (see the file comment).
inline std::string usda_strands_text(const strand_set& set) {
  using namespace detail;
  set.validate("write_usda_strands");
  for (std::size_t s = 0; s < set.counts.size(); ++s)
    if (set.counts[s] < 2)
      throw error("strand " + std::to_string(s) + " has fewer than 2 points; a linear curve needs 2",
                  "write_usda_strands");
  const double mpu = set.meters_per_unit > 0 ? set.meters_per_unit : 1.0;
  std::string out = "#usda 1.0\n(\n    defaultPrim = \"hair\"\n    doc = \"hair strands written by geomhair\"\n";
  out += "    metersPerUnit = ";
  put_float(out, mpu);
  out += std::string("\n    upAxis = \"") + (set.up_axis == 'z' ? "Z" : "Y") + "\"\n)\n\n";
  out += "def BasisCurves \"hair\"\n{\n    uniform token type = \"linear\"\n    uniform token wrap = \"nonperiodic\"\n";
  out += "    int[] curveVertexCounts = [";
  for (std::size_t s = 0; s < set.counts.size(); ++s) {
    if (s) out += ", ";
    append_number(out, (long long)set.counts[s]);
  }
  out += "]\n";
  auto tuple_list = [&out](const Eigen::MatrixXd& m) {
    out += '[';
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      if (i) out += ", ";
      out += '(';
      for (Eigen::Index k = 0; k < m.cols(); ++k) {
        if (k) out += ", ";
        put_float(out, m(i, k));
      }
      out += ')';
    }
    out += ']';
  };
  auto scalar_list = [&out](const Eigen::VectorXd& v) {
    out += '[';
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      if (i) out += ", ";
      put_float(out, v[i]);
    }
    out += ']';
  };
  out += "    point3f[] points = ";
  tuple_list(set.points);
  out += "\n    float[] widths = ";
  if (set.thickness.size()) {
    scalar_list(set.thickness);
    out += " (\n        interpolation = \"vertex\"\n    )\n";
  } else {
    out += '[';
    put_float(out, usda_default_width(set));
    out += "] (\n        interpolation = \"constant\"\n    )\n";
  }
  if (set.num_points() > 0) {
    Eigen::MatrixXd extent(2, 3);
    for (int k = 0; k < 3; ++k) {
      extent(0, k) = double(float(set.points.col(k).minCoeff()));
      extent(1, k) = double(float(set.points.col(k).maxCoeff()));
    }
    out += "    float3[] extent = ";
    tuple_list(extent);
    out += '\n';
  }
  if (set.colors.size()) {
    out += "    color3f[] primvars:displayColor = ";
    tuple_list(set.colors);
    out += " (\n        interpolation = \"vertex\"\n    )\n";
  }
  if (set.transparency.size()) {
    out += "    float[] primvars:transparency = ";
    scalar_list(set.transparency);
    out += " (\n        interpolation = \"vertex\"\n    )\n";
  }
  if (set.root_uv.size()) {
    out += "    texCoord2f[] primvars:st = ";
    tuple_list(set.root_uv);
    out += " (\n        interpolation = \"uniform\"\n    )\n";
  }
  out += "}\n";
  return out;
}

/// Writes `set` as a `.usda` BasisCurves layer (atomically).
inline void write_usda_strands(const std::string& path, const strand_set& set) {
  write_file_atomically(path, usda_strands_text(set));
}

}  // namespace geomhair
