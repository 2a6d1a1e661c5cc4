#pragma once
/// \file canonical_mesh.hpp
/// Flat, canonically ordered arrays of a triangle mesh that models the half-edge mesh concept:
/// positions, sorted one-ring neighbours (CSR), border flags, triangles and angle-weighted
/// vertex normals (mesh/vertex_normals.hpp). The per-vertex fits and the crest tracer run on
/// these arrays, so they read the (possibly slow, adapted) mesh once, and their output cannot
/// depend on a model's internal halfedge or face order: neighbours are sorted by vertex index,
/// the normals are canonical, and every triangle is rotated to start at its smallest index.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "../mesh/halfedge_mesh_concept.hpp"
#include "../mesh/vertex_normals.hpp"

namespace geomhair {

/// The arrays; vertex i is the mesh's vertex of dense index i.
struct canonical_mesh {
  std::vector<Eigen::Vector3d> positions;     ///< #V positions
  std::vector<std::int64_t> ring_offsets;     ///< #V+1; neighbours of i are ring[ring_offsets[i] .. ring_offsets[i+1])
  std::vector<int> ring;                      ///< one-ring neighbours of every vertex, sorted by index
  std::vector<std::uint8_t> border;           ///< #V, 1 for vertices on an open border (or isolated)
  std::vector<std::array<int, 3>> triangles;  ///< #F, counter-clockwise, smallest index first
  std::vector<Eigen::Vector3d> normals;       ///< #V unit angle-weighted normals (zero for isolated vertices)

  std::size_t num_vertices() const { return positions.size(); }
  /// The neighbours of vertex i as [begin, end).
  const int* ring_begin(std::size_t i) const { return ring.data() + ring_offsets[i]; }
  const int* ring_end(std::size_t i) const { return ring.data() + ring_offsets[i + 1]; }
  /// Mean length of the edges (each counted once); 0 without edges.
  double mean_edge_length() const {
    double sum = 0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < positions.size(); ++i)
      for (const int* j = ring_begin(i); j != ring_end(i); ++j)
        if (std::size_t(*j) > i) {
          sum += (positions[std::size_t(*j)] - positions[i]).norm();
          ++count;
        }
    return count ? sum / double(count) : 0.0;
  }
  /// The position of j in ring(i) (an edge slot, unique per directed edge), or -1.
  std::int64_t edge_slot(int i, int j) const {
    const int* b = ring_begin(std::size_t(i));
    const int* e = ring_end(std::size_t(i));
    const int* it = std::lower_bound(b, e, j);
    return (it != e && *it == j) ? std::int64_t(it - ring.data()) : -1;
  }
};

/// Reads `mesh` into flat arrays.
/// \throw geomhair::error when a face is not a triangle or a one-ring does not close (invalid
///        connectivity), naming the vertex or face.
template <class Mesh>
canonical_mesh to_canonical_mesh(const Mesh& mesh) {
  GEOMHAIR_REQUIRE_HALFEDGE_MESH(Mesh);
  using T = halfedge_mesh_traits<Mesh>;
  const std::size_t nv = T::num_vertices(mesh);
  const std::size_t nf = T::num_faces(mesh);
  const std::size_t nh = T::num_halfedges(mesh);
  if (nv >= std::size_t(std::numeric_limits<int>::max()) || nf >= std::size_t(std::numeric_limits<int>::max()))
    throw error("mesh too large for 32-bit vertex indices", "to_canonical_mesh");
  canonical_mesh out;
  out.positions.resize(nv);
  out.border.assign(nv, 0);
  out.normals.assign(nv, Eigen::Vector3d::Zero());
  out.triangles.resize(nf);
  std::vector<int> degree(nv, 0);
  std::vector<int> bad_vertex(nv, 0);

  // Pass 1: positions, degrees and border flags by circulating around every vertex.
  parallel_for(
      0, nv,
      [&](std::size_t i) {
        const auto v = T::vertex_at(mesh, i);
        out.positions[i] = T::position(mesh, v);
        if (T::is_isolated(mesh, v)) {
          out.border[i] = 1;
          return;
        }
        const auto h0 = T::halfedge(mesh, v);
        auto h = h0;
        int count = 0;
        do {
          if (T::is_border(mesh, h) || T::is_border(mesh, T::opposite(mesh, h))) out.border[i] = 1;
          ++count;
          h = T::opposite(mesh, T::next(mesh, h));
          if (std::size_t(count) > nh) {
            bad_vertex[i] = 1;
            return;
          }
        } while (!(h == h0));
        degree[i] = count;
      },
      1024);
  for (std::size_t i = 0; i < nv; ++i)
    if (bad_vertex[i])
      throw error("the halfedges around vertex " + std::to_string(i) + " do not close", "to_canonical_mesh");

  out.ring_offsets.assign(nv + 1, 0);
  for (std::size_t i = 0; i < nv; ++i) out.ring_offsets[i + 1] = out.ring_offsets[i] + degree[i];
  out.ring.resize(std::size_t(out.ring_offsets[nv]));

  // Pass 2: sorted one-rings.
  parallel_for(
      0, nv,
      [&](std::size_t i) {
        if (degree[i] == 0) return;
        int* ring = out.ring.data() + out.ring_offsets[i];
        const auto h0 = T::halfedge(mesh, T::vertex_at(mesh, i));
        auto h = h0;
        int k = 0;
        do {
          ring[k++] = int(T::vertex_index(mesh, T::source(mesh, h)));
          h = T::opposite(mesh, T::next(mesh, h));
        } while (!(h == h0));
        std::sort(ring, ring + k);
      },
      1024);
  // The mesh area's angle-weighted normals are canonical (bit-identical on every model).
  const Eigen::MatrixXd N = vertex_normals(mesh);
  parallel_for(
      0, nv, [&](std::size_t i) { out.normals[i] = N.row(Eigen::Index(i)).transpose(); }, 4096);

  // Triangles, rotated to start at the smallest index.
  std::vector<std::uint8_t> bad_face(nf, 0);
  parallel_for(
      0, nf,
      [&](std::size_t f) {
        const auto h = T::halfedge(mesh, T::face_at(mesh, f));
        const auto h1 = T::next(mesh, h), h2 = T::next(mesh, h1);
        if (!(T::next(mesh, h2) == h)) {
          bad_face[f] = 1;
          return;
        }
        std::array<int, 3> t{int(T::vertex_index(mesh, T::target(mesh, h))),
                             int(T::vertex_index(mesh, T::target(mesh, h1))),
                             int(T::vertex_index(mesh, T::target(mesh, h2)))};
        std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
        out.triangles[f] = t;
      },
      4096);
  for (std::size_t f = 0; f < nf; ++f)
    if (bad_face[f]) throw error("face " + std::to_string(f) + " is not a triangle", "to_canonical_mesh");
  return out;
}

}  // namespace geomhair
