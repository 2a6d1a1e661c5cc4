#pragma once
// Shared helpers of the recon tests: analytic distance fields and finite differences.

#include <cmath>
#include <functional>

#include <Eigen/Core>

#include <geomhair/recon/distance_field.hpp>

namespace recon_test {

/// The unsigned distance to a sphere.
struct sphere_field final : geomhair::distance_field {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius = 1;
  sphere_field(Eigen::Vector3d c, double r) : center(c), radius(r) {}
  double distance(const Eigen::Vector3d& q, Eigen::Vector3d* gradient) const override {
    const Eigen::Vector3d d = q - center;
    const double n = d.norm();
    const double s = n - radius;
    if (gradient) *gradient = (n > 0 ? Eigen::Vector3d(d / n) : Eigen::Vector3d::UnitX()) * (s >= 0 ? 1.0 : -1.0);
    return std::abs(s);
  }
};

/// Central differences of f at P (every coordinate), as #P by 3.
inline geomhair::point_rows numeric_gradient(const std::function<double(const geomhair::point_rows&)>& f,
                                             geomhair::point_rows P, double step) {
  geomhair::point_rows g(P.rows(), 3);
  for (Eigen::Index i = 0; i < P.rows(); ++i)
    for (int d = 0; d < 3; ++d) {
      const double x = P(i, d);
      P(i, d) = x + step;
      const double fp = f(P);
      P(i, d) = x - step;
      const double fm = f(P);
      P(i, d) = x;
      g(i, d) = (fp - fm) / (2 * step);
    }
  return g;
}

}  // namespace recon_test
