#pragma once
/// \file marching_cubes.hpp
/// Iso-surfaces of scalar fields on sparse regular grids, as closed oriented 2-manifold
/// triangle meshes.
///
/// `sparse_grid` stores field samples at grid corners in 8x8x8 blocks allocated on demand;
/// every other corner takes a background value (a function of position, e.g. a head's
/// analytic distance field). `marching_cubes` extracts {f = iso} with f > iso inside.
///
/// Rather than a 256-case lookup table, each cube's polygons are traced from its faces: on
/// every face the edge crossings are paired into segments that keep the inside on their right
/// (seen from outside the cube); a face with two diagonal inside corners is resolved by the
/// asymptotic decider (the value of the bilinear interpolant at its saddle), which depends
/// only on the face's four values, so the two cubes sharing a face always agree. The
/// segments of a cube chain into closed loops, which are triangulated (quads along the
/// shorter diagonal, longer loops as a fan around their centroid). Because every face is
/// resolved consistently and every loop is closed, the output has no cracks, every edge has
/// exactly two faces, every vertex one fan, and all triangles are oriented with normals
/// pointing towards decreasing f (outwards): a valid closed mesh. Corners outside the
/// allocated blocks still take the background value, so the surface closes wherever the
/// background is below iso.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <memory>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"

namespace geomhair {

/// Scalar samples at the corners of a regular grid, stored in blocks of 8^3 corners.
///
/// Corner (i, j, k) sits at origin + spacing * (i, j, k); indices may be negative. Reading a
/// corner of an unallocated block gives `background(position)` (0 without a background).
/// Not thread-safe for allocation; `block_values` of distinct allocated blocks may be filled
/// from different threads.
class sparse_grid {
 public:
  static constexpr int block = 8;
  using key = std::uint64_t;

  sparse_grid(const Eigen::Vector3d& origin, double spacing,
              std::function<float(const Eigen::Vector3d&)> background = {})
      : origin_(origin), spacing_(spacing), background_(std::move(background)) {
    if (!(spacing > 0) || !std::isfinite(spacing)) throw error("grid spacing must be positive", "sparse_grid");
  }

  const Eigen::Vector3d& origin() const { return origin_; }
  double spacing() const { return spacing_; }
  Eigen::Vector3d position(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return origin_ + spacing_ * Eigen::Vector3d(double(i), double(j), double(k));
  }

  /// The block holding corner (i, j, k), by block coordinates.
  static std::array<std::int64_t, 3> block_of(std::int64_t i, std::int64_t j, std::int64_t k) {
    return {floor_div(i), floor_div(j), floor_div(k)};
  }
  static key pack(std::int64_t bx, std::int64_t by, std::int64_t bz) {
    // 21 bits per coordinate, offset so that negative blocks sort before positive ones.
    const auto b = [](std::int64_t v) { return std::uint64_t(v + (1 << 20)) & 0x1fffff; };
    return (b(bz) << 42) | (b(by) << 21) | b(bx);
  }
  static std::array<std::int64_t, 3> unpack(key k) {
    return {std::int64_t(k & 0x1fffff) - (1 << 20), std::int64_t((k >> 21) & 0x1fffff) - (1 << 20),
            std::int64_t((k >> 42) & 0x1fffff) - (1 << 20)};
  }

  /// Allocates block (bx, by, bz) if needed, filling it with the background values (or
  /// `fill` when `use_fill`), and returns its 512 values (x fastest).
  float* allocate(std::int64_t bx, std::int64_t by, std::int64_t bz, bool use_fill = false, float fill = 0) {
    check_block(bx, by, bz);
    const key k = pack(bx, by, bz);
    auto it = blocks_.find(k);
    if (it != blocks_.end()) return it->second.get();
    std::unique_ptr<float[]> values(new float[block * block * block]);
    for (int z = 0; z < block; ++z)
      for (int y = 0; y < block; ++y)
        for (int x = 0; x < block; ++x)
          values[std::size_t((z * block + y) * block + x)] =
              use_fill ? fill : background_value(bx * block + x, by * block + y, bz * block + z);
    float* raw = values.get();
    blocks_.emplace(k, std::move(values));
    return raw;
  }
  /// The values of an allocated block, or nullptr.
  float* block_values(key k) {
    auto it = blocks_.find(k);
    return it == blocks_.end() ? nullptr : it->second.get();
  }
  const float* block_values(key k) const {
    auto it = blocks_.find(k);
    return it == blocks_.end() ? nullptr : it->second.get();
  }
  /// Keys of the allocated blocks, sorted.
  std::vector<key> blocks() const {
    std::vector<key> keys;
    keys.reserve(blocks_.size());
    for (const auto& b : blocks_) keys.push_back(b.first);
    std::sort(keys.begin(), keys.end());
    return keys;
  }
  std::size_t block_count() const { return blocks_.size(); }

