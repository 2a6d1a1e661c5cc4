#pragma once
/// \file one_ring.hpp
/// Neighbourhoods: halfedges around a vertex, one-rings and k-rings, generic over the
/// half-edge mesh concept; and `vertex_adjacency` for plain V/F arrays.
///
/// Neighbour lists are sorted by vertex index, so that algorithms built on them give the same
/// result on every model of the concept (see halfedge_mesh_concept.hpp).

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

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

/// Vertex adjacency of plain triangle (or polygon edge) arrays, in compressed rows:
/// the neighbours of vertex v are `neighbours[offsets[v] .. offsets[v+1])`, sorted ascending.
struct vertex_adjacency {
  std::vector<int> offsets;     ///< #V + 1
  std::vector<int> neighbours;

  vertex_adjacency() = default;
  /// \param F  #F by 3 triangles
  /// \param vertex_count  #V (at least F.maxCoeff() + 1)
  vertex_adjacency(const Eigen::MatrixXi& F, std::size_t vertex_count) {
    if (F.size() > 0 && (F.minCoeff() < 0 || std::size_t(F.maxCoeff()) >= vertex_count))
      throw error("F references a vertex outside [0, #V)", "vertex_adjacency");
    const Eigen::Index k = F.cols();
    offsets.assign(vertex_count + 1, 0);
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      for (Eigen::Index c = 0; c < k; ++c) {
        ++offsets[std::size_t(F(f, c)) + 1];
        ++offsets[std::size_t(F(f, (c + 1) % k)) + 1];
      }
    for (std::size_t v = 0; v < vertex_count; ++v) offsets[v + 1] += offsets[v];
    neighbours.resize(std::size_t(offsets.back()));
    std::vector<int> fill(offsets.begin(), offsets.end() - 1);
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      for (Eigen::Index c = 0; c < k; ++c) {
        const int a = F(f, c), b = F(f, (c + 1) % k);
        neighbours[std::size_t(fill[std::size_t(a)]++)] = b;
        neighbours[std::size_t(fill[std::size_t(b)]++)] = a;
      }
    // Sort and deduplicate each row, compacting in place.
    std::size_t out = 0;
    for (std::size_t v = 0; v < vertex_count; ++v) {
      const auto first = neighbours.begin() + offsets[v], last = neighbours.begin() + offsets[v + 1];
      std::sort(first, last);
      const auto unique_end = std::unique(first, last);
      const std::size_t start = out;
      for (auto it = first; it != unique_end; ++it) neighbours[out++] = *it;
      offsets[v] = int(start);
    }
    offsets[vertex_count] = int(out);
    neighbours.resize(out);
  }
  std::size_t size() const { return offsets.empty() ? 0 : offsets.size() - 1; }
  std::size_t degree(std::size_t v) const { return std::size_t(offsets[v + 1] - offsets[v]); }
  const int* begin(std::size_t v) const { return neighbours.data() + offsets[v]; }
  const int* end(std::size_t v) const { return neighbours.data() + offsets[v + 1]; }
};

}  // namespace geomhair
