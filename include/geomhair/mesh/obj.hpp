#pragma once
/// \file obj.hpp
/// Wavefront OBJ meshes: `read_obj`, `write_obj`.
///
/// Reads `v` (x y z, extra values such as w or colours ignored), `vt`, `vn` and polygon `f`
/// lines with corners `v`, `v/vt`, `v//vn` or `v/vt/vn`, 1-based or negative (relative to the
/// end) indices; comments, blank lines, CRLF endings and other statements (o, g, s, usemtl,
/// mtllib, l, p) are skipped. OBJ stores texture coordinates and normals per face corner;
/// `mesh_arrays` keeps them per vertex: the first corner's value wins and vertices whose corners
/// disagree are counted in `attribute_conflicts`, unless `split_attribute_seams` makes one vertex
/// per distinct (v, vt, vn) combination.

#include <algorithm>
#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/file_io.hpp"
#include "mesh_arrays.hpp"
#include "text_lines.hpp"

namespace geomhair {

/// Options of `read_obj`.
struct obj_read_options {
  /// Make one vertex per distinct (v, vt, vn) corner combination, so that texture seams are
  /// kept exactly (the mesh is then cut open along the seams).
  bool split_attribute_seams = false;
};

/// Parses OBJ text; `path` names the source in errors.
/// \throw error naming the file and line of the first problem
inline mesh_arrays parse_obj(std::string_view text, const std::string& path, const obj_read_options& options = {}) {
  if (text.empty()) throw error("empty file", error::at_offset(path, 0));
  detail::text_lines lines(text, path);
  std::vector<double> positions, texcoords, normals;
  std::vector<int> corner_v, corner_t, corner_n;  // 0-based, -1 when absent
  // Faces with positive indices past what was defined so far: (first corner, line), checked at the end.
  std::vector<std::pair<std::size_t, std::size_t>> forward_faces;
  polygon_list polys;
  std::string_view line;
  auto number = [&](std::string_view& rest, const char* what) {
    const std::string_view token = detail::next_token(rest);
    if (token.empty()) lines.fail(std::string("missing ") + what);
    double value;
    if (!text_cursor::parse_number(token, value))
      lines.fail(std::string(what) + " is not a number: " + detail::quote_token(token));
    if (!std::isfinite(value)) lines.fail(std::string(what) + " is not finite: " + detail::quote_token(token));
    return value;
  };
  // Resolves a 1-based or negative index against `count` elements read so far.
  auto resolve = [&](std::string_view token, std::size_t count, const char* what) -> long long {
    long long i = 0;
    if (!detail::parse_integer(token, i))
      lines.fail(std::string(what) + " index is not an integer: " + detail::quote_token(token));
    if (i == 0) lines.fail(std::string(what) + " index 0 (OBJ indices start at 1)");
    if (i < 0) {
      // Compared as i < -count: negating i itself overflows for -2^63.
      if (i < -static_cast<long long>(count))
        lines.fail(std::string(what) + " index " + std::to_string(i) + " refers before the first of the " +
                   std::to_string(count) + " defined so far");
      return static_cast<long long>(count) + i;
    }
    if (i > static_cast<long long>(std::numeric_limits<int>::max()))
      lines.fail(std::string(what) + " index is too large");
    return i - 1;
  };
  std::vector<int> face;
  const std::size_t max_elements = std::size_t(limits::max_mesh_elements());
  while (lines.next(line)) {
    std::string_view rest = line;
    const std::string_view key = detail::next_token(rest);
    if (key == "v") {
      if (positions.size() / 3 >= max_elements)
        limits::check_mesh_elements(positions.size() / 3 + 1, "vertex count", lines.path());
      for (const char* c : {"x coordinate", "y coordinate", "z coordinate"}) positions.push_back(number(rest, c));
    } else if (key == "vt") {
      texcoords.push_back(number(rest, "texture u"));
      texcoords.push_back(detail::text_lines::trim(rest).empty() ? 0.0 : number(rest, "texture v"));
    } else if (key == "vn") {
      for (const char* c : {"normal x", "normal y", "normal z"}) normals.push_back(number(rest, c));
    } else if (key == "f") {
      face.clear();
      bool forward = false;
      while (true) {
        const std::string_view corner = detail::next_token(rest);
        if (corner.empty()) break;
        const std::size_t s1 = corner.find('/');
        const std::string_view tv = corner.substr(0, s1);
        std::string_view tt, tn;
        if (s1 != std::string_view::npos) {
          const std::size_t s2 = corner.find('/', s1 + 1);
          tt = corner.substr(s1 + 1, s2 == std::string_view::npos ? std::string_view::npos : s2 - s1 - 1);
          if (s2 != std::string_view::npos) tn = corner.substr(s2 + 1);
        }
        const long long v = resolve(tv, positions.size() / 3, "vertex");
        const long long t = tt.empty() ? -1 : resolve(tt, texcoords.size() / 2, "texture coordinate");
        const long long n = tn.empty() ? -1 : resolve(tn, normals.size() / 3, "normal");
        if (v >= static_cast<long long>(positions.size() / 3) || t >= static_cast<long long>(texcoords.size() / 2) ||
            n >= static_cast<long long>(normals.size() / 3))
          forward = true;
        corner_v.push_back(int(v));
        corner_t.push_back(int(t));
        corner_n.push_back(int(n));
        face.push_back(int(v));
      }
      if (face.size() < 3) lines.fail("a face needs at least 3 corners, got " + std::to_string(face.size()));
      if (corner_v.size() >= std::size_t(std::numeric_limits<int>::max())) lines.fail("too many face corners");
      if (forward) forward_faces.emplace_back(corner_v.size() - face.size(), lines.line());
      if (polys.size() >= max_elements) limits::check_mesh_elements(polys.size() + 1, "face count", lines.path());
      polys.add(face.data(), int(face.size()));
    } else if (key.size() > 16 || !std::all_of(key.begin(), key.end(), [](char c) {
                 return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
               })) {
      lines.fail("unexpected statement " + detail::quote_token(key) + " (not an OBJ file?)");
    }
  }
  const std::size_t nv = positions.size() / 3, nt = texcoords.size() / 2, nn = normals.size() / 3;
  if (nv == 0) throw error("OBJ file has no vertices", error::at_line(path, lines.line()));
  for (std::size_t i = 0; i < forward_faces.size(); ++i) {
    const std::size_t first = forward_faces[i].first;
    const auto f = std::upper_bound(polys.offsets.begin(), polys.offsets.end(), int(first)) - polys.offsets.begin() - 1;
    for (std::size_t c = first; c < std::size_t(polys.offsets[std::size_t(f) + 1]); ++c)
      if (std::size_t(corner_v[c]) >= nv || (corner_t[c] >= 0 && std::size_t(corner_t[c]) >= nt) ||
          (corner_n[c] >= 0 && std::size_t(corner_n[c]) >= nn))
        throw error("face " + std::to_string(f) +
                        " refers to a vertex, texture coordinate or normal that does not exist (" + std::to_string(nv) +
                        " vertices, " + std::to_string(nt) + " texture coordinates, " + std::to_string(nn) +
                        " normals)",
                    error::at_line(path, forward_faces[i].second));
  }

  mesh_arrays m;
  const bool any_t = std::any_of(corner_t.begin(), corner_t.end(), [](int t) { return t >= 0; });
  const bool any_n = std::any_of(corner_n.begin(), corner_n.end(), [](int n) { return n >= 0; });
  std::vector<int> vertex_of_corner = corner_v;
  std::vector<int> source_vertex(nv);
  for (std::size_t i = 0; i < nv; ++i) source_vertex[i] = int(i);
  std::vector<int> first_t(nv, -1), first_n(nv, -1);
  std::vector<unsigned char> seen(nv, 0), conflicted(nv, 0);
  auto same_t = [&](int a, int b) {
    return a == b || (a >= 0 && b >= 0 && texcoords[2 * std::size_t(a)] == texcoords[2 * std::size_t(b)] &&
                      texcoords[2 * std::size_t(a) + 1] == texcoords[2 * std::size_t(b) + 1]);
  };
  auto same_n = [&](int a, int b) {
    if (a == b) return true;
    if (a < 0 || b < 0) return false;
    for (int k = 0; k < 3; ++k)
      if (normals[3 * std::size_t(a) + std::size_t(k)] != normals[3 * std::size_t(b) + std::size_t(k)]) return false;
    return true;
  };
  struct combo {
    int v, t, n;
    bool operator==(const combo& o) const { return v == o.v && t == o.t && n == o.n; }
  };
  struct combo_hash {
    std::size_t operator()(const combo& k) const {
      std::uint64_t h = std::uint64_t(std::uint32_t(k.v)) * 0x9e3779b97f4a7c15ULL;
      h ^= (std::uint64_t(std::uint32_t(k.t)) + 0x7f4a7c15ULL + (h << 6) + (h >> 2)) * 0xbf58476d1ce4e5b9ULL;
      h ^= (std::uint64_t(std::uint32_t(k.n)) + 0x94d049bbULL + (h << 6) + (h >> 2)) * 0x94d049bb133111ebULL;
      return std::size_t(h ^ (h >> 31));
    }
  };
  std::unordered_map<combo, int, combo_hash> split_vertex;  // (v, vt, vn) of a seam corner -> its copy
  std::vector<int> split_t, split_n;
  if (any_t || any_n) {
    for (std::size_t c = 0; c < corner_v.size(); ++c) {
      const std::size_t v = std::size_t(corner_v[c]);
      const int t = any_t ? corner_t[c] : -1, n = any_n ? corner_n[c] : -1;
      if (!seen[v]) {
        seen[v] = 1;
        first_t[v] = t;
        first_n[v] = n;
        continue;
      }
      if (same_t(first_t[v], t) && same_n(first_n[v], n)) continue;
      conflicted[v] = 1;
      if (!options.split_attribute_seams) continue;
      const auto inserted = split_vertex.emplace(combo{int(v), t, n}, int(source_vertex.size()));
      if (inserted.second) {
        source_vertex.push_back(int(v));
        split_t.push_back(t);
        split_n.push_back(n);
      }
      vertex_of_corner[c] = inserted.first->second;
    }
  }
  m.attribute_conflicts = std::size_t(std::count(conflicted.begin(), conflicted.end(), 1));
  const std::size_t total = source_vertex.size();
  m.V.resize(Eigen::Index(total), 3);
  for (std::size_t i = 0; i < total; ++i)
    for (int k = 0; k < 3; ++k) m.V(Eigen::Index(i), k) = positions[3 * std::size_t(source_vertex[i]) + std::size_t(k)];
  auto t_of = [&](std::size_t i) { return i < nv ? first_t[i] : split_t[i - nv]; };
  auto n_of = [&](std::size_t i) { return i < nv ? first_n[i] : split_n[i - nv]; };
  if (any_t) {
    m.UV = Eigen::MatrixXd::Zero(Eigen::Index(total), 2);
    for (std::size_t i = 0; i < total; ++i)
      if (t_of(i) >= 0)
        for (int k = 0; k < 2; ++k) m.UV(Eigen::Index(i), k) = texcoords[2 * std::size_t(t_of(i)) + std::size_t(k)];
  }
  if (any_n) {
    m.N = Eigen::MatrixXd::Zero(Eigen::Index(total), 3);
    for (std::size_t i = 0; i < total; ++i)
      if (n_of(i) >= 0)
        for (int k = 0; k < 3; ++k) m.N(Eigen::Index(i), k) = normals[3 * std::size_t(n_of(i)) + std::size_t(k)];
  }
  polys.corners = std::move(vertex_of_corner);
  m.polygons = std::move(polys);
  m.triangulate();
  return m;
}

/// Reads an OBJ file.
inline mesh_arrays read_obj(const std::string& path, const obj_read_options& options = {}) {
  return parse_obj(read_file(path), path, options);
}

/// The OBJ text of a mesh: v (and vt, vn when present), f with matching indices; `m.polygons`
/// when set, else the triangles of `m.F`. Numbers are written exactly (shortest round trip).
inline std::string obj_text(const mesh_arrays& m) {
  std::string out = "# written by geomhair\n";
  out.reserve(std::size_t(m.V.rows()) * 40 + std::size_t(m.F.rows()) * 30);
  auto row = [&](const char* key, const Eigen::MatrixXd& M, Eigen::Index i) {
    out += key;
    for (Eigen::Index k = 0; k < M.cols(); ++k) {
      out += ' ';
      append_number(out, M(i, k));
    }
    out += '\n';
  };
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) row("v", m.V, i);
  const bool uv = m.has_uv(), normals = m.has_normals();
  if (uv)
    for (Eigen::Index i = 0; i < m.UV.rows(); ++i) row("vt", m.UV, i);
  if (normals)
    for (Eigen::Index i = 0; i < m.N.rows(); ++i) row("vn", m.N, i);
  auto corner = [&](int v) {
    out += ' ';
    append_number(out, static_cast<long long>(v) + 1);
    if (uv || normals) {
      out += '/';
      if (uv) append_number(out, static_cast<long long>(v) + 1);
      if (normals) {
        out += '/';
        append_number(out, static_cast<long long>(v) + 1);
      }
    }
  };
  if (!m.polygons.empty()) {
    for (std::size_t f = 0; f < m.polygons.size(); ++f) {
      out += 'f';
      for (int c = 0; c < m.polygons.degree(f); ++c) corner(m.polygons.begin(f)[c]);
      out += '\n';
    }
  } else {
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
      out += 'f';
      for (int c = 0; c < m.F.cols(); ++c) corner(m.F(f, c));
      out += '\n';
    }
  }
  return out;
}

/// Writes a mesh as OBJ, atomically.
inline void write_obj(const std::string& path, const mesh_arrays& m) { write_file_atomically(path, obj_text(m)); }

/// Writes V, F as OBJ, atomically.
inline void write_obj(const std::string& path, const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  mesh_arrays m;
  m.V = V;
  m.F = F;
  write_obj(path, m);
}

}  // namespace geomhair
