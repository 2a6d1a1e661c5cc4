#pragma once
/// \file extremality_smoothing.hpp
/// Sign-consistent neighbour averaging of the extremality coefficients.
///
/// e_max changes sign with t_max, so a plain average of neighbours would cancel: every
/// neighbour's value is first expressed in the centre's orientation (negated when its t_max
/// points the other way), then averaged with the centre over the one-ring. Unreliable vertices
/// neither contribute nor change. Each iteration is a Jacobi step (reads the previous values
/// only), so the result does not depend on the vertex order or on threads.

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "../geometry/canonical_mesh.hpp"
#include "../geometry/vertex_curvatures.hpp"

namespace geomhair {

/// Smooths field.e_max and field.e_min in place, `iterations` times, over the one-rings of
/// `arrays` (the mesh the field was computed on). `center_weight` is the weight of the vertex
/// itself relative to each neighbour's weight of 1.
inline void smooth_extremality(const canonical_mesh& arrays, curvature_field& field, int iterations,
                               double center_weight = 1.0) {
  const std::size_t n = arrays.num_vertices();
  if (field.size() != n) throw error("the field does not belong to this mesh", "smooth_extremality");
  if (iterations <= 0) return;
  Eigen::VectorXd next_max(field.e_max.size()), next_min(field.e_min.size());
  for (int it = 0; it < iterations; ++it) {
    parallel_for(
        0, n,
        [&](std::size_t i) {
          const auto r = Eigen::Index(i);
          next_max[r] = field.e_max[r];
          next_min[r] = field.e_min[r];
          if (!field.reliable[i]) return;
          const Eigen::Vector3d tmax = field.t_max.row(r).transpose(), tmin = field.t_min.row(r).transpose();
          double sum_max = center_weight * field.e_max[r], sum_min = center_weight * field.e_min[r];
          double weight = center_weight;
          for (const int* j = arrays.ring_begin(i); j != arrays.ring_end(i); ++j) {
            const auto c = Eigen::Index(*j);
            if (!field.reliable[std::size_t(*j)]) continue;
            const double smax = field.t_max.row(c).dot(tmax) < 0 ? -1.0 : 1.0;
            const double smin = field.t_min.row(c).dot(tmin) < 0 ? -1.0 : 1.0;
            sum_max += smax * field.e_max[c];
            sum_min += smin * field.e_min[c];
            weight += 1.0;
          }
          next_max[r] = sum_max / weight;
          next_min[r] = sum_min / weight;
        },
        2048);
    field.e_max.swap(next_max);
    field.e_min.swap(next_min);
  }
}

}  // namespace geomhair
