#pragma once
/// \file polygons.hpp
/// Polygon faces in compressed rows, and their triangulation.
///
/// Meshes read from OBJ/PLY/OFF files may have faces with any number of corners. They are kept
/// as one flat array of corner indices plus row offsets (like a CSR matrix), which costs two
/// allocations instead of one per face, and are triangulated by `triangulate_polygons`.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "../core/error.hpp"

namespace geomhair {

/// Faces with any number of corners: face i has the corners
/// `corners[offsets[i]] ... corners[offsets[i+1]-1]`.
struct polygon_list {
  std::vector<int> offsets{0};  ///< #faces + 1, offsets[0] == 0, non-decreasing
  std::vector<int> corners;     ///< vertex indices of all faces, face after face

  std::size_t size() const { return offsets.empty() ? 0 : offsets.size() - 1; }
  bool empty() const { return size() == 0; }
  int degree(std::size_t f) const { return offsets[f + 1] - offsets[f]; }
  const int* begin(std::size_t f) const { return corners.data() + offsets[f]; }
  void clear() {
    offsets.assign(1, 0);
    corners.clear();
  }
  /// Appends a face with `n` corners.
  void add(const int* face, int n) {
    corners.insert(corners.end(), face, face + n);
    offsets.push_back(static_cast<int>(corners.size()));
  }
  void add(std::initializer_list<int> face) { add(face.begin(), static_cast<int>(face.size())); }

  /// All faces of an #F by k index matrix (k >= 3).
  static polygon_list from_matrix(const Eigen::MatrixXi& F) {
    polygon_list p;
    p.offsets.resize(static_cast<std::size_t>(F.rows()) + 1);
    p.corners.resize(static_cast<std::size_t>(F.size()));
    const Eigen::Index k = F.cols();
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      p.offsets[static_cast<std::size_t>(f)] = static_cast<int>(f * k);
      for (Eigen::Index c = 0; c < k; ++c) p.corners[static_cast<std::size_t>(f * k + c)] = F(f, c);
    }
    p.offsets.back() = static_cast<int>(F.size());
    return p;
  }
};

namespace detail {

// Ear clipping of one simple polygon projected onto the plane of its Newell normal. Convex and
// mildly concave faces (the ones scanners and modelling tools write) come out without overlaps;
// for a polygon with no ear (self-intersecting or degenerate) it falls back to a fan.
inline void triangulate_polygon(const Eigen::MatrixXd& V, const int* corners, int n, std::vector<int>& out) {
  if (n == 3) {
    out.insert(out.end(), corners, corners + 3);
    return;
  }
  if (n < 3) return;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d a = V.row(corners[i]).transpose();
    const Eigen::Vector3d b = V.row(corners[(i + 1) % n]).transpose();
    normal += a.cross(b);  // Newell's method: twice the area vector
  }
  const double length = normal.norm();
  if (!(length > 0)) {
    for (int i = 1; i + 1 < n; ++i) out.insert(out.end(), {corners[0], corners[i], corners[i + 1]});
    return;
  }
  normal /= length;
  Eigen::Vector3d u = normal.unitOrthogonal();
  Eigen::Vector3d w = normal.cross(u);
  std::vector<Eigen::Vector2d> p(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d x = V.row(corners[i]).transpose();
    p[static_cast<std::size_t>(i)] = Eigen::Vector2d(x.dot(u), x.dot(w));
  }
  std::vector<int> ring(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) ring[static_cast<std::size_t>(i)] = i;
  auto cross2 = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
    return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
  };
  while (ring.size() > 3) {
    const std::size_t m = ring.size();
    bool clipped = false;
    for (std::size_t i = 0; i < m && !clipped; ++i) {
      const int ia = ring[(i + m - 1) % m], ib = ring[i], ic = ring[(i + 1) % m];
      const auto &a = p[static_cast<std::size_t>(ia)], &b = p[static_cast<std::size_t>(ib)],
                 &c = p[static_cast<std::size_t>(ic)];
      if (cross2(a, b, c) <= 0) continue;  // reflex or flat corner: not an ear
      bool empty = true;
      for (std::size_t j = 0; j < m && empty; ++j) {
        const int id = ring[j];
        if (id == ia || id == ib || id == ic) continue;
        const auto& d = p[static_cast<std::size_t>(id)];
        if (cross2(a, b, d) >= 0 && cross2(b, c, d) >= 0 && cross2(c, a, d) >= 0) empty = false;
      }
      if (!empty) continue;
      out.insert(out.end(), {corners[ia], corners[ib], corners[ic]});
      ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(i));
      clipped = true;
    }
    if (!clipped) {  // no ear: fan over what is left
      for (std::size_t i = 1; i + 1 < ring.size(); ++i)
        out.insert(out.end(), {corners[ring[0]], corners[ring[i]], corners[ring[i + 1]]});
      return;
    }
  }
  out.insert(out.end(), {corners[ring[0]], corners[ring[1]], corners[ring[2]]});
}

}  // namespace detail

/// Triangulates polygon faces.
/// \param V  #V by 3 vertex positions (used to pick ears of non-convex polygons)
/// \param P  polygon faces; faces with fewer than 3 corners give no triangle
/// \param F  #T by 3 triangles, in face order, each polygon's triangles consecutive
/// \param face_origin  #T, the polygon each triangle came from
/// \throw error when a corner index is outside [0, #V)
inline void triangulate_polygons(const Eigen::MatrixXd& V, const polygon_list& P, Eigen::MatrixXi& F,
                                 std::vector<int>& face_origin) {
  std::vector<int> tris;
  tris.reserve(P.corners.size() > 2 * P.size() ? (P.corners.size() - 2 * P.size()) * 3 : 0);
  face_origin.clear();
  const long long nv = V.rows();
  for (std::size_t f = 0; f < P.size(); ++f) {
    const int n = P.degree(f);
    const int* c = P.begin(f);
    for (int i = 0; i < n; ++i)
      if (c[i] < 0 || c[i] >= nv)
        throw error("face " + std::to_string(f) + " references vertex " + std::to_string(c[i]) + ", but there are " +
                        std::to_string(nv) + " vertices",
                    "polygon faces");
    const std::size_t before = tris.size();
    detail::triangulate_polygon(V, c, n, tris);
    face_origin.insert(face_origin.end(), (tris.size() - before) / 3, static_cast<int>(f));
  }
  F.resize(static_cast<Eigen::Index>(tris.size() / 3), 3);
  for (std::size_t t = 0; t < tris.size() / 3; ++t)
    for (int k = 0; k < 3; ++k) F(static_cast<Eigen::Index>(t), k) = tris[3 * t + static_cast<std::size_t>(k)];
}

}  // namespace geomhair
