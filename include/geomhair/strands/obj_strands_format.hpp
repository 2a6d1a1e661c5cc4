#pragma once
/// \file obj_strands_format.hpp
/// Strands as Wavefront OBJ polylines (`v` vertices and `l` lines), read and written.
///
/// Reading: every `l` element is a strand through the listed vertices (1-based, negative =
/// relative). Exporters that write each segment as its own two-vertex `l` (Blender's edges) are
/// handled: a `l` that starts where the previous one ended continues that strand. `v` may carry
/// an RGB colour after x y z (a common extension); other elements (`vn`, `vt`, `f`, `o`, `g`,
/// ...) are ignored. Writing: all points as `v`, one `l` per strand, numbers in the shortest
/// form that reads back exactly.

#include <algorithm>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/file_io.hpp"
#include "strand_set.hpp"

namespace geomhair {

/// Parses OBJ text (see the file comment); `path` names it in errors.
inline strand_set read_obj_strands_text(std::string_view text, const std::string& path) {
  std::vector<double> v;      // x y z per vertex
  std::vector<double> color;  // r g b per vertex, when every vertex has one
  bool all_colored = true;
  std::vector<std::vector<std::int64_t>> lines;
  std::size_t line_number = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_number;
    if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    text_cursor cur(line, path, line_number);
    if (cur.at_end()) continue;
    const std::string_view key = cur.token();
    if (key == "v") {
      for (int k = 0; k < 3; ++k) v.push_back(cur.number("a vertex coordinate"));
      if (!cur.at_end()) {
        double c[3];
        for (double& x : c) x = cur.number("a vertex colour component");
        color.insert(color.end(), c, c + 3);
        if (!cur.at_end()) cur.number("a vertex weight");  // x y z w form: accepted, ignored
      } else {
        all_colored = false;
      }
    } else if (key == "l") {
      std::vector<std::int64_t> ids;
      const auto vertex_count = static_cast<std::int64_t>(v.size() / 3);
      while (!cur.at_end()) {
        std::string_view t = cur.token("a vertex index");
        // "l 1/1 2/2": the vertex index is what precedes the slash.
        if (const auto slash = t.find('/'); slash != std::string_view::npos) t = t.substr(0, slash);
        text_cursor one(t, path, line_number);
        std::int64_t id = one.integer("a vertex index", -vertex_count, vertex_count);
        if (id == 0) cur.fail("vertex index 0 (OBJ indices start at 1)");
        id = id > 0 ? id - 1 : vertex_count + id;
        ids.push_back(id);
      }
      if (ids.empty()) cur.fail("a line element without vertices");
      if (!lines.empty() && ids.size() >= 2 && lines.back().size() >= 2 && lines.back().back() == ids.front())
        lines.back().insert(lines.back().end(), ids.begin() + 1, ids.end());
      else lines.push_back(std::move(ids));
    }
  }
  if (lines.empty()) throw error("no polylines (`l` elements) in the file", path);
  strand_set set;
  std::size_t total = 0;
  for (const auto& l : lines) total += l.size();
  limits::check_strand_points(total, path);
  set.points.resize(Eigen::Index(total), 3);
  const bool colored = all_colored && !color.empty() && color.size() == v.size();
  if (colored) set.colors.resize(Eigen::Index(total), 3);
  Eigen::Index row = 0;
  for (const auto& l : lines) {
    for (std::int64_t id : l) {
      for (int k = 0; k < 3; ++k) {
        set.points(row, k) = v[std::size_t(id) * 3 + std::size_t(k)];
        if (colored) set.colors(row, k) = color[std::size_t(id) * 3 + std::size_t(k)];
      }
      ++row;
    }
    set.counts.push_back(int(l.size()));
  }
  return set;
}

/// Reads an OBJ file of polylines; throws `error` naming the file and line.
inline strand_set read_obj_strands(const std::string& path) { return read_obj_strands_text(read_file(path), path); }

/// OBJ text of `set` (colours after x y z when present).
inline std::string obj_strands_text(const strand_set& set) {
  set.validate("write_obj_strands");
  std::string out = "# hair strands written by geomhair: one `l` per strand, root first\n";
  out.reserve(out.size() + 40 * set.num_points() + 8 * set.num_points());
  const bool colored = set.colors.size() != 0;
  for (Eigen::Index i = 0; i < set.points.rows(); ++i) {
    out += "v ";
    for (int k = 0; k < 3; ++k) {
      append_number(out, set.points(i, k));
      out += k < 2 ? " " : "";
    }
    if (colored)
      for (int k = 0; k < 3; ++k) {
        out += ' ';
        append_number(out, set.colors(i, k));
      }
    out += '\n';
  }
  long long next = 1;
  for (std::size_t s = 0; s < set.counts.size(); ++s) {
    if (set.counts[s] < 1)
      throw error("strand " + std::to_string(s) + " has no points; OBJ cannot hold an empty strand",
                  "write_obj_strands");
    out += 'l';
    for (int i = 0; i < set.counts[s]; ++i) {
      out += ' ';
      append_number(out, next++);
    }
    out += '\n';
  }
  return out;
}

/// Writes `set` as OBJ polylines (atomically).
inline void write_obj_strands(const std::string& path, const strand_set& set) {
  write_file_atomically(path, obj_strands_text(set));
}

}  // namespace geomhair
