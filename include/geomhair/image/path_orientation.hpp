#pragma once
/// \file path_orientation.hpp
/// Per-pixel 2D orientations from skeleton paths (the GeomHair paper's step after
/// skeletonization): drop small skeleton components, prune spurs, cover each component with
/// its longest continuous paths, give every path pixel the direction between the points a few
/// pixels before and after it, and average where paths meet.
///
/// Angles are line directions (theta and theta + pi are the same) in image coordinates:
/// theta = atan2(dy, dx) with x to the right and y down, folded into [0, pi). Where several
/// paths pass a pixel their angles are averaged as axes (the mean of (cos 2 theta, sin 2 theta)),
/// so 1 and 179 degrees average to 0, not 90. (The research code averages the raw angles of
/// paths it first orients top to bottom; the axial mean needs no such convention.)

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "../core/error.hpp"
#include "../core/math.hpp"
#include "../render/image.hpp"
#include "morphology.hpp"
#include "skeleton_graph.hpp"

namespace geomhair {

/// Settings of extract_orientation_paths.
struct orientation_path_params {
  std::size_t min_component_pixels = 10;  ///< skeleton components smaller than this are dropped (research code: 10)
  double spur_length = 4;                 ///< tip branches shorter than this are pruned first (0: none)
  longest_path_params paths;              ///< which paths are kept
  int window = 3;           ///< a pixel's direction joins the path points this many steps before and after it
  bool angle_image = true;  ///< also the per-pixel image of the paths' angles (false: `angle` stays empty)
};

/// Paths and orientations of a skeleton.
struct orientation_paths {
  skeleton_graph graph;                    ///< the graph of the cleaned skeleton
  std::vector<skeleton_path> paths;        ///< the kept paths
  std::vector<std::vector<float>> angles;  ///< per path, per pixel: its angle in [0, pi)
  float_image angle;  ///< per pixel: axial mean of the angles of the paths through it, NaN elsewhere
};

/// Folds an angle into [0, pi).
inline double fold_angle(double theta) {
  theta = std::fmod(theta, pi);
  if (theta < 0) theta += pi;
  if (theta >= pi) theta -= pi;
  return theta;
}

/// The angle of every pixel of a path: direction from the point `window` steps before to the
/// point `window` steps after (clamped at the ends of open paths, wrapping on closed ones).
inline std::vector<float> path_angles(const skeleton_path& path, int width, int window) {
  const std::size_t n = path.closed && path.pixels.size() > 1 ? path.pixels.size() - 1 : path.pixels.size();
  std::vector<float> angles(path.pixels.size(), std::numeric_limits<float>::quiet_NaN());
  if (n < 2) return angles;
  const std::ptrdiff_t w = std::max(1, window), N = std::ptrdiff_t(n);
  auto at = [&](std::ptrdiff_t i) {
    if (path.closed) i = ((i % N) + N) % N;
    else i = std::clamp<std::ptrdiff_t>(i, 0, N - 1);
    const std::uint32_t p = path.pixels[std::size_t(i)];
    return std::pair<double, double>(double(p % std::uint32_t(width)), double(p / std::uint32_t(width)));
  };
  for (std::ptrdiff_t i = 0; i < N; ++i) {
    const auto a = at(i - w), b = at(i + w);
    angles[std::size_t(i)] = float(fold_angle(std::atan2(b.second - a.second, b.first - a.first)));
  }
  if (path.closed && path.pixels.size() > 1) angles.back() = angles.front();
  return angles;
}

/// Paths and per-pixel orientations of a skeleton image (single channel, non-zero = skeleton).
inline orientation_paths extract_orientation_paths(const byte_image& skeleton,
                                                   const orientation_path_params& params = {}) {
  if (skeleton.channels != 1) throw error("needs a single-channel image", "extract_orientation_paths");
  orientation_paths out;
  byte_image clean = remove_small_components(skeleton, params.min_component_pixels);
  if (params.spur_length > 0) clean = prune_spurs(clean, params.spur_length);
  out.graph = build_skeleton_graph(clean);
  out.paths = extract_longest_paths(out.graph, params.paths);
  const int W = skeleton.width;
  out.angles.reserve(out.paths.size());
  for (const auto& path : out.paths) out.angles.push_back(path_angles(path, W, params.window));
  if (!params.angle_image) return out;
  std::vector<double> c(skeleton.pixel_count(), 0.0), s(skeleton.pixel_count(), 0.0);
  for (std::size_t k = 0; k < out.paths.size(); ++k) {
    const auto& path = out.paths[k];
    const auto& a = out.angles[k];
    const std::size_t n = path.closed && path.pixels.size() > 1 ? path.pixels.size() - 1 : path.pixels.size();
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(a[i])) continue;
      c[path.pixels[i]] += std::cos(2.0 * a[i]);
      s[path.pixels[i]] += std::sin(2.0 * a[i]);
    }
  }
  out.angle = float_image(skeleton.width, skeleton.height, 1, std::numeric_limits<float>::quiet_NaN());
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c[i] != 0 || s[i] != 0) out.angle.data[i] = float(fold_angle(0.5 * std::atan2(s[i], c[i])));
  return out;
}

}  // namespace geomhair
