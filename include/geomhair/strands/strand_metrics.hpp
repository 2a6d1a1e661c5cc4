#pragma once
/// \file strand_metrics.hpp
/// Precision, recall, F1 and strand consistency of predicted strands against ground truth, as
/// in the hair reconstruction literature (semantics of hair-gs `loss/metrics.py`).
///
/// Both sets become oriented points: every segment start (all points of a strand but the last)
/// with the unit direction to the next point (zero-length segments are skipped). At a threshold
/// (d, theta), a predicted point is matched when some ground-truth point lies within distance
/// d (strictly closer) and their directions agree: dot >= cos(theta), or |dot| >= cos(theta)
/// when `bidirectional`. Precision is the share of matched predicted points, recall the share
/// of ground-truth points matched the other way, F1 their harmonic mean (0 when both are 0).
/// Strand consistency (computed on the recall side, as hair-gs does): for every ground-truth
/// strand, the largest share of its points that match points of one single predicted strand;
/// averaged over ground-truth strands.
///
/// Neighbours come from nanoflann k-d trees (float32 coordinates). The precision pass and,
/// without strand consistency, the recall pass stop a query as soon as every threshold is
/// matched and shrink the search radius to the largest threshold still open, so typical
/// queries touch only a few points. Results are integer counts: the same with any thread count.
///
/// Stray figures (directions ignored): `far_points` is the share of predicted strand points
/// (every point) lying farther than `far_mm` from every ground-truth strand point,
/// `stray_strands` the share of predicted strands with at least one such point, and
/// `stray_roots` the share of predicted roots (first points) farther than `root_mm` from every
/// ground-truth root. F1 forgives a burst of spikes; these do not.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nanoflann.hpp>

#include "../core/error.hpp"
#include "../core/json.hpp"
#include "../core/math.hpp"
#include "../core/parallel.hpp"
#include "../core/progress.hpp"
#include "../core/stopwatch.hpp"
#include "strand_set.hpp"

namespace geomhair {

/// One evaluation threshold, in millimetres and degrees.
struct metric_threshold {
  double mm = 2;
  double degrees = 20;
};

/// The thresholds of the literature: (2 mm, 20°), (3 mm, 30°), (4 mm, 40°), (4 mm, 90°).
inline std::vector<metric_threshold> default_metric_thresholds() { return {{2, 20}, {3, 30}, {4, 40}, {4, 90}}; }

/// Options of `evaluate_strands`.
struct strand_metrics_options {
  std::vector<metric_threshold> thresholds = default_metric_thresholds();
  /// Millimetres per unit of the strand coordinates (1000: metres; 1: millimetres).
  double mm_per_unit = 1000;
  /// Compare directions up to sign (for strands whose root-to-tip order is unknown).
  bool bidirectional = false;
  /// Compute strand consistency (a full neighbour enumeration on the recall side).
  bool strand_consistency = true;
  /// Ground-truth strands the consistency is averaged over: all of them (0) or at most this
  /// many, evenly spaced in file order (every point of a chosen strand counts). Consistency
  /// needs every neighbour of every point (hundreds within 4 mm in dense hair), so a sample
  /// keeps large evaluations fast; the default takes all strands of sets up to 1000 strands.
  std::size_t consistency_strands = 1000;
  /// Distance (mm) beyond which a predicted point counts as far from the truth.
  double far_mm = 10;
  /// Distance (mm) beyond which a predicted root counts as far from every true root.
  double root_mm = 15;
};

/// The metrics at one threshold.
struct threshold_metrics {
  metric_threshold threshold;
  double precision = 0, recall = 0, f1 = 0;
  double strand_consistency = 0;  ///< NaN when not computed
};

/// The result of `evaluate_strands`.
struct strand_metrics {
  std::vector<threshold_metrics> thresholds;
  std::size_t predicted_points = 0, ground_truth_points = 0;  ///< oriented points compared
  std::size_t consistency_strands = 0;                        ///< ground-truth strands strand consistency averages over
  bool bidirectional = false;
  double far_mm = 10, root_mm = 15;  ///< thresholds of the stray figures
  double far_points = 0;             ///< share of predicted points > far_mm from every true point
  double stray_strands = 0;          ///< share of predicted strands with a point > far_mm from every true point
  double stray_roots = 0;            ///< share of predicted roots > root_mm from every true root
  double seconds = 0;                ///< wall time of the evaluation

