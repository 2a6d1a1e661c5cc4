#pragma once
/// \file ply_strands_format.hpp
/// Strands in PLY files, on top of the generic PLY layer (mesh/ply.hpp), in two conventions:
///
/// - hairutil's: `element vertex` (x y z, optional red green blue and thickness, and
///   transparency), `element strand` with `nsegs` (points per strand = nsegs + 1), optional
///   `element edge` (vertex1 vertex2, written for tools that draw it, ignored when read);
/// - the point cloud of Neural Haircut and HAAR: `element vertex` only, every strand the same
///   number of points (`points_per_strand`, 100 in those tools).
///
/// Reading picks the convention by the presence of `element strand`. Colours may be stored as
/// uchar (0..255) or float (0..1).

#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/file_io.hpp"
#include "../mesh/ply.hpp"
#include "strand_set.hpp"

namespace geomhair {

/// Options of `write_ply_strands`.
struct ply_strands_options {
  bool binary = true;        ///< binary little-endian (else ASCII)
  bool point_cloud = false;  ///< vertex-only (uniform strands) instead of hairutil's layout
  bool edges = true;         ///< hairutil layout: also write `element edge`
};

/// Parses PLY bytes holding strands (see the file comment).
/// \param points_per_strand  points of every strand of a vertex-only file
inline strand_set read_ply_strands_bytes(std::string_view bytes, const std::string& path, int points_per_strand = 100) {
  ply_read_options checks;
  checks.finite = {
      {"vertex", "x"}, {"vertex", "y"}, {"vertex", "z"}, {"vertex", "thickness"}, {"vertex", "transparency"}};
  checks.indices = {{"edge", "vertex1", "vertex"}, {"edge", "vertex2", "vertex"}};
  checks.max_element_count = limits::max_strand_points();
  checks.limit_variable = "GEOMHAIR_MAX_STRAND_POINTS";
  const ply_data ply = parse_ply(bytes, path, checks);
  const ply_element* vertex = ply.find("vertex");
  if (!vertex) throw error("no vertex element: not a strand file", path);
  for (const char* p : {"x", "y", "z"})
    if (!vertex->has(p)) throw error(std::string("the vertex element has no '") + p + "' property", path);
  strand_set set;
  set.points = vertex->columns({"x", "y", "z"});
  const std::size_t n = vertex->count;
  if (const ply_element* strand = ply.find("strand")) {
    const ply_property* nsegs = strand->find("nsegs");
    if (!nsegs || nsegs->is_list || !ply_type_is_integer(nsegs->type))
      throw error("element strand needs an integer 'nsegs' property", path);
    set.counts.resize(strand->count);
    std::uint64_t total = 0;
    for (std::size_t s = 0; s < strand->count; ++s) {
      const long long segments = nsegs->value<long long>(s);
      if (segments < 0 || segments >= (1LL << 31) - 1)
        throw error("strand " + std::to_string(s) + " has " + std::to_string(segments) + " segments", path);
      set.counts[s] = int(segments + 1);
      total += std::uint64_t(segments + 1);
    }
    if (total != n)
      throw error("the strands' segments (nsegs + 1 per strand) give " + std::to_string(total) +
                      " points but there are " + std::to_string(n) + " vertices",
                  path);
  } else {
    if (points_per_strand < 1) throw error("a vertex-only strand file needs a points-per-strand count", path);
    if (n % std::size_t(points_per_strand) != 0)
      throw error(std::to_string(n) + " vertices are not a whole number of strands of " +
                      std::to_string(points_per_strand) + " points (vertex-only strand file)",
                  path);
    set.counts.assign(n / std::size_t(points_per_strand), points_per_strand);
  }
  if (vertex->has("red") && vertex->has("green") && vertex->has("blue")) {
    set.colors = vertex->columns({"red", "green", "blue"});
    if (ply_type_is_integer(vertex->require("red").type)) set.colors /= 255.0;
    if (!set.colors.allFinite()) throw error("a vertex colour is not finite", path);
  }
  if (vertex->has("thickness")) set.thickness = vertex->columns({"thickness"}).col(0);
  if (vertex->has("transparency")) set.transparency = vertex->columns({"transparency"}).col(0);
  return set;
}

/// Reads strands from a PLY file; throws `error` naming the file and offset or line.
inline strand_set read_ply_strands(const std::string& path, int points_per_strand = 100) {
  return read_ply_strands_bytes(read_file(path), path, points_per_strand);
}

/// The PLY data of `set` (see `ply_strands_options`): float32 coordinates, thickness and
/// transparency; uchar colours.
inline ply_data ply_strands_data(const strand_set& set, const ply_strands_options& options = {}) {
  set.validate("write_ply_strands");
  ply_data ply;
  ply.comments.push_back(options.point_cloud ? "hair strands written by geomhair: every strand has the same point count"
                                             : "hair strands written by geomhair (hairutil layout)");
  int L = 0;
  if (options.point_cloud) {
    if (!set.is_uniform(&L))
      throw error("a vertex-only PLY holds strands with one common point count; resample the strands first",
                  "write_ply_strands");
  } else {
    for (std::size_t s = 0; s < set.counts.size(); ++s)
      if (set.counts[s] < 1 || set.counts[s] > 65536)
        throw error("strand " + std::to_string(s) + " has " + std::to_string(set.counts[s]) +
                        " points; nsegs (ushort) holds 1 to 65536 points per strand",
                    "write_ply_strands");
  }
  ply_element& vertex = ply.add_element("vertex", set.num_points());
  vertex.add_columns({"x", "y", "z"}, ply_type::float32, set.points);
  if (!options.point_cloud) {
    if (set.colors.size()) {
      Eigen::MatrixXd c = (set.colors * 255.0).array().round().min(255.0).max(0.0).matrix();
      vertex.add_columns({"red", "green", "blue"}, ply_type::uint8, c);
    }
    if (set.thickness.size()) vertex.add_columns({"thickness"}, ply_type::float32, set.thickness);
    if (set.transparency.size()) vertex.add_columns({"transparency"}, ply_type::float32, set.transparency);
    ply_element& strand = ply.add_element("strand", set.num_strands());
    std::vector<std::uint16_t> nsegs(set.num_strands());
    for (std::size_t s = 0; s < nsegs.size(); ++s) nsegs[s] = std::uint16_t(set.counts[s] - 1);
    strand.add_scalar("nsegs", ply_type::uint16, nsegs);
    if (options.edges) {
      std::vector<int> v1, v2;
      int row = 0;
      for (int c : set.counts) {
        for (int i = 0; i + 1 < c; ++i) {
          v1.push_back(row + i);
          v2.push_back(row + i + 1);
        }
        row += c;
      }
      ply_element& edge = ply.add_element("edge", v1.size());
      edge.add_scalar("vertex1", ply_type::int32, v1);
      edge.add_scalar("vertex2", ply_type::int32, v2);
    }
  }
  return ply;
}

/// PLY bytes of `set`.
inline std::string ply_strands_bytes(const strand_set& set, const ply_strands_options& options = {}) {
  return ply_bytes(ply_strands_data(set, options),
                   options.binary ? ply_format::binary_little_endian : ply_format::ascii);
}

/// Writes `set` as a PLY file (atomically).
inline void write_ply_strands(const std::string& path, const strand_set& set, const ply_strands_options& options = {}) {
  write_file_atomically(path, ply_strands_bytes(set, options));
}

}  // namespace geomhair