  /// The value at corner (i, j, k).
  float at(std::int64_t i, std::int64_t j, std::int64_t k) const {
    const auto b = block_of(i, j, k);
    if (const float* v = block_values(pack(b[0], b[1], b[2])))
      return v[std::size_t(((k - b[2] * block) * block + (j - b[1] * block)) * block + (i - b[0] * block))];
    return background_value(i, j, k);
  }
  float background_value(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return background_ ? background_(position(i, j, k)) : 0.0f;
  }

 private:
  static std::int64_t floor_div(std::int64_t v) { return v >= 0 ? v / block : -((-v + block - 1) / block); }
  static void check_block(std::int64_t bx, std::int64_t by, std::int64_t bz) {
    const std::int64_t limit = (1 << 20) - 2;
    if (std::abs(bx) > limit || std::abs(by) > limit || std::abs(bz) > limit)
      throw error("grid block index out of range (the grid is too fine for the domain)", "sparse_grid");
  }
  Eigen::Vector3d origin_;
  double spacing_;
  std::function<float(const Eigen::Vector3d&)> background_;
  std::unordered_map<key, std::unique_ptr<float[]>> blocks_;
};

namespace detail {
// Corner c of a cube is (c & 1, (c >> 1) & 1, (c >> 2) & 1).
// Faces: corners counter-clockwise seen from outside the cube.
constexpr int face_corners[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};

// Key of the grid edge between two corners that differ along one axis.
inline std::uint64_t edge_key(std::int64_t i, std::int64_t j, std::int64_t k, int axis) {
  const auto b = [](std::int64_t v) { return std::uint64_t(v + (1 << 19)) & 0xfffff; };
  return (b(k) << 42) | (b(j) << 22) | (b(i) << 2) | std::uint64_t(axis);
}
}  // namespace detail

/// Options of `marching_cubes`.
struct marching_cubes_options {
  double iso = 0;
  /// Crossings are kept at least this fraction of an edge away from its corners, so that no
  /// two vertices coincide when a sample equals iso.
  double min_edge_fraction = 1e-3;
};

/// Extracts the iso-surface of `grid` over its allocated blocks and one block around them.
/// \param grid  the field (f > iso inside)
/// \param V     #V by 3 output vertex positions
/// \param F     #F by 3 output triangles, counter-clockwise seen from outside (f < iso)
inline void marching_cubes(const sparse_grid& grid, const marching_cubes_options& options, Eigen::MatrixXd& V,
                           Eigen::MatrixXi& F) {
  using namespace detail;
  const double iso = options.iso;
  const double eps = std::clamp(options.min_edge_fraction, 0.0, 0.49);
  // Blocks to visit: the allocated ones and their neighbours, since a cell whose lowest corner
  // lies in an unallocated block may still reach into an allocated one.
  std::vector<sparse_grid::key> visit;
  for (sparse_grid::key k : grid.blocks()) {
    const auto b = sparse_grid::unpack(k);
    for (int dz = -1; dz <= 0; ++dz)
      for (int dy = -1; dy <= 0; ++dy)
        for (int dx = -1; dx <= 0; ++dx) visit.push_back(sparse_grid::pack(b[0] + dx, b[1] + dy, b[2] + dz));
  }
  std::sort(visit.begin(), visit.end());
  visit.erase(std::unique(visit.begin(), visit.end()), visit.end());

  std::vector<double> vertices;  // 3 per vertex
  std::vector<int> faces;        // 3 per face
  std::unordered_map<std::uint64_t, int> edge_vertex;
  edge_vertex.reserve(grid.block_count() * 256);
  constexpr int B = sparse_grid::block;
  // Corner values of one block plus one layer above, so each cell reads its 8 corners from
  // this small cache.
  std::vector<float> cache(std::size_t((B + 1) * (B + 1) * (B + 1)));
  for (sparse_grid::key key : visit) {
    const auto b = sparse_grid::unpack(key);
    const std::int64_t i0 = b[0] * B, j0 = b[1] * B, k0 = b[2] * B;
    const bool allocated = grid.block_values(key) != nullptr;
    bool any_inside = false, any_outside = false;
    for (int z = 0; z <= B; ++z)
      for (int y = 0; y <= B; ++y)
        for (int x = 0; x <= B; ++x) {
          // In an unallocated block only the layer touching the allocated neighbours matters:
          // its interior corners are all background.
          float v;
          if (!allocated && x < B && y < B && z < B) {
            v = grid.background_value(i0 + x, j0 + y, k0 + z);
          } else {
            v = grid.at(i0 + x, j0 + y, k0 + z);
          }
          cache[std::size_t((z * (B + 1) + y) * (B + 1) + x)] = v;
          (double(v) > iso ? any_inside : any_outside) = true;
        }
    if (!any_inside || !any_outside) continue;
    for (int z = 0; z < B; ++z)
      for (int y = 0; y < B; ++y)
        for (int x = 0; x < B; ++x) {
          double f[8];
          int inside_mask = 0;
          for (int c = 0; c < 8; ++c) {
            const int cx = x + (c & 1), cy = y + ((c >> 1) & 1), cz = z + ((c >> 2) & 1);
            f[c] = double(cache[std::size_t((cz * (B + 1) + cy) * (B + 1) + cx)]) - iso;
            if (f[c] > 0) inside_mask |= 1 << c;
          }
          if (inside_mask == 0 || inside_mask == 255) continue;
          const std::int64_t ci = i0 + x, cj = j0 + y, ck = k0 + z;
          // The vertex on the cube edge between corners a and b (created once per grid edge).
          auto vertex = [&](int a, int bc) {
            if (a > bc) std::swap(a, bc);
            const int diff = a ^ bc;
            const int axis = diff == 1 ? 0 : diff == 2 ? 1 : 2;
            const std::int64_t ai = ci + (a & 1), aj = cj + ((a >> 1) & 1), ak = ck + ((a >> 2) & 1);
            const std::uint64_t ekey = edge_key(ai, aj, ak, axis);
            auto found = edge_vertex.find(ekey);
            if (found != edge_vertex.end()) return found->second;
            double t = f[a] / (f[a] - f[bc]);
            t = std::clamp(t, eps, 1 - eps);
            const Eigen::Vector3d pa = grid.position(ai, aj, ak);
            Eigen::Vector3d p = pa;
            p[axis] += t * grid.spacing();
            const int id = int(vertices.size() / 3);
            vertices.insert(vertices.end(), {p.x(), p.y(), p.z()});
            edge_vertex.emplace(ekey, id);
            return id;
          };
          // Segments: next[] maps a crossing vertex (local edge slot) to the next one.
          int from[12], to[12];
          int segments = 0;
          for (const auto& fc : face_corners) {
            int crossing[4], is_entry[4], count = 0;
            for (int e = 0; e < 4; ++e) {
              const int a = fc[e], bc = fc[(e + 1) & 3];
              const bool ia = (inside_mask >> a) & 1, ib = (inside_mask >> bc) & 1;
              if (ia != ib) {
                crossing[count] = vertex(a, bc);
                is_entry[count] = ib;  // outside -> inside
                ++count;
              }
            }
            if (count == 2) {
              const int entry = is_entry[0] ? 0 : 1;
              from[segments] = crossing[entry];
              to[segments] = crossing[1 - entry];
              ++segments;
            } else if (count == 4) {
              // Two diagonal inside corners: joined through the face centre when the bilinear
              // saddle value is inside.
              const double a = f[fc[0]], bb = f[fc[1]], c = f[fc[2]], d = f[fc[3]];
              const double denominator = a + c - bb - d;
              const double saddle = denominator != 0 ? (a * c - bb * d) / denominator : 0.25 * (a + bb + c + d);
              const bool joined = saddle > 0;
              for (int e = 0; e < 4; ++e) {
                if (!is_entry[e]) continue;
                const int partner = joined ? (e + 3) & 3 : (e + 1) & 3;
                from[segments] = crossing[e];
                to[segments] = crossing[partner];
                ++segments;
              }
            }
          }
          // Chain the segments into loops.
          bool used[12] = {false, false, false, false, false, false, false, false, false, false, false, false};
          for (int s0 = 0; s0 < segments; ++s0) {
            if (used[s0]) continue;
            int loop[12], n = 0;
            int s = s0;
            while (!used[s]) {
              used[s] = true;
              loop[n++] = from[s];
              int next = -1;
              for (int t = 0; t < segments; ++t)
                if (!used[t] && from[t] == to[s]) {
                  next = t;
                  break;
                }
              if (next < 0) break;
              s = next;
            }
            if (n < 3) continue;  // cannot happen for a consistent cube; kept as a guard
            auto point = [&](int v) {
              return Eigen::Vector3d(vertices[3 * std::size_t(v)], vertices[3 * std::size_t(v) + 1],
                                     vertices[3 * std::size_t(v) + 2]);
            };
            if (n == 3) {
              faces.insert(faces.end(), {loop[0], loop[1], loop[2]});
            } else if (n == 4) {
              const double d02 = (point(loop[0]) - point(loop[2])).squaredNorm();
              const double d13 = (point(loop[1]) - point(loop[3])).squaredNorm();
              if (d02 <= d13) {
                faces.insert(faces.end(), {loop[0], loop[1], loop[2], loop[0], loop[2], loop[3]});
              } else {
                faces.insert(faces.end(), {loop[1], loop[2], loop[3], loop[1], loop[3], loop[0]});
              }
            } else {
              Eigen::Vector3d centre = Eigen::Vector3d::Zero();
              for (int q = 0; q < n; ++q) centre += point(loop[q]);
              centre /= double(n);
              const int c = int(vertices.size() / 3);
              vertices.insert(vertices.end(), {centre.x(), centre.y(), centre.z()});
              for (int q = 0; q < n; ++q) faces.insert(faces.end(), {c, loop[q], loop[(q + 1) % n]});
            }
          }
        }
  }
  V = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(vertices.data(),
                                                                                  Eigen::Index(vertices.size() / 3), 3);
  F = Eigen::Map<const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>>(faces.data(),
                                                                               Eigen::Index(faces.size() / 3), 3);
}

/// Samples `field` on a grid of the given spacing covering [lo, hi] (plus one cell) and
/// extracts {field = iso}. A convenience for analytic fields; the surface is closed when the
/// field is below iso on the box boundary.
inline void marching_cubes(const std::function<double(const Eigen::Vector3d&)>& field, const Eigen::Vector3d& lo,
                           const Eigen::Vector3d& hi, double spacing, Eigen::MatrixXd& V, Eigen::MatrixXi& F,
                           const marching_cubes_options& options = {}) {
  if (!(spacing > 0)) throw error("grid spacing must be positive", "marching_cubes");
  const Eigen::Vector3d origin = lo - Eigen::Vector3d::Constant(spacing);
  const Eigen::Vector3d extent = (hi - origin) / spacing;
  const std::int64_t n[3] = {std::int64_t(std::ceil(extent.x())) + 2, std::int64_t(std::ceil(extent.y())) + 2,
                             std::int64_t(std::ceil(extent.z())) + 2};
  if (double(n[0]) * double(n[1]) * double(n[2]) > 4e8) throw error("grid too fine for the box", "marching_cubes");
  // Outside the box the field counts as far outside.
  sparse_grid grid(origin, spacing, [](const Eigen::Vector3d&) { return -1e30f; });
  constexpr int B = sparse_grid::block;
  for (std::int64_t bz = 0; bz * B < n[2]; ++bz)
    for (std::int64_t by = 0; by * B < n[1]; ++by)
      for (std::int64_t bx = 0; bx * B < n[0]; ++bx) {
        float* v = grid.allocate(bx, by, bz, true, -1e30f);
        for (int z = 0; z < B; ++z)
          for (int y = 0; y < B; ++y)
            for (int x = 0; x < B; ++x) {
              const std::int64_t i = bx * B + x, j = by * B + y, k = bz * B + z;
              if (i >= n[0] || j >= n[1] || k >= n[2]) continue;
              v[std::size_t((z * B + y) * B + x)] = float(field(grid.position(i, j, k)));
            }
      }
  marching_cubes(grid, options, V, F);
}

}  // namespace geomhair
