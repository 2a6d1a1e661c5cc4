#pragma once
/// \file halfedge_mesh_concept.hpp
/// The half-edge mesh concept that every generic geomhair mesh algorithm is written against.
///
/// A type `Mesh` models the concept when `geomhair::halfedge_mesh_traits<Mesh>` is specialized
/// with the members below. The traits class is the only thing an adapter writes: it never
/// touches the third-party mesh type, and algorithms never mention it (compare CGAL's
/// `graph_traits` and nanoflann's dataset adaptor). geomhair ships three models:
/// `geomhair::HalfedgeMesh` (mesh/halfedge_mesh.hpp), OpenMesh's `TriMesh_ArrayKernelT`
/// (mesh/adapters/openmesh.hpp) and `CGAL::Surface_mesh` (mesh/adapters/cgal_surface_mesh.hpp).
///
/// \code
/// template <> struct geomhair::halfedge_mesh_traits<MyMesh> {
///   // Handles: small, copyable, three distinct types.
///   using vertex_handle = ...;  using halfedge_handle = ...;  using face_handle = ...;
///
///   // Counts, and element iteration by dense index i in [0, count).
///   static std::size_t num_vertices(const MyMesh&);
///   static std::size_t num_halfedges(const MyMesh&);   // border halfedges included
///   static std::size_t num_faces(const MyMesh&);
///   static vertex_handle   vertex_at(const MyMesh&, std::size_t i);
///   static halfedge_handle halfedge_at(const MyMesh&, std::size_t i);
///   static face_handle     face_at(const MyMesh&, std::size_t i);
///   // The dense index of a handle, the inverse of *_at: lets algorithms keep per-element
///   // data in plain arrays.
///   static std::size_t vertex_index(const MyMesh&, vertex_handle);
///   static std::size_t halfedge_index(const MyMesh&, halfedge_handle);
///   static std::size_t face_index(const MyMesh&, face_handle);
///
///   // Connectivity. Every edge has two halfedges; a halfedge without a face is a border
///   // halfedge and `face()` of it is meaningless. Around a face, `next` goes counter-clockwise
///   // seen from the side the face normal points to.
///   static halfedge_handle next(const MyMesh&, halfedge_handle);
///   static halfedge_handle prev(const MyMesh&, halfedge_handle);
///   static halfedge_handle opposite(const MyMesh&, halfedge_handle);
///   static vertex_handle   source(const MyMesh&, halfedge_handle);
///   static vertex_handle   target(const MyMesh&, halfedge_handle);
///   static face_handle     face(const MyMesh&, halfedge_handle);
///   static bool            is_border(const MyMesh&, halfedge_handle);  // no face on this side
///   // A halfedge whose target is v (CGAL's convention); a border one when v is on a border.
///   // Undefined for isolated vertices: check is_isolated first.
///   static halfedge_handle halfedge(const MyMesh&, vertex_handle);
///   static bool            is_isolated(const MyMesh&, vertex_handle);
///   // A halfedge of face f.
///   static halfedge_handle halfedge(const MyMesh&, face_handle);
///
///   // Geometry.
///   static Eigen::Vector3d position(const MyMesh&, vertex_handle);
/// };
/// \endcode
///
/// Rules for algorithms written against the concept:
/// - Faces may be polygons in general, but geomhair's algorithms require triangles and say so.
/// - Results must not depend on a model's internal halfedge order: an algorithm that
///   accumulates over a one-ring orders the neighbours by dense index (or otherwise
///   canonically) first, so all three models give bit-identical output on the same mesh.
/// - Thread safety: the traits functions are const and may be called from many threads at once.
///
/// Who walks the concept: the mesh algorithms (vertex_normals, boundary_loops,
/// connected_components, one_ring and k_ring) do, on any model. Curvatures and crest lines do
/// not: they import the mesh once into flat arrays (`to_canonical_mesh`,
/// geometry/canonical_mesh.hpp, which circulates every vertex and reads every face) and work on
/// those, so for them the concept is generic at that import only; a model that gives the same
/// canonical arrays gives bit-identical crest lines.

#include <cstddef>
#include <type_traits>
#include <utility>

#include <Eigen/Core>

