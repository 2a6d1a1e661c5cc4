#pragma once
// A synthetic "hair-like" test surface: a cylinder around z with grooves along parallel
// helices of known pitch, so the true strand direction is known at every point.

#include <geomhair/mesh/primitives.hpp>

#include <cmath>

#include <Eigen/Core>

namespace image_test {

struct grooved_cylinder {
  double radius = 1, height = 2;
  int grooves = 24;    // around the circumference
  double twist = 0.6;  // helix: theta = theta0 + twist * z
  double depth = 0.02, width = 0.03;
  int segments = 320, stacks = 110;

  // The true (unit) strand direction at a point: the helix tangent.
  Eigen::Vector3d direction(const Eigen::Vector3d& p) const {
    const double theta = std::atan2(p.y(), p.x());
    return Eigen::Vector3d(-radius * twist * std::sin(theta), radius * twist * std::cos(theta), 1.0).normalized();
  }

  void build(Eigen::MatrixXd& V, Eigen::MatrixXi& F) const {
    const geomhair::triangle_mesh m = geomhair::cylinder(radius, height, segments, stacks, false);
    V = m.V;
    F = m.F;
    const double pi = 3.14159265358979323846, spacing = 2 * pi * radius / grooves;
    for (Eigen::Index i = 0; i < V.rows(); ++i) {
      const double theta = std::atan2(V(i, 1), V(i, 0)), z = V(i, 2);
      const double s = radius * (theta - twist * z);
      const double d = s - spacing * std::round(s / spacing);
      const double r = radius - depth * std::exp(-0.5 * d * d / (width * width));
      V(i, 0) = r * std::cos(theta);
      V(i, 1) = r * std::sin(theta);
    }
  }
};

// Area-weighted vertex normals (enough for the test's smooth shading).
inline Eigen::MatrixXd simple_vertex_normals(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(V.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    const Eigen::Vector3d n = (b - a).cross(c - a);
    for (int k = 0; k < 3; ++k) N.row(F(f, k)) += n.transpose();
  }
  N.rowwise().normalize();
  return N;
}

}  // namespace image_test
