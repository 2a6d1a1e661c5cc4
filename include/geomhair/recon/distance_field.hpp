#pragma once
/// \file distance_field.hpp
/// Unsigned distance fields as the losses and the hair-region search see them: a batch query
/// of distances and gradients, and sphere tracing of rays against the zero set.
///
/// `distance_field` is an interface so that the exact distance of a mesh's AABB tree (the
/// default, mesh_distance_field in recon_mesh.hpp), an analytic shape in tests, or a neural
/// UDF can stand behind the volume loss. Implementations must be safe to query from several
/// threads at once.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/parallel.hpp"

namespace geomhair {

/// Row-major #P by 3 points.
using point_rows = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

/// An unsigned distance field (see the file comment).
class distance_field {
 public:
  virtual ~distance_field() = default;
  /// Distance from q to the surface; `gradient` (when given) gets the unit direction away from
  /// the closest point (zero on the surface).
  virtual double distance(const Eigen::Vector3d& q, Eigen::Vector3d* gradient = nullptr) const = 0;
  /// Distances D (#P) and gradients G (#P by 3) of many points, in parallel.
  virtual void distances(const point_rows& P, Eigen::VectorXd& D, point_rows* G = nullptr) const {
    D.resize(P.rows());
    if (G) G->resize(P.rows(), 3);
    parallel_for(
        0, std::size_t(P.rows()),
        [&](std::size_t i) {
          Eigen::Vector3d g;
          const Eigen::Index r = Eigen::Index(i);
          D[r] = distance(P.row(r).transpose(), G ? &g : nullptr);
          if (G) G->row(r) = g.transpose();
        },
        256);
  }
};

/// A ray's first meeting with the zero set of a distance field.
struct ray_hit {
  bool hit = false;
  double t = 0;  ///< distance along the (unit) direction
};

/// Sphere tracing: marches from origin + t_min·direction by the distance itself (which never
/// steps over the surface of an unsigned distance) until the distance drops below `epsilon`
/// (a hit) or t exceeds t_max (a miss).
/// \param direction  unit direction
inline ray_hit sphere_trace(const distance_field& field, const Eigen::Vector3d& origin,
                            const Eigen::Vector3d& direction, double t_min, double t_max, double epsilon,
                            int max_steps = 512) {
  ray_hit r;
  double t = t_min;
  for (int step = 0; step < max_steps && t <= t_max; ++step) {
    const double d = field.distance(origin + t * direction);
    if (!std::isfinite(d)) return r;
    if (d < epsilon) {
      r.hit = true;
      r.t = t;
      return r;
    }
    // Near a grazing surface the steps shrink; never less than epsilon/2 so the march ends.
    t += std::max(d, 0.5 * epsilon);
  }
  return r;
}

/// The next meeting after leaving the surface found at `t_hit`: steps out of the epsilon band,
/// then traces on.
inline ray_hit sphere_trace_next(const distance_field& field, const Eigen::Vector3d& origin,
                                 const Eigen::Vector3d& direction, double t_hit, double t_max, double epsilon,
                                 int max_steps = 512) {
  double t = t_hit;
  for (int step = 0; step < max_steps && t <= t_max; ++step) {
    const double d = field.distance(origin + t * direction);
    if (d >= 2 * epsilon) return sphere_trace(field, origin, direction, t, t_max, epsilon, max_steps);
    t += epsilon;
  }
  return ray_hit{};
}

}  // namespace geomhair
