#pragma once
/// \file vertex_curvatures.hpp
/// Principal curvatures, principal directions and extremality coefficients at every vertex of
/// a triangle mesh, by a cubic jet fit (geometry/monge_jet.hpp) over an adaptive neighbourhood:
/// k-rings are grown until they hold enough points.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "../core/progress.hpp"
#include "../mesh/halfedge_mesh_concept.hpp"
#include "canonical_mesh.hpp"
#include "monge_jet.hpp"

namespace geomhair {

/// Neighbourhoods and fit options.
struct curvature_params {
  jet_fit_params jet;           ///< what is fitted and how points are weighted
  int min_rings = 2;            ///< always gather at least this many rings
  int max_rings = 6;            ///< never more (sparse or border regions stop here)
  std::size_t min_points = 16;  ///< grow rings until the neighbourhood holds this many vertices (10 is the minimum)
  /// Vertices on an open border get a one-sided neighbourhood whose third-order terms are
  /// biased: they are fitted but marked unreliable (tracing skips them).
  bool border_unreliable = true;
};

/// Per-vertex differential quantities. Curvatures are positive where the surface bends away
/// from the normal (outward normals: convex parts positive).
struct curvature_field {
  Eigen::MatrixXd normals;   ///< #V by 3 unit normals of the fitted surfaces (on the side of the vertex normals)
  Eigen::MatrixXd t_max;     ///< #V by 3 unit directions of maximal curvature
  Eigen::MatrixXd t_min;     ///< #V by 3 unit directions of minimal curvature
  Eigen::VectorXd k_max;     ///< #V maximal principal curvature
  Eigen::VectorXd k_min;     ///< #V minimal principal curvature
  Eigen::VectorXd e_max;     ///< #V dk_max/dt_max (its sign follows t_max's)
  Eigen::VectorXd e_min;     ///< #V dk_min/dt_min (its sign follows t_min's)
  Eigen::VectorXd residual;  ///< #V rms residual of each fit (monge_form::residual)
  Eigen::VectorXd curvature_noise_gain;  ///< #V monge_form::curvature_noise_gain of each fit
  std::vector<std::uint8_t> reliable;    ///< #V, 0 where the fit could not support third-order terms

  std::size_t size() const { return static_cast<std::size_t>(k_max.size()); }
  /// Sizes every array for n vertices; the values are left for set() to write.
  void resize(std::size_t n) {
    const auto m = Eigen::Index(n);
    normals.resize(m, 3);
    t_max.resize(m, 3);
    t_min.resize(m, 3);
    k_max.resize(m);
    k_min.resize(m);
    e_max.resize(m);
    e_min.resize(m);
    residual.resize(m);
    curvature_noise_gain.resize(m);
    reliable.assign(n, 0);
  }
  void set(std::size_t i, const monge_form& m) {
    const auto r = Eigen::Index(i);
    normals.row(r) = m.normal.transpose();
    t_max.row(r) = m.t_max.transpose();
    t_min.row(r) = m.t_min.transpose();
    k_max[r] = m.k_max;
    k_min[r] = m.k_min;
    e_max[r] = m.e_max;
    e_min[r] = m.e_min;
    residual[r] = m.residual;
    curvature_noise_gain[r] = m.curvature_noise_gain;
    reliable[i] = m.reliable ? 1 : 0;
  }
};

namespace detail {

/// A small set of vertex indices (open addressing, linear probing) that is cleared in time
/// proportional to its content, so one instance serves many neighbourhoods.
class small_index_set {
 public:
  /// Inserts i; false when it was there already.
  bool insert(int i) {
    if (2 * (size_ + 1) > table_.size()) grow();
    std::size_t h = slot(i);
    while (table_[h] != -1) {
      if (table_[h] == i) return false;
      h = (h + 1) & (table_.size() - 1);
    }
    table_[h] = i;
    used_.push_back(h);
    ++size_;
    return true;
  }
  void clear() {
    for (std::size_t h : used_) table_[h] = -1;
    used_.clear();
    size_ = 0;
  }