  /// {"thresholds": [{"mm", "deg", "precision", "recall", "f1", "strand_consistency"}, ...], ...}
  json to_json() const {
    json j = json::object();
    json list = json::array();
    for (const auto& t : thresholds) {
      json e = json::object();
      e["mm"] = t.threshold.mm;
      e["deg"] = t.threshold.degrees;
      e["precision"] = t.precision;
      e["recall"] = t.recall;
      e["f1"] = t.f1;
      if (std::isfinite(t.strand_consistency)) e["strand_consistency"] = t.strand_consistency;
      list.push_back(e);
    }
    j["thresholds"] = list;
    j["bidirectional"] = bidirectional;
    j["predicted_points"] = predicted_points;
    j["ground_truth_points"] = ground_truth_points;
    j["consistency_strands"] = consistency_strands;
    // Named after the default thresholds (the contract of issue 12); the thresholds used are
    // recorded beside them.
    j["far_points_10mm"] = far_points;
    j["stray_strands_10mm"] = stray_strands;
    j["stray_roots_15mm"] = stray_roots;
    j["far_mm"] = far_mm;
    j["root_mm"] = root_mm;
    j["seconds"] = seconds;
    return j;
  }
};

namespace detail {

/// Oriented segment starts of a strand set, float32, contiguous.
struct oriented_cloud {
  std::vector<float> points;      // 3 per point
  std::vector<float> directions;  // 3 per point, unit
  std::vector<std::uint32_t> strand;
  std::size_t strands = 0;

