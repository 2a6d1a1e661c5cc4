#pragma once
/// \file scan_mesh.hpp
/// Scan-like meshes from strands: what a structured-light scanner sees of a hairstyle.
///
/// The strands become a density field (every strand a tube of smooth kernels of radius
/// `strand_radius` around it, on a sparse grid); its iso-surface at a fraction of the typical
/// density inside the hair is the outer surface of the hair volume. Wisps, being denser than
/// the gaps between them, leave ridges along the flow and grooves between them: their spacing
/// is the wisps' spacing, their depth grows as `strand_radius` shrinks relative to it (a wide
/// kernel blurs the wisps together) and as the iso level rises. With a head, the field is the
/// union with the head's (the face and neck are scanned too, and the hair meets the scalp).
/// The head is the head proxy or any mesh (`scan_head`). Marching cubes (marching_cubes.hpp)
/// makes a closed manifold; surfaces of cavities inside
/// the hair (facing inwards) are dropped, as a scanner cannot see them. Optional smooth noise
/// along the normals and holes (removed discs, left manifold) imitate scanner artefacts.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <numeric>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "../core/progress.hpp"
#include "../core/random.hpp"
#include "../core/union_find.hpp"
#include "../mesh/aabb_tree.hpp"
#include "head_proxy.hpp"
#include "marching_cubes.hpp"
#include "strand_set.hpp"

