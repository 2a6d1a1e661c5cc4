#pragma once
/// \file strand_set.hpp
/// A set of hair strands: polylines stored contiguously, root to tip, with optional per-point
/// thickness, transparency and colour and an optional per-strand root UV.
///
/// The layout is the one every hair file format uses (points of strand 0, then strand 1, ...,
/// plus a count per strand), so readers and writers copy arrays instead of building nested
/// vectors, and algorithms index a strand's points through `offsets()`.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"

namespace geomhair {

/// Hair strands, root to tip.
///
/// Invariants (checked by `validate()`): `points` is #P by 3 with #P = sum of `counts`;
/// `thickness` and `transparency` are empty or #P long; `colors` is empty or #P by 3 (RGB in
/// [0, 1]); `root_uv` is empty or #S by 2. A strand may have zero points (some file formats hold
/// such strands); algorithms that need a direction skip strands with fewer than two points.
struct strand_set {
  Eigen::MatrixXd points;        ///< #P by 3 point positions, strand after strand, root first
  std::vector<int> counts;       ///< #S points of each strand
  Eigen::VectorXd thickness;     ///< #P per-point thickness (diameter, same units as points) or empty
  Eigen::VectorXd transparency;  ///< #P per-point transparency in [0, 1] or empty
  Eigen::MatrixXd colors;        ///< #P by 3 per-point RGB in [0, 1] or empty
  Eigen::MatrixXd root_uv;       ///< #S by 2 scalp UV of each root or empty

  /// Axis pointing up in the file's frame: 'y', 'z', or 0 when the source did not say.
  char up_axis = 0;
  /// Metres per unit of `points` as declared by the source (0 when it did not say).
  double meters_per_unit = 0;

  std::size_t num_strands() const { return counts.size(); }
  std::size_t num_points() const { return static_cast<std::size_t>(points.rows()); }
  bool empty() const { return counts.empty(); }

  /// #S + 1 offsets: strand s owns points [offsets[s], offsets[s + 1]).
  std::vector<std::size_t> offsets() const {
    std::vector<std::size_t> o(counts.size() + 1, 0);
    for (std::size_t s = 0; s < counts.size(); ++s) o[s + 1] = o[s] + static_cast<std::size_t>(counts[s]);
    return o;
  }

  /// True when every strand has the same number of points (`count` receives it; 0 for no strands).
  bool is_uniform(int* count = nullptr) const {
    const int first = counts.empty() ? 0 : counts.front();
    for (int c : counts)
      if (c != first) return false;
    if (count) *count = first;
    return true;
  }

