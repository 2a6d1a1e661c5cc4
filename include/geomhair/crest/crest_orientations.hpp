#pragma once
/// \file crest_orientations.hpp
/// 3D orientation guides from crest lines (the GeomHair appendix; the research code's
/// `trace_path.py`): every crest line is a guide strand, and every one of its points gets the
/// line's local direction.
///
/// Per line, with its points in order:
/// 1. the turning at each point, c = 1 - cos(angle between the incoming and the outgoing
///    segment), sets a window of w = clamp(floor(max_window (1 - c)), min_window, max_window)
///    points centred on it: straight parts use wide windows, bends narrow ones;
/// 2. the direction is the first principal component of the window's points, signed along the
///    traversal (so that neighbours agree);
/// 3. adaptive smoothing: the mean of the directions over the same window, each first signed
///    like the centre's (undirected vectors must not cancel), normalised;
/// 4. the line is kept when it has at least `min_points` points and the standard deviation of
///    the dot products of consecutive directions is below `max_dot_std` (jagged lines whose
///    direction keeps jumping are noise);
/// 5. signs are made consistent along the line: where a direction has a dot product of at most
///    `flip_dot` with its predecessor (the polyline folds back on itself) it is flipped, and
///    the flip carries on to the rest of the line.
/// The weight of a point is the linearity (l1 - l2) / l1 of its window's principal values.
/// Closed lines wrap their windows around.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "../core/error.hpp"
#include "../core/oriented_points.hpp"
#include "trace_crest_lines.hpp"

namespace geomhair {

/// Parameters of the guide extraction (defaults: the research code's).
struct crest_orientation_params {
  int min_window = 3;          ///< PCA window at sharp bends (points)
  int max_window = 7;          ///< PCA window on straight parts (points)
  std::size_t min_points = 3;  ///< shorter lines give no guide
  double max_dot_std = 0.6;    ///< lines whose consecutive-direction dot products spread more are dropped
  double flip_dot = -0.8;      ///< consecutive directions with a dot product at most this are flipped
  bool smooth = true;          ///< the adaptive smoothing step
};

/// What happened to one line.
struct polyline_orientation_result {
  bool kept = false;
  double dot_std = 0;     ///< standard deviation of consecutive dot products (before flips)
  std::size_t flips = 0;  ///< directions flipped by the sign fix
};

/// Directions of one polyline: when the line is kept, `directions` and `weights` get one unit
/// vector and one weight per point (otherwise they are left empty).
inline polyline_orientation_result polyline_orientations(const std::vector<Eigen::Vector3d>& points, bool closed,
                                                         const crest_orientation_params& params,
                                                         std::vector<Eigen::Vector3d>& directions,
                                                         std::vector<double>& weights) {
  polyline_orientation_result result;
  directions.clear();
  weights.clear();
  const std::size_t n = points.size();
  if (params.min_window < 2 || params.max_window < params.min_window)
    throw error("need 2 <= min_window <= max_window", "polyline_orientations");
  if (n < std::max<std::size_t>(params.min_points, 2)) return result;
  const bool wrap = closed && n >= 3;
  auto at = [&](std::ptrdiff_t i) -> const Eigen::Vector3d& {
    if (wrap) i = ((i % std::ptrdiff_t(n)) + std::ptrdiff_t(n)) % std::ptrdiff_t(n);
    return points[std::size_t(i)];
  };

  // 1. Turning and windows.
  std::vector<double> turning(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!wrap && (i == 0 || i + 1 == n)) continue;
    const Eigen::Vector3d a = at(std::ptrdiff_t(i)) - at(std::ptrdiff_t(i) - 1);
    const Eigen::Vector3d b = at(std::ptrdiff_t(i) + 1) - at(std::ptrdiff_t(i));
    const double la = a.norm(), lb = b.norm();
    if (la > 1e-300 && lb > 1e-300) turning[i] = 1.0 - std::max(-1.0, std::min(1.0, a.dot(b) / (la * lb)));
    else turning[i] = i > 0 ? turning[i - 1] : 0.0;
  }
  if (!wrap) {
    turning[0] = n > 2 ? turning[1] : 0.0;
    turning[n - 1] = n > 2 ? turning[n - 2] : 0.0;
  }
  auto window_range = [&](std::size_t i, std::ptrdiff_t& lo, std::ptrdiff_t& hi) {
    const int w = std::max(params.min_window,
                           std::min(params.max_window, int(std::floor(params.max_window * (1.0 - turning[i])))));
    lo = std::ptrdiff_t(i) - w / 2;
    hi = std::ptrdiff_t(i) + w / 2;
    if (wrap) {
      if (hi - lo + 1 > std::ptrdiff_t(n)) {
        lo = std::ptrdiff_t(i) - std::ptrdiff_t(n - 1) / 2;
        hi = lo + std::ptrdiff_t(n) - 1;
      }
    } else {
      lo = std::max<std::ptrdiff_t>(0, lo);
      hi = std::min<std::ptrdiff_t>(std::ptrdiff_t(n) - 1, hi);
    }
  };