namespace geomhair {

/// Options of `make_scan_mesh`. Lengths are in the strands' units; 0 picks a default relative
/// to the diagonal of the strands' bounding box D (for a head with medium hair, D is about
/// 0.4 m and the defaults are about 1.1 mm voxels and 2.3 mm strand radius).
struct scan_mesh_options {
  double voxel = 0;          ///< grid spacing; 0: D / 360
  double strand_radius = 0;  ///< kernel radius around every strand; 0: 2 voxels
  /// The iso level as a fraction of the median density at the strand points; lower values
  /// swell the surface and fill grooves, higher ones cut into them (and lose sparse strands).
  double iso_fraction = 0.3;
  double noise = 0;             ///< amplitude of the smooth displacement along the normals
  double noise_wavelength = 0;  ///< its wavelength; 0: 12 voxels
  int holes = 0;                ///< number of holes (removed discs)
  double hole_radius = 0;       ///< their radius; 0: 8 voxels
  std::uint64_t seed = 0;       ///< for noise and holes
  bool keep_cavities = false;   ///< keep inward-facing surfaces of cavities inside the hair
};

/// What `make_scan_mesh` did.
struct scan_mesh_report {
  double voxel = 0, strand_radius = 0, iso_density = 0;
  std::size_t blocks = 0, components = 0, dropped_components = 0, hole_faces = 0;
  /// Per output face: 1 where the hair made the surface, 0 where the head did (the head's
  /// field is within half a voxel of zero at the face's centre, before noise). All 1 without
  /// a head. The ground truth of a hair/skin segmentation of the scan.
  std::vector<std::uint8_t> hair_faces;
};

/// The head a scan mesh joins the hair with: a solid field (> 0 inside, about minus the
/// distance outside, in the head's units) and its surface (where the grid needs samples).
struct scan_head {
  std::function<double(const Eigen::Vector3d&)> solid;
  Eigen::MatrixXd V;  ///< surface vertices
  Eigen::MatrixXi F;  ///< surface triangles
  Eigen::Vector3d box_min = Eigen::Vector3d::Zero(), box_max = Eigen::Vector3d::Zero();
};

/// The head proxy as a scan head (its analytic field; the surface sampled every `spacing`).
inline scan_head proxy_scan_head(const head_proxy& head, double spacing = 0.004) {
  scan_head h;
  h.solid = [head](const Eigen::Vector3d& p) { return head.solid_field(p); };
  head.mesh(h.V, h.F, spacing);
  h.box_min = h.V.colwise().minCoeff().transpose();
  h.box_max = h.V.colwise().maxCoeff().transpose();
  return h;
}

/// Any triangle mesh as a scan head: the signed distance through an `aabb_tree`, signed by the
/// angle-weighted pseudo-normal of the closest feature (face, edge or vertex), which is exact
/// for closed meshes; near the rim of an open mesh (a neck opening) the sign is a guess, and
/// the surface closes the opening roughly there.
inline scan_head mesh_scan_head(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  if (V.rows() == 0 || F.rows() == 0) throw error("the head mesh is empty", "mesh_scan_head");
  auto tree = std::make_shared<aabb_tree>(V, F);
  // Face normals, angle-weighted vertex normals and edge normals (sum of the two faces').
  auto face_n = std::make_shared<Eigen::MatrixXd>(F.rows(), 3);
  auto vertex_n = std::make_shared<Eigen::MatrixXd>(Eigen::MatrixXd::Zero(V.rows(), 3));
  auto edge_n = std::make_shared<std::unordered_map<std::uint64_t, Eigen::Vector3d>>();
  auto edge_key = [](int a, int b) {
    if (a > b) std::swap(a, b);
    return (std::uint64_t(std::uint32_t(a)) << 32) | std::uint32_t(b);
  };
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d p[3] = {V.row(F(f, 0)).transpose(), V.row(F(f, 1)).transpose(), V.row(F(f, 2)).transpose()};
    Eigen::Vector3d n = (p[1] - p[0]).cross(p[2] - p[0]);
    n = n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::Zero();
    face_n->row(f) = n.transpose();
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d a = p[(k + 1) % 3] - p[k], b = p[(k + 2) % 3] - p[k];
      const double angle = std::atan2(a.cross(b).norm(), a.dot(b));
      vertex_n->row(F(f, k)) += angle * n.transpose();
      // (Eigen vectors are not zero-initialised by operator[].)
      edge_n->try_emplace(edge_key(F(f, k), F(f, (k + 1) % 3)), Eigen::Vector3d::Zero()).first->second += n;
    }
  }
  scan_head h;
  h.V = V;
  h.F = F;
  h.box_min = V.colwise().minCoeff().transpose();
  h.box_max = V.colwise().maxCoeff().transpose();
  const Eigen::MatrixXi faces = F;
  h.solid = [tree, face_n, vertex_n, edge_n, faces, edge_key](const Eigen::Vector3d& q) {
    const closest_point_result hit = tree->closest_point(q);
    if (hit.face < 0) return -1e30;
    const Eigen::Vector3d w = hit.barycentric;
    const double eps = 1e-9;
    Eigen::Vector3d n;
    const int zeros = int(w[0] < eps) + int(w[1] < eps) + int(w[2] < eps);
    if (zeros >= 2) {
      int k = 0;
      w.maxCoeff(&k);
      n = vertex_n->row(faces(hit.face, k)).transpose();
    } else if (zeros == 1) {
      int k = w[0] < eps ? 0 : w[1] < eps ? 1 : 2;
      n = edge_n->at(edge_key(faces(hit.face, (k + 1) % 3), faces(hit.face, (k + 2) % 3)));
    } else {
      n = face_n->row(hit.face).transpose();
    }
    const double d = hit.distance();
    return (q - hit.point).dot(n) < 0 ? d : -d;
  };
  return h;
}

namespace detail {

inline std::uint64_t hash3(std::int64_t i, std::int64_t j, std::int64_t k, std::uint64_t seed) {
  std::uint64_t s = seed ^ (std::uint64_t(i) * 0x9e3779b97f4a7c15ULL) ^ (std::uint64_t(j) * 0xc2b2ae3d27d4eb4fULL) ^
                    (std::uint64_t(k) * 0x165667b19e3779f9ULL);
  return splitmix64(s);
}
// Smooth value noise in [-1, 1] (trilinear interpolation of lattice values, smoothstep weights).
inline double value_noise(const Eigen::Vector3d& p, double wavelength, std::uint64_t seed) {
  const Eigen::Vector3d q = p / wavelength;
  const double fx = std::floor(q.x()), fy = std::floor(q.y()), fz = std::floor(q.z());
  const auto i = std::int64_t(fx), j = std::int64_t(fy), k = std::int64_t(fz);
  auto smooth = [](double t) { return t * t * (3 - 2 * t); };
  const double tx = smooth(q.x() - fx), ty = smooth(q.y() - fy), tz = smooth(q.z() - fz);
  double v = 0;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
    const double w = (dx ? tx : 1 - tx) * (dy ? ty : 1 - ty) * (dz ? tz : 1 - tz);
    v += w * (double(hash3(i + dx, j + dy, k + dz, seed) >> 11) * 0x1.0p-53 * 2 - 1);
  }
  return v;
}

