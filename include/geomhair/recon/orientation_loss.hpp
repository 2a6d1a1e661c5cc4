#pragma once
/// \file orientation_loss.hpp
/// The orientation loss of the paper: L(β) = mean over strand segments near the scan of
/// 1 − |t̂·β(p)|, t̂ the unit segment direction and β(p) the direction of the guide point
/// nearest the segment's midpoint p (k-d tree), and L = α·L(β_3D) + (1 − α)·L(β_2D).
///
/// Guides are undirected (|·|), so a strand may run either way along them. β is piecewise
/// constant (nearest neighbour), so only t̂ carries a gradient:
/// ∂(1 − |t̂·β|)/∂t = −sign(t̂·β)·(β − (t̂·β)·t̂)/|t|, given to the segment's end (+) and start (−).
/// A segment enters the mean when the mean of its end points' distances to the scan is at most
/// `max_distance` (the research code: squared distance 1e-4 m² of the remeshed surface): the
/// guides describe the surface, not the inside of the hair.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/oriented_points.hpp"
#include "../core/parallel.hpp"
#include "nearest_point_grid.hpp"
#include "point_index.hpp"
#include "volume_loss.hpp"

namespace geomhair {

/// Nearest-guide directions: oriented points in a k-d tree, queried through a grid of candidate
/// lists (nearest_point_grid.hpp: the same exact answers, faster); `exact_tree` asks the tree
/// every time.
class orientation_field {
 public:
  orientation_field() = default;
  explicit orientation_field(const oriented_points& guides, bool exact_tree = false) { assign(guides, exact_tree); }
  orientation_field(const orientation_field&) = delete;
  orientation_field& operator=(const orientation_field&) = delete;

  void assign(const oriented_points& guides, bool exact_tree = false, const nearest_point_grid_params& grid = {}) {
    guides.validate("orientation_field");
    positions_ = guides.positions;
    directions_ = guides.directions;
    index_.build(positions_);
    use_grid_ = !exact_tree;
    if (use_grid_) grid_.build(positions_, index_, grid);
  }
  bool empty() const { return index_.empty(); }
  std::size_t size() const { return std::size_t(positions_.rows()); }
  const nearest_point_grid* grid() const { return use_grid_ && !empty() ? &grid_ : nullptr; }
  /// The index of the guide point nearest p (requires !empty()).
  std::size_t nearest_index(const Eigen::Vector3d& p) const { return use_grid_ ? grid_.nearest(p) : index_.nearest(p); }
  /// The unit direction of the guide point nearest p (requires !empty()).
  Eigen::Vector3d direction_at(const Eigen::Vector3d& p) const {
    return directions_.row(Eigen::Index(nearest_index(p))).transpose();
  }
  /// Like direction_at, with a hint: `hint` is the position of a guide point near p (or NaN for
  /// none) and is updated to the position of the one found (the tree's search starts from it;
  /// the grid needs none and leaves it).
  Eigen::Vector3d direction_near(const Eigen::Vector3d& p, Eigen::Vector3d& hint) const {
    std::size_t i = 0;
    double d2 = 0;
    if (use_grid_) return directions_.row(Eigen::Index(grid_.nearest(p))).transpose();  // no hint needed (nor updated)
    if (!(hint.allFinite() && index_.nearest_within(p, (p - hint).squaredNorm() * (1 + 1e-9) + 1e-300, i, d2)))
      i = index_.nearest(p);
    hint = positions_.row(Eigen::Index(i)).transpose();
    return directions_.row(Eigen::Index(i)).transpose();
  }
  /// The direction of the guide point nearest p and its squared distance (requires !empty()).
  Eigen::Vector3d nearest(const Eigen::Vector3d& p, double* squared_distance) const {
    const std::size_t i = nearest_index(p);
    if (squared_distance) *squared_distance = (positions_.row(Eigen::Index(i)).transpose() - p).squaredNorm();
    return directions_.row(Eigen::Index(i)).transpose();
  }

