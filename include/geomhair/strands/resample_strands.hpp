#pragma once
/// \file resample_strands.hpp
/// Resampling strands to a fixed number of points, evenly spaced by arc length, and smoothing.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "strand_set.hpp"

namespace geomhair {

/// The number of points per strand of the research code's strand model (a root and 99 offsets).
constexpr int default_points_per_strand = 100;

/// Resamples every strand to `L` points evenly spaced by arc length, root and tip kept.
/// Per-point attributes are interpolated linearly along the arc; root UVs are kept. A strand of
/// one point or of zero length becomes L copies of its first point.
/// \param set  input strands; every strand needs at least one point
/// \param L    points per output strand, >= 2
/// \return #S strands of L points each
/// \throw error when L < 2 or a strand has no points
inline strand_set resample_strands(const strand_set& set, int L = default_points_per_strand) {
  if (L < 2) throw error("resampling needs at least 2 points per strand, got " + std::to_string(L), "resample_strands");
  set.validate("resample_strands");
  const auto offsets = set.offsets();
  const std::size_t S = set.num_strands();
  for (std::size_t s = 0; s < S; ++s)
    if (set.counts[s] < 1) throw error("strand " + std::to_string(s) + " has no points", "resample_strands");
  strand_set out;
  out.up_axis = set.up_axis;
  out.meters_per_unit = set.meters_per_unit;
  out.counts.assign(S, L);
  out.root_uv = set.root_uv;
  const Eigen::Index total = Eigen::Index(S) * L;
  out.points.resize(total, 3);
  const bool has_t = set.thickness.size() != 0, has_a = set.transparency.size() != 0, has_c = set.colors.size() != 0;
  if (has_t) out.thickness.resize(total);
  if (has_a) out.transparency.resize(total);
  if (has_c) out.colors.resize(total, 3);
  parallel_for(
      0, S,
      [&](std::size_t s) {
        const auto first = Eigen::Index(offsets[s]);
        const int n = set.counts[s];
        std::vector<double> arc(std::size_t(n), 0.0);
        for (int i = 1; i < n; ++i)
          arc[std::size_t(i)] =
              arc[std::size_t(i - 1)] + (set.points.row(first + i) - set.points.row(first + i - 1)).norm();
        const double length = arc.back();
        int segment = 0;
        for (int j = 0; j < L; ++j) {
          const Eigen::Index o = Eigen::Index(s) * L + j;
          Eigen::Index a = first, b = first;
          double w = 0;
          if (n > 1 && length > 0) {
            const double target = j == L - 1 ? length : length * double(j) / double(L - 1);
            while (segment < n - 2 && arc[std::size_t(segment + 1)] < target) ++segment;
            const double span = arc[std::size_t(segment + 1)] - arc[std::size_t(segment)];
            a = first + segment;
            b = a + 1;
            w = span > 0 ? std::clamp((target - arc[std::size_t(segment)]) / span, 0.0, 1.0) : 0.0;
            if (j == L - 1) {
              a = b = first + n - 1;
              w = 0;
            }
          }
          out.points.row(o) = (1 - w) * set.points.row(a) + w * set.points.row(b);
          if (has_t) out.thickness[o] = (1 - w) * set.thickness[a] + w * set.thickness[b];
          if (has_a) out.transparency[o] = (1 - w) * set.transparency[a] + w * set.transparency[b];
          if (has_c) out.colors.row(o) = (1 - w) * set.colors.row(a) + w * set.colors.row(b);
        }
      },
      64);
  return out;
}

/// Laplacian smoothing of every strand's interior points; roots and tips stay where they are.
/// \param set         strands, changed in place
/// \param iterations  smoothing passes
/// \param weight      step towards the neighbours' midpoint per pass, in (0, 1]
inline void smooth_strands(strand_set& set, int iterations = 3, double weight = 0.5) {
  if (iterations < 0 || !(weight > 0 && weight <= 1))
    throw error("smoothing needs iterations >= 0 and a weight in (0, 1]", "smooth_strands");
  set.validate("smooth_strands");
  const auto offsets = set.offsets();
  parallel_for(
      0, set.num_strands(),
      [&](std::size_t s) {
        const auto first = Eigen::Index(offsets[s]);
        const int n = set.counts[s];
        if (n < 3) return;
        Eigen::MatrixXd p = set.points.middleRows(first, n), q(n, 3);
        for (int it = 0; it < iterations; ++it) {
          q = p;
          for (int i = 1; i + 1 < n; ++i)
            q.row(i) = p.row(i) + weight * (0.5 * (p.row(i - 1) + p.row(i + 1)) - p.row(i));
          p.swap(q);
        }
        set.points.middleRows(first, n) = p;
      },
      64);
}

}  // namespace geomhair
