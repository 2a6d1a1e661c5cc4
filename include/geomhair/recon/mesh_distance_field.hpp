#pragma once
/// \file mesh_distance_field.hpp
/// The exact unsigned distance to a triangle mesh (the mesh area's AABB tree) as a
/// `distance_field`: what the volume loss and the hair-region search use by default.

#include <cstddef>

#include <Eigen/Core>

#include <geomhair/mesh/aabb_tree.hpp>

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
  const aabb_tree& tree() const { return tree_; }

 private:
  aabb_tree tree_;
};

}  // namespace geomhair
