#pragma once
/// \file nearest_point_grid.hpp
/// Exact nearest-point queries on a fixed point set through a regular grid of candidate lists,
/// for the many queries of the orientation loss (consecutive strand midpoints, 150M a run).
///
/// Each grid cell keeps the points that can be the nearest to some point of the cell, and a
/// query compares only those. The list of a cell is made the first time a query needs it:
///  1. d0 = distance from the cell's centre c to the nearest point (k-d tree); any point of the
///     cell has its nearest within d0 + r (r = half the cell's diagonal), so every candidate lies
///     within d0 + 2r of c (radius search);
///  2. a candidate g is dropped when another point g' is strictly nearer than g to every point of
///     the cell: |q−g|² − |q−g'|² is linear in q, so its minimum over the cell (a box) is exact:
///     |g−c|² − |g'−c|² − 2·Σ_k r_k·|g_k − g'_k| > 0 (with a relative margin against rounding;
///     the box is taken a little larger than the cell). The g' tried are the candidates kept so
///     far, nearest to c first.
/// So the answer is the exact nearest point (among points at the same distance the lowest index),
/// not an approximation. Cells whose centre is farther than `band_cells` cells from every point,
/// and queries outside the grid, ask the k-d tree (those lists would be long).
///
/// Lists are made by whichever thread needs them first and published with a compare-and-swap;
/// a list is a function of its cell alone, so answers do not depend on the threads.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "point_index.hpp"

namespace geomhair {

/// Settings of a nearest_point_grid.
struct nearest_point_grid_params {
  /// Cell side as a multiple of cbrt(bounding-box volume / points) (the mean spacing of points
  /// filling the box; points on a surface are closer than that).
  double cell_factor = 0.5;
  double band_cells = 8;             ///< cells farther than this from every point use the tree
  std::size_t max_cells = 1u << 22;  ///< a finer grid is coarsened (8 bytes a cell)
};

/// See the file comment. The points and the tree must outlive the grid and must not change.
class nearest_point_grid {
 public:
  nearest_point_grid() = default;
  nearest_point_grid(const nearest_point_grid&) = delete;
  nearest_point_grid& operator=(const nearest_point_grid&) = delete;
  ~nearest_point_grid() { clear(); }

  /// (Re)builds the (empty) grid over `points`, which `index` indexes.
  void build(const point_rows& points, const point_index& index, const nearest_point_grid_params& p = {}) {
    clear();
    if (!(p.cell_factor > 0) || !(p.band_cells >= 0) || p.max_cells < 1)
      throw error("bad grid settings", "nearest_point_grid");
    points_ = &points;
    index_ = &index;
    if (points.rows() == 0) return;
    if (points.rows() > Eigen::Index(std::numeric_limits<std::uint32_t>::max() - 1))
      throw error("too many points for the grid", "nearest_point_grid");
    const Eigen::Vector3d lo = points.colwise().minCoeff().transpose(), hi = points.colwise().maxCoeff().transpose();
    const Eigen::Vector3d ext = (hi - lo).cwiseMax(1e-12 * std::max(1.0, (hi - lo).maxCoeff()));
    double h = p.cell_factor * std::cbrt(ext.prod() / double(points.rows()));
    if (!(h > 0) || !std::isfinite(h)) h = ext.maxCoeff();
    const double pad = p.band_cells * h;
    for (;;) {
      double cells = 1;
      for (int k = 0; k < 3; ++k) cells *= std::floor((ext[k] + 2 * pad) / h) + 1;
      if (cells <= double(p.max_cells)) break;
      h *= 1.25;
    }
    h_ = h;
    origin_ = lo - Eigen::Vector3d::Constant(p.band_cells * h);
    for (int k = 0; k < 3; ++k) n_[k] = Eigen::Index(std::floor((ext[k] + 2 * p.band_cells * h) / h)) + 1;
    band_ = p.band_cells * h;
    const std::size_t total = std::size_t(n_[0] * n_[1] * n_[2]);
    cells_.reset(new std::atomic<const double*>[total]);
    for (std::size_t i = 0; i < total; ++i) cells_[i].store(nullptr, std::memory_order_relaxed);
    total_ = total;
  }

  bool empty() const { return !points_ || points_->rows() == 0; }
  double cell_size() const { return h_; }
  std::size_t cells() const { return total_; }
  /// Cells whose list was made so far, and their candidates (for reports and tests).
  std::size_t lists_made() const { return made_.load(std::memory_order_relaxed); }
  std::size_t candidates_kept() const { return kept_.load(std::memory_order_relaxed); }

