#pragma once
// Small meshes for the render tests.

#include <cmath>

#include <Eigen/Core>

namespace render_test {

/// A UV sphere of radius r around c with `rings` latitude bands and `segments` longitudes.
inline void uv_sphere(const Eigen::Vector3d& c, double r, int rings, int segments, Eigen::MatrixXd& V,
                      Eigen::MatrixXi& F) {
  const double pi = 3.14159265358979323846;
  V.resize(2 + (rings - 1) * segments, 3);
  V.row(0) = (c + Eigen::Vector3d(0, r, 0)).transpose();
  V.row(1) = (c - Eigen::Vector3d(0, r, 0)).transpose();
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double theta = pi * i / rings, phi = 2 * pi * j / segments;
      V.row(2 + (i - 1) * segments + j) =
          (c + r * Eigen::Vector3d(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi)))
              .transpose();
    }
  auto ring = [&](int i, int j) { return 2 + (i - 1) * segments + ((j % segments) + segments) % segments; };
  F.resize(2 * segments + 2 * (rings - 2) * segments, 3);
  int f = 0;
  for (int j = 0; j < segments; ++j) {
    F.row(f++) << 0, ring(1, j + 1), ring(1, j);
    F.row(f++) << 1, ring(rings - 1, j), ring(rings - 1, j + 1);
  }
  for (int i = 1; i + 1 < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      F.row(f++) << ring(i, j), ring(i, j + 1), ring(i + 1, j + 1);
      F.row(f++) << ring(i, j), ring(i + 1, j + 1), ring(i + 1, j);
    }
}

/// Unit vertex normals of a sphere around c.
inline Eigen::MatrixXd sphere_normals(const Eigen::MatrixXd& V, const Eigen::Vector3d& c) {
  Eigen::MatrixXd N = V.rowwise() - c.transpose();
  N.rowwise().normalize();
  return N;
}

}  // namespace render_test
