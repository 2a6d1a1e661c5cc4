#pragma once
/// \file vertex_normals.hpp
/// Angle-weighted vertex normals (Thürmer and Wüthrich 1998): the sum of the normals of the
/// faces around a vertex, each weighted by the face's corner angle at the vertex, normalized.
///
/// Both versions compute every corner in a canonical way (the face normal from the face's
/// lowest-index corner, the corners of a vertex summed in order of the next vertex's index), so
/// the result is bit-identical on every model of the half-edge mesh concept, for V/F arrays,
/// and with any number of threads.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "face_areas.hpp"
#include "halfedge_mesh_concept.hpp"

namespace geomhair {

namespace detail {
// The angle-weighted normal contribution of the corner at v of the counter-clockwise face
// (v, a, b) with vertex indices (iv, ia, ib).
inline Eigen::Vector3d corner_normal(const Eigen::Vector3d& v, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                     std::size_t iv, std::size_t ia, std::size_t ib) {
  // The face normal from its lowest-index corner, the same for all three corners.
  Eigen::Vector3d n;
  if (iv < ia && iv < ib) n = (a - v).cross(b - v);
  else if (ia < ib) n = (b - a).cross(v - a);
  else n = (v - b).cross(a - b);
  const double length = n.norm();
  if (!(length > 0)) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d e1 = a - v, e2 = b - v;
  const double angle = std::atan2(e1.cross(e2).norm(), e1.dot(e2));
  return (angle / length) * n;
}

struct corner_entry {
  std::size_t next_vertex;
  std::size_t prev_vertex;
};

inline Eigen::Vector3d normalized_or_zero(const Eigen::Vector3d& n) {
  const double length = n.norm();
  return length > 0 ? Eigen::Vector3d(n / length) : Eigen::Vector3d::Zero();
}
}  // namespace detail

/// Angle-weighted vertex normals of a triangle mesh given as arrays.
/// \param V  #V by 3 positions
/// \param F  #F by 3 triangles, counter-clockwise
/// \return   #V by 3 unit normals (zero rows for vertices without faces of positive area)
inline Eigen::MatrixXd vertex_normals(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  detail::check_triangles(V, F, "vertex_normals");
  const std::size_t nv = std::size_t(V.rows());
  // Corners bucketed by vertex (counting sort), so each vertex sums its own corners.
  std::vector<int> offsets(nv + 1, 0);
  for (Eigen::Index i = 0; i < F.size(); ++i) ++offsets[std::size_t(F.data()[i]) + 1];
  for (std::size_t v = 0; v < nv; ++v) offsets[v + 1] += offsets[v];
  std::vector<detail::corner_entry> corners(std::size_t(F.size()));
  std::vector<int> fill(offsets.begin(), offsets.end() - 1);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      corners[std::size_t(fill[std::size_t(F(f, k))]++)] = {std::size_t(F(f, (k + 1) % 3)),
                                                            std::size_t(F(f, (k + 2) % 3))};
  Eigen::MatrixXd N(V.rows(), 3);
  parallel_for(
      0, nv,
      [&](std::size_t v) {
        auto first = corners.begin() + offsets[v], last = corners.begin() + offsets[v + 1];
        std::sort(first, last, [](const detail::corner_entry& p, const detail::corner_entry& q) {
          return p.next_vertex != q.next_vertex ? p.next_vertex < q.next_vertex : p.prev_vertex < q.prev_vertex;
        });
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        const Eigen::Vector3d p = V.row(Eigen::Index(v)).transpose();
        for (auto it = first; it != last; ++it)
          sum += detail::corner_normal(p, V.row(Eigen::Index(it->next_vertex)).transpose(),
                                       V.row(Eigen::Index(it->prev_vertex)).transpose(), v, it->next_vertex,
                                       it->prev_vertex);
        N.row(Eigen::Index(v)) = detail::normalized_or_zero(sum).transpose();
      },
      1024);
  return N;
}

/// Angle-weighted vertex normals of any model of the half-edge mesh concept (triangles).
/// \return #V by 3 unit normals, row i for the vertex of dense index i
template <class Mesh>
Eigen::MatrixXd vertex_normals(const Mesh& mesh) {
  GEOMHAIR_REQUIRE_HALFEDGE_MESH(Mesh);
  using T = halfedge_mesh_traits<Mesh>;
  const std::size_t nv = T::num_vertices(mesh), limit = T::num_halfedges(mesh);
  Eigen::MatrixXd N(Eigen::Index(nv), 3);
  parallel_for(
      0, nv,
      [&](std::size_t i) {
        thread_local std::vector<detail::corner_entry> corners;
        corners.clear();
        const auto v = T::vertex_at(mesh, i);
        if (!T::is_isolated(mesh, v)) {
          const auto h0 = T::halfedge(mesh, v);
          const std::size_t i0 = T::halfedge_index(mesh, h0);
          auto h = h0;
          std::size_t steps = 0;
          do {
            if (!T::is_border(mesh, h))  // h = (b -> v) in face (v, a, b)
              corners.push_back({T::vertex_index(mesh, T::target(mesh, T::next(mesh, h))),
                                 T::vertex_index(mesh, T::source(mesh, h))});
            h = T::opposite(mesh, T::next(mesh, h));
            if (++steps > limit) throw error("halfedge rotation around a vertex does not close", "vertex_normals");
          } while (T::halfedge_index(mesh, h) != i0);
        }
        std::sort(corners.begin(), corners.end(), [](const detail::corner_entry& p, const detail::corner_entry& q) {
          return p.next_vertex != q.next_vertex ? p.next_vertex < q.next_vertex : p.prev_vertex < q.prev_vertex;
        });
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        const Eigen::Vector3d p = T::position(mesh, v);
        for (const auto& c : corners)
          sum += detail::corner_normal(p, T::position(mesh, T::vertex_at(mesh, c.next_vertex)),
                                       T::position(mesh, T::vertex_at(mesh, c.prev_vertex)), i, c.next_vertex,
                                       c.prev_vertex);
        N.row(Eigen::Index(i)) = detail::normalized_or_zero(sum).transpose();
      },
      1024);
  return N;
}

}  // namespace geomhair
