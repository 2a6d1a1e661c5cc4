#pragma once
/// \file mhclo.hpp
/// MakeHuman's `.mhclo` fitting files: each vertex of a clothes or hair mesh as barycentric
/// weights of three body vertices plus an offset scaled by the body's size (the `x_scale`,
/// `y_scale`, `z_scale` lines: two body vertices and the distance between them on the body
/// the asset was made on), so that the asset follows any body. `fit_mhclo` places it on a body.

#include <array>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/file_io.hpp"

namespace geomhair {

/// A parsed .mhclo: per asset vertex three body vertices, their weights and an offset.
struct mhclo_fit {
  Eigen::MatrixXi body_vertices;                              ///< #V by 3 (a single-vertex row repeats its vertex)
  Eigen::MatrixXd weights;                                    ///< #V by 3
  Eigen::MatrixXd offsets;                                    ///< #V by 3, in units of the scale references
  int scale_vertices[3][2] = {{-1, -1}, {-1, -1}, {-1, -1}};  ///< per axis x, y, z: two body vertices
  double scale_lengths[3] = {1, 1, 1};                        ///< their distance on the reference body
  std::string obj_file;                                       ///< the asset's mesh, as named in the file
};

/// Parses a .mhclo file's text (`path` names it in errors).
inline mhclo_fit parse_mhclo(const std::string& text, const std::string& path) {
  mhclo_fit m;
  std::istringstream in(text);
  std::string line;
  bool in_verts = false;
  std::size_t line_no = 0;
  std::vector<std::array<double, 9>> rows;
  std::vector<char> single;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string key;
    if (!(ls >> key) || key[0] == '#') continue;
    const char c0 = key[0];
    const bool numeric = (c0 >= '0' && c0 <= '9') || c0 == '-';
    if (!numeric) {
      if (key == "verts") in_verts = true;
      else if (key == "obj_file") ls >> m.obj_file;
      else if (key == "x_scale" || key == "y_scale" || key == "z_scale") {
        const int axis = key[0] - 'x';
        if (!(ls >> m.scale_vertices[axis][0] >> m.scale_vertices[axis][1] >> m.scale_lengths[axis]) ||
            !(m.scale_lengths[axis] > 0))
          throw error(
              "line " + std::to_string(line_no) + ": " + key + " needs two vertex indices and a positive length", path);
      }
      continue;
    }
    if (!in_verts) continue;
    std::vector<double> values;
    std::istringstream vs(line);
    double x = 0;
    while (vs >> x) values.push_back(x);
    if (!vs.eof()) throw error("line " + std::to_string(line_no) + ": not a number", path);
    std::array<double, 9> r{};
    if (values.size() == 9) {
      for (int k = 0; k < 9; ++k) r[std::size_t(k)] = values[std::size_t(k)];
      single.push_back(0);
    } else if (values.size() == 1) {
      r = {values[0], values[0], values[0], 1, 0, 0, 0, 0, 0};
      single.push_back(1);
    } else {
      throw error(
          "line " + std::to_string(line_no) + ": a vertex row needs 9 numbers (3 vertices, 3 weights, 3 offsets) or 1",
          path);
    }
    rows.push_back(r);
  }
  if (rows.empty()) throw error("no vertex rows after 'verts'", path);
  const auto n = Eigen::Index(rows.size());
  m.body_vertices.resize(n, 3);
  m.weights.resize(n, 3);
  m.offsets.resize(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto& r = rows[std::size_t(i)];
    for (int k = 0; k < 3; ++k) {
      if (r[std::size_t(k)] < 0 || r[std::size_t(k)] != std::floor(r[std::size_t(k)]))
        throw error("vertex row " + std::to_string(i) + ": body vertex indices must be non-negative integers", path);
      m.body_vertices(i, k) = int(r[std::size_t(k)]);
      m.weights(i, k) = r[std::size_t(3 + k)];
      m.offsets(i, k) = r[std::size_t(6 + k)];
    }
  }
  return m;
}

inline mhclo_fit read_mhclo(const std::string& path) { return parse_mhclo(read_file(path), path); }

/// The asset's vertices on a body: sum of w_k · body(v_k) + offset · (the body's scale
/// reference distance / the file's), per axis.
/// \param body_V  #B by 3 the body's vertices (the base mesh the file names, in its order)
/// \return #V by 3
inline Eigen::MatrixXd fit_mhclo(const mhclo_fit& m, const Eigen::MatrixXd& body_V) {
  const auto nb = body_V.rows();
  auto check = [&](int v, const char* what) {
    if (v < 0 || v >= nb)
      throw error(
          std::string(what) + " refers to body vertex " + std::to_string(v) + ", the body has " + std::to_string(nb),
          "fit_mhclo");
  };
  double scale[3] = {1, 1, 1};
  for (int a = 0; a < 3; ++a) {
    if (m.scale_vertices[a][0] < 0) continue;
    check(m.scale_vertices[a][0], "a scale line");
    check(m.scale_vertices[a][1], "a scale line");
    scale[a] = std::abs(body_V(m.scale_vertices[a][0], a) - body_V(m.scale_vertices[a][1], a)) / m.scale_lengths[a];
  }
  Eigen::MatrixXd V(m.body_vertices.rows(), 3);
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    Eigen::RowVector3d p = Eigen::RowVector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      check(m.body_vertices(i, k), "a vertex row");
      p += m.weights(i, k) * body_V.row(m.body_vertices(i, k));
    }
    for (int a = 0; a < 3; ++a) p[a] += m.offsets(i, a) * scale[a];
    V.row(i) = p;
  }
  return V;
}

}  // namespace geomhair
