#pragma once
/// \file openmesh.hpp
/// OpenMesh's `TriMesh_ArrayKernelT<Traits>` as a model of geomhair's half-edge mesh concept,
/// and `openmesh_from_arrays` to make an OpenMesh copy of V/F arrays.
///
/// Not included by <geomhair/geomhair.hpp>: include it yourself and link OpenMesh (CMake target
/// `OpenMeshCore`). Any `Traits` works; positions are converted to double, so use a traits
/// class with `Vec3d` points (like `geomhair::openmesh_double_traits`) to keep them exact.
///
/// The mesh must be garbage-free (call `garbage_collection()` after deleting elements): the
/// concept's dense indices are OpenMesh's handle indices.

#include <string>

#include <Eigen/Core>

// OpenMesh's PropertyT<T>::push_back() copies a default-constructed (uninitialized) vector,
// which GCC reports when it inlines the code into ours; the value is never read.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include "../../core/error.hpp"
#include "../halfedge_mesh_concept.hpp"

namespace geomhair {

/// OpenMesh traits with double-precision points.
struct openmesh_double_traits : public OpenMesh::DefaultTraits {
  typedef OpenMesh::Vec3d Point;
  typedef OpenMesh::Vec3d Normal;
};

/// The OpenMesh triangle mesh type the helpers below make.
using openmesh_triangle_mesh = OpenMesh::TriMesh_ArrayKernelT<openmesh_double_traits>;

template <class Traits>
struct halfedge_mesh_traits<OpenMesh::TriMesh_ArrayKernelT<Traits>> {
  using mesh = OpenMesh::TriMesh_ArrayKernelT<Traits>;
  using vertex_handle = OpenMesh::VertexHandle;
  using halfedge_handle = OpenMesh::HalfedgeHandle;
  using face_handle = OpenMesh::FaceHandle;

  static std::size_t num_vertices(const mesh& m) { return m.n_vertices(); }
  static std::size_t num_halfedges(const mesh& m) { return m.n_halfedges(); }
  static std::size_t num_faces(const mesh& m) { return m.n_faces(); }
  static vertex_handle vertex_at(const mesh&, std::size_t i) { return vertex_handle(static_cast<int>(i)); }
  static halfedge_handle halfedge_at(const mesh&, std::size_t i) { return halfedge_handle(static_cast<int>(i)); }
  static face_handle face_at(const mesh&, std::size_t i) { return face_handle(static_cast<int>(i)); }
  static std::size_t vertex_index(const mesh&, vertex_handle v) { return static_cast<std::size_t>(v.idx()); }
  static std::size_t halfedge_index(const mesh&, halfedge_handle h) { return static_cast<std::size_t>(h.idx()); }
  static std::size_t face_index(const mesh&, face_handle f) { return static_cast<std::size_t>(f.idx()); }

  static halfedge_handle next(const mesh& m, halfedge_handle h) { return m.next_halfedge_handle(h); }
  static halfedge_handle prev(const mesh& m, halfedge_handle h) { return m.prev_halfedge_handle(h); }
  static halfedge_handle opposite(const mesh& m, halfedge_handle h) { return m.opposite_halfedge_handle(h); }
  static vertex_handle source(const mesh& m, halfedge_handle h) { return m.from_vertex_handle(h); }
  static vertex_handle target(const mesh& m, halfedge_handle h) { return m.to_vertex_handle(h); }
  static face_handle face(const mesh& m, halfedge_handle h) { return m.face_handle(h); }
  static bool is_border(const mesh& m, halfedge_handle h) { return m.is_boundary(h); }
  /// OpenMesh keeps an outgoing halfedge per vertex (a border one on borders); the halfedge
  /// before it ends at v and is a border halfedge exactly when the outgoing one is.
  static halfedge_handle halfedge(const mesh& m, vertex_handle v) {
    return m.prev_halfedge_handle(m.halfedge_handle(v));
  }
  static bool is_isolated(const mesh& m, vertex_handle v) { return m.is_isolated(v); }
  static halfedge_handle halfedge(const mesh& m, face_handle f) { return m.halfedge_handle(f); }
  static Eigen::Vector3d position(const mesh& m, vertex_handle v) {
    const auto& p = m.point(v);
    return Eigen::Vector3d(double(p[0]), double(p[1]), double(p[2]));
  }
};

/// Fills `mesh` (emptied first) with the vertices of V and the triangles of F, in order, so that
/// vertex i and face f keep their indices.
/// \throw error when OpenMesh refuses a face (a non-manifold configuration: repair the input
///        with geomhair::HalfedgeMesh first and pass its V(), F())
template <class Traits>
void openmesh_from_arrays(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                          OpenMesh::TriMesh_ArrayKernelT<Traits>& mesh) {
  if ((V.cols() != 3 && V.rows() > 0) || (F.cols() != 3 && F.rows() > 0))
    throw error("need #V by 3 and #F by 3 arrays", "openmesh_from_arrays");
  using mesh_type = OpenMesh::TriMesh_ArrayKernelT<Traits>;
  using point = typename mesh_type::Point;
  using scalar = typename point::value_type;
  mesh.clear();
  mesh.reserve(std::size_t(V.rows()), std::size_t(V.rows() + F.rows()), std::size_t(F.rows()));
  for (Eigen::Index i = 0; i < V.rows(); ++i) mesh.add_vertex(point(scalar(V(i, 0)), scalar(V(i, 1)), scalar(V(i, 2))));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int k = 0; k < 3; ++k)
      if (F(f, k) < 0 || F(f, k) >= V.rows())
        throw error("face " + std::to_string(f) + " references a vertex outside V", "openmesh_from_arrays");
    const auto added = mesh.add_face(OpenMesh::VertexHandle(F(f, 0)), OpenMesh::VertexHandle(F(f, 1)),
                                     OpenMesh::VertexHandle(F(f, 2)));
    if (!added.is_valid() || added.idx() != int(f))
      throw error("OpenMesh refused face " + std::to_string(f) + " (non-manifold)", "openmesh_from_arrays");
  }
}

/// An OpenMesh copy (double points) of V/F arrays; see the overload above.
inline openmesh_triangle_mesh openmesh_from_arrays(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  openmesh_triangle_mesh mesh;
  openmesh_from_arrays(V, F, mesh);
  return mesh;
}

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

}  // namespace geomhair