  std::size_t size() const { return strand.size(); }
  // nanoflann dataset concept
  std::size_t kdtree_get_point_count() const { return strand.size(); }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return points[3 * i + d]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

/// The oriented points of `set` in strand order.
inline oriented_cloud make_cloud(const strand_set& set) {
  oriented_cloud c;
  c.strands = set.num_strands();
  std::size_t n = 0;
  for (int count : set.counts) n += count > 1 ? std::size_t(count - 1) : 0;
  c.points.reserve(3 * n);
  c.directions.reserve(3 * n);
  c.strand.reserve(n);
  const Eigen::Index rows = set.points.rows();
  const double* x = set.points.data();  // column-major: x column, then y, then z
  Eigen::Index row = 0;
  for (std::size_t s = 0; s < set.num_strands(); ++s) {
    const int count = set.counts[s];
    for (Eigen::Index i = row; i + 1 < row + count; ++i) {
      const double p[3] = {x[i], x[rows + i], x[2 * rows + i]};
      const double d[3] = {x[i + 1] - p[0], x[rows + i + 1] - p[1], x[2 * rows + i + 1] - p[2]};
      const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      if (!(len > 0)) continue;
      for (int k = 0; k < 3; ++k) {
        c.points.push_back(float(p[k]));
        c.directions.push_back(float(d[k] / len));
      }
      c.strand.push_back(std::uint32_t(s));
    }
    row += count;
  }
  return c;
}

/// A cloud reordered along a Morton curve for the k-d tree (so the points of a leaf are
/// neighbours in memory too), with the maps between the two orders. Strand-order indices stay
/// meaningful for hints: point i + 1 follows point i on its strand.
struct spatial_cloud {
  oriented_cloud sorted;
  std::vector<std::uint32_t> to_sorted;    // strand order -> sorted
  std::vector<std::uint32_t> from_sorted;  // sorted -> strand order
};

inline std::uint64_t spread_bits(std::uint64_t v) {
  // 16 bits to every third of 48 bits.
  v &= 0xffff;
  v = (v | v << 16) & 0x0000ff0000ffull;
  v = (v | v << 8) & 0x00f00f00f00full;
  v = (v | v << 4) & 0x0c30c30c30c3ull;
  v = (v | v << 2) & 0x249249249249ull;
  return v;
}

inline spatial_cloud make_spatial(const oriented_cloud& c) {
  spatial_cloud s;
  const std::size_t n = c.size();
  s.sorted.strands = c.strands;
  if (n == 0) return s;
  float lo[3], hi[3];
  for (int k = 0; k < 3; ++k) lo[k] = hi[k] = c.points[std::size_t(k)];
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], c.points[3 * i + std::size_t(k)]);
      hi[k] = std::max(hi[k], c.points[3 * i + std::size_t(k)]);
    }
  float scale = 0;
  for (int k = 0; k < 3; ++k) scale = std::max(scale, hi[k] - lo[k]);
  // 16 bits per axis: cells of about 6 micrometres for a head-sized cloud.
  const double q = scale > 0 ? 65535.0 / double(scale) : 0.0;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keys(n), scratch(n);
  parallel_for(
      0, n,
      [&](std::size_t i) {
        std::uint64_t key = 0;
        for (int k = 0; k < 3; ++k) {
          const auto cell = std::uint64_t(std::min(65535.0, double(c.points[3 * i + std::size_t(k)] - lo[k]) * q));
          key |= spread_bits(cell) << k;
        }
        keys[i] = {key, std::uint32_t(i)};
      },
      1 << 14);
  // LSD radix sort on 16-bit digits of the 48-bit keys: stable, linear, deterministic.
  for (int pass = 0; pass < 3; ++pass) {
    std::vector<std::size_t> bucket(65537, 0);
    const int shift = 16 * pass;
    for (const auto& k : keys) ++bucket[((k.first >> shift) & 0xffff) + 1];
    for (std::size_t b = 0; b < 65536; ++b) bucket[b + 1] += bucket[b];
    for (const auto& k : keys) scratch[bucket[(k.first >> shift) & 0xffff]++] = k;
    keys.swap(scratch);
  }
  s.to_sorted.resize(n);
  s.from_sorted.resize(n);
  s.sorted.points.resize(3 * n);
  s.sorted.directions.resize(3 * n);
  s.sorted.strand.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    const std::uint32_t i = keys[j].second;
    s.from_sorted[j] = i;
    s.to_sorted[i] = std::uint32_t(j);
    for (int k = 0; k < 3; ++k) {
      s.sorted.points[3 * j + std::size_t(k)] = c.points[3 * std::size_t(i) + std::size_t(k)];
      s.sorted.directions[3 * j + std::size_t(k)] = c.directions[3 * std::size_t(i) + std::size_t(k)];
    }
    s.sorted.strand[j] = c.strand[i];
  }
  return s;
}

using kd_tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, oriented_cloud, float>,
                                                    oriented_cloud, 3, std::uint32_t>;

/// Thresholds as squared distances (set units) and cosines; index k is the caller's threshold k.
struct prepared_thresholds {
  std::vector<float> radius2;
  std::vector<float> cosine;
  float max_radius2 = 0;
};

/// nanoflann result set that records, per threshold, whether a match exists; stops once all
/// thresholds match and narrows the radius to the largest one still open.
class match_result_set {
 public:
  using DistanceType = float;
  using IndexType = std::uint32_t;

  match_result_set(const prepared_thresholds& t, const oriented_cloud& target, const float* direction,
                   bool bidirectional)
      : t_(t), target_(target), dir_(direction), bidirectional_(bidirectional), worst_(t.max_radius2) {}

