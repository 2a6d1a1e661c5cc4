#pragma once
/// \file cgal_surface_mesh.hpp
/// CGAL's `Surface_mesh<Point>` as a model of geomhair's half-edge mesh concept, and
/// `surface_mesh_from_arrays` to make a CGAL copy of V/F arrays.
///
/// CGAL is GPL: this header is the only geomhair header that mentions it, and nothing in
/// geomhair includes it. Include it yourself (and link `CGAL::CGAL`) when your project may
/// use CGAL's license.
///
/// The mesh must be garbage-free (`collect_garbage()` after removing elements): the concept's
/// dense indices are Surface_mesh's indices.

#include <string>
#include <vector>

#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <Eigen/Core>

#include "../../core/error.hpp"
#include "../halfedge_mesh_concept.hpp"

namespace geomhair {

/// The CGAL mesh type `surface_mesh_from_arrays` makes (exact double points).
using cgal_surface_mesh = CGAL::Surface_mesh<CGAL::Simple_cartesian<double>::Point_3>;

template <class Point>
struct halfedge_mesh_traits<CGAL::Surface_mesh<Point>> {
  using mesh = CGAL::Surface_mesh<Point>;
  using vertex_handle = typename mesh::Vertex_index;
  using halfedge_handle = typename mesh::Halfedge_index;
  using face_handle = typename mesh::Face_index;
  using size_type = typename mesh::size_type;

  static std::size_t num_vertices(const mesh& m) { return m.number_of_vertices(); }
  static std::size_t num_halfedges(const mesh& m) { return m.number_of_halfedges(); }
  static std::size_t num_faces(const mesh& m) { return m.number_of_faces(); }
  static vertex_handle vertex_at(const mesh&, std::size_t i) { return vertex_handle(size_type(i)); }
  static halfedge_handle halfedge_at(const mesh&, std::size_t i) { return halfedge_handle(size_type(i)); }
  static face_handle face_at(const mesh&, std::size_t i) { return face_handle(size_type(i)); }
  static std::size_t vertex_index(const mesh&, vertex_handle v) { return std::size_t(v.idx()); }
  static std::size_t halfedge_index(const mesh&, halfedge_handle h) { return std::size_t(h.idx()); }
  static std::size_t face_index(const mesh&, face_handle f) { return std::size_t(f.idx()); }

  static halfedge_handle next(const mesh& m, halfedge_handle h) { return m.next(h); }
  static halfedge_handle prev(const mesh& m, halfedge_handle h) { return m.prev(h); }
  static halfedge_handle opposite(const mesh& m, halfedge_handle h) { return m.opposite(h); }
  static vertex_handle source(const mesh& m, halfedge_handle h) { return m.source(h); }
  static vertex_handle target(const mesh& m, halfedge_handle h) { return m.target(h); }
  static face_handle face(const mesh& m, halfedge_handle h) { return m.face(h); }
  static bool is_border(const mesh& m, halfedge_handle h) { return m.is_border(h); }
  /// Surface_mesh keeps an incoming halfedge per vertex, a border one on borders.
  static halfedge_handle halfedge(const mesh& m, vertex_handle v) { return m.halfedge(v); }
  static bool is_isolated(const mesh& m, vertex_handle v) { return m.is_isolated(v); }
  static halfedge_handle halfedge(const mesh& m, face_handle f) { return m.halfedge(f); }
  static Eigen::Vector3d position(const mesh& m, vertex_handle v) {
    const auto& p = m.point(v);
    return Eigen::Vector3d(CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z()));
  }
};

/// Fills `mesh` (cleared first) with the vertices of V and the triangles of F in order, so that
/// vertex i and face f keep their indices.
/// \throw error when CGAL refuses a face (non-manifold: repair with geomhair::HalfedgeMesh first)
template <class Point>
void surface_mesh_from_arrays(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, CGAL::Surface_mesh<Point>& mesh) {
  if ((V.cols() != 3 && V.rows() > 0) || (F.cols() != 3 && F.rows() > 0))
    throw error("need #V by 3 and #F by 3 arrays", "surface_mesh_from_arrays");
  using mesh_type = CGAL::Surface_mesh<Point>;
  mesh.clear();
  mesh.reserve(typename mesh_type::size_type(V.rows()), typename mesh_type::size_type(V.rows() + F.rows()),
               typename mesh_type::size_type(F.rows()));
  for (Eigen::Index i = 0; i < V.rows(); ++i) mesh.add_vertex(Point(V(i, 0), V(i, 1), V(i, 2)));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int k = 0; k < 3; ++k)
      if (F(f, k) < 0 || F(f, k) >= V.rows())
        throw error("face " + std::to_string(f) + " references a vertex outside V", "surface_mesh_from_arrays");
    using vertex = typename mesh_type::Vertex_index;
    using size_type = typename mesh_type::size_type;
    const auto added =
        mesh.add_face(vertex(size_type(F(f, 0))), vertex(size_type(F(f, 1))), vertex(size_type(F(f, 2))));
    if (added == mesh_type::null_face() || std::size_t(added.idx()) != std::size_t(f))
      throw error("CGAL refused face " + std::to_string(f) + " (non-manifold)", "surface_mesh_from_arrays");
  }
}

/// A CGAL copy of V/F arrays; see the overload above.
inline cgal_surface_mesh surface_mesh_from_arrays(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  cgal_surface_mesh mesh;
  surface_mesh_from_arrays(V, F, mesh);
  return mesh;
}

}  // namespace geomhair
