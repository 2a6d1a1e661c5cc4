#pragma once
/// \file crest_lines.hpp
/// The whole crest-line pipeline on a triangle mesh that models the half-edge mesh concept:
/// per-vertex jet fits, optional smoothing of the extremality coefficients, tracing, and
/// filtering by strength, length and cyclideness.
///
/// Filtering is scale-free. The strength ∫|k| ds is dimensionless already; the length is
/// compared with the bounding-box diagonal D; the cyclideness C = sqrt(e_max² + e_min²) of the
/// paper's appendix (1/length² units) is compared as C·D². Dupin cyclides (spheres, cylinders,
/// cones, tori) have e ≡ 0: their principal radii are constant along their lines of
/// curvature, so any zero set traced on them is noise with C ≈ 0 and is removed.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/progress.hpp"
#include "../core/stopwatch.hpp"
#include "../geometry/canonical_mesh.hpp"
#include "../geometry/vertex_curvatures.hpp"
#include "../mesh/halfedge_mesh_concept.hpp"
#include "extremality_smoothing.hpp"
#include "trace_crest_lines.hpp"

namespace geomhair {

/// Which traced lines are kept. The defaults keep salient lines on head scans and drop the
/// noise lines of flat or cyclide-like regions.
struct crest_filter_params {
  std::size_t min_points = 3;     ///< fewer polyline points: dropped
  double min_strength = 1.0;      ///< ∫|k| ds below this: dropped (a quarter circle has π/2)
  double min_length = 0.01;       ///< length below this fraction of the bounding-box diagonal: dropped
  double min_cyclideness = 2.0;   ///< mean C·D² below this: dropped (Dupin cyclides give ≈ 0)
};

/// Everything the pipeline does, with defaults that work on real data.
struct crest_params {
  curvature_params curvature;  ///< neighbourhoods and jet fit
  int smoothing_iterations = 1;  ///< sign-consistent averaging of e_max, e_min before tracing (0: none)
  crest_trace_params trace;    ///< ridges and/or ravines
  crest_filter_params filter;  ///< which lines are kept
};

/// The lines and what the pipeline measured.
struct crest_lines_result {
  std::vector<crest_line> lines;  ///< kept lines, strongest first
  std::size_t traced = 0;         ///< lines before filtering
  double diagonal = 0;            ///< bounding-box diagonal D of the mesh
  curvature_field field;          ///< the per-vertex quantities (after smoothing)
  double seconds_fitting = 0, seconds_tracing = 0;
};

/// Keeps the lines that pass `params` (D = the bounding-box diagonal), strongest first (ties
/// keep their order).
inline std::vector<crest_line> filter_crest_lines(std::vector<crest_line> lines, double diagonal,
                                                  const crest_filter_params& params = {}) {
  std::vector<crest_line> kept;
  const double d2 = diagonal * diagonal;
  for (auto& line : lines) {
    if (line.points.size() < params.min_points) continue;
    if (line.strength < params.min_strength) continue;
    if (line.length < params.min_length * diagonal) continue;
    if (line.mean_cyclideness * d2 < params.min_cyclideness) continue;
    kept.push_back(std::move(line));
  }
  std::stable_sort(kept.begin(), kept.end(),
                   [](const crest_line& a, const crest_line& b) { return a.strength > b.strength; });
  return kept;
}

/// The bounding-box diagonal of a point array.
inline double bounding_box_diagonal(const std::vector<Eigen::Vector3d>& points) {
  if (points.empty()) return 0;
  Eigen::Vector3d lo = points[0], hi = points[0];
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return (hi - lo).norm();
}

/// The pipeline on flat arrays (see to_canonical_mesh), with the given vertex normals.
inline crest_lines_result crest_lines(const canonical_mesh& arrays, const std::vector<Eigen::Vector3d>& normals,
                                      const crest_params& params = {}, const progress_callback& progress = {}) {
  crest_lines_result result;
  stopwatch clock;
  result.diagonal = bounding_box_diagonal(arrays.positions);
  result.field = vertex_curvatures(arrays, normals, params.curvature, progress);
  smooth_extremality(arrays, result.field, params.smoothing_iterations);
  result.seconds_fitting = clock.lap();
  report_progress(progress, "crest lines: tracing", 0, 1);
  auto lines = trace_crest_lines(arrays, result.field, params.trace);
  result.traced = lines.size();
  result.lines = filter_crest_lines(std::move(lines), result.diagonal, params.filter);
  result.seconds_tracing = clock.lap();
  report_progress(progress, "crest lines: tracing", 1, 1);
  return result;
}

/// The pipeline on any triangle mesh modelling the concept, with angle-weighted normals; the
/// normals must point outwards for ridges to be the convex crests. Identical output for every
/// model of the same mesh.
template <class Mesh>
crest_lines_result crest_lines(const Mesh& mesh, const crest_params& params = {}, const progress_callback& progress = {}) {
  GEOMHAIR_REQUIRE_HALFEDGE_MESH(Mesh);
  const canonical_mesh arrays = to_canonical_mesh(mesh);
  return crest_lines(arrays, arrays.normals, params, progress);
}

}  // namespace geomhair
