#pragma once
/// \file aabb_tree.hpp
/// `aabb_tree`: a bounding-volume hierarchy over triangles for closest points and the unsigned
/// distance to a surface, with its gradient.
///
/// Built once (median splits along the longest axis of the triangle centroids, small leaves),
/// then queried from any number of threads at once: the tree is immutable and queries keep
/// their state on the stack. Triangles are copied into leaf order, so a query touches
/// contiguous memory; boxes are stored as floats rounded outwards (half the memory of doubles,
/// still conservative). Closest points on triangles follow Ericson, "Real-Time Collision
/// Detection" §5.1.5, with a fallback for degenerate triangles.
///
/// \code
///   geomhair::aabb_tree tree(V, F);
///   auto hit = tree.closest_point(q);           // hit.point, hit.face, hit.squared_distance
///   Eigen::Vector3d g;
///   double d = tree.unsigned_distance(q, &g);   // g = (q - closest) / d
///   Eigen::VectorXd D; Eigen::MatrixXd G;
///   tree.unsigned_distances(Q, D, &G);          // many queries in parallel
/// \endcode

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "detail/huge_pages.hpp"

namespace geomhair {

/// The closest point of a surface to a query.
struct closest_point_result {
  double squared_distance = std::numeric_limits<double>::infinity();
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d barycentric = Eigen::Vector3d::Zero();  ///< weights of the triangle's corners F.row(face)
  int face = -1;                                          ///< -1 when nothing is within reach
  double distance() const { return std::sqrt(squared_distance); }
};

namespace detail {

// Closest point of triangle (a, b, c) to p; writes barycentric weights (u, v, w) of a, b, c.
inline Eigen::Vector3d closest_point_on_segment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                                const Eigen::Vector3d& b, double& t) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return a + t * ab;
}

inline Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                                 const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                                 Eigen::Vector3d& weights) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {
    weights << 1, 0, 0;
    return a;
  }
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) {
    weights << 0, 1, 0;
    return b;
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) {
    weights << 0, 0, 1;
    return c;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0 && d1 - d3 > 0) {
    const double v = d1 / (d1 - d3);
    weights << 1 - v, v, 0;
    return a + v * ab;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0 && d2 - d6 > 0) {
    const double w = d2 / (d2 - d6);
    weights << 1 - w, 0, w;
    return a + w * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0 && (d4 - d3) + (d5 - d6) > 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    weights << 0, 1 - w, w;
    return b + w * (c - b);
  }
  const double denom = va + vb + vc;
  if (denom > 0 && std::isfinite(denom)) {
    const double v = vb / denom, w = vc / denom;
    weights << 1 - v - w, v, w;
    return a + ab * v + ac * w;
  }
  // Degenerate (collinear or coincident corners): the closest of the three edges.
  double t0, t1, t2;
  const Eigen::Vector3d q0 = closest_point_on_segment(p, a, b, t0);
  const Eigen::Vector3d q1 = closest_point_on_segment(p, b, c, t1);
  const Eigen::Vector3d q2 = closest_point_on_segment(p, c, a, t2);
  const double e0 = (p - q0).squaredNorm(), e1 = (p - q1).squaredNorm(), e2 = (p - q2).squaredNorm();
  if (e0 <= e1 && e0 <= e2) {
    weights << 1 - t0, t0, 0;
    return q0;
  }
  if (e1 <= e2) {
    weights << 0, 1 - t1, t1;
    return q1;
  }
  weights << t2, 0, 1 - t2;
  return q2;
}

inline float round_down(double x) {
  float f = static_cast<float>(x);
  if (double(f) > x) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}
inline float round_up(double x) {
  float f = static_cast<float>(x);
  if (double(f) < x) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

}  // namespace detail

/// A bounding-volume hierarchy over the triangles of a mesh (see the file comment).
class aabb_tree {
 public:
  /// Triangles per leaf at most.
  static constexpr int leaf_size = 4;

  aabb_tree() = default;

  /// \param V  #V by 3 positions (finite)
  /// \param F  #F by 3 triangles
  /// \throw error on non-finite positions or indices outside V
  aabb_tree(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) { build(V, F); }

  std::size_t num_triangles() const { return face_.size(); }
  bool empty() const { return face_.empty(); }