 private:
  point_rows positions_, directions_;
  point_index index_;
  nearest_point_grid grid_;
  bool use_grid_ = false;
};

/// Settings of the orientation loss.
struct orientation_loss_params {
  double alpha = 0.5;       ///< weight of the 3D (crest-line) field; 1 − alpha for the 2D field
  double max_distance = 0;  ///< segments farther from the scan are not supervised (<= 0: all are)
};

/// One field's term: value = weight · mean over the supervised segments of 1 − |t̂·β|; adds the
/// gradient into `gradient`.
/// \param P          #K·L by 3 strand points, strand after strand
/// \param L          points per strand
/// \param D          #K·L distances of the points to the scan (empty: every segment is supervised)
/// \param gradient   #K·L by 3, accumulated into
inline loss_term orientation_term(const point_rows& P, int L, const orientation_field& field, const Eigen::VectorXd& D,
                                  double max_distance, double weight, point_rows& gradient) {
  if (L < 2 || P.rows() % L != 0) throw error("points must be whole strands of L >= 2 points", "orientation_term");
  if (gradient.rows() != P.rows()) throw error("gradient and points disagree", "orientation_term");
  const bool masked = D.size() > 0 && max_distance > 0;
  if (D.size() > 0 && D.size() != P.rows()) throw error("distances and points disagree", "orientation_term");
  loss_term out;
  if (field.empty() || P.rows() == 0) return out;
  const std::size_t K = std::size_t(P.rows() / L);
  // Pass 1: per-segment values and raw gradients (per strand: no write conflicts).
  struct partial {
    double sum = 0;
    std::size_t count = 0;
  };
  point_rows raw = point_rows::Zero(P.rows(), 3);
  const partial total = parallel_reduce(
      0, K, 64, partial{},
      [&](std::size_t lo, std::size_t hi) {
        partial acc;
        for (std::size_t k = lo; k < hi; ++k) {
          // Consecutive midpoints are close: the previous nearest guide bounds the search.
          Eigen::Vector3d hint = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
          for (int m = 0; m + 1 < L; ++m) {
            const Eigen::Index i = Eigen::Index(k) * L + m;
            if (masked && 0.5 * (D[i] + D[i + 1]) > max_distance) continue;
            const Eigen::Vector3d a = P.row(i).transpose(), b = P.row(i + 1).transpose();
            const Eigen::Vector3d t = b - a;
            const double len = t.norm();
            if (!(len > 0)) continue;
            const Eigen::Vector3d th = t / len;
            const Eigen::Vector3d beta = field.direction_near(0.5 * (a + b), hint);
            const double c = th.dot(beta);
            acc.sum += 1.0 - std::abs(c);
            ++acc.count;
            const double s = c >= 0 ? 1.0 : -1.0;
            const Eigen::Vector3d g = -s * (beta - c * th) / len;
            raw.row(i + 1) += g.transpose();
            raw.row(i) -= g.transpose();
          }
        }
        return acc;
      },
      [](partial x, const partial& y) {
        x.sum += y.sum;
        x.count += y.count;
        return x;
      });
  out.terms = total.count;
  if (total.count == 0) return out;
  const double scale = weight / double(total.count);
  out.value = scale * total.sum;
  gradient += scale * raw;
  return out;
}

/// Both fields: value = weight · (α·L(β_3D) + (1 − α)·L(β_2D)). When one field is empty the
/// other takes the whole weight (a scan without crest lines still gets its 2D supervision).
/// \param terms3d, terms2d  optional: each field's own unweighted term
inline loss_term orientation_loss(const point_rows& P, int L, const orientation_field& field3d,
                                  const orientation_field& field2d, const Eigen::VectorXd& D,
                                  const orientation_loss_params& params, double weight, point_rows& gradient,
                                  loss_term* terms3d = nullptr, loss_term* terms2d = nullptr) {
  if (!(params.alpha >= 0 && params.alpha <= 1)) throw error("alpha must be in [0, 1]", "orientation_loss");
  double a3 = params.alpha, a2 = 1 - params.alpha;
  if (field3d.empty()) a3 = 0, a2 = field2d.empty() ? 0 : 1;
  if (field2d.empty()) a2 = 0, a3 = field3d.empty() ? 0 : 1;
  loss_term t3, t2, out;
  if (a3 > 0) t3 = orientation_term(P, L, field3d, D, params.max_distance, weight * a3, gradient);
  if (a2 > 0) t2 = orientation_term(P, L, field2d, D, params.max_distance, weight * a2, gradient);
  out.value = t3.value + t2.value;
  out.terms = std::max(t3.terms, t2.terms);
  if (terms3d) *terms3d = loss_term{a3 > 0 && weight != 0 ? t3.value / (weight * a3) : 0.0, t3.terms};
  if (terms2d) *terms2d = loss_term{a2 > 0 && weight != 0 ? t2.value / (weight * a2) : 0.0, t2.terms};
  return out;
}

}  // namespace geomhair