// Keeps the faces with keep[f] (and their labels, when given), then drops unreferenced vertices.
inline void compact(Eigen::MatrixXd& V, Eigen::MatrixXi& F, const std::vector<char>& keep,
                    std::vector<std::uint8_t>* labels = nullptr) {
  std::vector<int> remap(std::size_t(V.rows()), -1);
  Eigen::Index nf = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    if (keep[std::size_t(f)]) {
      if (labels) (*labels)[std::size_t(nf)] = (*labels)[std::size_t(f)];
      F.row(nf++) = F.row(f);
    }
  F.conservativeResize(nf, 3);
  if (labels) labels->resize(std::size_t(nf));
  int nv = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      int& m = remap[std::size_t(F(f, c))];
      if (m < 0) m = nv++;
      F(f, c) = m;
    }
  Eigen::MatrixXd W(nv, 3);
  for (std::size_t v = 0; v < remap.size(); ++v)
    if (remap[v] >= 0) W.row(remap[v]) = V.row(Eigen::Index(v));
  V = std::move(W);
}

// Removes faces until no vertex has more than one fan of faces (what removing faces around a
// vertex from two sides leaves behind).
inline void remove_bowties(Eigen::MatrixXd& V, Eigen::MatrixXi& F, std::vector<std::uint8_t>* labels = nullptr) {
  for (int pass = 0; pass < 16; ++pass) {
    const std::size_t nv = std::size_t(V.rows());
    std::vector<std::vector<int>> faces_of(nv);
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      for (int c = 0; c < 3; ++c) faces_of[std::size_t(F(f, c))].push_back(int(f));
    std::vector<char> keep(std::size_t(F.rows()), 1);
    bool changed = false;
    for (std::size_t v = 0; v < nv; ++v) {
      const auto& fs = faces_of[v];
      if (fs.size() < 2) continue;
      // Fans: faces around v joined when they share an edge through v.
      union_find<int> uf(fs.size());
      for (std::size_t a = 0; a < fs.size(); ++a)
        for (std::size_t b = a + 1; b < fs.size(); ++b) {
          int shared = 0;
          for (int x = 0; x < 3; ++x)
            for (int y = 0; y < 3; ++y)
              if (F(fs[a], x) == F(fs[b], y) && std::size_t(F(fs[a], x)) != v) ++shared;
          if (shared) uf.unite(int(a), int(b));
        }
      std::vector<int> size(fs.size(), 0);
      for (std::size_t a = 0; a < fs.size(); ++a) ++size[std::size_t(uf.find(int(a)))];
      const int largest = int(std::max_element(size.begin(), size.end()) - size.begin());
      for (std::size_t a = 0; a < fs.size(); ++a)
        if (uf.find(int(a)) != largest && keep[std::size_t(fs[a])]) {
          keep[std::size_t(fs[a])] = 0;
          changed = true;
        }
    }
    if (!changed) return;
    compact(V, F, keep, labels);
  }
}

}  // namespace detail