  bool full() const { return true; }
  float worstDist() const { return worst_; }
  /// Tests one target point (sorted index); false once every threshold is matched (nanoflann
  /// then stops).
  bool addPoint(float dist2, std::uint32_t index) {
    const float* d = &target_.directions[3 * std::size_t(index)];
    float dot = dir_[0] * d[0] + dir_[1] * d[1] + dir_[2] * d[2];
    if (bidirectional_) dot = std::abs(dot);
    bool changed = false;
    for (std::size_t k = 0; k < t_.radius2.size(); ++k) {
      if (!(mask_ & (1u << k)) && dist2 < t_.radius2[k] && dot >= t_.cosine[k]) {
        mask_ |= 1u << k;
        match_[k] = index;
        changed = true;
      }
    }
    if (changed) {
      if (mask_ == all()) return false;
      worst_ = 0;
      for (std::size_t k = 0; k < t_.radius2.size(); ++k)
        if (!(mask_ & (1u << k))) worst_ = std::max(worst_, t_.radius2[k]);
    }
    return true;
  }
  /// Tests target point `index` (sorted) before the tree search.
  void try_point(const float* query, std::uint32_t index) {
    const float* p = &target_.points[3 * std::size_t(index)];
    const float dx = query[0] - p[0], dy = query[1] - p[1], dz = query[2] - p[2];
    const float dist2 = dx * dx + dy * dy + dz * dz;
    if (dist2 < worst_) addPoint(dist2, index);
  }
  std::uint32_t mask() const { return mask_; }
  bool done() const { return mask_ == all(); }
  /// The target point (sorted index) that matched threshold k (valid when bit k of `mask()` is set).
  std::uint32_t match(std::size_t k) const { return match_[k]; }

 private:
  std::uint32_t all() const { return t_.radius2.size() >= 32 ? 0xffffffffu : (1u << t_.radius2.size()) - 1; }
  const prepared_thresholds& t_;
  const oriented_cloud& target_;
  const float* dir_;
  bool bidirectional_;
  float worst_;
  std::uint32_t mask_ = 0;
  std::array<std::uint32_t, 32> match_{};
};

/// Per-thread scratch of the consistency pass: for the current query point, the target strands
/// matched and their threshold masks, gathered without sorting (`seen` marks strands by query).
struct strand_marks {
  std::vector<std::uint32_t> seen;  // per target strand: last query point (+1) that touched it
  std::vector<std::uint32_t> mask;  // per target strand: thresholds matched for that query point
  std::vector<std::uint32_t> list;  // target strands touched by the current query point
  std::uint32_t query = 0;
  explicit strand_marks(std::size_t strands) : seen(strands, 0), mask(strands, 0) {}
};

/// nanoflann result set that records, for one query point, which target strands have a point
/// matching it at each threshold.
class enumerate_result_set {
 public:
  using DistanceType = float;
  using IndexType = std::uint32_t;

  enumerate_result_set(const prepared_thresholds& t, const oriented_cloud& target, const float* direction,
                       bool bidirectional, strand_marks& marks)
      : t_(t), target_(target), dir_(direction), bidirectional_(bidirectional), marks_(marks) {
    marks_.list.clear();
    ++marks_.query;
  }
  bool full() const { return true; }
  float worstDist() const { return t_.max_radius2; }
  bool addPoint(float dist2, std::uint32_t index) {
    const float* d = &target_.directions[3 * std::size_t(index)];
    float dot = dir_[0] * d[0] + dir_[1] * d[1] + dir_[2] * d[2];
    if (bidirectional_) dot = std::abs(dot);
    std::uint32_t m = 0;
    for (std::size_t k = 0; k < t_.radius2.size(); ++k)
      if (dist2 < t_.radius2[k] && dot >= t_.cosine[k]) m |= 1u << k;
    if (m) {
      const std::uint32_t s = target_.strand[index];
      if (marks_.seen[s] != marks_.query) {
        marks_.seen[s] = marks_.query;
        marks_.mask[s] = m;
        marks_.list.push_back(s);
      } else {
        marks_.mask[s] |= m;
      }
      mask_ |= m;
    }
    return true;
  }
  std::uint32_t mask() const { return mask_; }

 private:
  const prepared_thresholds& t_;
  const oriented_cloud& target_;
  const float* dir_;
  bool bidirectional_;
  strand_marks& marks_;
  std::uint32_t mask_ = 0;
};

