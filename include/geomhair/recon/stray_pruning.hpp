#pragma once
/// \file stray_pruning.hpp
/// Stray strands: decoded strand points outside the scan's hair volume, and what is done about
/// them after decoding.
///
/// The losses hold the strands that the optimiser draws on the scan (volume loss) but the
/// output decodes every hair texel, including texels no iteration supervised well: texels at the
/// border of the hair region, whose latents the pyramid interpolates between trained and
/// untrained cells, and texels whose roots lie far under the hair (their strands reach the scan
/// late, or not at all). Their strands leave the hair volume in spikes, which F1 forgives but a
/// viewer does not. After decoding, every strand point gets its distance to the scan (the same
/// unsigned distance the volume loss uses) and, with `tolerance` = `params.tolerance` × the
/// scene's length scale, a point is outside the hair when it lies farther than the tolerance
/// from the scan *and* on the outer side of the closest face (its outward normal facing the
/// point; when the scan's mesh is given as a `hair_volume`): a strand deep inside a solid hair
/// volume is no stray. A point deeper than the tolerance inside the head (`hair_volume::
/// head_depth`: the scalp mesh or the head proxy) is outside the hair wherever it is. Then:
///   - a strand none of whose points comes within the tolerance (or inside) is dropped (it is
///     nowhere near hair: an unsupervised texel);
///   - without an inside test, the points before the first one within the tolerance stay (the
///     root may lie under thick hair, away from the scan's surface); with one, a root under hair
///     is inside, and a strand whose root lies outside the hair (skin in the open: a strand
///     shooting off the face towards bangs) is dropped;
///   - the strand is cut before the first later point outside (the spike and everything after
///     it go);
///   - a cut strand keeping fewer than `params.min_kept` of its points (and fewer than 2) is
///     dropped.
/// Counts of each case go to the run's report (`report.json`, "stray_pruning").

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "../mesh/aabb_tree.hpp"

#include "../core/error.hpp"
#include "../core/json.hpp"
#include "../strands/strand_set.hpp"
#include "distance_field.hpp"

namespace geomhair {

/// +1 when the faces of (V, F) point away from `centre` overall (area-weighted sum of
/// dot(face normal, face centroid - centre) >= 0), -1 otherwise.
inline double outward_orientation(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::Vector3d& centre) {
  double sum = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)).transpose(), b = V.row(F(f, 1)).transpose(),
                          c = V.row(F(f, 2)).transpose();
    sum += (b - a).cross(c - a).dot((a + b + c) / 3 - centre);
  }
  return sum >= 0 ? 1.0 : -1.0;
}

/// The scan as a volume: a point is inside when it lies behind the closest face (against its
/// outward normal, `orientation` × the face's winding normal).
struct hair_volume {
  const aabb_tree* tree = nullptr;
  const Eigen::MatrixXd* V = nullptr;
  const Eigen::MatrixXi* F = nullptr;
  double orientation = 1;
  /// Optional: how deep a point lies inside the head (> 0 inside); a point deeper than the
  /// tolerance is a stray wherever the hair's surface is (strands must not enter the head).
  std::function<double(const Eigen::Vector3d&)> head_depth;
  /// Drop strands whose root lies outside the hair (false: keep an off-scan start, as without
  /// an inside test; reconstruct judges roots on a user's head mesh only, where skin in the open
  /// grows roots, and not on the fitted proxy, whose roots lie under the hair by construction).
  bool judge_roots = true;
  /// \param distance  p's distance to the scan when known: the search is bounded by it (the same
  ///                  closest face, ties go by face index; a bound too small falls back)
  bool inside(const Eigen::Vector3d& p, double distance = std::numeric_limits<double>::infinity()) const {
    closest_point_result c;
    if (std::isfinite(distance)) c = tree->closest_point(p, distance * distance * (1 + 1e-9) + 1e-300);
    if (c.face < 0) c = tree->closest_point(p);
    if (c.face < 0) return false;
    const Eigen::Vector3d a = V->row((*F)(c.face, 0)).transpose(), b = V->row((*F)(c.face, 1)).transpose(),
                          d = V->row((*F)(c.face, 2)).transpose();
    return orientation * (b - a).cross(d - a).dot(p - c.point) < 0;
  }
};

struct stray_pruning_params {
  bool enabled = true;
  double tolerance = 0.01;  ///< × length scale: points farther than this from the scan are outside the hair
  double min_kept = 0.25;   ///< share of its points a cut strand must keep, else it is dropped
};

struct stray_pruning_report {
  std::size_t strands_in = 0, strands_out = 0;
  std::size_t never_near = 0;     ///< dropped: no point within the tolerance of the scan
  std::size_t cut = 0;            ///< kept, cut before a point that left the hair
  std::size_t dropped_short = 0;  ///< dropped: the cut left too few points
  std::size_t points_in = 0, points_out = 0;
  double tolerance = 0;  ///< in scene units

