#pragma once
// Analytic test meshes as V, F arrays, and a minimal half-edge model of the concept used by the
// geometry and crest tests (an independent fourth model: it numbers halfedges differently from
// the library's models, which is what the canonical-order rule has to survive).

#include <geomhair/core/random.hpp>
#include <geomhair/mesh/halfedge_mesh_concept.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <map>
#include <stdexcept>
#include <utility>
#include <vector>

namespace geomhair_test {

struct VF {
  Eigen::MatrixXd V;  // #V by 3
  Eigen::MatrixXi F;  // #F by 3
};

// A plain half-edge structure built from V, F (manifold input expected).
struct test_mesh {
  struct vh {
    int i = -1;
    bool operator==(const vh& o) const { return i == o.i; }
  };
  struct hh {
    int i = -1;
    bool operator==(const hh& o) const { return i == o.i; }
  };
  struct fh {
    int i = -1;
    bool operator==(const fh& o) const { return i == o.i; }
  };
  std::vector<Eigen::Vector3d> positions;
  std::vector<int> next_, prev_, opposite_, target_, face_, vertex_halfedge, face_halfedge;

  // `reverse_halfedges` numbers the halfedges backwards, so that circulations start elsewhere.
  explicit test_mesh(const VF& m, bool reverse_halfedges = false) {
    const int nv = int(m.V.rows()), nf = int(m.F.rows());
    for (int i = 0; i < nv; ++i) positions.push_back(m.V.row(i).transpose());
    std::map<std::pair<int, int>, int> directed;
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) {
        const int h = 3 * f + k;
        next_.push_back(3 * f + (k + 1) % 3);
        prev_.push_back(3 * f + (k + 2) % 3);
        target_.push_back(m.F(f, (k + 1) % 3));
        face_.push_back(f);
        if (!directed.emplace(std::make_pair(m.F(f, k), m.F(f, (k + 1) % 3)), h).second)
          throw std::runtime_error("test_mesh: non-manifold input");
      }
    opposite_.assign(next_.size(), -1);
    std::map<int, int> border_from;  // source vertex -> border halfedge
    const int interior = int(next_.size());
    for (int h = 0; h < interior; ++h) {
      const int a = target_[std::size_t(prev_[std::size_t(h)])], b = target_[std::size_t(h)];
      auto it = directed.find({b, a});
      if (it != directed.end()) {
        opposite_[std::size_t(h)] = it->second;
      } else {
        const int g = int(next_.size());
        next_.push_back(-1);
        prev_.push_back(-1);
        target_.push_back(a);
        face_.push_back(-1);
        opposite_.push_back(h);
        opposite_[std::size_t(h)] = g;
        border_from[b] = g;
      }
    }
    for (int g = interior; g < int(next_.size()); ++g) {
      const int n = border_from.at(target_[std::size_t(g)]);
      next_[std::size_t(g)] = n;
      prev_[std::size_t(n)] = g;
    }
    vertex_halfedge.assign(std::size_t(nv), -1);
    for (int h = 0; h < int(next_.size()); ++h) {
      int& slot = vertex_halfedge[std::size_t(target_[std::size_t(h)])];
      if (slot < 0 || face_[std::size_t(h)] < 0) slot = h;
    }
    face_halfedge.resize(std::size_t(nf));
    for (int f = 0; f < nf; ++f) face_halfedge[std::size_t(f)] = 3 * f + 2;
    if (reverse_halfedges) {
      const int n = int(next_.size());
      auto r = [n](int h) { return h < 0 ? h : n - 1 - h; };
      auto remap = [&](std::vector<int>& a, bool values) {
        std::vector<int> b(a.size());
        for (int h = 0; h < n; ++h) b[std::size_t(r(h))] = values ? r(a[std::size_t(h)]) : a[std::size_t(h)];
        a = b;
      };
      remap(next_, true);
      remap(prev_, true);
      remap(opposite_, true);
      remap(target_, false);
      remap(face_, false);
      for (int& h : vertex_halfedge) h = r(h);
      for (int& h : face_halfedge) h = r(h);
    }
  }
};

}  // namespace geomhair_test

