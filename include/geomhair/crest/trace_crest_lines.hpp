#pragma once
/// \file trace_crest_lines.hpp
/// Crest lines as polylines: the zero sets of the extremality coefficients where the curvature
/// is extreme along its own direction (Ohtake, Belyaev and Seidel 2004; Yoshizawa, Belyaev and
/// Seidel 2005).
///
/// Ridges (type 0) are maxima of k_max along t_max where k_max > |k_min|; ravines (type 1) are
/// minima of k_min along t_min where k_min < -|k_max|. With outward normals ridges are convex
/// crests and ravines concave valleys.
///
/// Per edge (i, j), t_j is first made consistent with t_i (t_j and e_j flipped when
/// t_i·t_j < 0). A crossing lies on the edge when the signs of e differ (a zero counts as
/// positive, a symbolic perturbation that keeps every count consistent), both ends are reliable
/// and both pass the curvature condition; it sits where the linear interpolation of e vanishes.
/// Per triangle:
/// - 2 crossings make a segment when the derivative test passes: with the triangle's three
///   directions made consistent, sum_i e_i t_i·(m − p_i) (m the segment's midpoint) is positive
///   for a maximum of k along t and negative for a minimum. It is a robust estimate of
///   −∇e·t, whose sign is the one of the second derivative of k along t.
/// - 1 or 3 crossings happen only in a singular triangle, whose three directions cannot be
///   oriented consistently (a singularity of the direction field, typically an umbilic, lies
///   inside): e has no sign there, so no segment is made and the lines end on its edges.
/// - 1 crossing also happens where the curvature condition stops holding: the line ends.
/// Segments sharing a crossing are chained into polylines. Each crossing is shared by at most
/// two triangles, so the chains are simple; open chains start at their smaller end, closed ones
/// at their smallest crossing. Everything is keyed by vertex indices, so the result does not
/// depend on how the mesh model orders halfedges or faces.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "../geometry/canonical_mesh.hpp"
#include "../geometry/vertex_curvatures.hpp"

namespace geomhair {

/// Ridge (convex crest, k_max maximal) or ravine (concave crest, k_min minimal).
enum class crest_type : std::uint8_t { ridge = 0, ravine = 1 };

inline const char* crest_type_name(crest_type t) { return t == crest_type::ridge ? "ridge" : "ravine"; }

/// One crest line.
struct crest_line {
  crest_type type = crest_type::ridge;
  std::vector<Eigen::Vector3d> points;  ///< polyline vertices (a closed line does not repeat its first point)
  std::vector<double> curvature;        ///< |k| of the line's curvature (k_max or k_min) at each point
  std::vector<double> cyclideness;      ///< sqrt(e_max² + e_min²) interpolated from the crossed edge's ends
  bool closed = false;
  double strength = 0;          ///< ∫ |k| ds (dimensionless: does not change with the mesh's scale)
  double length = 0;            ///< polyline length, in mesh units
  double mean_cyclideness = 0;  ///< length-weighted mean of `cyclideness`, in 1/units²

