#pragma once
/// \file mesh_distance_field.hpp
/// The exact unsigned distance to a triangle mesh (the mesh area's AABB tree) as a
/// `distance_field`: what the volume loss and the hair-region search use by default.
///
/// Batch queries run in blocks of consecutive rows, each query bounded by its distance to the
/// previous row's closest point (a point of the surface, so the bound is safe): consecutive
/// points of a strand are close, the bound is tight and the tree search prunes early (about
/// twice as fast on strands as unbounded queries). The result is the same as unbounded queries.

#include <algorithm>
#include <cstddef>

#include <Eigen/Core>

#include "../mesh/aabb_tree.hpp"

#include "distance_field.hpp"

namespace geomhair {

/// Unsigned distance to a mesh (the tree is built at construction; queries are thread-safe).
class mesh_distance_field final : public distance_field {
 public:
  /// \param V  #V by 3 positions, F  #F by 3 triangles (kept only inside the tree)
  mesh_distance_field(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) : tree_(V, F) {
    if (tree_.empty()) throw error("a distance field needs at least one triangle", "mesh_distance_field");
  }
  double distance(const Eigen::Vector3d& q, Eigen::Vector3d* gradient = nullptr) const override {
    return tree_.unsigned_distance(q, gradient);
  }
  void distances(const point_rows& P, Eigen::VectorXd& D, point_rows* G = nullptr) const override {
    const std::size_t n = std::size_t(P.rows()), block = 100;
    D.resize(P.rows());
    if (G) G->resize(P.rows(), 3);
    parallel_for(
        0, (n + block - 1) / block,
        [&](std::size_t b) {
          Eigen::Vector3d previous = Eigen::Vector3d::Zero();
          bool hint = false;
          for (std::size_t i = b * block; i < std::min(n, (b + 1) * block); ++i) {
            const auto r = Eigen::Index(i);
            const Eigen::Vector3d q = P.row(r).transpose();
            closest_point_result hit;
            if (hint) hit = tree_.closest_point(q, (q - previous).squaredNorm() * (1 + 1e-9) + 1e-300);
            if (hit.face < 0) hit = tree_.closest_point(q);
            const double d = hit.distance();
            D[r] = d;
            if (G)
              G->row(r) = (d > 0 && std::isfinite(d) ? Eigen::Vector3d((q - hit.point) / d) : Eigen::Vector3d::Zero())
                              .transpose();
            previous = hit.point;
            hint = hit.face >= 0;
          }
        },
        1);
  }
  const aabb_tree& tree() const { return tree_; }

 private:
  aabb_tree tree_;
};

}  // namespace geomhair
