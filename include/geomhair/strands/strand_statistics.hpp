#pragma once
/// \file strand_statistics.hpp
/// Per-strand length and curvature, and a summary of a whole set (what `geomhair info` prints).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "../core/json.hpp"
#include "strand_set.hpp"

namespace geomhair {

/// Arc length of every strand (#S; 0 for strands of fewer than 2 points).
inline Eigen::VectorXd strand_lengths(const strand_set& set) {
  Eigen::VectorXd lengths = Eigen::VectorXd::Zero(Eigen::Index(set.num_strands()));
  Eigen::Index row = 0;
  for (std::size_t s = 0; s < set.num_strands(); ++s) {
    for (int i = 1; i < set.counts[s]; ++i)
      lengths[Eigen::Index(s)] += (set.points.row(row + i) - set.points.row(row + i - 1)).norm();
    row += set.counts[s];
  }
  return lengths;
}

/// Discrete curvature at every point (#P): the turning angle between the two segments at an
/// interior point divided by their mean length (1/units); 0 at roots, tips and where a segment
/// has zero length. A circle of radius r gives about 1/r.
inline Eigen::VectorXd strand_point_curvature(const strand_set& set) {
  Eigen::VectorXd k = Eigen::VectorXd::Zero(set.points.rows());
  Eigen::Index row = 0;
  for (std::size_t s = 0; s < set.num_strands(); ++s) {
    const int n = set.counts[s];
    for (int i = 1; i + 1 < n; ++i) {
      const Eigen::Vector3d a = (set.points.row(row + i) - set.points.row(row + i - 1)).transpose();
      const Eigen::Vector3d b = (set.points.row(row + i + 1) - set.points.row(row + i)).transpose();
      const double la = a.norm(), lb = b.norm();
      if (la <= 0 || lb <= 0) continue;
      const double angle = std::atan2(a.cross(b).norm(), a.dot(b));
      k[row + i] = angle / (0.5 * (la + lb));
    }
    row += n;
  }
  return k;
}

/// Minimum, mean, median and maximum of a list of values (zeros when it is empty).
struct value_summary {
  double min = 0, mean = 0, median = 0, max = 0;
  std::size_t count = 0;

  static value_summary of(std::vector<double> v) {
    value_summary r;
    r.count = v.size();
    if (v.empty()) return r;
    double sum = 0;
    for (double x : v) sum += x;
    r.mean = sum / double(v.size());
    std::sort(v.begin(), v.end());
    r.min = v.front();
    r.max = v.back();
    const std::size_t h = v.size() / 2;
    r.median = v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
    return r;
  }
  json to_json() const {
    json j = json::object();
    j["min"] = min;
    j["mean"] = mean;
    j["median"] = median;
    j["max"] = max;
    return j;
  }
};

/// A summary of a strand set.
struct strand_summary {
  std::size_t strands = 0, points = 0;
  Eigen::Vector3d box_min = Eigen::Vector3d::Zero(), box_max = Eigen::Vector3d::Zero();
  value_summary points_per_strand;  ///< over strands
  value_summary length;             ///< strand arc lengths (units of the points)
  value_summary segment_length;     ///< over all segments
  value_summary curvature;          ///< over interior points of strands (1/units)
  bool has_thickness = false, has_transparency = false, has_colors = false, has_root_uv = false;

  json to_json() const {
    json j = json::object();
    j["strands"] = strands;
    j["points"] = points;
    json box = json::object();
    box["min"] = json::array({box_min.x(), box_min.y(), box_min.z()});
    box["max"] = json::array({box_max.x(), box_max.y(), box_max.z()});
    j["bounding_box"] = box;
    j["points_per_strand"] = points_per_strand.to_json();
    j["length"] = length.to_json();
    j["segment_length"] = segment_length.to_json();
    j["curvature"] = curvature.to_json();
    json attributes = json::array();
    if (has_thickness) attributes.push_back("thickness");
    if (has_transparency) attributes.push_back("transparency");
    if (has_colors) attributes.push_back("colors");
    if (has_root_uv) attributes.push_back("root_uv");
    j["attributes"] = attributes;
    return j;
  }
};

/// Summarises `set`: counts, bounding box, and length, segment and curvature statistics.
inline strand_summary summarize_strands(const strand_set& set) {
  strand_summary r;
  r.strands = set.num_strands();
  r.points = set.num_points();
  strand_bounding_box(set, r.box_min, r.box_max);
  std::vector<double> counts, segments, curvature;
  const Eigen::VectorXd lengths = strand_lengths(set);
  const Eigen::VectorXd k = strand_point_curvature(set);
  Eigen::Index row = 0;
  for (std::size_t s = 0; s < set.num_strands(); ++s) {
    const int n = set.counts[s];
    counts.push_back(double(n));
    for (int i = 1; i < n; ++i) segments.push_back((set.points.row(row + i) - set.points.row(row + i - 1)).norm());
    for (int i = 1; i + 1 < n; ++i) curvature.push_back(k[row + i]);
    row += n;
  }
  r.points_per_strand = value_summary::of(counts);
  r.length = value_summary::of(std::vector<double>(lengths.data(), lengths.data() + lengths.size()));
  r.segment_length = value_summary::of(segments);
  r.curvature = value_summary::of(curvature);
  r.has_thickness = set.thickness.size() != 0;
  r.has_transparency = set.transparency.size() != 0;
  r.has_colors = set.colors.size() != 0;
  r.has_root_uv = set.root_uv.size() != 0;
  return r;
}

}  // namespace geomhair