/// Matched counts of `query` points (strand order) against `target`, per threshold.
inline std::vector<std::uint64_t> count_matches(const oriented_cloud& query, const spatial_cloud& target,
                                                const kd_tree& tree, const prepared_thresholds& t, bool bidirectional,
                                                const progress_callback& progress, const char* stage) {
  const std::size_t K = t.radius2.size();
  const std::size_t chunk = 1 << 12;
  std::vector<std::uint64_t> total(K, 0);
  const std::size_t n = query.size();
  const auto target_size = std::uint32_t(target.sorted.size());
  // Batches of chunks, so progress is reported from this thread between parallel loops.
  const std::size_t batch = chunk * 64;
  for (std::size_t lo = 0; lo < n; lo += batch) {
    const std::size_t hi = std::min(n, lo + batch);
    auto partial = parallel_reduce(
        lo, hi, chunk, std::vector<std::uint64_t>(K, 0),
        [&](std::size_t a, std::size_t b) {
          std::vector<std::uint64_t> c(K, 0);
          // Strands are coherent: the target points next (along their strands) to those that
          // matched the previous point of this query strand usually match this point too.
          // Trying them first answers most queries without the tree; the tree search then
          // covers only the thresholds still open, within the largest of their radii.
          std::array<std::uint32_t, 32> hint{};
          std::uint32_t hint_mask = 0;
          for (std::size_t i = a; i < b; ++i) {
            const float* q = &query.points[3 * i];
            match_result_set result(t, target.sorted, &query.directions[3 * i], bidirectional);
            if (i > a && query.strand[i] == query.strand[i - 1]) {
              std::uint32_t tried = 0xffffffffu;
              for (std::size_t k = 0; k < K && !result.done(); ++k) {
                if (!(hint_mask & (1u << k)) || hint[k] == tried) continue;
                tried = hint[k];
                const std::uint32_t lo_j = hint[k] >= 1 ? hint[k] - 1 : 0, hi_j = std::min(target_size, hint[k] + 3);
                for (std::uint32_t j = lo_j; j < hi_j && !result.done(); ++j) result.try_point(q, target.to_sorted[j]);
              }
            }
            if (!result.done()) tree.findNeighbors(result, q, nanoflann::SearchParams(32, 0, false));
            hint_mask = result.mask();
            for (std::size_t k = 0; k < K; ++k)
              if (hint_mask & (1u << k)) hint[k] = target.from_sorted[result.match(k)];
            for (std::size_t k = 0; k < K; ++k) c[k] += (hint_mask >> k) & 1u;
          }
          return c;
        },
        [](std::vector<std::uint64_t> acc, std::vector<std::uint64_t> piece) {
          for (std::size_t k = 0; k < acc.size(); ++k) acc[k] += piece[k];
          return acc;
        });
    for (std::size_t k = 0; k < K; ++k) total[k] += partial[k];
    report_progress(progress, stage, hi, n);
  }
  return total;
}