namespace geomhair {

/// Specialize for a mesh type to make it model the half-edge mesh concept (see above).
template <class Mesh, class Enable = void>
struct halfedge_mesh_traits;

namespace detail {
template <class...>
using void_t = void;

template <class Mesh, class = void>
struct has_halfedge_mesh_traits : std::false_type {};

template <class Mesh>
struct has_halfedge_mesh_traits<Mesh, void_t<typename halfedge_mesh_traits<Mesh>::vertex_handle,
                                             typename halfedge_mesh_traits<Mesh>::halfedge_handle,
                                             typename halfedge_mesh_traits<Mesh>::face_handle>> {
  using T = halfedge_mesh_traits<Mesh>;
  using V = typename T::vertex_handle;
  using H = typename T::halfedge_handle;
  using F = typename T::face_handle;
  template <class R, class Expr>
  static constexpr bool returns = std::is_convertible<Expr, R>::value;

  template <class M, class = void>
  struct check : std::false_type {};
  template <class M>
  struct check<
      M, void_t<decltype(T::num_vertices(std::declval<const M&>())),
                decltype(T::num_halfedges(std::declval<const M&>())), decltype(T::num_faces(std::declval<const M&>())),
                decltype(T::vertex_at(std::declval<const M&>(), std::size_t())),
                decltype(T::halfedge_at(std::declval<const M&>(), std::size_t())),
                decltype(T::face_at(std::declval<const M&>(), std::size_t())),
                decltype(T::vertex_index(std::declval<const M&>(), std::declval<V>())),
                decltype(T::halfedge_index(std::declval<const M&>(), std::declval<H>())),
                decltype(T::face_index(std::declval<const M&>(), std::declval<F>())),
                decltype(T::next(std::declval<const M&>(), std::declval<H>())),
                decltype(T::prev(std::declval<const M&>(), std::declval<H>())),
                decltype(T::opposite(std::declval<const M&>(), std::declval<H>())),
                decltype(T::source(std::declval<const M&>(), std::declval<H>())),
                decltype(T::target(std::declval<const M&>(), std::declval<H>())),
                decltype(T::face(std::declval<const M&>(), std::declval<H>())),
                decltype(T::is_border(std::declval<const M&>(), std::declval<H>())),
                decltype(T::halfedge(std::declval<const M&>(), std::declval<V>())),
                decltype(T::is_isolated(std::declval<const M&>(), std::declval<V>())),
                decltype(T::halfedge(std::declval<const M&>(), std::declval<F>())),
                decltype(T::position(std::declval<const M&>(), std::declval<V>()))>>
      : std::integral_constant<
            bool, returns<std::size_t, decltype(T::num_vertices(std::declval<const M&>()))> &&
                      returns<V, decltype(T::vertex_at(std::declval<const M&>(), std::size_t()))> &&
                      returns<H, decltype(T::next(std::declval<const M&>(), std::declval<H>()))> &&
                      returns<V, decltype(T::target(std::declval<const M&>(), std::declval<H>()))> &&
                      returns<F, decltype(T::face(std::declval<const M&>(), std::declval<H>()))> &&
                      returns<bool, decltype(T::is_border(std::declval<const M&>(), std::declval<H>()))> &&
                      returns<H, decltype(T::halfedge(std::declval<const M&>(), std::declval<V>()))> &&
                      returns<H, decltype(T::halfedge(std::declval<const M&>(), std::declval<F>()))> &&
                      returns<Eigen::Vector3d, decltype(T::position(std::declval<const M&>(), std::declval<V>()))> &&
                      !std::is_same<V, H>::value && !std::is_same<V, F>::value && !std::is_same<H, F>::value> {};
  static constexpr bool value = check<Mesh>::value;
};
}  // namespace detail

/// True when `Mesh` models the half-edge mesh concept (usable in static_assert under C++17).
template <class Mesh>
struct is_halfedge_mesh : std::integral_constant<bool, detail::has_halfedge_mesh_traits<Mesh>::value> {};
template <class Mesh>
inline constexpr bool is_halfedge_mesh_v = is_halfedge_mesh<Mesh>::value;

#if defined(__cpp_concepts) && __cpp_concepts >= 201907L
/// The C++20 spelling of the same check.
template <class Mesh>
concept halfedge_mesh = is_halfedge_mesh_v<Mesh>;
#endif

/// Put at the top of a generic algorithm: a readable error instead of a template backtrace.
#define GEOMHAIR_REQUIRE_HALFEDGE_MESH(Mesh)                                              \
  static_assert(::geomhair::is_halfedge_mesh_v<Mesh>,                                     \
                "this type does not model geomhair's half-edge mesh concept: specialize " \
                "geomhair::halfedge_mesh_traits for it (see geomhair/mesh/halfedge_mesh_concept.hpp)")

}  // namespace geomhair