template <>
struct geomhair::halfedge_mesh_traits<geomhair_test::test_mesh> {
  using M = geomhair_test::test_mesh;
  using vertex_handle = M::vh;
  using halfedge_handle = M::hh;
  using face_handle = M::fh;
  static std::size_t num_vertices(const M& m) { return m.positions.size(); }
  static std::size_t num_halfedges(const M& m) { return m.next_.size(); }
  static std::size_t num_faces(const M& m) { return m.face_halfedge.size(); }
  static vertex_handle vertex_at(const M&, std::size_t i) { return {int(i)}; }
  static halfedge_handle halfedge_at(const M&, std::size_t i) { return {int(i)}; }
  static face_handle face_at(const M&, std::size_t i) { return {int(i)}; }
  static std::size_t vertex_index(const M&, vertex_handle v) { return std::size_t(v.i); }
  static std::size_t halfedge_index(const M&, halfedge_handle h) { return std::size_t(h.i); }
  static std::size_t face_index(const M&, face_handle f) { return std::size_t(f.i); }
  static halfedge_handle next(const M& m, halfedge_handle h) { return {m.next_[std::size_t(h.i)]}; }
  static halfedge_handle prev(const M& m, halfedge_handle h) { return {m.prev_[std::size_t(h.i)]}; }
  static halfedge_handle opposite(const M& m, halfedge_handle h) { return {m.opposite_[std::size_t(h.i)]}; }
  static vertex_handle target(const M& m, halfedge_handle h) { return {m.target_[std::size_t(h.i)]}; }
  static vertex_handle source(const M& m, halfedge_handle h) { return target(m, opposite(m, h)); }
  static face_handle face(const M& m, halfedge_handle h) { return {m.face_[std::size_t(h.i)]}; }
  static bool is_border(const M& m, halfedge_handle h) { return m.face_[std::size_t(h.i)] < 0; }
  static halfedge_handle halfedge(const M& m, vertex_handle v) { return {m.vertex_halfedge[std::size_t(v.i)]}; }
  static bool is_isolated(const M& m, vertex_handle v) { return m.vertex_halfedge[std::size_t(v.i)] < 0; }
  static halfedge_handle halfedge(const M& m, face_handle f) { return {m.face_halfedge[std::size_t(f.i)]}; }
  static Eigen::Vector3d position(const M& m, vertex_handle v) { return m.positions[std::size_t(v.i)]; }
};