/// The strand consistency sums per threshold over the query strands listed in `strands` (all
/// points of those strands), and how many of them have points.
inline void count_matches_with_consistency(const oriented_cloud& query, const spatial_cloud& target,
                                           const kd_tree& tree, const prepared_thresholds& t, bool bidirectional,
                                           const std::vector<std::uint32_t>& strands, std::vector<double>& consistency,
                                           std::size_t& strands_with_points, const progress_callback& progress) {
  const std::size_t K = t.radius2.size();
  // The points of one query strand are contiguous in the cloud.
  std::vector<std::size_t> first(query.strands + 1, 0);
  for (std::size_t i = 0; i < query.size(); ++i) ++first[query.strand[i] + 1];
  for (std::size_t s = 0; s < query.strands; ++s) first[s + 1] += first[s];
  struct piece {
    std::vector<double> consistency;
    std::size_t strands = 0;
  };
  const std::size_t S = strands.size();
  const std::size_t chunk = 32;
  const std::size_t batch = chunk * 32;
  consistency.assign(K, 0.0);
  strands_with_points = 0;
  for (std::size_t lo = 0; lo < S; lo += batch) {
    const std::size_t hi = std::min(S, lo + batch);
    piece p = parallel_reduce(
        lo, hi, chunk, piece{std::vector<double>(K, 0.0), 0},
        [&](std::size_t a, std::size_t b) {
          piece c{std::vector<double>(K, 0.0), 0};
          strand_marks marks(target.sorted.strands);
          // Per target strand: its slot in `counts` for the current query strand (-1: none).
          std::vector<int> slot(target.sorted.strands, -1);
          std::vector<std::uint32_t> slot_strand;
          std::vector<std::uint32_t> counts;  // K per slot: query points matched by that strand
          for (std::size_t x = a; x < b; ++x) {
            const std::uint32_t s = strands[x];
            const std::size_t n = first[s + 1] - first[s];
            if (n == 0) continue;
            ++c.strands;
            for (std::size_t i = first[s]; i < first[s + 1]; ++i) {
              enumerate_result_set result(t, target.sorted, &query.directions[3 * i], bidirectional, marks);
              tree.findNeighbors(result, &query.points[3 * i], nanoflann::SearchParams(32, 0, false));
              for (std::uint32_t target_strand : marks.list) {
                int& sl = slot[target_strand];
                if (sl < 0) {
                  sl = int(slot_strand.size());
                  slot_strand.push_back(target_strand);
                  counts.insert(counts.end(), K, 0u);
                }
                const std::uint32_t m = marks.mask[target_strand];
                for (std::size_t k = 0; k < K; ++k) counts[std::size_t(sl) * K + k] += (m >> k) & 1u;
              }
            }
            for (std::size_t k = 0; k < K; ++k) {
              std::uint32_t best = 0;
              for (std::size_t q = 0; q < slot_strand.size(); ++q) best = std::max(best, counts[q * K + k]);
              c.consistency[k] += double(best) / double(n);
            }
            for (std::uint32_t ts : slot_strand) slot[ts] = -1;
            slot_strand.clear();
            counts.clear();
          }
          return c;
        },
        [](piece acc, piece x) {
          for (std::size_t k = 0; k < acc.consistency.size(); ++k) acc.consistency[k] += x.consistency[k];
          acc.strands += x.strands;
          return acc;
        });
    for (std::size_t k = 0; k < K; ++k) consistency[k] += p.consistency[k];
    strands_with_points += p.strands;
    report_progress(progress, "metrics: strand consistency", hi, S);
  }
}

/// Plain float32 points for the stray figures' k-d trees.
struct plain_cloud {
  std::vector<float> points;  // 3 per point
  std::size_t kdtree_get_point_count() const { return points.size() / 3; }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return points[3 * i + d]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};
using plain_tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, plain_cloud, float>,
                                                       plain_cloud, 3, std::uint32_t>;

/// nanoflann result set answering "is any point strictly within the radius?" (stops at the first).
class any_within_result_set {
 public:
  using DistanceType = float;
  using IndexType = std::uint32_t;
  explicit any_within_result_set(float radius2) : r2_(radius2) {}
  bool full() const { return true; }
  float worstDist() const { return r2_; }
  bool addPoint(float dist2, std::uint32_t) {
    if (dist2 < r2_) found_ = true;
    return !found_;
  }
  bool found() const { return found_; }

 private:
  float r2_;
  bool found_ = false;
};

/// True when some point of `tree` lies strictly within sqrt(radius2) of q.
inline bool any_within(const plain_tree& tree, const plain_cloud& cloud, const float* q, float radius2) {
  if (cloud.points.empty()) return false;
  any_within_result_set r(radius2);
  tree.findNeighbors(r, q, nanoflann::SearchParams(32, 0, false));
  return r.found();
}

