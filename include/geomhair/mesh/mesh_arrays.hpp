#pragma once
/// \file mesh_arrays.hpp
/// `mesh_arrays`: a mesh as read from or written to a file, as plain arrays.

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "polygons.hpp"

namespace geomhair {

/// A mesh file's content. Readers fill `F` with the faces, triangulated, and `polygons` with
/// the faces as stored when some of them are not triangles (empty when all are: then F holds
/// them as stored). Writers use `polygons` when it is non-empty, else `F`.
struct mesh_arrays {
  Eigen::MatrixXd V;             ///< #V by 3 positions
  Eigen::MatrixXi F;             ///< #F by 3 triangles (the polygons triangulated)
  Eigen::MatrixXd UV;            ///< #V by 2 texture coordinates, or empty
  Eigen::MatrixXd N;             ///< #V by 3 normals as stored, or empty
  polygon_list polygons;         ///< faces as stored when not all are triangles, else empty
  std::vector<int> face_origin;  ///< #F: the polygon each triangle came from
  /// Vertices whose corners disagree on their texture coordinate or normal (OBJ `f v/vt/vn`
  /// with different vt or vn for one v): the first one seen is kept, unless the reader was
  /// asked to split such vertices.
  std::size_t attribute_conflicts = 0;

  bool has_uv() const { return UV.rows() > 0 && UV.rows() == V.rows(); }
  bool has_normals() const { return N.rows() > 0 && N.rows() == V.rows(); }

  /// Sets F and face_origin from V and polygons; clears polygons when they are all triangles.
  void triangulate() {
    triangulate_polygons(V, polygons, F, face_origin);
    bool triangles = true;
    for (std::size_t f = 0; f < polygons.size() && triangles; ++f) triangles = polygons.degree(f) == 3;
    if (triangles) polygons.clear();
  }
  /// Sets polygons from F (one polygon per triangle).
  void polygons_from_triangles() {
    polygons = polygon_list::from_matrix(F);
    face_origin.resize(std::size_t(F.rows()));
    for (std::size_t i = 0; i < face_origin.size(); ++i) face_origin[i] = int(i);
  }
};

}  // namespace geomhair
