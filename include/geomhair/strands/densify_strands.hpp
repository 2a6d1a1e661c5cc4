#pragma once
/// \file densify_strands.hpp
/// Dense hair from sparse guide strands (such as the 100 strands of hairutil's Bangs): new
/// strands are interpolated between neighbouring guides across the scalp, as hair grooming
/// tools do, and pulled towards their own guide towards the tip so that each guide becomes a
/// wisp.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "../core/error.hpp"
#include "../core/math.hpp"
#include "../core/parallel.hpp"
#include "../core/random.hpp"
#include "resample_strands.hpp"
#include "strand_set.hpp"

namespace geomhair {

/// Options of `densify_strands`.
struct densify_options {
  int per_guide = 10;           ///< new strands per guide (the guides themselves are kept)
  int points_per_strand = 0;    ///< points of every output strand; 0: the guides' largest count
  double spread = 0.6;          ///< root offsets, as a fraction of the distance to the nearest guide root
  double clump_strength = 0.6;  ///< pull towards the own guide at the tip (0: pure interpolation)
  int neighbours = 3;           ///< guides blended per new strand
  std::uint64_t seed = 0;
};

/// Interpolates `options.per_guide` strands around each guide (see the file comment). Roots are
/// scattered in the scalp's tangent plane at the guide root (estimated from the neighbouring
/// roots), shapes blended from the nearest guides by inverse distance and moved to the new root.
/// \param guides  strands with at least 2 points each
/// \return the guides (resampled) followed by the new strands, all with the same point count
inline strand_set densify_strands(const strand_set& guides, const densify_options& options = {}) {
  guides.validate("densify_strands");
  if (options.per_guide < 0 || options.neighbours < 1 || !(options.spread >= 0) ||
      !(options.clump_strength >= 0 && options.clump_strength <= 1))
    throw error("invalid densify options", "densify_strands");
  const std::size_t G = guides.num_strands();
  if (G == 0) return guides;
  int L = options.points_per_strand;
  for (int c : guides.counts) {
    if (c < 2) throw error("every guide needs at least 2 points", "densify_strands");
    if (options.points_per_strand <= 0) L = std::max(L, c);
  }
  const strand_set g = resample_strands(guides, L);
  std::vector<Eigen::Vector3d> roots(G);
  for (std::size_t s = 0; s < G; ++s) roots[s] = g.points.row(Eigen::Index(s) * L).transpose();
  // Neighbours of every guide root (brute force: guide sets are small).
  const std::size_t K = std::min<std::size_t>(G, std::size_t(std::max(options.neighbours, 8)));
  std::vector<std::vector<std::size_t>> near(G);
  parallel_for(0, G, [&](std::size_t s) {
    std::vector<std::pair<double, std::size_t>> d(G);
    for (std::size_t t = 0; t < G; ++t) d[t] = {(roots[t] - roots[s]).squaredNorm(), t};
    std::partial_sort(d.begin(), d.begin() + std::ptrdiff_t(K), d.end());
    for (std::size_t k = 0; k < K; ++k) near[s].push_back(d[k].second);
  });
  strand_set out;
  out.up_axis = guides.up_axis;
  out.meters_per_unit = guides.meters_per_unit;
  const std::size_t total = G * (1 + std::size_t(options.per_guide));
  out.counts.assign(total, L);
  out.points.resize(Eigen::Index(total) * L, 3);
  out.points.topRows(Eigen::Index(G) * L) = g.points;
  parallel_for(
      0, G,
      [&](std::size_t s) {
        rng r = rng::stream(options.seed, s);
        // Tangent plane at the root: the least-spread direction of the neighbouring roots is the
        // scalp normal (with fewer than 3 neighbours, the plane across the strand's first segment).
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        for (std::size_t t : near[s]) mean += roots[t];
        mean /= double(near[s].size());
        Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
        for (std::size_t t : near[s]) cov += (roots[t] - mean) * (roots[t] - mean).transpose();
        Eigen::Vector3d normal =
            (g.points.row(Eigen::Index(s) * L + 1) - g.points.row(Eigen::Index(s) * L)).transpose();
        if (near[s].size() >= 3) {
          Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
          normal = eig.eigenvectors().col(0);
        }
        if (!(normal.norm() > 0)) normal = Eigen::Vector3d::UnitZ();
        normal.normalize();
        const Eigen::Vector3d a = (std::abs(normal.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY());
        const Eigen::Vector3d e1 = (a - a.dot(normal) * normal).normalized(), e2 = normal.cross(e1);
        const double spacing = near[s].size() > 1 ? (roots[near[s][1]] - roots[s]).norm() : 0.0;
        for (int k = 0; k < options.per_guide; ++k) {
          // Uniform in a disc of radius spread * spacing.
          const double rad = options.spread * spacing * std::sqrt(r.uniform()), ang = 2 * pi * r.uniform();
          const Eigen::Vector3d root = roots[s] + rad * (std::cos(ang) * e1 + std::sin(ang) * e2);
          // Inverse-distance blend of the nearest guides' shapes relative to their roots.
          std::vector<std::pair<double, std::size_t>> d;
          for (std::size_t t : near[s]) d.push_back({(roots[t] - root).norm(), t});
          std::sort(d.begin(), d.end());
          d.resize(std::min<std::size_t>(d.size(), std::size_t(options.neighbours)));
          double wsum = 0;
          Eigen::MatrixXd shape = Eigen::MatrixXd::Zero(L, 3);
          for (const auto& [dist, t] : d) {
            const double w = 1.0 / std::max(dist, 1e-9 * (spacing + 1e-300));
            wsum += w;
            const Eigen::MatrixXd rel = g.points.middleRows(Eigen::Index(t) * L, L).rowwise() - roots[t].transpose();
            shape += w * rel;
          }
          shape /= wsum;
          const Eigen::MatrixXd own = g.points.middleRows(Eigen::Index(s) * L, L);
          const Eigen::Index row = Eigen::Index(G + s * std::size_t(options.per_guide) + std::size_t(k)) * L;
          for (int i = 0; i < L; ++i) {
            const double pull = options.clump_strength * std::pow(double(i) / (L - 1), 0.7);
            const Eigen::RowVector3d p = root.transpose() + shape.row(i);
            out.points.row(row + i) = p + pull * (own.row(i) - p);
          }
        }
      },
      4);
  return out;
}

}  // namespace geomhair
