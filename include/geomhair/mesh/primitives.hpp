#pragma once
/// \file primitives.hpp
/// Simple triangle meshes with known geometry, for tests and examples: spheres, an ellipsoid,
/// a torus, a cylinder and a grid patch of a height function. All are counter-clockwise seen
/// from outside (normals point outwards; +z for the height field), without duplicate vertices.

#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/math.hpp"

namespace geomhair {

/// A triangle mesh as plain arrays.
struct triangle_mesh {
  Eigen::MatrixXd V;  ///< #V by 3 positions
  Eigen::MatrixXi F;  ///< #F by 3 vertex indices, counter-clockwise
};

namespace detail {
inline void require_at_least(int value, int least, const char* what) {
  if (value < least) throw error(std::string(what) + " must be at least " + std::to_string(least), "primitives");
}
inline void require_positive(double value, const char* what) {
  if (!(value > 0) || !std::isfinite(value))
    throw error(std::string(what) + " must be positive and finite", "primitives");
}
}  // namespace detail

/// Unit-radius icosahedron subdivided `subdivisions` times (each step splits every triangle into
/// four and pushes the new vertices onto the sphere), scaled to `radius`.
/// #V = 10·4^s + 2, #F = 20·4^s.
inline triangle_mesh icosphere(int subdivisions = 3, double radius = 1.0) {
  detail::require_at_least(subdivisions, 0, "icosphere subdivisions");
  if (subdivisions > 10) throw error("icosphere subdivisions must be at most 10", "primitives");
  detail::require_positive(radius, "icosphere radius");
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> points = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : points) p.normalize();
  std::vector<Eigen::Vector3i> faces = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                        {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                        {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                        {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int s = 0; s < subdivisions; ++s) {
    std::unordered_map<std::uint64_t, int> midpoint;
    midpoint.reserve(faces.size() * 2);
    auto mid = [&](int a, int b) {
      const std::uint64_t key = (std::uint64_t(std::min(a, b)) << 32) | std::uint32_t(std::max(a, b));
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      points.push_back((points[std::size_t(a)] + points[std::size_t(b)]).normalized());
      const int index = int(points.size()) - 1;
      midpoint.emplace(key, index);
      return index;
    };
    std::vector<Eigen::Vector3i> finer;
    finer.reserve(faces.size() * 4);
    for (const auto& f : faces) {
      const int ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
      finer.push_back({f[0], ab, ca});
      finer.push_back({f[1], bc, ab});
      finer.push_back({f[2], ca, bc});
      finer.push_back({ab, bc, ca});
    }
    faces.swap(finer);
  }
  triangle_mesh m;
  m.V.resize(Eigen::Index(points.size()), 3);
  for (std::size_t i = 0; i < points.size(); ++i) m.V.row(Eigen::Index(i)) = radius * points[i].transpose();
  m.F.resize(Eigen::Index(faces.size()), 3);
  for (std::size_t i = 0; i < faces.size(); ++i) m.F.row(Eigen::Index(i)) = faces[i].transpose();
  return m;
}

/// Latitude-longitude sphere: `rings` >= 2 bands from pole to pole, `segments` >= 3 around,
/// one vertex at each pole (z = ±radius). #V = (rings-1)·segments + 2, #F = 2·(rings-1)·segments.
inline triangle_mesh uv_sphere(int rings = 16, int segments = 32, double radius = 1.0) {
  detail::require_at_least(rings, 2, "uv_sphere rings");
  detail::require_at_least(segments, 3, "uv_sphere segments");
  detail::require_positive(radius, "uv_sphere radius");
  triangle_mesh m;
  const int nv = (rings - 1) * segments + 2;
  m.V.resize(nv, 3);
  m.V.row(0) << 0, 0, radius;
  for (int r = 1; r < rings; ++r) {
    const double theta = pi * r / rings;
    for (int s = 0; s < segments; ++s) {
      const double phi = 2 * pi * s / segments;
      m.V.row(1 + (r - 1) * segments + s) << radius * std::sin(theta) * std::cos(phi),
          radius * std::sin(theta) * std::sin(phi), radius * std::cos(theta);
    }
  }
  m.V.row(nv - 1) << 0, 0, -radius;
  auto ring_vertex = [&](int r, int s) { return 1 + (r - 1) * segments + (s % segments); };
  m.F.resize(2 * (rings - 1) * segments, 3);
  int f = 0;
  for (int s = 0; s < segments; ++s) m.F.row(f++) << 0, ring_vertex(1, s), ring_vertex(1, s + 1);
  for (int r = 1; r + 1 < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const int a = ring_vertex(r, s), b = ring_vertex(r, s + 1), c = ring_vertex(r + 1, s),
                d = ring_vertex(r + 1, s + 1);
      m.F.row(f++) << a, c, d;
      m.F.row(f++) << a, d, b;
    }
  for (int s = 0; s < segments; ++s) m.F.row(f++) << nv - 1, ring_vertex(rings - 1, s + 1), ring_vertex(rings - 1, s);
  return m;
}

/// The icosphere scaled to semi-axes a, b, c along x, y, z.
inline triangle_mesh ellipsoid(double a, double b, double c, int subdivisions = 4) {
  detail::require_positive(a, "ellipsoid semi-axis a");
  detail::require_positive(b, "ellipsoid semi-axis b");
  detail::require_positive(c, "ellipsoid semi-axis c");
  triangle_mesh m = icosphere(subdivisions, 1.0);
  m.V.col(0) *= a;
  m.V.col(1) *= b;
  m.V.col(2) *= c;
  return m;
}

/// Torus around the z axis: tube centre circle of radius `major_radius`, tube radius
/// `minor_radius` < major_radius; `major_segments` around z, `minor_segments` around the tube.
inline triangle_mesh torus(double major_radius = 1.0, double minor_radius = 0.3, int major_segments = 48,
                           int minor_segments = 24) {
  detail::require_positive(major_radius, "torus major radius");
  detail::require_positive(minor_radius, "torus minor radius");
  if (!(minor_radius < major_radius)) throw error("torus minor radius must be below the major radius", "primitives");
  detail::require_at_least(major_segments, 3, "torus major segments");
  detail::require_at_least(minor_segments, 3, "torus minor segments");
  triangle_mesh m;
  m.V.resize(major_segments * minor_segments, 3);
  auto index = [&](int i, int j) { return (i % major_segments) * minor_segments + (j % minor_segments); };
  for (int i = 0; i < major_segments; ++i) {
    const double u = 2 * pi * i / major_segments;
    for (int j = 0; j < minor_segments; ++j) {
      const double v = 2 * pi * j / minor_segments;
      const double rho = major_radius + minor_radius * std::cos(v);
      m.V.row(index(i, j)) << rho * std::cos(u), rho * std::sin(u), minor_radius * std::sin(v);
    }
  }
  m.F.resize(2 * major_segments * minor_segments, 3);
  int f = 0;
  for (int i = 0; i < major_segments; ++i)
    for (int j = 0; j < minor_segments; ++j) {
      const int a = index(i, j), b = index(i + 1, j), c = index(i + 1, j + 1), d = index(i, j + 1);
      m.F.row(f++) << a, b, c;
      m.F.row(f++) << a, c, d;
    }
  return m;
}

/// Cylinder around the z axis from z = 0 to z = height: `segments` around, `stacks` >= 1 rows
/// of quads along z (each split in two). Open at both ends unless `capped` (a centre vertex
/// and a triangle fan at each end, making it closed).
inline triangle_mesh cylinder(double radius = 1.0, double height = 2.0, int segments = 32, int stacks = 8,
                              bool capped = false) {
  detail::require_positive(radius, "cylinder radius");
  detail::require_positive(height, "cylinder height");
  detail::require_at_least(segments, 3, "cylinder segments");
  detail::require_at_least(stacks, 1, "cylinder stacks");
  const int rows = stacks + 1;
  triangle_mesh m;
  m.V.resize(rows * segments + (capped ? 2 : 0), 3);
  auto index = [&](int r, int s) { return r * segments + (s % segments); };
  for (int r = 0; r < rows; ++r)
    for (int s = 0; s < segments; ++s) {
      const double phi = 2 * pi * s / segments;
      m.V.row(index(r, s)) << radius * std::cos(phi), radius * std::sin(phi), height * r / stacks;
    }
  m.F.resize(2 * stacks * segments + (capped ? 2 * segments : 0), 3);
  int f = 0;
  for (int r = 0; r < stacks; ++r)
    for (int s = 0; s < segments; ++s) {
      const int a = index(r, s), b = index(r, s + 1), c = index(r + 1, s + 1), d = index(r + 1, s);
      m.F.row(f++) << a, b, c;
      m.F.row(f++) << a, c, d;
    }
  if (capped) {
    const int bottom = rows * segments, top = bottom + 1;
    m.V.row(bottom) << 0, 0, 0;
    m.V.row(top) << 0, 0, height;
    for (int s = 0; s < segments; ++s) {
      m.F.row(f++) << bottom, index(0, s + 1), index(0, s);
      m.F.row(f++) << top, index(stacks, s), index(stacks, s + 1);
    }
  }
  return m;
}

/// Grid patch of the height function z = height(x, y) over [x0, x1] × [y0, y1] with nx by ny
/// vertices (row-major: vertex j·nx + i is at x_i, y_j). Each cell is split along the diagonal
/// from (i, j) to (i+1, j+1), or, with `alternate_diagonals`, in a checkerboard of both
/// diagonals (which removes the directional bias of a single diagonal). Normals point to +z.
inline triangle_mesh height_field_grid(const std::function<double(double, double)>& height, int nx = 33, int ny = 33,
                                       double x0 = -1.0, double x1 = 1.0, double y0 = -1.0, double y1 = 1.0,
                                       bool alternate_diagonals = false) {
  detail::require_at_least(nx, 2, "grid nx");
  detail::require_at_least(ny, 2, "grid ny");
  if (!(x1 > x0) || !(y1 > y0)) throw error("grid extent must be non-empty", "primitives");
  triangle_mesh m;
  m.V.resize(nx * ny, 3);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = x0 + (x1 - x0) * i / (nx - 1), y = y0 + (y1 - y0) * j / (ny - 1);
      const double z = height ? height(x, y) : 0.0;
      if (!std::isfinite(z)) throw error("height function is not finite at a grid point", "primitives");
      m.V.row(j * nx + i) << x, y, z;
    }
  m.F.resize(2 * (nx - 1) * (ny - 1), 3);
  int f = 0;
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const int a = j * nx + i, b = a + 1, c = a + nx + 1, d = a + nx;
      if (alternate_diagonals && (i + j) % 2 == 1) {
        m.F.row(f++) << a, b, d;
        m.F.row(f++) << b, c, d;
      } else {
        m.F.row(f++) << a, b, c;
        m.F.row(f++) << a, c, d;
      }
    }
  return m;
}

}  // namespace geomhair
