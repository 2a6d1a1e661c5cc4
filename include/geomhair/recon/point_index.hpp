#pragma once
/// \file point_index.hpp
/// Nearest-point queries on a fixed point set (a nanoflann k-d tree over row-major points), as
/// the orientation and coverage losses use them. Built once; queries are const and may run
/// from several threads at once. The points must outlive the index and must not change.

#include <cstddef>
#include <cstdint>
#include <memory>

#include <Eigen/Core>
#include <nanoflann.hpp>

#include "../core/error.hpp"
#include "distance_field.hpp"

namespace geomhair {

/// A k-d tree over #P by 3 row-major points (see the file comment).
class point_index {
 public:
  point_index() = default;
  explicit point_index(const point_rows& points, std::size_t leaf_size = 16) { build(points, leaf_size); }
  point_index(const point_index&) = delete;
  point_index& operator=(const point_index&) = delete;

  /// (Re)builds the tree over `points` (kept by reference).
  void build(const point_rows& points, std::size_t leaf_size = 16) {
    cloud_.points = &points;
    tree_.reset();
    if (points.rows() > 0) tree_ = std::make_unique<tree_type>(3, cloud_, nanoflann::KDTreeSingleIndexAdaptorParams(leaf_size));
  }
  bool empty() const { return !tree_; }
  std::size_t size() const { return cloud_.points ? std::size_t(cloud_.points->rows()) : 0; }

  /// The index of the point nearest q and its squared distance (requires !empty()).
  std::size_t nearest(const Eigen::Vector3d& q, double* squared_distance = nullptr) const {
    if (!tree_) throw error("nearest point of an empty set", "point_index");
    std::size_t index = 0;
    double d2 = 0;
    nanoflann::KNNResultSet<double, std::size_t> result(1);
    result.init(&index, &d2);
    const double query[3] = {q.x(), q.y(), q.z()};
    tree_->findNeighbors(result, query, nanoflann::SearchParams());
    if (squared_distance) *squared_distance = d2;
    return index;
  }

 private:
  struct cloud {
    const point_rows* points = nullptr;
    std::size_t kdtree_get_point_count() const { return points ? std::size_t(points->rows()) : 0; }
    double kdtree_get_pt(std::size_t i, std::size_t d) const { return (*points)(Eigen::Index(i), Eigen::Index(d)); }
    template <class Box>
    bool kdtree_get_bbox(Box&) const {
      return false;
    }
  };
  using tree_type = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, cloud>, cloud, 3, std::size_t>;
  cloud cloud_;
  std::unique_ptr<tree_type> tree_;
};

}  // namespace geomhair