/// A scan-like mesh of `strands` (see the file comment), joined with `head` when it is not null.
/// \param V  #V by 3 output vertices
/// \param F  #F by 3 output triangles, counter-clockwise seen from outside
inline scan_mesh_report make_scan_mesh(const strand_set& strands, const scan_head* head,
                                       const scan_mesh_options& options, Eigen::MatrixXd& V, Eigen::MatrixXi& F,
                                       const progress_callback& progress = {}) {
  using namespace detail;
  strands.validate("make_scan_mesh");
  if (strands.num_points() == 0) throw error("no strand points", "make_scan_mesh");
  if (!(options.voxel >= 0) || !(options.strand_radius >= 0) || !(options.iso_fraction > 0) || !(options.noise >= 0) ||
      options.holes < 0 || !(options.hole_radius >= 0) || !(options.noise_wavelength >= 0))
    throw error("invalid scan mesh options", "make_scan_mesh");
  Eigen::Vector3d lo, hi;
  strand_bounding_box(strands, lo, hi);
  if (head) {
    if (!head->solid || head->V.rows() == 0) throw error("the head has no field or surface", "make_scan_mesh");
    lo = lo.cwiseMin(head->box_min);
    hi = hi.cwiseMax(head->box_max);
  }
  const double diagonal = (hi - lo).norm();
  if (!(diagonal > 0)) throw error("the strands have no extent", "make_scan_mesh");
  scan_mesh_report report;
  const double voxel = options.voxel > 0 ? options.voxel : diagonal / 360;
  const double h = options.strand_radius > 0 ? options.strand_radius : 2 * voxel;
  report.voxel = voxel;
  report.strand_radius = h;
  if ((hi - lo).maxCoeff() / voxel > 4e5)
    throw error("the voxel size is too small for the strands' extent", "make_scan_mesh");

  // 1. Kernel samples along the strands, every h/2, weighted by the length they stand for.
  std::vector<Eigen::Vector3d> samples;
  std::vector<double> weights;
  {
    Eigen::Index row = 0;
    for (int c : strands.counts) {
      for (int i = 0; i + 1 < c; ++i) {
        const Eigen::Vector3d a = strands.points.row(row + i).transpose(),
                              b = strands.points.row(row + i + 1).transpose();
        const double len = (b - a).norm();
        const int n = std::max(1, int(std::ceil(len / (0.5 * h))));
        for (int k = 0; k < n; ++k) {
          samples.push_back(a + (b - a) * ((k + 0.5) / n));
          weights.push_back(len / n / h);
        }
      }
      row += c;
    }
  }
  const Eigen::Vector3d origin = lo - Eigen::Vector3d::Constant(2 * h + 2 * voxel);
  constexpr int B = sparse_grid::block;
  const double block_size = B * voxel;
  auto block_key_of = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = (p - origin) / block_size;
    return sparse_grid::pack(std::int64_t(std::floor(q.x())), std::int64_t(std::floor(q.y())),
                             std::int64_t(std::floor(q.z())));
  };
  // Samples sorted by block (stable: the order within a block is the strands' order).
  std::vector<std::uint32_t> order(samples.size());
  std::vector<sparse_grid::key> sample_block(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) sample_block[i] = block_key_of(samples[i]);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return sample_block[a] < sample_block[b]; });
  std::unordered_map<sparse_grid::key, std::pair<std::size_t, std::size_t>> ranges;
  for (std::size_t i = 0; i < order.size();) {
    std::size_t e = i;
    while (e < order.size() && sample_block[order[e]] == sample_block[order[i]]) ++e;
    ranges[sample_block[order[i]]] = {i, e};
    i = e;
  }
  // Blocks to fill: those with samples and their neighbours (kernels reach across borders),
  // and with a head, those along its surface.
  std::vector<sparse_grid::key> fill;
  for (const auto& r : ranges) {
    const auto b = sparse_grid::unpack(r.first);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) fill.push_back(sparse_grid::pack(b[0] + dx, b[1] + dy, b[2] + dz));
  }
  if (head) {
    // Blocks along the head's surface: its vertices, and points along its edges and faces
    // every half block.
    std::vector<Eigen::Vector3d> surface;
    for (Eigen::Index v = 0; v < head->V.rows(); ++v) surface.push_back(head->V.row(v).transpose());
    for (Eigen::Index f = 0; f < head->F.rows(); ++f) {
      const Eigen::Vector3d a = head->V.row(head->F(f, 0)).transpose(), b = head->V.row(head->F(f, 1)).transpose(),
                            c = head->V.row(head->F(f, 2)).transpose();
      const double extent = std::max({(b - a).norm(), (c - a).norm(), (c - b).norm()});
      const int n = int(std::ceil(extent / (0.5 * block_size)));
      for (int i = 0; i <= n && n > 1; ++i)
        for (int j = 0; i + j <= n; ++j) surface.push_back(a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n));
    }
    for (const Eigen::Vector3d& x : surface) {
      const auto b = sparse_grid::unpack(block_key_of(x));
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) fill.push_back(sparse_grid::pack(b[0] + dx, b[1] + dy, b[2] + dz));
    }
  }
  std::sort(fill.begin(), fill.end());
  fill.erase(std::unique(fill.begin(), fill.end()), fill.end());
  report.blocks = fill.size();

  // 2. Densities at the corners of every block, from the samples of its 27-block neighbourhood.
  // The head's field in voxels, clamped; far outside the head's box no query is needed.
  const double far = 8 * voxel;
  const auto head_term = [&](const Eigen::Vector3d& p) -> float {
    if (!head) return -1.0f;
    const Eigen::Vector3d outside_box = (head->box_min - p).cwiseMax(p - head->box_max).cwiseMax(0.0);
    if (outside_box.norm() > far) return -float(far / voxel);
    return float(std::clamp(head->solid(p) / voxel, -1e3, 1e3));
  };
  sparse_grid grid(origin, voxel, head_term);
  std::vector<float*> values(fill.size());
  for (std::size_t b = 0; b < fill.size(); ++b) {
    const auto c = sparse_grid::unpack(fill[b]);
    values[b] = grid.allocate(c[0], c[1], c[2], true, 0.0f);
  }
  report_progress(progress, "scan mesh: density", 0, fill.size());
  const double h2 = h * h;
  parallel_for(
      0, fill.size(),
      [&](std::size_t b) {
        const auto c = sparse_grid::unpack(fill[b]);
        float* v = values[b];
        for (int dz = -1; dz <= 1; ++dz)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              auto it = ranges.find(sparse_grid::pack(c[0] + dx, c[1] + dy, c[2] + dz));
              if (it == ranges.end()) continue;
              for (std::size_t s = it->second.first; s < it->second.second; ++s) {
                const std::uint32_t idx = order[s];
                const Eigen::Vector3d q = (samples[idx] - origin) / voxel;
                const double w = weights[idx];
                const double r = h / voxel;
                for (int z = std::max(0, int(std::ceil(q.z() - r)) - int(c[2] * B)); z < B && z + c[2] * B <= q.z() + r;
                     ++z)
                  for (int y = std::max(0, int(std::ceil(q.y() - r)) - int(c[1] * B));
                       y < B && y + c[1] * B <= q.y() + r; ++y)
                    for (int x = std::max(0, int(std::ceil(q.x() - r)) - int(c[0] * B));
                         x < B && x + c[0] * B <= q.x() + r; ++x) {
                      const double ddx = (x + c[0] * B - q.x()) * voxel, ddy = (y + c[1] * B - q.y()) * voxel,
                                   ddz = (z + c[2] * B - q.z()) * voxel;
                      const double d2 = ddx * ddx + ddy * ddy + ddz * ddz;
                      if (d2 >= h2) continue;
                      const double t = 1 - d2 / h2;
                      v[(z * B + y) * B + x] += float(w * t * t * t);
                    }
              }
            }
      },
      8);
  report_progress(progress, "scan mesh: density", fill.size(), fill.size());

  // 3. The iso level: a fraction of the median density at the strand points (trilinear).
  std::vector<float> at_points;
  {
    const std::size_t stride = std::max<std::size_t>(1, strands.num_points() / 20000);
    for (std::size_t i = 0; i < strands.num_points(); i += stride) {
      const Eigen::Vector3d q = (strands.points.row(Eigen::Index(i)).transpose() - origin) / voxel;
      const auto i0 = std::int64_t(std::floor(q.x())), j0 = std::int64_t(std::floor(q.y())),
                 k0 = std::int64_t(std::floor(q.z()));
      double value = 0;
      for (int c = 0; c < 8; ++c) {
        const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
        const double w = (dx ? q.x() - double(i0) : 1 - (q.x() - double(i0))) *
                         (dy ? q.y() - double(j0) : 1 - (q.y() - double(j0))) *
                         (dz ? q.z() - double(k0) : 1 - (q.z() - double(k0)));
        const auto b = sparse_grid::block_of(i0 + dx, j0 + dy, k0 + dz);
        const float* bv = grid.block_values(sparse_grid::pack(b[0], b[1], b[2]));
        if (bv)
          value +=
              w * bv[std::size_t((((k0 + dz) - b[2] * B) * B + ((j0 + dy) - b[1] * B)) * B + ((i0 + dx) - b[0] * B))];
      }
      at_points.push_back(float(value));
    }
  }
  std::nth_element(at_points.begin(), at_points.begin() + std::ptrdiff_t(at_points.size() / 2), at_points.end());
  const double median = at_points[at_points.size() / 2];
  if (!(median > 0)) throw error("the strand density is zero (degenerate strands?)", "make_scan_mesh");
  const double tau = options.iso_fraction * median;
  report.iso_density = tau;
  // 4. The field: density over the iso level, joined with the head.
  parallel_for(
      0, fill.size(),
      [&](std::size_t b) {
        const auto c = sparse_grid::unpack(fill[b]);
        float* v = values[b];
        for (int z = 0; z < B; ++z)
          for (int y = 0; y < B; ++y)
            for (int x = 0; x < B; ++x) {
              float& f = v[(z * B + y) * B + x];
              f = float(double(f) / tau - 1.0);
            }
        if (!head) return;
        // One query at the block's centre tells whether the head's surface can be near; if not,
        // the head's term has one sign over the whole block and only matters inside the head.
        const Eigen::Vector3d centre =
            grid.position(c[0] * B, c[1] * B, c[2] * B) + Eigen::Vector3d::Constant(0.5 * (B - 1) * voxel);
        const double reach = std::sqrt(3.0) * 0.5 * B * voxel + 2 * voxel;
        const double at_centre = head_term(centre) * voxel;
        if (std::abs(at_centre) > reach) {
          const float inside_value = float(std::clamp((std::abs(at_centre) - reach) / voxel, 1.0, 1e3));
          if (at_centre > 0)
            for (int i = 0; i < B * B * B; ++i) v[i] = std::max(v[i], inside_value);
          return;
        }
        for (int z = 0; z < B; ++z)
          for (int y = 0; y < B; ++y)
            for (int x = 0; x < B; ++x) {
              float& f = v[(z * B + y) * B + x];
              f = std::max(f, head_term(grid.position(c[0] * B + x, c[1] * B + y, c[2] * B + z)));
            }
      },
      8);
  report_progress(progress, "scan mesh: marching cubes", 0, 1);
  marching_cubes(grid, {}, V, F);
  report_progress(progress, "scan mesh: marching cubes", 1, 1);
  // The truth of hair against head, per face (see scan_mesh_report::hair_faces): at the
  // face's centre, the term nearer zero (the surface is where the larger one crosses it)
  // made the face (where the head's field jumps, near the rim of an open head mesh, the
  // surface is the head's though neither term is near zero).
  report.hair_faces.assign(std::size_t(F.rows()), 1);
  if (head)
    parallel_for(
        0, std::size_t(F.rows()),
        [&](std::size_t f) {
          const auto r = Eigen::Index(f);
          const Eigen::Vector3d c = (V.row(F(r, 0)) + V.row(F(r, 1)) + V.row(F(r, 2))).transpose() / 3.0;
          const double head_value = head_term(c);
          // The hair's term at c, from the kernel samples of the blocks around it.
          double density = 0;
          const auto b = sparse_grid::unpack(block_key_of(c));
          for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                auto it = ranges.find(sparse_grid::pack(b[0] + dx, b[1] + dy, b[2] + dz));
                if (it == ranges.end()) continue;
                for (std::size_t k = it->second.first; k < it->second.second; ++k) {
                  const std::uint32_t idx = order[k];
                  const double d2 = (samples[idx] - c).squaredNorm();
                  if (d2 >= h2) continue;
                  const double t = 1 - d2 / h2;
                  density += weights[idx] * t * t * t;
                }
              }
          const double hair_value = density / tau - 1.0;
          report.hair_faces[f] = hair_value >= head_value && hair_value > -0.5 ? 1 : 0;
        },
        256);

  // 5. Components: drop the inward-facing surfaces of cavities (negative enclosed volume).
  {
    union_find<int> uf(std::size_t(V.rows()));
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      uf.unite(F(f, 0), F(f, 1));
      uf.unite(F(f, 0), F(f, 2));
    }
    std::unordered_map<int, double> volume;
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      const Eigen::Vector3d a = V.row(F(f, 0)).transpose() - origin, b = V.row(F(f, 1)).transpose() - origin,
                            c = V.row(F(f, 2)).transpose() - origin;
      volume[uf.find(F(f, 0))] += a.dot(b.cross(c)) / 6.0;
    }
    report.components = volume.size();
    if (!options.keep_cavities) {
      std::vector<char> keep(std::size_t(F.rows()), 1);
      for (Eigen::Index f = 0; f < F.rows(); ++f) keep[std::size_t(f)] = volume[uf.find(F(f, 0))] > 0;
      for (const auto& c : volume) report.dropped_components += c.second <= 0;
      compact(V, F, keep, &report.hair_faces);
    }
  }
  // 6. Scanner artefacts: smooth noise along the normals, holes.
  if (options.noise > 0 && V.rows() > 0) {
    const double wavelength = options.noise_wavelength > 0 ? options.noise_wavelength : 12 * voxel;
    Eigen::MatrixXd N = Eigen::MatrixXd::Zero(V.rows(), 3);
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      const Eigen::Vector3d a = V.row(F(f, 0)).transpose(), b = V.row(F(f, 1)).transpose(),
                            c = V.row(F(f, 2)).transpose();
      const Eigen::RowVector3d n = (b - a).cross(c - a).transpose();
      for (int k = 0; k < 3; ++k) N.row(F(f, k)) += n;
    }
    parallel_for(
        0, std::size_t(V.rows()),
        [&](std::size_t i) {
          const auto r = Eigen::Index(i);
          const double len = N.row(r).norm();
          if (!(len > 0)) return;
          const Eigen::Vector3d p = V.row(r).transpose();
          // Two octaves: broad waviness and fine grain.
          const double n = 0.75 * value_noise(p, wavelength, options.seed) +
                           0.25 * value_noise(p, 0.25 * wavelength, options.seed + 1);
          V.row(r) += (options.noise * n / len) * N.row(r);
        },
        4096);
  }
  if (options.holes > 0 && F.rows() > 0) {
    const double radius = options.hole_radius > 0 ? options.hole_radius : 8 * voxel;
    rng r = rng::stream(options.seed, 0x686f6c65ULL);
    std::vector<Eigen::Vector3d> centres;
    for (int k = 0; k < options.holes; ++k)
      centres.push_back(V.row(Eigen::Index(r.below(std::uint64_t(V.rows())))).transpose());
    std::vector<char> keep(std::size_t(F.rows()), 1);
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      const Eigen::Vector3d c = (V.row(F(f, 0)) + V.row(F(f, 1)) + V.row(F(f, 2))).transpose() / 3.0;
      for (const auto& h0 : centres)
        if ((c - h0).squaredNorm() < radius * radius) {
          keep[std::size_t(f)] = 0;
          ++report.hole_faces;
          break;
        }
    }
    compact(V, F, keep, &report.hair_faces);
    remove_bowties(V, F, &report.hair_faces);
  }
  return report;
}

