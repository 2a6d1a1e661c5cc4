#pragma once
/// \file scalp.hpp
/// The scalp region of a head proxy, parametrised by (u, v) in [0, 1]^2 so that equal areas of
/// the unit square cover equal areas of the scalp (texels of a hair map are all the same size
/// on the head).
///
/// Construction: on the sphere, a cylindrical equal-area map whose poles sit at the ears:
/// u runs from the left ear side to the right (sin of the latitude towards +x, in
/// [-s_max, s_max]), v from the front hairline over the crown to the nape (the angle around the
/// x axis from `front_degrees` to `back_degrees`, 0 = facing +z, 90 = up). The region is the
/// sphere without the face, the ear regions and the neck. Mapped onto the ellipsoid this map
/// is no longer equal-area, so it is corrected by tables: v is remapped by the cumulative area
/// of rows, and u, within each row, by the cumulative area along the row. Curves of constant v
/// stay curves of constant v, so the +u direction (towards +x, the root frame's t) is smooth
/// everywhere.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "../core/error.hpp"
#include "../core/math.hpp"
#include "head_proxy.hpp"
#include "strand_frames.hpp"

namespace geomhair {

/// Where hair grows on the head proxy (see the file comment).
struct scalp_region {
  double front_degrees = 32;  ///< hairline at the forehead (angle above the front horizontal)
  double back_degrees = 218;  ///< hairline at the nape (past the back, below the horizontal)
  double side_limit = 0.9;    ///< sin of the largest latitude towards the ears (< 1)
};

/// A point of the scalp with its tangent frame.
struct scalp_point {
  Eigen::Vector3d position;
  Eigen::Vector3d normal;       ///< outward unit normal
  Eigen::Vector3d u_direction;  ///< unit tangent along +u (towards +x)
};

/// The scalp of a `head_proxy` with an equal-area (u, v) parametrisation.
class ellipsoid_scalp {
 public:
  explicit ellipsoid_scalp(const head_proxy& head = {}, const scalp_region& region = {}, int table_size = 256)
      : head_(head), region_(region), n_(table_size) {
    if (!(region.side_limit > 0 && region.side_limit < 1) || !(region.back_degrees > region.front_degrees) ||
        region.back_degrees - region.front_degrees >= 360 || table_size < 8)
      throw error("invalid scalp region", "ellipsoid_scalp");
    build_tables();
  }

  const head_proxy& head() const { return head_; }
  const scalp_region& region() const { return region_; }
  /// The scalp's area (square units of the head).
  double area() const { return area_; }

  /// The scalp point at (u, v) in [0, 1]^2 (clamped).
  scalp_point at(double u, double v) const {
    double a, b;
    to_base(std::clamp(u, 0.0, 1.0), std::clamp(v, 0.0, 1.0), a, b);
    scalp_point s;
    s.position = base_point(a, b);
    s.normal = head_.ellipsoid_normal(s.position);
    const double h = 1e-4;
    Eigen::Vector3d du = base_point(std::min(1.0, a + h), b) - base_point(std::max(0.0, a - h), b);
    du -= du.dot(s.normal) * s.normal;
    s.u_direction = du.normalized();
    return s;
  }

  /// The root frame at (u, v): t along +u, n the normal, b = n x t.
  root_frame frame(double u, double v) const {
    const scalp_point s = at(u, v);
    return make_root_frame(s.position, s.normal, s.u_direction);
  }

  /// The unit direction on the sphere of base coordinates (a, b) in [0, 1]^2 (the equal-area map
  /// on the sphere before the area correction).
  Eigen::Vector3d base_direction(double a, double b) const {
    const double s = region_.side_limit * (2 * a - 1);
    const double c = std::sqrt(std::max(0.0, 1 - s * s));
    const double alpha = radians(region_.front_degrees + b * (region_.back_degrees - region_.front_degrees));
    return Eigen::Vector3d(s, c * std::sin(alpha), c * std::cos(alpha));
  }

 private:
  static double radians(double d) { return d * pi / 180.0; }
  Eigen::Vector3d base_point(double a, double b) const {
    return head_.center + head_.radii.cwiseProduct(base_direction(a, b));
  }
  // Area density of the base map at (a, b) on the ellipsoid.
  double density(double a, double b) const {
    const double h = 0.5 / n_;
    const Eigen::Vector3d da = base_point(std::min(1.0, a + h), b) - base_point(std::max(0.0, a - h), b);
    const Eigen::Vector3d db = base_point(a, std::min(1.0, b + h)) - base_point(a, std::max(0.0, b - h));
    return da.cross(db).norm() /
           ((std::min(1.0, a + h) - std::max(0.0, a - h)) * (std::min(1.0, b + h) - std::max(0.0, b - h)));
  }
  void build_tables() {
    // Cell-centred densities on an n by n grid of the base square; rows are b, columns a.
    const int n = n_;
    std::vector<double> d(std::size_t(n) * std::size_t(n));
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        d[std::size_t(j) * std::size_t(n) + std::size_t(i)] = density((i + 0.5) / n, (j + 0.5) / n);
    // Cumulative area over rows (b) and, per row, along a.
    row_cdf_.assign(std::size_t(n) + 1, 0.0);
    col_cdf_.assign(std::size_t(n) * (std::size_t(n) + 1), 0.0);
    for (int j = 0; j < n; ++j) {
      double row = 0;
      double* c = &col_cdf_[std::size_t(j) * (std::size_t(n) + 1)];
      for (int i = 0; i < n; ++i) {
        row += d[std::size_t(j) * std::size_t(n) + std::size_t(i)];
        c[i + 1] = row;
      }
      for (int i = 0; i <= n; ++i) c[i] /= row;
      row_cdf_[std::size_t(j) + 1] = row_cdf_[std::size_t(j)] + row;
    }
    area_ = row_cdf_.back() / (double(n) * double(n));
    for (double& x : row_cdf_) x /= row_cdf_.back();
  }
  // Inverse of a cumulative table with knots at k / n (linear between knots).
  static double invert(const double* cdf, int n, double y) {
    const double* hit = std::upper_bound(cdf, cdf + n + 1, y);
    int k = int(hit - cdf) - 1;
    k = std::clamp(k, 0, n - 1);
    const double span = cdf[k + 1] - cdf[k];
    const double t = span > 0 ? (y - cdf[k]) / span : 0.0;
    return (k + std::clamp(t, 0.0, 1.0)) / n;
  }
  void to_base(double u, double v, double& a, double& b) const {
    const int n = n_;
    b = invert(row_cdf_.data(), n, v);
    // Blend the along-row inverses of the two rows whose centres bracket b.
    const double row = b * n - 0.5;
    const int j0 = std::clamp(int(std::floor(row)), 0, n - 1), j1 = std::min(n - 1, j0 + 1);
    const double w = std::clamp(row - j0, 0.0, 1.0);
    const double a0 = invert(&col_cdf_[std::size_t(j0) * (std::size_t(n) + 1)], n, u);
    const double a1 = invert(&col_cdf_[std::size_t(j1) * (std::size_t(n) + 1)], n, u);
    a = (1 - w) * a0 + w * a1;
  }

  head_proxy head_;
  scalp_region region_;
  int n_;
  double area_ = 0;
  std::vector<double> row_cdf_;
  std::vector<double> col_cdf_;
};

}  // namespace geomhair