  /// The closest surface point to q among points within sqrt(max_squared_distance). Among
  /// triangles at the same distance the lowest face index wins, so the answer does not depend
  /// on the tree's layout or on the order of queries.
  closest_point_result closest_point(const Eigen::Vector3d& q,
                                     double max_squared_distance = std::numeric_limits<double>::infinity()) const {
    int slot = -1;
    return search(q, max_squared_distance, -1, slot);
  }

  /// Distance from q to the surface; when `gradient` is given, the gradient of the distance,
  /// (q - closest) / distance, or zero exactly on the surface.
  double unsigned_distance(const Eigen::Vector3d& q, Eigen::Vector3d* gradient = nullptr) const {
    const closest_point_result hit = closest_point(q);
    const double d = hit.distance();
    if (gradient)
      *gradient = d > 0 && std::isfinite(d) ? Eigen::Vector3d((q - hit.point) / d) : Eigen::Vector3d::Zero();
    return d;
  }

  /// Closest points of many queries, in parallel.
  /// \param Q  #Q by 3 queries
  /// \param squared_distances  #Q
  /// \param faces  #Q triangle indices
  /// \param points  #Q by 3 closest points
  void closest_points(const Eigen::MatrixXd& Q, Eigen::VectorXd& squared_distances, Eigen::VectorXi& faces,
                      Eigen::MatrixXd& points) const {
    check_queries(Q);
    squared_distances.resize(Q.rows());
    faces.resize(Q.rows());
    points.resize(Q.rows(), 3);
    for_each_query(Q, [&](Eigen::Index r, const closest_point_result& hit) {
      squared_distances[r] = hit.squared_distance;
      faces[r] = hit.face;
      points.row(r) = hit.point.transpose();
    });
  }

  /// Unsigned distances (and gradients, #Q by 3, when `gradients` is given) of many queries.
  void unsigned_distances(const Eigen::MatrixXd& Q, Eigen::VectorXd& distances,
                          Eigen::MatrixXd* gradients = nullptr) const {
    check_queries(Q);
    distances.resize(Q.rows());
    if (gradients) gradients->resize(Q.rows(), 3);
    for_each_query(Q, [&](Eigen::Index r, const closest_point_result& hit) {
      const double d = hit.distance();
      distances[r] = d;
      if (gradients)
        gradients->row(r) = d > 0 && std::isfinite(d) ? Eigen::RowVector3d((Q.row(r) - hit.point.transpose()) / d)
                                                      : Eigen::RowVector3d::Zero();
    });
  }

 private:
  struct node {
    float lo[3], hi[3];
    int first;  // leaf: first triangle slot; inner: index of the right child (left is the next node)
    int count;  // leaf: number of triangles (> 0); inner: 0
  };

  // Tests triangle slot t against the best so far (ties go to the lowest face index).
  void test_triangle(const Eigen::Vector3d& q, int t, closest_point_result& best, int& best_slot) const {
    const double* c = &corners_[9 * std::size_t(t)];
    const Eigen::Map<const Eigen::Vector3d> a(c), b(c + 3), cc(c + 6);
    Eigen::Vector3d w;
    const Eigen::Vector3d p = detail::closest_point_on_triangle(q, a, b, cc, w);
    const double d2 = (p - q).squaredNorm();
    const int f = face_[std::size_t(t)];
    if (d2 < best.squared_distance || (d2 == best.squared_distance && best_slot >= 0 && f < best.face)) {
      best.squared_distance = d2;
      best.point = p;
      best.face = f;
      best.barycentric = w;
      best_slot = t;
    }
  }