 private:
  std::size_t slot(int i) const { return (std::size_t(std::uint32_t(i)) * 2654435761u) & (table_.size() - 1); }
  void grow() {
    std::vector<int> old;
    for (std::size_t h : used_) old.push_back(table_[h]);
    table_.assign(std::max<std::size_t>(64, 2 * table_.size()), -1);
    used_.clear();
    size_ = 0;
    for (int i : old) insert(i);
  }
  std::vector<int> table_;
  std::vector<std::size_t> used_;
  std::size_t size_ = 0;
};

/// Gathers the adaptive k-ring neighbourhood of `center` into `out`, centre first, in
/// breadth-first order over the sorted one-rings: a function of the canonical mesh alone, so
/// the fit's sums run in the same order on every model. `seen`, `frontier` and `next` are scratch.
inline void gather_rings(const canonical_mesh& arrays, int center, const curvature_params& params,
                         std::vector<int>& out, small_index_set& seen, std::vector<int>& frontier,
                         std::vector<int>& next) {
  out.clear();
  frontier.clear();
  seen.clear();
  out.push_back(center);
  frontier.push_back(center);
  seen.insert(center);
  for (int ring = 1; ring <= params.max_rings; ++ring) {
    next.clear();
    for (int f : frontier)
      for (const int* it = arrays.ring_begin(std::size_t(f)); it != arrays.ring_end(std::size_t(f)); ++it)
        if (seen.insert(*it)) {
          out.push_back(*it);
          next.push_back(*it);
        }
    if (next.empty()) break;
    frontier.swap(next);
    if (ring >= params.min_rings && out.size() >= params.min_points) break;
  }
}

}  // namespace detail

/// Fits every vertex of `arrays` with the normals `normals` (#V unit vectors; zero ones mark
/// vertices to skip).
inline curvature_field vertex_curvatures(const canonical_mesh& arrays, const std::vector<Eigen::Vector3d>& normals,
                                         const curvature_params& params = {}, const progress_callback& progress = {}) {
  const std::size_t n = arrays.num_vertices();
  if (normals.size() != n) throw error("need one normal per vertex", "vertex_curvatures");
  if (params.min_rings < 1 || params.max_rings < params.min_rings)
    throw error("need 1 <= min_rings <= max_rings", "vertex_curvatures");
  curvature_field field;
  field.resize(n);
  // Blocks keep progress reports on the calling thread; each block is one parallel loop.
  const std::size_t block = 1 << 16;
  const std::size_t chunk = 256;
  for (std::size_t start = 0; start < n; start += block) {
    const std::size_t stop = std::min(n, start + block);
    const std::size_t chunks = (stop - start + chunk - 1) / chunk;
    parallel_for(0, chunks, [&](std::size_t c) {
      std::vector<int> hood, frontier, next;
      detail::small_index_set seen;
      std::vector<Eigen::Vector3d> points;
      const std::size_t lo = start + c * chunk, hi = std::min(stop, lo + chunk);
      for (std::size_t i = lo; i < hi; ++i) {
        const Eigen::Vector3d& normal = normals[i];
        if (arrays.ring_offsets[i + 1] == arrays.ring_offsets[i] || normal.squaredNorm() == 0) {
          monge_form none;
          none.normal = normal;
          none.t_max.setZero();
          none.t_min.setZero();
          field.set(i, none);
          continue;
        }
        detail::gather_rings(arrays, int(i), params, hood, seen, frontier, next);
        points.clear();
        for (int j : hood) points.push_back(arrays.positions[std::size_t(j)]);
        monge_form m = fit_monge_jet(points.data(), points.size(), arrays.positions[i], normal, params.jet);
        if (params.border_unreliable && arrays.border[i]) m.reliable = false;
        field.set(i, m);
      }
    });
    report_progress(progress, "curvatures: jet fitting", stop, n);
  }
  return field;
}

/// The median fit residual over the reliable vertices: a robust estimate of the standard
/// deviation of the mesh's noise (0 when no vertex is reliable).
inline double median_residual(const curvature_field& field) {
  std::vector<double> values;
  values.reserve(field.size());
  for (std::size_t i = 0; i < field.size(); ++i)
    if (field.reliable[i]) values.push_back(field.residual[Eigen::Index(i)]);
  if (values.empty()) return 0;
  auto middle = values.begin() + std::ptrdiff_t(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

/// Fits every vertex of a triangle mesh, with its angle-weighted vertex normals.
/// \return the per-vertex quantities; identical for every model of the same mesh.
template <class Mesh>
curvature_field vertex_curvatures(const Mesh& mesh, const curvature_params& params = {},
                                  const progress_callback& progress = {}) {
  GEOMHAIR_REQUIRE_HALFEDGE_MESH(Mesh);
  const canonical_mesh arrays = to_canonical_mesh(mesh);
  return vertex_curvatures(arrays, arrays.normals, params, progress);
}

}  // namespace geomhair
