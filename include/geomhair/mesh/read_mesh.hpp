#pragma once
/// \file read_mesh.hpp
/// `read_mesh` / `write_mesh`: mesh files by extension (.obj, .ply, .off; any letter case).

#include <algorithm>
#include <cctype>
#include <string>

#include "../core/error.hpp"
#include "mesh_arrays.hpp"
#include "obj.hpp"
#include "off.hpp"
#include "ply_mesh.hpp"

namespace geomhair {

namespace detail {
inline std::string lower_extension(const std::string& path) {
  const std::size_t slash = path.find_last_of("/\\");
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return {};
  std::string ext = path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}
}  // namespace detail

/// Reads a mesh: V, F (polygons triangulated), per-vertex UV and normals when the file has them.
/// \param path  a .obj, .ply or .off file
/// \throw error naming the file (and line or byte offset) on an unknown extension or bad content
inline mesh_arrays read_mesh(const std::string& path) {
  const std::string ext = detail::lower_extension(path);
  if (ext == "ply") return read_ply_mesh(path);
  if (ext == "obj") return read_obj(path);
  if (ext == "off") return read_off(path);
  throw error("unknown mesh format '." + ext + "' (expected .obj, .ply or .off)", path);
}

/// Writes a mesh by extension: .ply (binary little endian, float), .obj or .off; atomically.
inline void write_mesh(const std::string& path, const mesh_arrays& m) {
  const std::string ext = detail::lower_extension(path);
  if (ext == "ply") return write_ply_mesh(path, m);
  if (ext == "obj") return write_obj(path, m);
  if (ext == "off") return write_off(path, m);
  throw error("unknown mesh format '." + ext + "' (expected .obj, .ply or .off)", path);
}

/// Writes V, F by extension.
inline void write_mesh(const std::string& path, const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  mesh_arrays m;
  m.V = V;
  m.F = F;
  write_mesh(path, m);
}

}  // namespace geomhair
