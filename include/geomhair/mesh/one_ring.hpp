#pragma once
/// \file one_ring.hpp
/// Neighbourhoods: halfedges around a vertex, one-rings and k-rings, generic over the
/// half-edge mesh concept (geometry/canonical_mesh.hpp imports all one-rings at once, as CSR).
///
/// Neighbour lists are sorted by vertex index, so that algorithms built on them give the same
/// result on every model of the concept (see halfedge_mesh_concept.hpp).

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "../core/error.hpp"
#include "halfedge_mesh_concept.hpp"

namespace geomhair {

/// The halfedges ending at v, in rotation order from `halfedge(v)` (border ones included).
/// Nothing for an isolated vertex.
template <class Mesh>
void incoming_halfedges(const Mesh& mesh, typename halfedge_mesh_traits<Mesh>::vertex_handle v,
                        std::vector<typename halfedge_mesh_traits<Mesh>::halfedge_handle>& out) {
  GEOMHAIR_REQUIRE_HALFEDGE_MESH(Mesh);
  using T = halfedge_mesh_traits<Mesh>;
  out.clear();
  if (T::is_isolated(mesh, v)) return;
  const auto h0 = T::halfedge(mesh, v);
  const std::size_t i0 = T::halfedge_index(mesh, h0), limit = T::num_halfedges(mesh);
  auto h = h0;
  do {
    out.push_back(h);
    h = T::opposite(mesh, T::next(mesh, h));
    if (out.size() > limit) throw error("halfedge rotation around a vertex does not close", "incoming_halfedges");
  } while (T::halfedge_index(mesh, h) != i0);
}

/// The dense indices of the vertices sharing an edge with vertex index v, sorted ascending.
template <class Mesh>
void one_ring(const Mesh& mesh, std::size_t v, std::vector<std::size_t>& neighbours) {
  GEOMHAIR_REQUIRE_HALFEDGE_MESH(Mesh);
  using T = halfedge_mesh_traits<Mesh>;
  neighbours.clear();
  const auto vh = T::vertex_at(mesh, v);
  if (T::is_isolated(mesh, vh)) return;
  const auto h0 = T::halfedge(mesh, vh);
  const std::size_t i0 = T::halfedge_index(mesh, h0), limit = T::num_halfedges(mesh);
  auto h = h0;
  do {
    neighbours.push_back(T::vertex_index(mesh, T::source(mesh, h)));
    h = T::opposite(mesh, T::next(mesh, h));
    if (neighbours.size() > limit) throw error("halfedge rotation around a vertex does not close", "one_ring");
  } while (T::halfedge_index(mesh, h) != i0);
  std::sort(neighbours.begin(), neighbours.end());
  // Multi-edges (possible after cutting non-manifold edges open) list a neighbour once.
  neighbours.erase(std::unique(neighbours.begin(), neighbours.end()), neighbours.end());
}

/// k-ring neighbourhoods by breadth-first search over edges, with a reusable workspace: keep
/// one per thread and call it for many vertices (each call costs the size of the ring, not
/// of the mesh).
template <class Mesh>
class k_ring_finder {
 public:
  explicit k_ring_finder(const Mesh& mesh) : mesh_(&mesh), stamp_(halfedge_mesh_traits<Mesh>::num_vertices(mesh), 0) {}

  /// The vertices within `k` edges of vertex index v (v itself included), sorted ascending.
  const std::vector<std::size_t>& operator()(std::size_t v, int k) {
    if (++current_ == 0) {  // the stamp wrapped around: clear once every 2^32 calls
      std::fill(stamp_.begin(), stamp_.end(), 0);
      current_ = 1;
    }
    ring_.assign(1, v);
    stamp_[v] = current_;
    std::size_t begin = 0;
    for (int depth = 0; depth < k; ++depth) {
      const std::size_t end = ring_.size();
      for (std::size_t i = begin; i < end; ++i) {
        one_ring(*mesh_, ring_[i], neighbours_);
        for (std::size_t u : neighbours_)
          if (stamp_[u] != current_) {
            stamp_[u] = current_;
            ring_.push_back(u);
          }
      }
      if (ring_.size() == end) break;
      begin = end;
    }
    std::sort(ring_.begin(), ring_.end());
    return ring_;
  }

 private:
  const Mesh* mesh_;
  std::vector<std::uint32_t> stamp_;
  std::uint32_t current_ = 0;
  std::vector<std::size_t> ring_, neighbours_;
};

/// The vertices within `k` edges of vertex index v (v included), sorted ascending.
template <class Mesh>
std::vector<std::size_t> k_ring(const Mesh& mesh, std::size_t v, int k) {
  k_ring_finder<Mesh> finder(mesh);
  return finder(v, k);
}

}  // namespace geomhair
