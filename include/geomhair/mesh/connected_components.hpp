#pragma once
/// \file connected_components.hpp
/// Connected components of faces (through shared edges, on a half-edge mesh) or of vertices
/// (through shared faces, on plain F arrays).

#include <cstddef>
#include <numeric>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/union_find.hpp"
#include "halfedge_mesh_concept.hpp"

namespace geomhair {

/// Components of faces connected through interior edges.
/// \param face_component  #F output: component of each face, numbered in order of the
///                        component's lowest face index
/// \return the number of components
template <class Mesh>
std::size_t connected_components(const Mesh& mesh, std::vector<int>& face_component) {
  GEOMHAIR_REQUIRE_HALFEDGE_MESH(Mesh);
  using T = halfedge_mesh_traits<Mesh>;
  union_find<> sets(T::num_faces(mesh));
  const std::size_t nh = T::num_halfedges(mesh);
  for (std::size_t i = 0; i < nh; ++i) {
    const auto h = T::halfedge_at(mesh, i);
    const auto o = T::opposite(mesh, h);
    if (T::is_border(mesh, h) || T::is_border(mesh, o)) continue;
    sets.unite(T::face_index(mesh, T::face(mesh, h)), T::face_index(mesh, T::face(mesh, o)));
  }
  return sets.labels(face_component);
}

/// Components of vertices connected through faces of F (#F by k).
/// \param vertex_count    #V
/// \param vertex_component  #V output (isolated vertices form their own components)
/// \return the number of components
inline std::size_t vertex_components(const Eigen::MatrixXi& F, std::size_t vertex_count,
                                     std::vector<int>& vertex_component) {
  if (F.size() > 0 && (F.minCoeff() < 0 || std::size_t(F.maxCoeff()) >= vertex_count))
    throw error("F references a vertex outside [0, #V)", "vertex_components");
  union_find<> sets(vertex_count);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (Eigen::Index c = 1; c < F.cols(); ++c) sets.unite(std::size_t(F(f, 0)), std::size_t(F(f, c)));
  return sets.labels(vertex_component);
}

}  // namespace geomhair
