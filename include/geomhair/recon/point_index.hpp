#pragma once
/// \file point_index.hpp
/// Nearest-point queries on a fixed point set (a nanoflann k-d tree over row-major points), as
/// the orientation and coverage losses use them. Built once; queries are const and may run
/// from several threads at once. The points must outlive the index and must not change.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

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
    if (points.rows() > 0)
      tree_ = std::make_unique<tree_type>(3, cloud_, nanoflann::KDTreeSingleIndexAdaptorParams(leaf_size));
  }
  bool empty() const { return !tree_; }
  std::size_t size() const { return cloud_.points ? std::size_t(cloud_.points->rows()) : 0; }

  /// The nearest point to q among those closer than sqrt(bound2) (a hint: the distance to any
  /// point known to be near); false when there is none.
  bool nearest_within(const Eigen::Vector3d& q, double bound2, std::size_t& index, double& squared_distance) const {
    if (!tree_) throw error("nearest point of an empty set", "point_index");
    bounded_result result(bound2);
    const double query[3] = {q.x(), q.y(), q.z()};
    tree_->findNeighbors(result, query, nanoflann::SearchParams());
    if (!result.found) return false;
    index = result.index;
    squared_distance = result.best;
    return true;
  }

  /// Every point closer than sqrt(radius2) to q as (index, squared distance), in no order.
  void within(const Eigen::Vector3d& q, double radius2, std::vector<std::pair<std::size_t, double>>& out) const {
    if (!tree_) throw error("points near a query in an empty set", "point_index");
    nanoflann::RadiusResultSet<double, std::size_t> result(radius2, out);
    const double query[3] = {q.x(), q.y(), q.z()};
    tree_->findNeighbors(result, query, nanoflann::SearchParams());
  }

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
  // nanoflann's result-set concept with a starting bound (it prunes from the first node on).
  struct bounded_result {
    double best;
    std::size_t index = 0;
    bool found = false;
    explicit bounded_result(double bound2) : best(bound2) {}
    bool full() const { return true; }
    double worstDist() const { return best; }
    bool addPoint(double dist, std::size_t i) {
      if (dist < best) {
        best = dist;
        index = i;
        found = true;
      }
      return true;
    }
  };
  struct cloud {
    const point_rows* points = nullptr;
    std::size_t kdtree_get_point_count() const { return points ? std::size_t(points->rows()) : 0; }
    double kdtree_get_pt(std::size_t i, std::size_t d) const { return (*points)(Eigen::Index(i), Eigen::Index(d)); }
    template <class Box>
    bool kdtree_get_bbox(Box&) const {
      return false;
    }
  };
  using tree_type =
      nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, cloud>, cloud, 3, std::size_t>;
  cloud cloud_;
  std::unique_ptr<tree_type> tree_;
};

}  // namespace geomhair
