#pragma once
/// \file crest_lines_io.hpp
/// Crest lines in files: a PLY polyline file and a JSON summary.
///
/// PLY layout (`write_crest_lines_ply`): `element vertex` with `x y z` (float), `type` (uchar:
/// 0 ridge, 1 ravine), `strength` (float: the strength ∫|k| ds of the point's line) and `line`
/// (int: the line's index); `element edge` with `vertex1 vertex2` (int), one per polyline
/// segment (a closed line has the segment back to its first point). MeshLab, CloudCompare
/// and Blender's PLY importer show the edges as lines.
///
/// JSON summary (`crest_lines_summary`):
/// `{"vertices": N, "seconds": t, "lines": [{"type": "ridge"|"ravine", "strength": s,
///   "length": l, "points": k, "closed": bool}]}`.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/json.hpp"
#include "../mesh/ply.hpp"
#include "trace_crest_lines.hpp"

namespace geomhair {

/// The lines as PLY data (see the file comment); line ids are indices into `lines`.
inline ply_data crest_lines_to_ply(const std::vector<crest_line>& lines) {
  std::size_t points = 0, segments = 0;
  for (const auto& line : lines) {
    points += line.points.size();
    if (line.points.size() >= 2)
      segments += line.closed && line.points.size() >= 3 ? line.points.size() : line.points.size() - 1;
  }
  Eigen::MatrixXd xyz(Eigen::Index(points), 3);
  std::vector<std::uint8_t> type;
  std::vector<float> strength;
  std::vector<std::int32_t> line_id, first, second;
  type.reserve(points);
  strength.reserve(points);
  line_id.reserve(points);
  first.reserve(segments);
  second.reserve(segments);
  std::size_t base = 0;
  for (std::size_t l = 0; l < lines.size(); ++l) {
    const auto& line = lines[l];
    const std::size_t n = line.points.size();
    for (std::size_t i = 0; i < n; ++i) {
      xyz.row(Eigen::Index(base + i)) = line.points[i].transpose();
      type.push_back(static_cast<std::uint8_t>(line.type));
      strength.push_back(static_cast<float>(line.strength));
      line_id.push_back(static_cast<std::int32_t>(l));
    }
    for (std::size_t i = 0; i + 1 < n; ++i) {
      first.push_back(std::int32_t(base + i));
      second.push_back(std::int32_t(base + i + 1));
    }
    if (line.closed && n >= 3) {
      first.push_back(std::int32_t(base + n - 1));
      second.push_back(std::int32_t(base));
    }
    base += n;
  }
  if (base > std::size_t(INT32_MAX))
    throw error("too many crest-line points for a PLY int index", "crest_lines_to_ply");
  ply_data ply;
  ply.comments.push_back("geomhair crest lines: type 0 ridge, 1 ravine; strength = integral of |k| ds of the line");
  ply_element& vertex = ply.add_element("vertex", points);
  vertex.add_columns({"x", "y", "z"}, ply_type::float32, xyz);
  vertex.add_scalar("type", ply_type::uint8, type);
  vertex.add_scalar("strength", ply_type::float32, strength);
  vertex.add_scalar("line", ply_type::int32, line_id);
  ply_element& edge = ply.add_element("edge", first.size());
  edge.add_scalar("vertex1", ply_type::int32, first);
  edge.add_scalar("vertex2", ply_type::int32, second);
  return ply;
}

/// Writes the lines as a PLY polyline file, atomically.
inline void write_crest_lines_ply(const std::string& path, const std::vector<crest_line>& lines,
                                  ply_format format = ply_format::binary_little_endian) {
  write_ply(path, crest_lines_to_ply(lines), format);
}

/// The JSON summary (see the file comment): `vertices` of the mesh, `seconds` of computing.
inline json crest_lines_summary(const std::vector<crest_line>& lines, std::size_t vertices, double seconds) {
  json out = json::object();
  out["vertices"] = json(static_cast<unsigned long long>(vertices));
  out["seconds"] = json(seconds);
  json list = json::array();
  for (const auto& line : lines) {
    json item = json::object();
    item["type"] = json(crest_type_name(line.type));
    item["strength"] = json(line.strength);
    item["length"] = json(line.length);
    item["points"] = json(static_cast<unsigned long long>(line.points.size()));
    item["closed"] = json(line.closed);
    list.push_back(std::move(item));
  }
  out["lines"] = std::move(list);
  return out;
}

}  // namespace geomhair