  /// The index of the point nearest q (requires !empty()).
  std::size_t nearest(const Eigen::Vector3d& q) const {
    if (empty()) throw error("nearest point of an empty set", "nearest_point_grid");
    Eigen::Index c[3];
    for (int k = 0; k < 3; ++k) {
      const double x = std::floor((q[k] - origin_[k]) / h_);
      if (!(x >= 0 && x < double(n_[k]))) return index_->nearest(q);
      c[k] = Eigen::Index(x);
    }
    const std::size_t cell = std::size_t((c[2] * n_[1] + c[1]) * n_[0] + c[0]);
    const double* list = cells_[cell].load(std::memory_order_acquire);
    if (!list) list = make(cell, c);
    if (list == far()) return index_->nearest(q);
    const std::size_t count = std::size_t(list[0]);
    const double* e = list + 1;
    double bd = sq(q, e), best = e[3];
    for (std::size_t j = 1; j < count; ++j) {
      e += 4;
      const double d = sq(q, e);
      if (d < bd || (d == bd && e[3] < best)) bd = d, best = e[3];
    }
    return std::size_t(best);
  }

 private:
  static double sq(const Eigen::Vector3d& q, const double* g) {
    const double x = q[0] - g[0], y = q[1] - g[1], z = q[2] - g[2];
    return x * x + y * y + z * z;
  }
  static const double* far() {
    static const double marker[1] = {0};
    return marker;
  }
  void clear() {
    for (std::size_t i = 0; i < total_; ++i) {
      const double* l = cells_[i].load(std::memory_order_relaxed);
      if (l && l != far()) delete[] l;
    }
    cells_.reset();
    total_ = 0;
    made_ = 0;
    kept_ = 0;
  }

  const double* make(std::size_t cell, const Eigen::Index c[3]) const {
    const Eigen::Vector3d centre =
        origin_ + h_ * Eigen::Vector3d(double(c[0]) + 0.5, double(c[1]) + 0.5, double(c[2]) + 0.5);
    const double half = 0.5 * h_ * (1 + 1e-6);  // a little more than the cell
    const double r = std::sqrt(3.0) * half;
    double d2 = 0;
    index_->nearest(centre, &d2);
    const double d0 = std::sqrt(d2);
    const double* list = nullptr;
    double* made = nullptr;
    if (d0 > band_ + r) {
      list = far();
    } else {
      const double R = (d0 + 2 * r) * (1 + 1e-9) + 1e-300;
      std::vector<std::pair<std::size_t, double>> found;
      index_->within(centre, R * R, found);
      std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) {
        return a.second < b.second || (a.second == b.second && a.first < b.first);
      });
      const double* P = points_->data();
      std::vector<std::uint32_t> keep;
      std::vector<Eigen::Vector3d> kept;  // relative to the centre
      for (const auto& f : found) {
        const double* g = P + 3 * f.first;
        const Eigen::Vector3d a(g[0] - centre[0], g[1] - centre[1], g[2] - centre[2]);
        const double aa = a.squaredNorm();
        bool dominated = false;
        for (const Eigen::Vector3d& b : kept) {
          const double m = aa - b.squaredNorm() - 2 * half * (a - b).cwiseAbs().sum();
          if (m > 1e-9 * (aa + r * r)) {
            dominated = true;
            break;
          }
        }
        if (dominated) continue;
        keep.push_back(std::uint32_t(f.first));
        kept.push_back(a);
      }
      if (keep.empty())
        keep.push_back(std::uint32_t(index_->nearest(centre)));  // cannot happen: d0's point is within R
      made = new double[4 * keep.size() + 1];
      made[0] = double(keep.size());
      for (std::size_t j = 0; j < keep.size(); ++j) {
        const double* g = P + 3 * std::size_t(keep[j]);
        double* e = made + 1 + 4 * j;
        e[0] = g[0], e[1] = g[1], e[2] = g[2], e[3] = double(keep[j]);
      }
      list = made;
    }
    const double* expected = nullptr;
    if (cells_[cell].compare_exchange_strong(expected, list, std::memory_order_acq_rel, std::memory_order_acquire)) {
      made_.fetch_add(1, std::memory_order_relaxed);
      if (made) kept_.fetch_add(std::size_t(made[0]), std::memory_order_relaxed);
      return list;
    }
    delete[] made;  // another thread made the same list first
    return expected;
  }

  const point_rows* points_ = nullptr;
  const point_index* index_ = nullptr;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double h_ = 1, band_ = 0;
  Eigen::Index n_[3] = {0, 0, 0};
  std::unique_ptr<std::atomic<const double*>[]> cells_;
  std::size_t total_ = 0;
  mutable std::atomic<std::size_t> made_{0}, kept_{0};
};

}  // namespace geomhair
