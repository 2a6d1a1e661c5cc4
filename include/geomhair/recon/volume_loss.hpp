#pragma once
/// \file volume_loss.hpp
/// The volume loss: strand points stay on the scan, mean over points of (UDF(p) / h)².
///
/// The paper writes Σ UDF(p)² with a pre-trained neural UDF; the research code takes the mean
/// of relu(UDF)². Here the UDF is exact (an AABB tree over the scan, or any distance_field),
/// h is the scene's length scale (so the loss is unit-free), and the mean keeps the weight
/// independent of how many strands an iteration draws. The gradient of UDF² is
/// 2·UDF·∇UDF = 2·(p − closest point): smooth even on the surface, where UDF itself has a kink.

#include <cstddef>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "distance_field.hpp"

namespace geomhair {

/// Value of a loss term and how many terms the mean ran over.
struct loss_term {
  double value = 0;       ///< weighted mean
  std::size_t terms = 0;  ///< points / segments / samples that entered the mean
};

/// Volume loss from precomputed distances: value = weight · mean_i (D_i / h)²; adds its
/// gradient to `gradient`.
/// \param D         #P unsigned distances of the points
/// \param G         #P by 3 distance gradients (unit vectors away from the closest points)
/// \param h         length scale (> 0)
/// \param gradient  #P by 3, accumulated into
inline loss_term volume_loss(const Eigen::VectorXd& D, const point_rows& G, double h, double weight,
                             point_rows& gradient) {
  const Eigen::Index n = D.size();
  if (G.rows() != n || gradient.rows() != n) throw error("distances, gradients and points disagree", "volume_loss");
  if (!(h > 0)) throw error("the length scale must be positive", "volume_loss");
  loss_term out;
  out.terms = std::size_t(n);
  if (n == 0) return out;
  const double scale = weight / (double(n) * h * h);
  double sum = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    sum += D[i] * D[i];
    gradient.row(i) += (2.0 * scale * D[i]) * G.row(i);
  }
  out.value = scale * sum;
  return out;
}

/// Volume loss of points P against a distance field (see the other overload); `distances`
/// (optional) gets D for reuse by the orientation mask.
inline loss_term volume_loss(const distance_field& field, const point_rows& P, double h, double weight,
                             point_rows& gradient, Eigen::VectorXd* distances = nullptr) {
  Eigen::VectorXd D;
  point_rows G;
  field.distances(P, D, &G);
  const loss_term t = volume_loss(D, G, h, weight, gradient);
  if (distances) *distances = std::move(D);
  return t;
}

}  // namespace geomhair