/// Far points, stray strands and stray roots of `predicted` against `ground_truth`, as shares
/// (see the file comment); radii in set units.
inline void stray_figures(const strand_set& predicted, const strand_set& ground_truth, double far_radius,
                          double root_radius, double& far_points, double& stray_strands, double& stray_roots) {
  far_points = stray_strands = stray_roots = 0;
  if (predicted.num_points() == 0) return;
  plain_cloud all, roots;
  const auto gt_offsets = ground_truth.offsets();
  const Eigen::Index G = ground_truth.points.rows();
  all.points.resize(3 * std::size_t(G));
  for (Eigen::Index i = 0; i < G; ++i)
    for (int k = 0; k < 3; ++k) all.points[3 * std::size_t(i) + std::size_t(k)] = float(ground_truth.points(i, k));
  for (std::size_t s = 0; s < ground_truth.num_strands(); ++s)
    if (ground_truth.counts[s] > 0)
      for (int k = 0; k < 3; ++k) roots.points.push_back(float(ground_truth.points(Eigen::Index(gt_offsets[s]), k)));
  const nanoflann::KDTreeSingleIndexAdaptorParams params(32);
  plain_tree all_tree(3, all, params), root_tree(3, roots, params);
  const auto far2 = float(far_radius * far_radius), root2 = float(root_radius * root_radius);
  const auto offsets = predicted.offsets();
  const std::size_t S = predicted.num_strands();
  struct counts3 {
    std::uint64_t far = 0, strands = 0, roots = 0, with_root = 0;
  };
  const counts3 c = parallel_reduce(
      0, S, 256, counts3{},
      [&](std::size_t a, std::size_t b) {
        counts3 x;
        for (std::size_t s = a; s < b; ++s) {
          bool stray = false;
          for (std::size_t i = offsets[s]; i < offsets[s + 1]; ++i) {
            const float q[3] = {float(predicted.points(Eigen::Index(i), 0)),
                                float(predicted.points(Eigen::Index(i), 1)),
                                float(predicted.points(Eigen::Index(i), 2))};
            if (!any_within(all_tree, all, q, far2)) {
              ++x.far;
              stray = true;
            }
            if (i == offsets[s]) {
              ++x.with_root;
              if (!any_within(root_tree, roots, q, root2)) ++x.roots;
            }
          }
          x.strands += stray ? 1u : 0u;
        }
        return x;
      },
      [](counts3 acc, counts3 x) {
        acc.far += x.far;
        acc.strands += x.strands;
        acc.roots += x.roots;
        acc.with_root += x.with_root;
        return acc;
      });
  far_points = double(c.far) / double(predicted.num_points());
  stray_strands = c.with_root ? double(c.strands) / double(c.with_root) : 0.0;
  stray_roots = c.with_root ? double(c.roots) / double(c.with_root) : 0.0;
}

}  // namespace detail