  // 2. PCA directions, signed along the traversal.
  std::vector<Eigen::Vector3d> direction(n);
  std::vector<double> linearity(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    std::ptrdiff_t lo, hi;
    window_range(i, lo, hi);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (std::ptrdiff_t k = lo; k <= hi; ++k) mean += at(k);
    mean /= double(hi - lo + 1);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (std::ptrdiff_t k = lo; k <= hi; ++k) {
      const Eigen::Vector3d d = at(k) - mean;
      cov += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    Eigen::Vector3d d = es.eigenvectors().col(2);
    const Eigen::Vector3d chord = at(hi) - at(lo);
    if (d.dot(chord) < 0) d = -d;
    if (!d.allFinite() || d.squaredNorm() == 0)
      d = chord.squaredNorm() > 0 ? Eigen::Vector3d(chord.normalized()) : Eigen::Vector3d::UnitX();
    direction[i] = d.normalized();
    const Eigen::Vector3d l = es.eigenvalues();
    linearity[i] = l[2] > 0 ? std::max(0.0, std::min(1.0, (l[2] - l[1]) / l[2])) : 0.0;
  }

  // 3. Adaptive smoothing with sign-consistent averaging.
  std::vector<Eigen::Vector3d> smoothed = direction;
  if (params.smooth) {
    for (std::size_t i = 0; i < n; ++i) {
      std::ptrdiff_t lo, hi;
      window_range(i, lo, hi);
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (std::ptrdiff_t k = lo; k <= hi; ++k) {
        const std::size_t kk =
            wrap ? std::size_t(((k % std::ptrdiff_t(n)) + std::ptrdiff_t(n)) % std::ptrdiff_t(n)) : std::size_t(k);
        const Eigen::Vector3d& d = direction[kk];
        sum += d.dot(direction[i]) < 0 ? Eigen::Vector3d(-d) : d;
      }
      smoothed[i] = sum.squaredNorm() > 0 ? Eigen::Vector3d(sum.normalized()) : direction[i];
    }
  }

  // 4. The line filter on consecutive dot products.
  std::vector<double> dots;
  for (std::size_t i = 1; i < n; ++i) dots.push_back(smoothed[i].dot(smoothed[i - 1]));
  double mean = 0, var = 0;
  for (double d : dots) mean += d;
  mean /= double(dots.size());
  for (double d : dots) var += (d - mean) * (d - mean);
  result.dot_std = std::sqrt(var / double(dots.size()));
  if (!(result.dot_std < params.max_dot_std)) return result;

  // 5. Consistent signs: fix folds and carry the flip on.
  for (std::size_t i = 1; i < n; ++i)
    if (smoothed[i].dot(smoothed[i - 1]) <= params.flip_dot) {
      smoothed[i] = -smoothed[i];
      ++result.flips;
    }

  result.kept = true;
  directions = std::move(smoothed);
  weights = std::move(linearity);
  return result;
}

/// Oriented points of every kept crest line; the line id of a point is the index of its line
/// in `lines`.
inline oriented_points crest_orientations(const std::vector<crest_line>& lines,
                                          const crest_orientation_params& params = {}) {
  std::vector<std::vector<Eigen::Vector3d>> directions(lines.size());
  std::vector<std::vector<double>> weights(lines.size());
  std::size_t total = 0;
  for (std::size_t l = 0; l < lines.size(); ++l) {
    polyline_orientations(lines[l].points, lines[l].closed, params, directions[l], weights[l]);
    total += directions[l].size();
  }
  oriented_points out;
  out.positions.resize(Eigen::Index(total), 3);
  out.directions.resize(Eigen::Index(total), 3);
  out.weights.resize(Eigen::Index(total));
  out.line_ids.reserve(total);
  Eigen::Index r = 0;
  for (std::size_t l = 0; l < lines.size(); ++l)
    for (std::size_t i = 0; i < directions[l].size(); ++i, ++r) {
      out.positions.row(r) = lines[l].points[i].transpose();
      out.directions.row(r) = directions[l][i].transpose();
      out.weights[r] = weights[l][i];
      out.line_ids.push_back(std::int64_t(l));
    }
  return out;
}

}  // namespace geomhair
