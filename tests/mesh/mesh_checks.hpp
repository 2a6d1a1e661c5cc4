#pragma once
// Invariant checks of the half-edge mesh concept, shared by the mesh tests.

#include <geomhair/mesh/halfedge_mesh_concept.hpp>

#include <string>
#include <vector>

#include "geomhair_test.hpp"

namespace mesh_checks {

/// Returns an empty string when every half-edge invariant holds, else the first violation.
template <class Mesh>
std::string halfedge_invariants(const Mesh& m) {
  using T = geomhair::halfedge_mesh_traits<Mesh>;
  const std::size_t nh = T::num_halfedges(m), nv = T::num_vertices(m), nf = T::num_faces(m);
  if (nh % 2) return "odd halfedge count";
  for (std::size_t i = 0; i < nh; ++i) {
    const auto h = T::halfedge_at(m, i);
    if (T::halfedge_index(m, h) != i) return "halfedge_index(halfedge_at(i)) != i at " + std::to_string(i);
    const auto o = T::opposite(m, h);
    if (T::halfedge_index(m, o) == i) return "opposite(h) == h at " + std::to_string(i);
    if (T::halfedge_index(m, T::opposite(m, o)) != i) return "opposite not an involution at " + std::to_string(i);
    if (T::halfedge_index(m, T::prev(m, T::next(m, h))) != i) return "prev(next(h)) != h at " + std::to_string(i);
    if (T::halfedge_index(m, T::next(m, T::prev(m, h))) != i) return "next(prev(h)) != h at " + std::to_string(i);
    if (T::vertex_index(m, T::source(m, T::next(m, h))) != T::vertex_index(m, T::target(m, h)))
      return "source(next(h)) != target(h) at " + std::to_string(i);
    if (T::vertex_index(m, T::target(m, o)) != T::vertex_index(m, T::source(m, h)))
      return "target(opposite(h)) != source(h) at " + std::to_string(i);
    if (T::is_border(m, h) && T::is_border(m, o)) return "edge with borders on both sides at " + std::to_string(i);
    if (T::is_border(m, h) != T::is_border(m, T::next(m, h)))
      return "border flag changes along next at " + std::to_string(i);
    if (!T::is_border(m, h) && T::face_index(m, T::face(m, h)) != T::face_index(m, T::face(m, T::next(m, h))))
      return "face changes along next at " + std::to_string(i);
    if (T::vertex_index(m, T::source(m, h)) == T::vertex_index(m, T::target(m, h))) return "loop edge";
  }
  for (std::size_t i = 0; i < nf; ++i) {
    const auto f = T::face_at(m, i);
    if (T::face_index(m, f) != i) return "face_index(face_at(i)) != i";
    auto h = T::halfedge(m, f);
    if (T::is_border(m, h) || T::face_index(m, T::face(m, h)) != i) return "halfedge(f) not on f";
    if (T::halfedge_index(m, T::next(m, T::next(m, T::next(m, h)))) != T::halfedge_index(m, h))
      return "face not a triangle";
  }
  // Manifold vertices: the rotation around v reaches every halfedge ending at v.
  std::vector<std::size_t> incoming(nv, 0);
  for (std::size_t i = 0; i < nh; ++i) ++incoming[T::vertex_index(m, T::target(m, T::halfedge_at(m, i)))];
  for (std::size_t i = 0; i < nv; ++i) {
    const auto v = T::vertex_at(m, i);
    if (T::vertex_index(m, v) != i) return "vertex_index(vertex_at(i)) != i";
    if (T::is_isolated(m, v)) {
      if (incoming[i]) return "isolated vertex with halfedges";
      continue;
    }
    const auto h0 = T::halfedge(m, v);
    if (T::vertex_index(m, T::target(m, h0)) != i) return "target(halfedge(v)) != v at " + std::to_string(i);
    std::size_t count = 0;
    bool border = false;
    auto h = h0;
    do {
      border = border || T::is_border(m, h);
      ++count;
      h = T::opposite(m, T::next(m, h));
      if (count > nh) return "rotation does not close";
    } while (T::halfedge_index(m, h) != T::halfedge_index(m, h0));
    if (count != incoming[i]) return "non-manifold vertex " + std::to_string(i);
    if (border != T::is_border(m, h0))
      return "border vertex whose halfedge(v) is not a border one: " + std::to_string(i);
  }
  return {};
}

}  // namespace mesh_checks
