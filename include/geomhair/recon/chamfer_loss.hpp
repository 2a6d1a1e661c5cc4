#pragma once
/// \file chamfer_loss.hpp
/// The coverage loss: a one-way Chamfer distance from samples of the scan to the strands,
/// value = weight · mean over samples x_q of |x_q − p(q)|² / h², p(q) the strand point nearest
/// x_q. Every part of the scan pulls its nearest strand point towards itself, so strands spread
/// over the whole visible surface (the volume and orientation losses alone would let them
/// bunch up). The gradient goes to p(q) only: −2·(x_q − p(q))·weight / (Q·h²), summed over the
/// samples that chose that point.

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "point_index.hpp"
#include "volume_loss.hpp"

namespace geomhair {

/// \param samples   #Q by 3 points on the scan
/// \param P         #P by 3 strand points
/// \param h         length scale (> 0)
/// \param gradient  #P by 3, accumulated into
inline loss_term chamfer_loss(const point_rows& samples, const point_rows& P, double h, double weight,
                              point_rows& gradient) {
  if (gradient.rows() != P.rows()) throw error("gradient and points disagree", "chamfer_loss");
  if (!(h > 0)) throw error("the length scale must be positive", "chamfer_loss");
  loss_term out;
  const std::size_t Q = std::size_t(samples.rows());
  if (Q == 0 || P.rows() == 0) return out;
  const point_index index(P);
  std::vector<std::size_t> nearest(Q);
  parallel_for(
      0, Q, [&](std::size_t q) { nearest[q] = index.nearest(samples.row(Eigen::Index(q)).transpose()); }, 512);
  // Accumulate in sample order: the same bytes with any thread count.
  const double scale = weight / (double(Q) * h * h);
  double sum = 0;
  for (std::size_t q = 0; q < Q; ++q) {
    const Eigen::Index p = Eigen::Index(nearest[q]);
    const Eigen::RowVector3d diff = samples.row(Eigen::Index(q)) - P.row(p);
    sum += diff.squaredNorm();
    gradient.row(p) -= (2.0 * scale) * diff;
  }
  out.value = scale * sum;
  out.terms = Q;
  return out;
}

}  // namespace geomhair
