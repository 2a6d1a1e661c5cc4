#pragma once
/// \file grid_distance_field.hpp
/// A cached distance field: trilinear interpolation of another (exact) field's values at the
/// corners of a regular grid, each corner computed once, when a query first needs it.
///
/// The volume loss asks for the distance of every strand point at every iteration: about 50k
/// exact closest-point searches per iteration in a tree of a million triangles, two thirds of a
/// default reconstruction's time. Strand points move little between iterations and stay near the
/// scan, so the same few grid cells serve thousands of queries: after the first iterations a query
/// is eight cached values and a trilinear blend. Only cells that queries touch are ever
/// computed (the grid is sparse in effect; the corner array is dense but lazily filled).
///
/// Accuracy: an unsigned distance d is 1-Lipschitz, so every corner value lies within the
/// corner's distance from q of d(q), and so does their convex blend: |d_grid(q) − d(q)| ≤ √3·step
/// (the cell diagonal). In practice the error is far smaller (a tenth of the step on average on
/// scans; tests/recon/grid_distance_field.cpp measures it against the exact field). Points outside
/// the grid's box are answered by the exact field. Corner values do not depend on which thread
/// computes them first, so results are the same with any thread count.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "distance_field.hpp"

namespace geomhair {

/// See the file comment. `exact` must outlive this object.
class grid_distance_field final : public distance_field {
 public:
  /// Largest number of grid corners (4 bytes each: 128 MB); a finer step is coarsened to fit.
  static constexpr std::size_t max_corners = std::size_t(1) << 25;

  /// \param exact  the field to sample (thread-safe, as every distance_field)
  /// \param lo, hi the box the grid covers (queries outside go to `exact`)
  /// \param step   the grid spacing (> 0)
  grid_distance_field(const distance_field& exact, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double step)
      : exact_(exact), lo_(lo) {
    if (!(step > 0) || !std::isfinite(step)) throw error("the grid step must be positive", "grid_distance_field");
    if (!lo.allFinite() || !hi.allFinite() || (hi - lo).minCoeff() < 0)
      throw error("the grid box is empty", "grid_distance_field");
    for (;;) {
      std::size_t total = 1;
      for (int k = 0; k < 3; ++k) {
        n_[k] = std::max<std::int64_t>(2, std::int64_t(std::ceil((hi[k] - lo[k]) / step)) + 1);
        total *= std::size_t(n_[k]);
      }
      if (total <= max_corners) {
        corner_count_ = total;
        break;
      }
      step *= 1.25;
    }
    step_ = step;
    corners_.reset(new std::atomic<float>[corner_count_]);
    for (std::size_t i = 0; i < corner_count_; ++i) corners_[i].store(unknown(), std::memory_order_relaxed);
  }

  /// The grid spacing actually used.
  double step() const { return step_; }
  /// The guaranteed bound on |distance − exact distance| inside the box.
  double error_bound() const { return std::sqrt(3.0) * step_; }
  /// Corners computed so far (a measure of how much of the grid the queries touched).
  std::size_t corners_computed() const { return computed_.load(std::memory_order_relaxed); }
  std::size_t corner_count() const { return corner_count_; }

  double distance(const Eigen::Vector3d& q, Eigen::Vector3d* gradient = nullptr) const override {
    const Eigen::Vector3d u = (q - lo_) / step_;
    std::int64_t c[3];
    double f[3];
    for (int k = 0; k < 3; ++k) {
      const double x = std::floor(u[k]);
      if (!(x >= 0) || x > double(n_[k] - 2)) return exact_.distance(q, gradient);  // outside (or NaN)
      c[k] = std::int64_t(x);
      f[k] = u[k] - x;
    }
    double v[8];
    for (int corner = 0; corner < 8; ++corner)
      v[corner] = value(c[0] + (corner & 1), c[1] + ((corner >> 1) & 1), c[2] + ((corner >> 2) & 1));
    // Trilinear blend, x then y then z.
    const double fx = f[0], fy = f[1], fz = f[2];
    const double x00 = v[0] + fx * (v[1] - v[0]), x10 = v[2] + fx * (v[3] - v[2]);
    const double x01 = v[4] + fx * (v[5] - v[4]), x11 = v[6] + fx * (v[7] - v[6]);
    const double y0 = x00 + fy * (x10 - x00), y1 = x01 + fy * (x11 - x01);
    const double d = y0 + fz * (y1 - y0);
    if (gradient) {
      const double gx0 = (1 - fy) * (v[1] - v[0]) + fy * (v[3] - v[2]);
      const double gx1 = (1 - fy) * (v[5] - v[4]) + fy * (v[7] - v[6]);
      const double gy0 = (1 - fx) * (v[2] - v[0]) + fx * (v[3] - v[1]);
      const double gy1 = (1 - fx) * (v[6] - v[4]) + fx * (v[7] - v[5]);
      *gradient = Eigen::Vector3d((1 - fz) * gx0 + fz * gx1, (1 - fz) * gy0 + fz * gy1, y1 - y0) / step_;
    }
    return d;
  }

 private:
  static float unknown() { return std::numeric_limits<float>::quiet_NaN(); }

  double value(std::int64_t i, std::int64_t j, std::int64_t k) const {
    const std::size_t index = std::size_t(i + n_[0] * (j + n_[1] * k));
    float v = corners_[index].load(std::memory_order_relaxed);
    if (v != v) {
      const Eigen::Vector3d p = lo_ + step_ * Eigen::Vector3d(double(i), double(j), double(k));
      v = float(exact_.distance(p));
      // Two threads may compute the same corner; both store the same value.
      corners_[index].store(v, std::memory_order_relaxed);
      computed_.fetch_add(1, std::memory_order_relaxed);
    }
    return double(v);
  }

  const distance_field& exact_;
  Eigen::Vector3d lo_;
  double step_ = 0;
  std::int64_t n_[3] = {0, 0, 0};
  std::size_t corner_count_ = 0;
  std::unique_ptr<std::atomic<float>[]> corners_;
  mutable std::atomic<std::size_t> computed_{0};
};

}  // namespace geomhair