  /// Throws `error` (naming `where`) unless the invariants hold and every value is finite.
  void validate(const std::string& where = "strand set") const {
    std::size_t total = 0;
    for (std::size_t s = 0; s < counts.size(); ++s) {
      if (counts[s] < 0) throw error("strand " + std::to_string(s) + " has a negative point count", where);
      total += static_cast<std::size_t>(counts[s]);
    }
    if (points.cols() != 3 && points.rows() != 0) throw error("points must have 3 columns", where);
    if (static_cast<std::size_t>(points.rows()) != total)
      throw error("the strand point counts sum to " + std::to_string(total) + " but there are " +
                      std::to_string(points.rows()) + " points",
                  where);
    const auto n = points.rows();
    if (thickness.size() != 0 && thickness.size() != n) throw error("thickness must have one value per point", where);
    if (transparency.size() != 0 && transparency.size() != n)
      throw error("transparency must have one value per point", where);
    if (colors.size() != 0 && (colors.rows() != n || colors.cols() != 3)) throw error("colors must be #P by 3", where);
    if (root_uv.size() != 0 && (root_uv.rows() != static_cast<Eigen::Index>(counts.size()) || root_uv.cols() != 2))
      throw error("root_uv must be #S by 2", where);
    for (Eigen::Index i = 0; i < n; ++i)
      if (!points.row(i).allFinite()) throw error("point " + std::to_string(i) + " is not finite", where);
    if (!thickness.allFinite() || !transparency.allFinite() || !colors.allFinite() || !root_uv.allFinite())
      throw error("a per-point or per-strand attribute is not finite", where);
  }
};

/// Strands from a list of #S polylines (each #points by 3); no attributes.
inline strand_set make_strand_set(const std::vector<Eigen::MatrixXd>& polylines) {
  strand_set set;
  Eigen::Index total = 0;
  for (const auto& p : polylines) total += p.rows();
  set.points.resize(total, 3);
  Eigen::Index row = 0;
  for (const auto& p : polylines) {
    if (p.rows() > 0 && p.cols() != 3) throw error("make_strand_set: every polyline must be #points by 3");
    if (p.rows() > 0) set.points.middleRows(row, p.rows()) = p;
    row += p.rows();
    set.counts.push_back(static_cast<int>(p.rows()));
  }
  return set;
}

/// The points of strand `s` as a #count by 3 matrix (a copy).
inline Eigen::MatrixXd strand_points(const strand_set& set, std::size_t s) {
  std::size_t first = 0;
  for (std::size_t i = 0; i < s; ++i) first += static_cast<std::size_t>(set.counts[i]);
  return set.points.middleRows(static_cast<Eigen::Index>(first), set.counts.at(s));
}

/// A new set holding the strands listed in `which` (in that order), with their attributes.
inline strand_set select_strands(const strand_set& set, const std::vector<std::size_t>& which) {
  const auto offsets = set.offsets();
  strand_set out;
  out.up_axis = set.up_axis;
  out.meters_per_unit = set.meters_per_unit;
  Eigen::Index total = 0;
  for (std::size_t s : which) {
    if (s >= set.num_strands()) throw error("select_strands: strand index " + std::to_string(s) + " out of range");
    total += set.counts[s];
  }
  out.points.resize(total, 3);
  if (set.thickness.size()) out.thickness.resize(total);
  if (set.transparency.size()) out.transparency.resize(total);
  if (set.colors.size()) out.colors.resize(total, 3);
  if (set.root_uv.size()) out.root_uv.resize(static_cast<Eigen::Index>(which.size()), 2);
  Eigen::Index row = 0;
  for (std::size_t k = 0; k < which.size(); ++k) {
    const std::size_t s = which[k];
    const auto first = static_cast<Eigen::Index>(offsets[s]);
    const Eigen::Index n = set.counts[s];
    out.points.middleRows(row, n) = set.points.middleRows(first, n);
    if (set.thickness.size()) out.thickness.segment(row, n) = set.thickness.segment(first, n);
    if (set.transparency.size()) out.transparency.segment(row, n) = set.transparency.segment(first, n);
    if (set.colors.size()) out.colors.middleRows(row, n) = set.colors.middleRows(first, n);
    if (set.root_uv.size())
      out.root_uv.row(static_cast<Eigen::Index>(k)) = set.root_uv.row(static_cast<Eigen::Index>(s));
    out.counts.push_back(set.counts[s]);
    row += n;
  }
  return out;
}

/// Appends the strands of `other` to `set`. Attributes present in only one of the two are
/// dropped (a partly missing attribute has no meaning).
inline void append_strands(strand_set& set, const strand_set& other) {
  const Eigen::Index n = set.points.rows(), m = other.points.rows();
  const bool thickness = (set.thickness.size() || n == 0) && (other.thickness.size() || m == 0) &&
                         (set.thickness.size() || other.thickness.size());
  const bool transparency = (set.transparency.size() || n == 0) && (other.transparency.size() || m == 0) &&
                            (set.transparency.size() || other.transparency.size());
  const bool colors =
      (set.colors.size() || n == 0) && (other.colors.size() || m == 0) && (set.colors.size() || other.colors.size());
  const bool uv = (set.root_uv.size() || set.counts.empty()) && (other.root_uv.size() || other.counts.empty()) &&
                  (set.root_uv.size() || other.root_uv.size());
  Eigen::MatrixXd points(n + m, 3);
  if (n) points.topRows(n) = set.points;
  if (m) points.bottomRows(m) = other.points;
  set.points = std::move(points);
  auto join_vector = [&](Eigen::VectorXd& a, const Eigen::VectorXd& b, bool keep) {
    if (!keep) {
      a.resize(0);
      return;
    }
    Eigen::VectorXd c(n + m);
    if (n) c.head(n) = a;
    if (m) c.tail(m) = b;
    a = std::move(c);
  };
  join_vector(set.thickness, other.thickness, thickness);
  join_vector(set.transparency, other.transparency, transparency);
  if (colors) {
    Eigen::MatrixXd c(n + m, 3);
    if (n) c.topRows(n) = set.colors;
    if (m) c.bottomRows(m) = other.colors;
    set.colors = std::move(c);
  } else {
    set.colors.resize(0, 0);
  }
  const auto s0 = static_cast<Eigen::Index>(set.counts.size()), s1 = static_cast<Eigen::Index>(other.counts.size());
  if (uv) {
    Eigen::MatrixXd c(s0 + s1, 2);
    if (s0) c.topRows(s0) = set.root_uv;
    if (s1) c.bottomRows(s1) = other.root_uv;
    set.root_uv = std::move(c);
  } else {
    set.root_uv.resize(0, 0);
  }
  set.counts.insert(set.counts.end(), other.counts.begin(), other.counts.end());
}

/// Axis-aligned bounding box of all points (`lo` = `hi` = 0 for an empty set).
inline void strand_bounding_box(const strand_set& set, Eigen::Vector3d& lo, Eigen::Vector3d& hi) {
  if (set.points.rows() == 0) {
    lo.setZero();
    hi.setZero();
    return;
  }
  lo = set.points.colwise().minCoeff().transpose();
  hi = set.points.colwise().maxCoeff().transpose();
}

}  // namespace geomhair
