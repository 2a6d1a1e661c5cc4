#pragma once
/// \file boundary_loops.hpp
/// The border loops of a mesh (the rims of its holes and open patches).

#include <algorithm>
#include <cstddef>
#include <vector>

#include "../core/error.hpp"
#include "halfedge_mesh_concept.hpp"

namespace geomhair {

/// Border loops of any model of the half-edge mesh concept.
/// \return one vector of vertex indices per loop, in the order the border halfedges run
///         (clockwise around the hole, seen from the side the normals point to); each loop
///         starts at its lowest vertex index and loops are sorted by that vertex, so the result
///         does not depend on the model's halfedge order.
template <class Mesh>
std::vector<std::vector<std::size_t>> boundary_loops(const Mesh& mesh) {
  GEOMHAIR_REQUIRE_HALFEDGE_MESH(Mesh);
  using T = halfedge_mesh_traits<Mesh>;
  const std::size_t nh = T::num_halfedges(mesh);
  std::vector<unsigned char> done(nh, 0);
  std::vector<std::vector<std::size_t>> loops;
  for (std::size_t i = 0; i < nh; ++i) {
    const auto h0 = T::halfedge_at(mesh, i);
    if (done[i] || !T::is_border(mesh, h0)) continue;
    std::vector<std::size_t> loop;
    auto h = h0;
    do {
      const std::size_t index = T::halfedge_index(mesh, h);
      if (done[index]) throw error("border halfedges do not form closed loops", "boundary_loops");
      done[index] = 1;
      loop.push_back(T::vertex_index(mesh, T::source(mesh, h)));
      h = T::next(mesh, h);
    } while (T::halfedge_index(mesh, h) != i);
    std::rotate(loop.begin(), std::min_element(loop.begin(), loop.end()), loop.end());
    loops.push_back(std::move(loop));
  }
  std::sort(loops.begin(), loops.end(), [](const auto& a, const auto& b) { return a.front() < b.front(); });
  return loops;
}

}  // namespace geomhair