  std::size_t size() const { return points.size(); }
  /// Recomputes strength, length and mean_cyclideness from the per-point arrays.
  void update_measures() {
    strength = length = mean_cyclideness = 0;
    const std::size_t n = points.size();
    if (n < 2) return;
    const std::size_t segments = closed ? n : n - 1;
    double c = 0;
    for (std::size_t s = 0; s < segments; ++s) {
      const std::size_t a = s, b = (s + 1) % n;
      const double ds = (points[b] - points[a]).norm();
      length += ds;
      strength += 0.5 * (curvature[a] + curvature[b]) * ds;
      c += 0.5 * (cyclideness[a] + cyclideness[b]) * ds;
    }
    mean_cyclideness = length > 0 ? c / length : 0;
  }
};

/// Which lines to trace.
struct crest_trace_params {
  bool ridges = true;   ///< lines of k_max (type 0)
  bool ravines = true;  ///< lines of k_min (type 1)
  /// True (crest lines): only maxima of k_max where k_max > |k_min| and minima of k_min where
  /// k_min < -|k_max|. False: every extremum of either principal curvature along its own
  /// direction, maxima and minima, whatever the magnitudes (the ridges of Porteous, CGAL's max
  /// and min ridges, elliptic and hyperbolic); type 0 then means e_max = 0 and type 1 e_min = 0.
  bool crests_only = true;
};

namespace detail {

struct crest_crossing {
  Eigen::Vector3d position;
  double curvature;    // |k|
  double cyclideness;  // sqrt(e_max² + e_min²) interpolated
};

/// Traces one type. `crossing_of_slot` maps a ring slot (i -> j, i < j) to a crossing index.
inline void trace_one_type(const canonical_mesh& arrays, const curvature_field& field, crest_type type,
                           bool crests_only, std::vector<crest_line>& lines) {
  const std::size_t nv = arrays.num_vertices();
  const bool ridge = type == crest_type::ridge;
  const Eigen::VectorXd& k = ridge ? field.k_max : field.k_min;
  const Eigen::VectorXd& k_other = ridge ? field.k_min : field.k_max;
  const Eigen::VectorXd& e = ridge ? field.e_max : field.e_min;
  const Eigen::MatrixXd& t = ridge ? field.t_max : field.t_min;
  auto valid = [&](std::size_t i) {
    if (!field.reliable[i]) return false;
    if (!crests_only) return true;
    const auto r = Eigen::Index(i);
    return ridge ? k[r] > std::abs(k_other[r]) : k[r] < -std::abs(k_other[r]);
  };
  auto sign_of = [](double x) { return x >= 0 ? 1 : -1; };
  auto dot_t = [&](std::size_t i, std::size_t j) { return t.row(Eigen::Index(i)).dot(t.row(Eigen::Index(j))); };

  // Pass 1: which edges (slots i -> j with i < j) hold a crossing; parallel over i.
  std::vector<std::uint8_t> crosses(arrays.ring.size(), 0);
  std::vector<std::uint8_t> is_valid(nv, 0);
  parallel_for(
      0, nv, [&](std::size_t i) { is_valid[i] = valid(i) ? 1 : 0; }, 4096);
  parallel_for(
      0, nv,
      [&](std::size_t i) {
        if (!is_valid[i]) return;
        const int si = sign_of(e[Eigen::Index(i)]);
        for (std::int64_t s = arrays.ring_offsets[i]; s < arrays.ring_offsets[i + 1]; ++s) {
          const std::size_t j = std::size_t(arrays.ring[std::size_t(s)]);
          if (j <= i || !is_valid[j]) continue;
          const int flip = dot_t(i, j) < 0 ? -1 : 1;
          if (si != flip * sign_of(e[Eigen::Index(j)])) crosses[std::size_t(s)] = 1;
        }
      },
      2048);
  // Crossing indices in slot order (canonical), then their positions.
  std::vector<std::int32_t> crossing_of_slot(arrays.ring.size(), -1);
  std::vector<std::int64_t> slot_of_crossing;
  for (std::size_t s = 0; s < crosses.size(); ++s)
    if (crosses[s]) {
      if (slot_of_crossing.size() >= std::size_t(INT32_MAX)) throw error("too many crossings", "trace_crest_lines");
      crossing_of_slot[s] = std::int32_t(slot_of_crossing.size());
      slot_of_crossing.push_back(std::int64_t(s));
    }
  const std::size_t nc = slot_of_crossing.size();
  if (nc == 0) return;
  std::vector<int> slot_source(nc);
  {
    // The source vertex of each crossing slot: the i whose ring holds the slot.
    std::size_t i = 0;
    for (std::size_t c = 0; c < nc; ++c) {
      while (arrays.ring_offsets[i + 1] <= slot_of_crossing[c]) ++i;
      slot_source[c] = int(i);
    }
  }
  std::vector<crest_crossing> crossings(nc);
  parallel_for(
      0, nc,
      [&](std::size_t c) {
        const std::size_t i = std::size_t(slot_source[c]);
        const std::size_t j = std::size_t(arrays.ring[std::size_t(slot_of_crossing[c])]);
        const double ei = e[Eigen::Index(i)];
        const double ej = (dot_t(i, j) < 0 ? -1.0 : 1.0) * e[Eigen::Index(j)];
        const double denominator = ei - ej;
        double s = denominator != 0 ? ei / denominator : 0.5;
        s = std::min(1.0, std::max(0.0, s));
        const auto ri = Eigen::Index(i), rj = Eigen::Index(j);
        crossings[c].position = (1 - s) * arrays.positions[i] + s * arrays.positions[j];
        crossings[c].curvature = (1 - s) * std::abs(k[ri]) + s * std::abs(k[rj]);
        const double ci = std::hypot(field.e_max[ri], field.e_min[ri]);
        const double cj = std::hypot(field.e_max[rj], field.e_min[rj]);
        crossings[c].cyclideness = (1 - s) * ci + s * cj;
      },
      1024);

  // Pass 2: segments per triangle; each crossing gets at most two neighbours.
  const std::size_t nf = arrays.triangles.size();
  std::vector<std::array<std::int64_t, 2>> segment_of_face(nf, {-1, -1});
  auto crossing_on = [&](int a, int b) -> std::int64_t {
    if (a > b) std::swap(a, b);
    const std::int64_t s = arrays.edge_slot(a, b);
    return s < 0 ? -1 : crossing_of_slot[std::size_t(s)];
  };
  parallel_for(
      0, nf,
      [&](std::size_t f) {
        const auto& tri = arrays.triangles[f];
        std::int64_t c[3];
        int count = 0;
        for (int q = 0; q < 3; ++q) {
          c[q] = crossing_on(tri[std::size_t(q)], tri[std::size_t((q + 1) % 3)]);
          if (c[q] >= 0) ++count;
        }
        if (count != 2) return;  // 0: nothing; 1 or 3: singular or the end of the valid region
        // Two crossings imply a regular triangle (the parity argument in the file comment).
        // e_i t_i does not change when t_i is flipped, so the test needs no alignment.
        std::int64_t a = -1, b = -1;
        for (int q = 0; q < 3; ++q)
          if (c[q] >= 0) (a < 0 ? a : b) = c[q];
        const Eigen::Vector3d m = 0.5 * (crossings[std::size_t(a)].position + crossings[std::size_t(b)].position);
        double test = 0;
        for (int q = 0; q < 3; ++q) {
          const std::size_t v = std::size_t(tri[std::size_t(q)]);
          const auto r = Eigen::Index(v);
          test += e[r] * t.row(r).dot(m - arrays.positions[v]);
        }
        if (!crests_only || (ridge ? test > 0 : test < 0)) segment_of_face[f] = {std::min(a, b), std::max(a, b)};
      },
      4096);
  std::vector<std::array<std::int64_t, 2>> neighbours(nc, {-1, -1});
  for (std::size_t f = 0; f < nf; ++f) {
    const auto& s = segment_of_face[f];
    if (s[0] < 0) continue;
    for (int q = 0; q < 2; ++q) {
      auto& slots = neighbours[std::size_t(s[q])];
      const std::int64_t other = s[1 - q];
      if (slots[0] < 0) slots[0] = other;
      else if (slots[1] < 0 && slots[0] != other) slots[1] = other;
      // A third segment at one crossing needs a non-manifold edge; the mesh layer splits those.
    }
  }
  for (auto& s : neighbours)
    if (s[0] >= 0 && s[1] >= 0 && s[1] < s[0]) std::swap(s[0], s[1]);

  // Pass 3: chains.
  std::vector<std::uint8_t> visited(nc, 0);
  auto degree = [&](std::size_t c) { return int(neighbours[c][0] >= 0) + int(neighbours[c][1] >= 0); };
  auto walk = [&](std::size_t start, bool closed) {
    crest_line line;
    line.type = type;
    line.closed = closed;
    std::int64_t previous = -1, current = std::int64_t(start);
    while (current >= 0 && !visited[std::size_t(current)]) {
      visited[std::size_t(current)] = 1;
      const auto& x = crossings[std::size_t(current)];
      line.points.push_back(x.position);
      line.curvature.push_back(x.curvature);
      line.cyclideness.push_back(x.cyclideness);
      const auto& nb = neighbours[std::size_t(current)];
      // Closed chains leave their start towards the smaller neighbour (nb is sorted).
      std::int64_t next = nb[0] != previous ? nb[0] : nb[1];
      if (nb[0] == previous && nb[1] == previous) next = -1;
      previous = current;
      current = next;
    }
    if (line.points.size() >= 2) {
      line.update_measures();
      lines.push_back(std::move(line));
    }
  };
  for (std::size_t c = 0; c < nc; ++c)
    if (!visited[c] && degree(c) == 1) walk(c, false);
  for (std::size_t c = 0; c < nc; ++c)
    if (!visited[c] && degree(c) == 2) walk(c, true);
}

}  // namespace detail

/// Traces the crest lines of `field` (computed on `arrays`); no filtering.
/// \return ridges first, then ravines, each in the canonical order described above.
inline std::vector<crest_line> trace_crest_lines(const canonical_mesh& arrays, const curvature_field& field,
                                                 const crest_trace_params& params = {}) {
  if (field.size() != arrays.num_vertices()) throw error("the field does not belong to this mesh", "trace_crest_lines");
  std::vector<crest_line> lines;
  if (params.ridges) detail::trace_one_type(arrays, field, crest_type::ridge, params.crests_only, lines);
  if (params.ravines) detail::trace_one_type(arrays, field, crest_type::ravine, params.crests_only, lines);
  return lines;
}

}  // namespace geomhair