  // Nearest-first descent with pruning; `hint` (a triangle slot, or -1) seeds the bound, which
  // prunes most of the tree when queries come in spatial order.
  closest_point_result search(const Eigen::Vector3d& q, double max_squared_distance, int hint, int& best_slot) const {
    closest_point_result best;
    best.squared_distance = max_squared_distance;
    best_slot = -1;
    if (nodes_.empty()) {
      best.squared_distance = std::numeric_limits<double>::infinity();
      return best;
    }
    if (hint >= 0) test_triangle(q, hint, best, best_slot);
    struct entry {
      int node;
      double d2;
    };
    entry stack[128];
    int top = 0;
    stack[top++] = {0, box_distance2(nodes_[0], q)};
    while (top > 0) {
      const entry e = stack[--top];
      if (e.d2 > best.squared_distance) continue;
      const node& n = nodes_[std::size_t(e.node)];
      if (n.count > 0) {
        for (int t = n.first; t < n.first + n.count; ++t) test_triangle(q, t, best, best_slot);
        continue;
      }
      const int left = e.node + 1, right = n.first;
      const double dl = box_distance2(nodes_[std::size_t(left)], q), dr = box_distance2(nodes_[std::size_t(right)], q);
      // Nearer child last, so it is popped first.
      if (dl <= dr) {
        if (dr <= best.squared_distance) stack[top++] = {right, dr};
        if (dl <= best.squared_distance) stack[top++] = {left, dl};
      } else {
        if (dl <= best.squared_distance) stack[top++] = {left, dl};
        if (dr <= best.squared_distance) stack[top++] = {right, dr};
      }
    }
    if (best_slot < 0) return closest_point_result();
    return best;
  }

  // Runs `store(row, hit)` for every query, in parallel. Queries are visited in Morton order of
  // their position in chunks of fixed size, each query seeded with the previous one's triangle:
  // neighbouring queries share tree paths (cache hits) and bounds. Results do not depend on the
  // order (ties are broken by face index), so they are the same with any thread count.
  template <class Store>
  void for_each_query(const Eigen::MatrixXd& Q, Store&& store) const {
    const std::size_t n = std::size_t(Q.rows());
    if (n == 0) return;
    std::vector<std::pair<std::uint64_t, std::uint32_t>> order(n);
    const Eigen::Vector3d lo(nodes_.empty() ? 0.0 : double(nodes_[0].lo[0]),
                             nodes_.empty() ? 0.0 : double(nodes_[0].lo[1]),
                             nodes_.empty() ? 0.0 : double(nodes_[0].lo[2]));
    const Eigen::Vector3d hi(nodes_.empty() ? 1.0 : double(nodes_[0].hi[0]),
                             nodes_.empty() ? 1.0 : double(nodes_[0].hi[1]),
                             nodes_.empty() ? 1.0 : double(nodes_[0].hi[2]));
    const Eigen::Vector3d scale = (hi - lo).cwiseMax(Eigen::Vector3d::Constant(1e-300)).cwiseInverse() * 1023.0;
    parallel_for(
        0, n,
        [&](std::size_t i) {
          std::uint64_t code = 0;
          for (int k = 0; k < 3; ++k) {
            const double x = (Q(Eigen::Index(i), k) - lo[k]) * scale[k];
            const std::uint64_t cell = x <= 0 || !(x == x) ? 0 : (x >= 1023 ? 1023 : std::uint64_t(x));
            for (int b = 0; b < 10; ++b) code |= ((cell >> b) & 1u) << (3 * b + k);
          }
          order[i] = {code, std::uint32_t(i)};
        },
        4096);
    std::sort(order.begin(), order.end());
    const std::size_t chunk = 256;
    parallel_for(0, (n + chunk - 1) / chunk, [&](std::size_t c) {
      int hint = -1;
      for (std::size_t k = c * chunk; k < std::min(n, (c + 1) * chunk); ++k) {
        const Eigen::Index r = Eigen::Index(order[k].second);
        int slot = -1;
        const closest_point_result hit =
            search(Q.row(r).transpose(), std::numeric_limits<double>::infinity(), hint, slot);
        hint = slot;
        store(r, hit);
      }
    });
  }