namespace geomhair_test {

// Unit icosphere subdivided `levels` times (10·4^levels + 2 vertices), rotated by `rotation`
// so that no edge lines up with a coordinate plane by accident. Outward orientation.
inline VF icosphere(int levels, const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity()) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Eigen::Vector3d> v{{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                                 {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<int, 3>> f{{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                    {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                                    {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[std::size_t(a)] + v[std::size_t(b)]).normalized());
      return mid[key] = int(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> g;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      g.push_back({tri[0], a, c});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], c, b});
      g.push_back({a, b, c});
    }
    f.swap(g);
  }
  VF m;
  m.V.resize(Eigen::Index(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) m.V.row(Eigen::Index(i)) = (rotation * v[i]).transpose();
  m.F.resize(Eigen::Index(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) m.F.row(Eigen::Index(i)) << f[i][0], f[i][1], f[i][2];
  return m;
}

// Geodesic unit sphere of frequency n: every icosahedron face split into n² triangles, points
// pushed onto the sphere; 10n² + 2 vertices (n = 79: 62 412; 158: 249 642; 316: 998 562).
// Shared edge points are computed from the same corners in the same order, so they are bitwise
// identical across faces. Rotated by `rotation`, outward orientation.
inline VF geodesic_sphere(int n, const Eigen::Matrix3d& rotation) {
  const VF base = icosphere(0);
  std::vector<Eigen::Vector3d> v;
  for (Eigen::Index i = 0; i < base.V.rows(); ++i) v.push_back(base.V.row(i).transpose());
  std::map<std::pair<int, int>, std::vector<int>> edge_points;  // (lo, hi) -> points from lo to hi, ends excluded
  auto edge = [&](int a, int b) -> const std::vector<int>& {
    const auto key = std::minmax(a, b);
    auto it = edge_points.find(key);
    if (it != edge_points.end()) return it->second;
    std::vector<int> ids;
    for (int k = 1; k < n; ++k) {
      v.push_back((double(n - k) * v[std::size_t(key.first)] + double(k) * v[std::size_t(key.second)]).normalized());
      ids.push_back(int(v.size()) - 1);
    }
    return edge_points[key] = ids;
  };
  std::vector<std::array<int, 3>> faces;
  for (Eigen::Index f = 0; f < base.F.rows(); ++f) {
    const int A = base.F(f, 0), B = base.F(f, 1), C = base.F(f, 2);
    // grid[i][j]: the point A + i/n (B - A) + j/n (C - A), i + j <= n.
    std::vector<std::vector<int>> grid(std::size_t(n + 1), std::vector<int>(std::size_t(n + 1), -1));
    auto along = [&](int from, int to, int k) {  // the k-th point from `from` towards `to`
      const auto& ids = edge(from, to);
      return from < to ? ids[std::size_t(k - 1)] : ids[std::size_t(n - 1 - k)];
    };
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) {
        int id;
        if (i == 0 && j == 0) id = A;
        else if (i == n) id = B;
        else if (j == n) id = C;
        else if (j == 0) id = along(A, B, i);
        else if (i == 0) id = along(A, C, j);
        else if (i + j == n) id = along(B, C, j);
        else {
          v.push_back(
              (double(n - i - j) * v[std::size_t(A)] + double(i) * v[std::size_t(B)] + double(j) * v[std::size_t(C)])
                  .normalized());
          id = int(v.size()) - 1;
        }
        grid[std::size_t(i)][std::size_t(j)] = id;
      }
    for (int i = 0; i < n; ++i)
      for (int j = 0; i + j < n; ++j) {
        faces.push_back({grid[std::size_t(i)][std::size_t(j)], grid[std::size_t(i + 1)][std::size_t(j)],
                         grid[std::size_t(i)][std::size_t(j + 1)]});
        if (i + j + 1 < n)
          faces.push_back({grid[std::size_t(i + 1)][std::size_t(j)], grid[std::size_t(i + 1)][std::size_t(j + 1)],
                           grid[std::size_t(i)][std::size_t(j + 1)]});
      }
  }
  VF m;
  m.V.resize(Eigen::Index(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) m.V.row(Eigen::Index(i)) = (rotation * v[i]).transpose();
  m.F.resize(Eigen::Index(faces.size()), 3);
  for (std::size_t i = 0; i < faces.size(); ++i) m.F.row(Eigen::Index(i)) << faces[i][0], faces[i][1], faces[i][2];
  return m;
}

inline Eigen::Matrix3d some_rotation() {
  return (Eigen::AngleAxisd(0.37, Eigen::Vector3d(1, 2, 3).normalized()) *
          Eigen::AngleAxisd(1.1, Eigen::Vector3d(-2, 1, 0.5).normalized()))
      .toRotationMatrix();
}

// Ellipsoid x²/a² + y²/b² + z²/c² = 1 from a rotated icosphere (outward normals).
inline VF ellipsoid(double a, double b, double c, int levels) {
  VF m = icosphere(levels, some_rotation());
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    m.V(i, 0) *= a;
    m.V(i, 1) *= b;
    m.V(i, 2) *= c;
  }
  return m;
}

// Ellipsoid from a rotated geodesic sphere of frequency n (10n² + 2 vertices).
inline VF geodesic_ellipsoid(double a, double b, double c, int n) {
  VF m = geodesic_sphere(n, some_rotation());
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    m.V(i, 0) *= a;
    m.V(i, 1) *= b;
    m.V(i, 2) *= c;
  }
  return m;
}

// A grid mesh over [x0,x1]×[y0,y1] with (nx+1)(ny+1) vertices, alternating diagonals, each
// interior vertex moved by `jitter` cells at random, lifted by z = f(x, y). Faces are
// counter-clockwise seen from +z (normals up).
template <class F>
VF graph_patch(F f, double x0, double x1, double y0, double y1, int nx, int ny, double jitter = 0.0,
               std::uint64_t seed = 1) {
  VF m;
  m.V.resize((nx + 1) * (ny + 1), 3);
  geomhair::rng random(seed);
  const double dx = (x1 - x0) / nx, dy = (y1 - y0) / ny;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      double x = x0 + i * dx, y = y0 + j * dy;
      if (i > 0 && i < nx && j > 0 && j < ny && jitter > 0) {
        x += jitter * dx * random.uniform(-1, 1);
        y += jitter * dy * random.uniform(-1, 1);
      }
      m.V.row(j * (nx + 1) + i) << x, y, f(x, y);
    }
  m.F.resize(2 * nx * ny, 3);
  int k = 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = c + 1;
      if ((i + j) % 2 == 0) {
        m.F.row(k++) << a, b, d;
        m.F.row(k++) << a, d, c;
      } else {
        m.F.row(k++) << a, b, c;
        m.F.row(k++) << b, d, c;
      }
    }
  return m;
}

