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
  std::size_t min_points = 3;    ///< fewer polyline points: dropped
  double min_strength = 1.0;     ///< ∫|k| ds below this: dropped (a quarter circle has π/2)
  double min_length = 0.01;      ///< length below this fraction of the bounding-box diagonal: dropped
  double min_cyclideness = 2.0;  ///< mean C·D² below this: dropped (Dupin cyclides give ≈ 0)
};

/// Everything the pipeline does, with defaults that work on real data.
struct crest_params {
  curvature_params curvature;    ///< neighbourhoods and jet fit (the first pass, with auto_scale)
  int smoothing_iterations = 0;  ///< sign-consistent averaging of e_max, e_min before tracing (0: none)
  /// Third-order terms are very sensitive to noise (their error grows like σ / r³), so on a
  /// noisy mesh the fits must span more rings and e must be smoothed more. With auto_scale the
  /// first pass estimates the noise σ (the median fit residual) and the curvature scale k (the
  /// median of max(|k_max|, |k_min|), less what σ adds to it), and when ν = σ / h (h the mean
  /// edge length) calls for it, fits again over R rings, R = (noise_constant · ν / (h k)²)^(1/4),
  /// and smooths e (R² − 4) / 2 times. A clean mesh keeps the first pass. Fine features (high
  /// k) keep small neighbourhoods; only noise that would swamp them widens the fits.
  bool auto_scale = true;
  double noise_constant = 100.0;  ///< the constant of R's formula (calibrated on noisy ellipsoids)
  int max_auto_rings = 12;        ///< auto_scale never uses more rings than this
  crest_trace_params trace;       ///< ridges and/or ravines
  /// Laplacian smoothing of each traced polyline (positions and curvatures; the ends of open
  /// lines stay): removes the zig-zag of the edge crossings, which would otherwise lengthen
  /// noisy lines and overstate their strength.
  int line_smoothing_iterations = 2;
  crest_filter_params filter;  ///< which lines are kept
};

/// The lines and what the pipeline measured.
struct crest_lines_result {
  std::vector<crest_line> lines;  ///< kept lines, strongest first
  std::size_t traced = 0;         ///< lines before filtering
  double diagonal = 0;            ///< bounding-box diagonal D of the mesh
  curvature_field field;          ///< the per-vertex quantities (after smoothing)
  double noise = 0;               ///< estimated noise σ of the vertices (median fit residual of the first pass)
  double mean_edge_length = 0;    ///< h
  int rings = 0;                  ///< rings of the fits used (at least; 0 when auto_scale kept the first pass)
  int smoothing_iterations = 0;   ///< extremality smoothing used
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

/// `iterations` steps of Laplacian smoothing (weight 1/2) of each line's interior points and
/// of their curvature and cyclideness values; the ends of open lines stay. Measures are updated.
inline void smooth_crest_lines(std::vector<crest_line>& lines, int iterations) {
  if (iterations <= 0) return;
  for (auto& line : lines) {
    const std::size_t n = line.points.size();
    if (n < 3) continue;
    std::vector<Eigen::Vector3d> p(n);
    std::vector<double> k(n), c(n);
    for (int it = 0; it < iterations; ++it) {
      for (std::size_t i = 0; i < n; ++i) {
        const bool end = !line.closed && (i == 0 || i + 1 == n);
        if (end) {
          p[i] = line.points[i];
          k[i] = line.curvature[i];
          c[i] = line.cyclideness[i];
          continue;
        }
        const std::size_t a = (i + n - 1) % n, b = (i + 1) % n;
        p[i] = 0.5 * line.points[i] + 0.25 * (line.points[a] + line.points[b]);
        k[i] = 0.5 * line.curvature[i] + 0.25 * (line.curvature[a] + line.curvature[b]);
        c[i] = 0.5 * line.cyclideness[i] + 0.25 * (line.cyclideness[a] + line.cyclideness[b]);
      }
      line.points.swap(p);
      line.curvature.swap(k);
      line.cyclideness.swap(c);
    }
    line.update_measures();
  }
}

/// The median of max(|k_max|, |k_min|) over the reliable vertices (0 when none is), with the
/// part a vertex noise of standard deviation `noise` adds removed: sqrt(max(0, k² − (noise ·
/// gain)²)) per vertex, gain = curvature_noise_gain.
inline double median_curvature_magnitude(const curvature_field& field, double noise = 0) {
  std::vector<double> values;
  values.reserve(field.size());
  for (std::size_t i = 0; i < field.size(); ++i)
    if (field.reliable[i]) {
      const auto r = Eigen::Index(i);
      const double k = std::max(std::abs(field.k_max[r]), std::abs(field.k_min[r]));
      const double spread = noise * field.curvature_noise_gain[r];
      values.push_back(std::sqrt(std::max(0.0, k * k - spread * spread)));
    }
  if (values.empty()) return 0;
  auto middle = values.begin() + std::ptrdiff_t(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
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
  result.smoothing_iterations = params.smoothing_iterations;
  if (params.auto_scale) {
    result.noise = median_residual(result.field);
    result.mean_edge_length = arrays.mean_edge_length();
    const double hk = result.mean_edge_length * median_curvature_magnitude(result.field, result.noise);
    if (result.noise > 0 && hk > 0) {
      const double nu = result.noise / result.mean_edge_length;
      const double R = std::pow(params.noise_constant * nu / (hk * hk), 0.25);
      const int rings = std::min(params.max_auto_rings, int(std::ceil(R - 0.25)));
      if (rings > params.curvature.min_rings) {
        curvature_params wide = params.curvature;
        wide.min_rings = rings;
        wide.max_rings = std::max(wide.max_rings, rings + 2);
        wide.min_points = std::max(wide.min_points, std::size_t(3 * rings * rings + 3 * rings + 1));
        result.field = vertex_curvatures(arrays, normals, wide, progress);
        result.rings = rings;
        result.smoothing_iterations = std::max(params.smoothing_iterations, (rings * rings - 4) / 2);
      }
    }
  }
  smooth_extremality(arrays, result.field, result.smoothing_iterations);
  result.seconds_fitting = clock.lap();
  report_progress(progress, "crest lines: tracing", 0, 1);
  auto lines = trace_crest_lines(arrays, result.field, params.trace);
  smooth_crest_lines(lines, params.line_smoothing_iterations);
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
crest_lines_result crest_lines(const Mesh& mesh, const crest_params& params = {},
                               const progress_callback& progress = {}) {
  GEOMHAIR_REQUIRE_HALFEDGE_MESH(Mesh);
  const canonical_mesh arrays = to_canonical_mesh(mesh);
  return crest_lines(arrays, arrays.normals, params, progress);
}

}  // namespace geomhair
