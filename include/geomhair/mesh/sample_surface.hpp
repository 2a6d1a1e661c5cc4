#pragma once
/// \file sample_surface.hpp
/// Seeded, area-weighted random points on a triangle mesh.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "../core/random.hpp"
#include "face_areas.hpp"

namespace geomhair {

/// Points on a surface with where they lie.
struct surface_samples {
  Eigen::MatrixXd positions;    ///< #S by 3
  Eigen::VectorXi faces;        ///< #S, the triangle of each sample
  Eigen::MatrixXd barycentric;  ///< #S by 3, weights of the triangle's corners (sum 1)
  Eigen::MatrixXd normals;      ///< #S by 3, the unit normal of the sample's triangle
};

/// Uniform random points on the surface (density proportional to area).
/// \param V  #V by 3 positions
/// \param F  #F by 3 triangles
/// \param count  number of samples
/// \param seed   the same seed gives the same samples with any thread count
/// \throw error when the mesh has no area
inline surface_samples sample_surface(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, std::size_t count,
                                      std::uint64_t seed) {
  const Eigen::VectorXd areas = face_areas(V, F);
  std::vector<double> cumulative(std::size_t(F.rows()));
  double total = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) cumulative[std::size_t(f)] = (total += areas[f]);
  if (!(total > 0) || !std::isfinite(total))
    throw error("the mesh has no area to sample points on (every face is degenerate)");
  const Eigen::MatrixXd normals = face_normals(V, F);
  surface_samples s;
  const Eigen::Index n = Eigen::Index(count);
  s.positions.resize(n, 3);
  s.faces.resize(n);
  s.barycentric.resize(n, 3);
  s.normals.resize(n, 3);
  parallel_for(
      0, count,
      [&](std::size_t i) {
        rng random = rng::stream(seed, i);
        const double target = random.uniform() * total;
        auto it = std::upper_bound(cumulative.begin(), cumulative.end(), target);
        if (it == cumulative.end()) --it;
        std::size_t f = std::size_t(it - cumulative.begin());
        while (areas[Eigen::Index(f)] <= 0 && f > 0) --f;  // never land on a zero-area face
        // Uniform in the triangle: the square-root trick (Osada et al. 2002).
        const double r1 = std::sqrt(random.uniform()), r2 = random.uniform();
        const Eigen::Vector3d w(1 - r1, r1 * (1 - r2), r1 * r2);
        const Eigen::Index row = Eigen::Index(i), face = Eigen::Index(f);
        s.faces[row] = int(f);
        s.barycentric.row(row) = w.transpose();
        s.positions.row(row) = w[0] * V.row(F(face, 0)) + w[1] * V.row(F(face, 1)) + w[2] * V.row(F(face, 2));
        s.normals.row(row) = normals.row(face);
      },
      1024);
  return s;
}

}  // namespace geomhair
