#pragma once
/// \file face_areas.hpp
/// Areas and unit normals of triangles.

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "../core/error.hpp"
#include "../core/parallel.hpp"

namespace geomhair {

namespace detail {
inline void check_triangles(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const char* where) {
  if (V.cols() != 3 && V.rows() > 0) throw error("V must be #V by 3", where);
  if (F.cols() != 3 && F.rows() > 0) throw error("F must be #F by 3 triangles", where);
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()))
    throw error("F references a vertex outside V", where);
}
}  // namespace detail

/// Triangle areas.
/// \param V  #V by 3 positions
/// \param F  #F by 3 triangles
/// \return   #F areas
inline Eigen::VectorXd face_areas(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  detail::check_triangles(V, F, "face_areas");
  Eigen::VectorXd A(F.rows());
  parallel_for(
      0, std::size_t(F.rows()),
      [&](std::size_t f) {
        const Eigen::Index i = Eigen::Index(f);
        const Eigen::Vector3d a = V.row(F(i, 0)), b = V.row(F(i, 1)), c = V.row(F(i, 2));
        A[i] = 0.5 * (b - a).cross(c - a).norm();
      },
      4096);
  return A;
}

/// Unit triangle normals (right-hand rule over the corner order); zero rows for degenerate
/// triangles.
/// \return #F by 3 normals
inline Eigen::MatrixXd face_normals(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  detail::check_triangles(V, F, "face_normals");
  Eigen::MatrixXd N(F.rows(), 3);
  parallel_for(
      0, std::size_t(F.rows()),
      [&](std::size_t f) {
        const Eigen::Index i = Eigen::Index(f);
        const Eigen::Vector3d a = V.row(F(i, 0)), b = V.row(F(i, 1)), c = V.row(F(i, 2));
        const Eigen::Vector3d n = (b - a).cross(c - a);
        const double length = n.norm();
        N.row(i) = length > 0 ? Eigen::RowVector3d((n / length).transpose()) : Eigen::RowVector3d::Zero();
      },
      4096);
  return N;
}

}  // namespace geomhair
