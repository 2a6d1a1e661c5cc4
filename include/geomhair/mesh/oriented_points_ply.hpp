#pragma once
/// \file oriented_points_ply.hpp
/// Oriented points (core/oriented_points.hpp) in PLY files: `write_oriented_points_ply`,
/// `read_oriented_points_ply`.
///
/// Layout: one `element vertex` with `x y z nx ny nz` (float, or double when asked), `weight`
/// (float) and `line` (int, the line/path id, -1 for none). MeshLab, CloudCompare and Open3D
/// show it as a point cloud with normals. The reader also accepts files without `weight`
/// (weight 1) or `line` (id -1; `line_id` is accepted too), and normalizes the directions.

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/oriented_points.hpp"
#include "ply.hpp"

namespace geomhair {

/// How `write_oriented_points_ply` stores the points.
struct oriented_points_ply_options {
  ply_format format = ply_format::binary_little_endian;
  bool double_precision = false;
  std::vector<std::string> comments;
};

/// The points as PLY data (see the file comment).
inline ply_data oriented_points_to_ply(const oriented_points& points, const oriented_points_ply_options& options = {}) {
  points.validate("oriented points to write");
  ply_data ply;
  ply.comments = options.comments;
  const ply_type real = options.double_precision ? ply_type::float64 : ply_type::float32;
  ply_element& vertex = ply.add_element("vertex", points.size());
  vertex.add_columns({"x", "y", "z"}, real, points.positions);
  vertex.add_columns({"nx", "ny", "nz"}, real, points.directions);
  std::vector<double> weights(points.size());
  for (std::size_t i = 0; i < weights.size(); ++i) weights[i] = points.weights[Eigen::Index(i)];
  vertex.add_scalar("weight", ply_type::float32, weights.data());
  vertex.add_scalar("line", ply_type::int32, points.line_ids.data());
  return ply;
}

/// Writes oriented points as a PLY point cloud, atomically.
inline void write_oriented_points_ply(const std::string& path, const oriented_points& points,
                                      const oriented_points_ply_options& options = {}) {
  write_ply(path, oriented_points_to_ply(points, options), options.format);
}

/// The oriented points of parsed PLY data (`path` names it in errors).
inline oriented_points oriented_points_from_ply(const ply_data& ply, const std::string& path) {
  const ply_element* vertex = ply.find("vertex");
  if (!vertex) throw error("PLY file has no 'vertex' element", path);
  for (const char* name : {"x", "y", "z", "nx", "ny", "nz"})
    if (!vertex->has(name) || vertex->find(name)->is_list)
      throw error(std::string("the vertex element has no scalar property '") + name + "'", path);
  oriented_points points;
  points.positions = vertex->columns({"x", "y", "z"});
  points.directions = vertex->columns({"nx", "ny", "nz"});
  const std::size_t n = vertex->count;
  for (std::size_t i = 0; i < n; ++i) {
    const double length = points.directions.row(Eigen::Index(i)).norm();
    if (!(length > 0) || !std::isfinite(length) || !points.positions.row(Eigen::Index(i)).allFinite())
      throw error("point " + std::to_string(i) + " has a zero or non-finite direction or position", path);
    points.directions.row(Eigen::Index(i)) /= length;
  }
  points.weights = Eigen::VectorXd::Ones(Eigen::Index(n));
  if (const ply_property* w = vertex->find("weight"); w && !w->is_list) {
    const std::vector<double> values = w->values<double>();
    for (std::size_t i = 0; i < n; ++i) {
      if (!(values[i] >= 0 && values[i] <= 1))
        throw error("point " + std::to_string(i) + " has a weight outside [0, 1]", path);
      points.weights[Eigen::Index(i)] = values[i];
    }
  }
  points.line_ids.assign(n, -1);
  const ply_property* line = vertex->find("line");
  if (!line) line = vertex->find("line_id");
  if (line && !line->is_list) {
    const std::vector<double> values = line->values<double>();
    for (std::size_t i = 0; i < n; ++i) {
      if (values[i] != std::floor(values[i]) || std::abs(values[i]) > 9e15)
        throw error("point " + std::to_string(i) + " has a line id that is not an integer", path);
      points.line_ids[i] = static_cast<std::int64_t>(values[i]);
    }
  }
  return points;
}

/// Reads oriented points from a PLY point cloud.
/// \throw error naming the file (and byte offset or line) on bad content
inline oriented_points read_oriented_points_ply(const std::string& path) {
  ply_read_options options;
  for (const char* name : {"x", "y", "z", "nx", "ny", "nz"}) options.finite.push_back({"vertex", name});
  return oriented_points_from_ply(read_ply(path, options), path);
}

}  // namespace geomhair