/// Evaluates predicted strands against ground-truth strands (see the file comment).
/// \param predicted     strands to judge
/// \param ground_truth  reference strands, in the same frame and units
/// \throw error for more than 32 thresholds, a non-positive distance or an angle outside [0, 180]
inline strand_metrics evaluate_strands(const strand_set& predicted, const strand_set& ground_truth,
                                       const strand_metrics_options& options = {},
                                       const progress_callback& progress = {}) {
  using namespace detail;
  stopwatch clock;
  if (options.thresholds.empty() || options.thresholds.size() > 32)
    throw error("between 1 and 32 thresholds are needed", "evaluate_strands");
  if (!(options.mm_per_unit > 0) || !std::isfinite(options.mm_per_unit))
    throw error("mm_per_unit must be positive", "evaluate_strands");
  if (!(options.far_mm > 0) || !(options.root_mm > 0) || !std::isfinite(options.far_mm) ||
      !std::isfinite(options.root_mm))
    throw error("far_mm and root_mm must be positive", "evaluate_strands");
  predicted.validate("evaluate_strands: predicted strands");
  ground_truth.validate("evaluate_strands: ground-truth strands");
  prepared_thresholds t;
  for (const auto& th : options.thresholds) {
    if (!(th.mm > 0) || !(th.degrees >= 0 && th.degrees <= 180))
      throw error("a threshold needs a positive distance and an angle in [0, 180] degrees", "evaluate_strands");
    const double r = th.mm / options.mm_per_unit;
    t.radius2.push_back(float(r * r));
    t.cosine.push_back(float(std::cos(th.degrees * pi / 180.0)));
    t.max_radius2 = std::max(t.max_radius2, t.radius2.back());
  }
  oriented_cloud pred, gt;
  spatial_cloud pred_spatial, gt_spatial;
  parallel_for(0, 2, [&](std::size_t i) {
    if (i == 0) {
      pred = make_cloud(predicted);
    } else {
      gt = make_cloud(ground_truth);
    }
  });
  parallel_for(0, 2, [&](std::size_t i) {
    if (i == 0) {
      pred_spatial = make_spatial(pred);
    } else {
      gt_spatial = make_spatial(gt);
    }
  });
  strand_metrics result;
  result.bidirectional = options.bidirectional;
  result.predicted_points = pred.size();
  result.ground_truth_points = gt.size();
  const std::size_t K = t.radius2.size();
  std::vector<std::uint64_t> precision_hits(K, 0), recall_hits(K, 0);
  std::vector<double> consistency(K, 0.0);
  std::size_t consistency_strands = 0;
  if (pred.size() > 0 && gt.size() > 0) {
    const nanoflann::KDTreeSingleIndexAdaptorParams params(
        32, nanoflann::KDTreeSingleIndexAdaptorFlags::SkipInitialBuildIndex);
    report_progress(progress, "metrics: k-d trees", 0, 2);
    kd_tree gt_tree(3, gt_spatial.sorted, params);
    kd_tree pred_tree(3, pred_spatial.sorted, params);
    // The two builds are independent: one per thread.
    parallel_for(0, 2, [&](std::size_t i) { (i == 0 ? gt_tree : pred_tree).buildIndex(); });
    report_progress(progress, "metrics: k-d trees", 2, 2);
    precision_hits = count_matches(pred, gt_spatial, gt_tree, t, options.bidirectional, progress, "metrics: precision");
    recall_hits = count_matches(gt, pred_spatial, pred_tree, t, options.bidirectional, progress, "metrics: recall");
    if (options.strand_consistency) {
      // Every strand, or an evenly spaced sample of them for large sets.
      std::vector<std::uint32_t> strands;
      const std::size_t S = gt.strands;
      const std::size_t want = options.consistency_strands == 0 ? S : std::min(S, options.consistency_strands);
      for (std::size_t j = 0; j < want; ++j) strands.push_back(std::uint32_t(j * S / want));
      count_matches_with_consistency(gt, pred_spatial, pred_tree, t, options.bidirectional, strands, consistency,
                                     consistency_strands, progress);
    }
  }
  for (std::size_t k = 0; k < K; ++k) {
    threshold_metrics m;
    m.threshold = options.thresholds[k];
    m.precision = pred.size() ? double(precision_hits[k]) / double(pred.size()) : 0.0;
    m.recall = gt.size() ? double(recall_hits[k]) / double(gt.size()) : 0.0;
    m.f1 = m.precision + m.recall > 0 ? 2 * m.precision * m.recall / (m.precision + m.recall) : 0.0;
    if (options.strand_consistency)
      m.strand_consistency = consistency_strands ? consistency[k] / double(consistency_strands) : 0.0;
    else m.strand_consistency = std::nan("");
    result.thresholds.push_back(m);
  }
  result.consistency_strands = consistency_strands;
  result.far_mm = options.far_mm;
  result.root_mm = options.root_mm;
  report_progress(progress, "metrics: stray figures", 0, 1);
  stray_figures(predicted, ground_truth, options.far_mm / options.mm_per_unit, options.root_mm / options.mm_per_unit,
                result.far_points, result.stray_strands, result.stray_roots);
  report_progress(progress, "metrics: stray figures", 1, 1);
  result.seconds = clock.seconds();
  return result;
}

}  // namespace geomhair