  json to_json() const {
    json j = json::object();
    j["strands_in"] = strands_in;
    j["strands_out"] = strands_out;
    j["dropped_never_near_scan"] = never_near;
    j["cut"] = cut;
    j["dropped_too_short"] = dropped_short;
    j["points_in"] = points_in;
    j["points_out"] = points_out;
    j["tolerance"] = tolerance;
    return j;
  }
};

/// The points of strand [begin, end) to keep under the rule of the file comment (0: drop).
/// \param d  the distances of its points to the scan
/// \param off_scan_root  keep the points before the first one near the scan (a root under thick
///                       hair, when no inside test tells that it lies in the hair volume)
inline std::size_t stray_kept_points(const double* d, std::size_t n, double tolerance, double min_kept,
                                     bool* cut = nullptr, bool* never_near = nullptr, bool off_scan_root = true) {
  if (cut) *cut = false;
  if (never_near) *never_near = false;
  std::size_t first = 0;
  while (first < n && !(d[first] <= tolerance)) ++first;
  if (!off_scan_root && first > 0 && first < n) {
    // The root lies outside the hair: the strand is cut before its first point.
    if (cut) *cut = true;
    return 0;
  }
  if (first == n) {
    if (never_near) *never_near = n > 0;
    return 0;
  }
  std::size_t end = first;
  while (end < n && d[end] <= tolerance) ++end;
  if (end == n) return n;
  if (cut) *cut = true;
  const double need = std::max(2.0, std::ceil(min_kept * double(n)));
  return double(end) >= need ? end : 0;
}

/// Prunes stray points and strands of `in` against the scan's distance field (see the file
/// comment). Per-point and per-strand attributes follow the kept points.
inline strand_set prune_stray_strands(const strand_set& in, const distance_field& scan, double length_scale,
                                      const stray_pruning_params& params = {}, stray_pruning_report* report = nullptr,
                                      const hair_volume* volume = nullptr) {
  if (!(length_scale > 0)) throw error("the length scale must be positive", "prune_stray_strands");
  if (!(params.tolerance > 0)) throw error("the tolerance must be positive", "prune_stray_strands");
  stray_pruning_report r;
  r.strands_in = in.num_strands();
  r.points_in = in.num_points();
  r.tolerance = params.tolerance * length_scale;
  Eigen::VectorXd D;
  const point_rows P = in.points;
  scan.distances(P, D);
  if (volume) {
    // Points inside the hair count as on it (distance 0); points inside the head as strays.
    parallel_for(
        0, std::size_t(D.size()),
        [&](std::size_t i) {
          const auto e = Eigen::Index(i);
          const Eigen::Vector3d p = P.row(e).transpose();
          if (volume->head_depth && volume->head_depth(p) > r.tolerance) {
            D[e] = std::numeric_limits<double>::infinity();
            return;
          }
          if (volume->tree && D[e] > r.tolerance && volume->inside(p, D[e])) D[e] = 0;
        },
        1024);
  }
  const auto offsets = in.offsets();
  std::vector<std::size_t> keep(in.num_strands(), 0);
  for (std::size_t s = 0; s < in.num_strands(); ++s) {
    bool cut = false, never = false;
    const std::size_t n = offsets[s + 1] - offsets[s];
    keep[s] = stray_kept_points(D.data() + offsets[s], n, r.tolerance, params.min_kept, &cut, &never,
                                !(volume && volume->tree && volume->judge_roots));
    if (never) ++r.never_near;
    if (cut && keep[s] > 0) ++r.cut;
    if (cut && keep[s] == 0) ++r.dropped_short;
  }
  strand_set out;
  out.up_axis = in.up_axis;
  out.meters_per_unit = in.meters_per_unit;
  std::size_t kept_points = 0, S = 0;
  for (std::size_t k : keep) kept_points += k, S += k > 0 ? 1 : 0;
  const auto KP = Eigen::Index(kept_points);
  out.points.resize(KP, 3);
  const bool thick = in.thickness.size() > 0, transp = in.transparency.size() > 0, colors = in.colors.rows() > 0,
             uv = in.root_uv.rows() > 0;
  if (thick) out.thickness.resize(KP);
  if (transp) out.transparency.resize(KP);
  if (colors) out.colors.resize(KP, 3);
  if (uv) out.root_uv.resize(Eigen::Index(S), 2);
  out.counts.reserve(S);
  Eigen::Index row = 0, srow = 0;
  for (std::size_t s = 0; s < in.num_strands(); ++s) {
    const auto k = Eigen::Index(keep[s]);
    if (k == 0) continue;
    const auto from = Eigen::Index(offsets[s]);
    out.points.middleRows(row, k) = in.points.middleRows(from, k);
    if (thick) out.thickness.segment(row, k) = in.thickness.segment(from, k);
    if (transp) out.transparency.segment(row, k) = in.transparency.segment(from, k);
    if (colors) out.colors.middleRows(row, k) = in.colors.middleRows(from, k);
    if (uv) out.root_uv.row(srow) = in.root_uv.row(Eigen::Index(s));
    out.counts.push_back(int(k));
    row += k;
    ++srow;
  }
  r.strands_out = out.num_strands();
  r.points_out = out.num_points();
  if (report) *report = r;
  return out;
}

}  // namespace geomhair
