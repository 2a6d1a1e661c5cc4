#pragma once
/// \file off.hpp
/// Geomview OFF meshes: `read_off`, `write_off`.
///
/// Reads the header keyword `OFF` with the optional prefixes `ST` (texture coordinates, the
/// last two values of a vertex line), `C` (colours, skipped) and `N` (normals after x y z), the
/// counts (on the keyword line or the next), one vertex per line and one polygon per line
/// (`n i0 ... i(n-1)`, a trailing colour skipped). Comments and blank lines are skipped.

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/file_io.hpp"
#include "mesh_arrays.hpp"
#include "text_lines.hpp"

namespace geomhair {

/// Parses OFF text; `path` names the source in errors.
/// \throw error naming the file and line of the first problem
inline mesh_arrays parse_off(std::string_view text, const std::string& path) {
  if (text.empty()) throw error("empty file", error::at_offset(path, 0));
  detail::text_lines lines(text, path);
  std::string_view line;
  if (!lines.next(line)) throw error("OFF file has no header", path);
  std::string_view rest = line;
  std::string_view keyword = detail::next_token(rest);
  bool texture = false, normals = false;
  if (keyword.size() >= 2 && keyword.substr(0, 2) == "ST") {
    texture = true;
    keyword.remove_prefix(2);
  }
  if (!keyword.empty() && keyword[0] == 'C') keyword.remove_prefix(1);
  if (!keyword.empty() && keyword[0] == 'N') {
    normals = true;
    keyword.remove_prefix(1);
  }
  if (keyword != "OFF") {
    if (keyword.find("OFF") != std::string_view::npos)
      lines.fail("unsupported OFF variant " + detail::quote_token(line.substr(0, 10)) + " (4D or n-dimensional)");
    lines.fail("not an OFF file (the header is not 'OFF')");
  }
  if (detail::text_lines::trim(rest).empty()) {
    if (!lines.next(line)) lines.fail("OFF file has no counts line");
    rest = line;
  }
  long long counts[3] = {0, 0, 0};
  for (int i = 0; i < 2; ++i) {
    const std::string_view token = detail::next_token(rest);
    if (!detail::parse_integer(token, counts[i]) || counts[i] < 0)
      lines.fail(std::string(i == 0 ? "vertex" : "face") +
                 " count is not a non-negative integer: " + detail::quote_token(token));
  }
  // A vertex line has at least "0 0 0\n", a face line at least "3 0 1 2\n".
  const long long room = static_cast<long long>(lines.remaining_bytes());
  if (counts[0] > room / 6 + 1)
    lines.fail("vertex count " + std::to_string(counts[0]) + " is larger than the file can hold");
  if (counts[1] > (room - 6 * counts[0]) / 8 + 1)
    lines.fail("face count " + std::to_string(counts[1]) + " is larger than the file can hold");
  const std::size_t nv = std::size_t(counts[0]), nf = std::size_t(counts[1]);
  limits::check_mesh_elements(nv, "vertex count", lines.path());
  limits::check_mesh_elements(nf, "face count", lines.path());
  if (nv >= std::size_t(std::numeric_limits<int>::max())) lines.fail("too many vertices");
  mesh_arrays m;
  m.V.resize(Eigen::Index(nv), 3);
  if (texture) m.UV.resize(Eigen::Index(nv), 2);
  if (normals) m.N.resize(Eigen::Index(nv), 3);
  std::vector<double> values;
  for (std::size_t i = 0; i < nv; ++i) {
    if (!lines.next(line))
      lines.fail("file ends after " + std::to_string(i) + " of " + std::to_string(nv) + " vertices");
    values.clear();
    rest = line;
    for (std::string_view token = detail::next_token(rest); !token.empty(); token = detail::next_token(rest)) {
      double value;
      if (!text_cursor::parse_number(token, value))
        lines.fail("vertex " + std::to_string(i) + ": not a number: " + detail::quote_token(token));
      values.push_back(value);
    }
    const std::size_t needed = 3 + (normals ? 3 : 0) + (texture ? 2 : 0);
    if (values.size() < needed)
      lines.fail("vertex " + std::to_string(i) + " has " + std::to_string(values.size()) + " values, needs " +
                 std::to_string(needed));
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(values[std::size_t(k)]))
        lines.fail("vertex " + std::to_string(i) + " has a non-finite coordinate");
      m.V(Eigen::Index(i), k) = values[std::size_t(k)];
    }
    if (normals)
      for (int k = 0; k < 3; ++k) m.N(Eigen::Index(i), k) = values[3 + std::size_t(k)];
    if (texture)
      for (int k = 0; k < 2; ++k) m.UV(Eigen::Index(i), k) = values[values.size() - 2 + std::size_t(k)];
  }
  std::vector<int> face;
  for (std::size_t f = 0; f < nf; ++f) {
    if (!lines.next(line)) lines.fail("file ends after " + std::to_string(f) + " of " + std::to_string(nf) + " faces");
    rest = line;
    long long n = 0;
    const std::string_view count_token = detail::next_token(rest);
    if (!detail::parse_integer(count_token, n) || n < 3)
      lines.fail("face " + std::to_string(f) + ": corner count " + detail::quote_token(count_token) +
                 " is not an integer >= 3");
    if (n > static_cast<long long>(line.size()))
      lines.fail("face " + std::to_string(f) + " lists fewer corners than it declares");
    face.clear();
    for (long long c = 0; c < n; ++c) {
      const std::string_view token = detail::next_token(rest);
      long long index = 0;
      if (token.empty()) lines.fail("face " + std::to_string(f) + " lists fewer corners than it declares");
      if (!detail::parse_integer(token, index))
        lines.fail("face " + std::to_string(f) + ": index is not an integer: " + detail::quote_token(token));
      if (index < 0 || index >= static_cast<long long>(nv))
        lines.fail("face " + std::to_string(f) + " references vertex " + std::to_string(index) + ", but there are " +
                   std::to_string(nv) + " vertices");
      face.push_back(int(index));
    }
    m.polygons.add(face.data(), int(face.size()));
  }
  m.triangulate();
  return m;
}

/// Reads an OFF file.
inline mesh_arrays read_off(const std::string& path) { return parse_off(read_file(path), path); }

/// The OFF text of a mesh (`m.polygons` when set, else the triangles of `m.F`).
inline std::string off_text(const mesh_arrays& m) {
  const bool polygons = !m.polygons.empty();
  const std::size_t nf = polygons ? m.polygons.size() : std::size_t(m.F.rows());
  std::string out = "OFF\n" + std::to_string(m.V.rows()) + " " + std::to_string(nf) + " 0\n";
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    for (int k = 0; k < 3; ++k) {
      if (k) out += ' ';
      append_number(out, m.V(i, k));
    }
    out += '\n';
  }
  for (std::size_t f = 0; f < nf; ++f) {
    const int n = polygons ? m.polygons.degree(f) : int(m.F.cols());
    append_number(out, static_cast<long long>(n));
    for (int c = 0; c < n; ++c) {
      out += ' ';
      append_number(out, static_cast<long long>(polygons ? m.polygons.begin(f)[c] : m.F(Eigen::Index(f), c)));
    }
    out += '\n';
  }
  return out;
}

/// Writes a mesh as OFF, atomically.
inline void write_off(const std::string& path, const mesh_arrays& m) { write_file_atomically(path, off_text(m)); }

}  // namespace geomhair