  static double box_distance2(const node& n, const Eigen::Vector3d& q) {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double lo = n.lo[k], hi = n.hi[k];
      const double d = q[k] < lo ? lo - q[k] : (q[k] > hi ? q[k] - hi : 0.0);
      d2 += d * d;
    }
    return d2;
  }

  static void check_queries(const Eigen::MatrixXd& Q) {
    if (Q.cols() != 3 && Q.rows() > 0) throw error("queries must be #Q by 3", "aabb_tree");
  }

  void build(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
    if (V.cols() != 3 && V.rows() > 0) throw error("V must be #V by 3", "aabb_tree");
    if (F.cols() != 3 && F.rows() > 0) throw error("F must be #F by 3 triangles", "aabb_tree");
    if (F.rows() >= std::numeric_limits<int>::max() / 2) throw error("too many triangles", "aabb_tree");
    if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()))
      throw error("F references a vertex outside V", "aabb_tree");
    if (!V.allFinite()) throw error("V has non-finite coordinates", "aabb_tree");
    const std::size_t nf = std::size_t(F.rows());
    if (nf == 0) return;
    std::vector<item> items;
    detail::resize_huge(items, nf);
    for (std::size_t f = 0; f < nf; ++f) {
      item& it = items[f];
      it.face = int(f);
      for (int k = 0; k < 3; ++k)
        it.c[k] =
            float((V(F(Eigen::Index(f), 0), k) + V(F(Eigen::Index(f), 1), k) + V(F(Eigen::Index(f), 2), k)) / 3.0);
    }
    nodes_.reserve(2 * (nf / leaf_size + 1));
    detail::advise_huge_pages(nodes_.data(), nodes_.capacity() * sizeof(node));
    build_node(V, F, items, 0, int(nf));
    std::vector<int> order(nf);
    for (std::size_t i = 0; i < nf; ++i) order[i] = items[i].face;
    // Triangles in leaf order.
    detail::resize_huge(corners_, 9 * nf);
    detail::resize_huge(face_, nf);
    for (std::size_t slot = 0; slot < nf; ++slot) {
      const int f = order[slot];
      face_[slot] = f;
      for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 3; ++k) corners_[9 * slot + std::size_t(3 * c + k)] = V(F(f, c), k);
    }
  }

  // Appends the node of triangles order[begin, end) and its subtree in depth-first order (the
  // left child follows its parent); median splits keep the depth at about log2(#F). Boxes are
  // made bottom-up: a leaf bounds its triangles, an inner node its two children.
  // A triangle's centroid next to its index, so that splitting sorts contiguous memory.
  struct item {
    float c[3];
    int face;
  };

  int build_node(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, std::vector<item>& items, int begin, int end) {
    const int index = int(nodes_.size());
    nodes_.push_back(node{});
    const int count = end - begin;
    if (count <= leaf_size) {
      double lo[3] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                      std::numeric_limits<double>::infinity()};
      double hi[3] = {-lo[0], -lo[1], -lo[2]};
      for (int i = begin; i < end; ++i)
        for (int c = 0; c < 3; ++c)
          for (int k = 0; k < 3; ++k) {
            const double x = V(F(items[std::size_t(i)].face, c), k);
            lo[k] = std::min(lo[k], x);
            hi[k] = std::max(hi[k], x);
          }
      node& n = nodes_[std::size_t(index)];
      for (int k = 0; k < 3; ++k) {
        n.lo[k] = detail::round_down(lo[k]);
        n.hi[k] = detail::round_up(hi[k]);
      }
      n.first = begin;
      n.count = count;
      return index;
    }
    float clo[3] = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
                    std::numeric_limits<float>::infinity()};
    float chi[3] = {-clo[0], -clo[1], -clo[2]};
    for (int i = begin; i < end; ++i) {
      const float* c = items[std::size_t(i)].c;
      for (int k = 0; k < 3; ++k) {
        clo[k] = std::min(clo[k], c[k]);
        chi[k] = std::max(chi[k], c[k]);
      }
    }
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (chi[k] - clo[k] > chi[axis] - clo[axis]) axis = k;
    const int mid = begin + count / 2;
    std::nth_element(items.begin() + begin, items.begin() + mid, items.begin() + end,
                     [axis](const item& a, const item& b) {
                       return a.c[axis] != b.c[axis] ? a.c[axis] < b.c[axis] : a.face < b.face;
                     });
    const int left = build_node(V, F, items, begin, mid);
    const int right = build_node(V, F, items, mid, end);
    node& n = nodes_[std::size_t(index)];
    const node &l = nodes_[std::size_t(left)], &r = nodes_[std::size_t(right)];
    for (int k = 0; k < 3; ++k) {
      n.lo[k] = std::min(l.lo[k], r.lo[k]);
      n.hi[k] = std::max(l.hi[k], r.hi[k]);
    }
    n.first = right;
    n.count = 0;
    return index;
  }

  std::vector<node> nodes_;
  std::vector<double> corners_;  // 9 per triangle slot: a, b, c
  std::vector<int> face_;        // triangle slot -> face index in F
};

}  // namespace geomhair
