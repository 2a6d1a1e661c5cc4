#pragma once
/// \file union_find.hpp
/// Disjoint sets over the indices 0 .. n-1 (union by lowest index, path halving), used for mesh
/// components, skeleton graphs and scan meshes.
///
/// The root of a set is always its lowest member, so roots and labels depend only on which
/// elements were joined, not on the order of the joins: results are canonical.

#include <cstddef>
#include <numeric>
#include <type_traits>
#include <utility>
#include <vector>

namespace geomhair {

/// \tparam Index  the element type (std::size_t by default; std::uint32_t or int halve the
///                memory of large sets)
template <class Index = std::size_t>
class union_find {
  static_assert(std::is_integral_v<Index>, "union_find needs an integral index type");

 public:
  explicit union_find(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), Index(0)); }

  std::size_t size() const { return parent_.size(); }

  /// The lowest member of x's set.
  Index find(Index x) {
    while (parent_[std::size_t(x)] != x) x = parent_[std::size_t(x)] = parent_[std::size_t(parent_[std::size_t(x)])];
    return x;
  }

  /// Joins the sets of a and b; false when they were one set already.
  bool unite(Index a, Index b) {
    a = find(a);
    b = find(b);
    if (a == b) return false;
    if (a < b) std::swap(a, b);
    parent_[std::size_t(a)] = b;
    return true;
  }

  /// Labels 0, 1, ... in order of each set's lowest member; returns the number of sets.
  std::size_t labels(std::vector<int>& out) {
    out.assign(parent_.size(), -1);
    std::vector<int> label_of_root(parent_.size(), -1);
    int next = 0;
    for (std::size_t i = 0; i < parent_.size(); ++i) {
      const std::size_t r = std::size_t(find(Index(i)));
      if (label_of_root[r] < 0) label_of_root[r] = next++;
      out[i] = label_of_root[r];
    }
    return std::size_t(next);
  }

 private:
  std::vector<Index> parent_;
};

}  // namespace geomhair
