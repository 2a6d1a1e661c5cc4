#pragma once
/// \file bounding_box.hpp
/// Axis-aligned bounding box of points.

#include <cmath>
#include <limits>

#include <Eigen/Core>

namespace geomhair {

/// An axis-aligned box; empty (min > max) when made from no points.
struct bounding_box_3d {
  Eigen::Vector3d min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d max = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());

  bool empty() const { return !(min.array() <= max.array()).all(); }
  Eigen::Vector3d extent() const { return empty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(max - min); }
  Eigen::Vector3d center() const { return empty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(0.5 * (min + max)); }
  /// The length of the diagonal (0 when empty): the scale that relative parameters refer to.
  double diagonal() const { return extent().norm(); }
  void extend(const Eigen::Vector3d& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
};

/// The bounding box of the rows of V (#V by 3).
inline bounding_box_3d bounding_box(const Eigen::MatrixXd& V) {
  bounding_box_3d box;
  if (V.rows() == 0 || V.cols() != 3) return box;
  box.min = V.colwise().minCoeff().transpose();
  box.max = V.colwise().maxCoeff().transpose();
  return box;
}

}  // namespace geomhair
