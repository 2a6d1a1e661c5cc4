#pragma once
/// \file guide_agreement.hpp
/// How well strands follow orientation guides (crest lines, lifted 2D paths): the median
/// undirected angle between strand segments and the direction of the nearest guide point, over
/// the segments whose midpoint has a guide within `radius` (the share of such segments is
/// reported beside it).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "../strands/strand_set.hpp"

#include "../core/error.hpp"
#include "../core/json.hpp"
#include "../core/oriented_points.hpp"
#include "../core/parallel.hpp"
#include "orientation_loss.hpp"

namespace geomhair {

struct guide_agreement {
  double median_angle_degrees = std::numeric_limits<double>::quiet_NaN();
  double mean_angle_degrees = std::numeric_limits<double>::quiet_NaN();
  double share_near_guides = 0;  ///< of all segments: a guide within the radius
  std::size_t segments = 0;      ///< all segments

  json to_json() const {
    json j = json::object();
    j["median_angle_degrees"] = median_angle_degrees;
    j["mean_angle_degrees"] = mean_angle_degrees;
    j["share_near_guides"] = share_near_guides;
    j["segments"] = segments;
    return j;
  }
};

/// See the file comment. \param radius  in the strands' units (> 0)
inline guide_agreement measure_guide_agreement(const strand_set& strands, const oriented_points& guides,
                                               double radius) {
  if (!(radius > 0)) throw error("the radius must be positive", "guide_agreement");
  guide_agreement r;
  if (guides.empty() || strands.empty()) return r;
  const orientation_field field(guides);
  const std::size_t S = strands.num_strands();
  std::vector<std::size_t> offset(S + 1, 0);
  for (std::size_t s = 0; s < S; ++s) offset[s + 1] = offset[s] + std::size_t(strands.counts[s]);
  std::vector<double> angle(offset[S], -1);
  const double r2 = radius * radius;
  parallel_for(
      0, S,
      [&](std::size_t s) {
        for (std::size_t i = offset[s]; i + 1 < offset[s + 1]; ++i) {
          const Eigen::Vector3d x = strands.points.row(Eigen::Index(i)).transpose(),
                                y = strands.points.row(Eigen::Index(i + 1)).transpose();
          const Eigen::Vector3d t = y - x;
          if (!(t.norm() > 0)) continue;
          double d2 = 0;
          const Eigen::Vector3d g = field.nearest(0.5 * (x + y), &d2);
          if (d2 > r2) continue;
          angle[i] = std::acos(std::min(1.0, std::abs(t.normalized().dot(g)))) * 57.29577951308232;
        }
      },
      64);
  std::vector<double> a;
  std::size_t segments = 0;
  for (std::size_t s = 0; s < S; ++s)
    for (std::size_t i = offset[s]; i + 1 < offset[s + 1]; ++i) {
      ++segments;
      if (angle[i] >= 0) a.push_back(angle[i]);
    }
  r.segments = segments;
  r.share_near_guides = segments ? double(a.size()) / double(segments) : 0;
  if (a.empty()) return r;
  double sum = 0;
  for (double x : a) sum += x;
  r.mean_angle_degrees = sum / double(a.size());
  std::nth_element(a.begin(), a.begin() + std::ptrdiff_t(a.size() / 2), a.end());
  r.median_angle_degrees = a[a.size() / 2];
  return r;
}

}  // namespace geomhair