/// `make_scan_mesh` with the head proxy (or none when `head` is null).
inline scan_mesh_report make_scan_mesh(const strand_set& strands, const head_proxy* head,
                                       const scan_mesh_options& options, Eigen::MatrixXd& V, Eigen::MatrixXi& F,
                                       const progress_callback& progress = {}) {
  if (!head) return make_scan_mesh(strands, static_cast<const scan_head*>(nullptr), options, V, F, progress);
  Eigen::Vector3d lo, hi;
  strand_bounding_box(strands, lo, hi);
  const double voxel =
      options.voxel > 0
          ? options.voxel
          : (hi.cwiseMax(head->center + head->radii) - lo.cwiseMin(head->center - head->radii)).norm() / 360;
  const scan_head h = proxy_scan_head(*head, std::max(4.0 * voxel, 0.002));
  return make_scan_mesh(strands, &h, options, V, F, progress);
}

/// `make_scan_mesh` of the hair alone (`nullptr` would be ambiguous between the two heads).
inline scan_mesh_report make_scan_mesh(const strand_set& strands, std::nullptr_t, const scan_mesh_options& options,
                                       Eigen::MatrixXd& V, Eigen::MatrixXi& F, const progress_callback& progress = {}) {
  return make_scan_mesh(strands, static_cast<const scan_head*>(nullptr), options, V, F, progress);
}

}  // namespace geomhair