// Torus with tube radius r around a circle of radius R in the xy plane, n×m quads split in
// alternating diagonals, rotated so no edge lies in a coordinate plane. Outward normals.
inline VF torus(double R, double r, int n, int m) {
  VF t;
  t.V.resize(n * m, 3);
  const Eigen::Matrix3d rot = some_rotation();
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const double u = 2 * M_PI * i / n, v = 2 * M_PI * j / m;
      const Eigen::Vector3d p((R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u),
                              r * std::sin(v));
      t.V.row(i * m + j) = (rot * p).transpose();
    }
  t.F.resize(2 * n * m, 3);
  int k = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const int a = i * m + j, b = ((i + 1) % n) * m + j, c = i * m + (j + 1) % m, d = ((i + 1) % n) * m + (j + 1) % m;
      t.F.row(k++) << a, b, d;
      t.F.row(k++) << a, d, c;
    }
  return t;
}

// Open cylinder of radius r, height h around the z axis (then rotated), n around, m along.
inline VF cylinder(double r, double h, int n, int m) {
  VF t;
  t.V.resize(n * (m + 1), 3);
  const Eigen::Matrix3d rot = some_rotation();
  for (int j = 0; j <= m; ++j)
    for (int i = 0; i < n; ++i) {
      const double u = 2 * M_PI * (i + 0.5 * (j % 2)) / n;
      t.V.row(j * n + i) = (rot * Eigen::Vector3d(r * std::cos(u), r * std::sin(u), h * j / m)).transpose();
    }
  t.F.resize(2 * n * m, 3);
  int k = 0;
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * n + i, b = j * n + (i + 1) % n, c = a + n, d = b + n;
      if (j % 2 == 0) {
        t.F.row(k++) << a, b, c;
        t.F.row(k++) << b, d, c;
      } else {
        t.F.row(k++) << a, b, d;
        t.F.row(k++) << a, d, c;
      }
    }
  return t;
}

// Adds Gaussian noise of standard deviation `sigma` to every coordinate.
inline void add_noise(VF& m, double sigma, std::uint64_t seed) {
  geomhair::rng random(seed);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i)
    for (int k = 0; k < 3; ++k) m.V(i, k) += random.normal(0, sigma);
}

inline double diagonal(const VF& m) { return (m.V.colwise().maxCoeff() - m.V.colwise().minCoeff()).norm(); }

}  // namespace geomhair_test
