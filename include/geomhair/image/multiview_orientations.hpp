#pragma once
/// \file multiview_orientations.hpp
/// The whole 2D orientation path of GeomHair on a mesh: head-light renders from a ring of
/// views, an edge detector on each, Otsu threshold inside the silhouette, removal of the
/// silhouette's outline, skeletonization, longest paths and their per-pixel angles, lifting to
/// 3D oriented points, and the merge of all views on a voxel grid.

#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/oriented_points.hpp"
#include "../core/progress.hpp"
#include "../mesh/aabb_tree.hpp"
#include "../render/shading.hpp"
#include "../render/view_rig.hpp"
#include "edge_detector.hpp"
#include "lift.hpp"
#include "morphology.hpp"
#include "path_orientation.hpp"
#include "skeletonize.hpp"
#include "threshold.hpp"

namespace geomhair {

/// Settings of multiview_orientations.
struct multiview_params {
  view_rig_params rig;             ///< cameras (views, image size, elevations, up axis)
  headlight_params shading;        ///< the renders' material
  outer_boundary_params boundary;  ///< the band removed around the silhouette's outline
  orientation_path_params paths;   ///< skeleton clean-up, longest paths, angle smoothing
  lift_params lift;                ///< which pixels are lifted
  /// Threshold log(strength) with Otsu instead of the strength itself: a Hessian detector's
  /// strengths span decades (strong where grooves are seen in profile, weak where seen face-on)
  /// and Otsu on the raw values keeps only the strongest lines (on the grooved test cylinder
  /// log keeps about 30% more points at the same angular error).
  bool log_threshold = true;
  /// Take per-pixel angles from the detector's orientation map (when it has one) instead of
  /// from the skeleton paths' geometry (the paper's way, the default).
  bool detector_orientation = false;
  /// Voxel size of the merge, as a fraction of the mesh's bounding box diagonal (<= 0: no merge).
  double voxel_fraction = 0.0025;
  /// Points farther than this fraction of the diagonal from the mesh are dropped (<= 0: no
  /// check). Lifted points come from the rendered faces, so this is a safety net.
  double max_distance_fraction = 1e-4;
};

/// Everything one view produced (for debugging pictures and tests).
struct multiview_view {
  camera cam;
  float_image render;       ///< head-light shading
  edge_response response;   ///< the detector's output
  double threshold = 0;     ///< Otsu threshold of the (log) strength inside the silhouette
  byte_image edges;         ///< binary edges after the outline removal
  byte_image skeleton;      ///< their skeleton
  orientation_paths paths;  ///< paths and angles
  oriented_points points;   ///< lifted points of this view
};

/// Oriented points of mesh (V, F) with normals N (empty: face normals; #V by 3: vertex normals)
/// from `detector` on head-light renders of the views of params.rig around the mesh's bounding
/// box. `on_view` (optional) sees each view's intermediate results. Line ids number the kept
/// paths of all views one after another (view 0's first). Reports progress per view.
inline oriented_points multiview_orientations(
    const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixXd& N, const edge_detector& detector,
    const multiview_params& params = {}, const progress_callback& progress = {},
    const std::function<void(std::size_t, const multiview_view&)>& on_view = {}) {
  if (!detector) throw error("no edge detector", "multiview_orientations");
  Eigen::Vector3d lo, hi;
  bounding_box(V, lo, hi);
  const std::vector<camera> cams = view_rig(lo, hi, params.rig);
  headlight_renderer renderer;
  renderer.shading = params.shading;
  oriented_points all;
  std::int64_t first_path_id = 0;
  all.positions.resize(0, 3);
  all.directions.resize(0, 3);
  for (std::size_t k = 0; k < cams.size(); ++k) {
    report_progress(progress, "2D orientations: views", k, cams.size());
    multiview_view view;
    view.cam = cams[k];
    view.render = renderer.render(V, F, N, view.cam);
    const raster_buffers& buffers = renderer.buffers;
    const int W = view.cam.width, H = view.cam.height;
    byte_image silhouette(W, H, 1, 0);
    for (std::size_t i = 0; i < silhouette.data.size(); ++i) silhouette.data[i] = buffers.face[i] >= 0;
    view.response = detector(view.render);
    validate_edge_response(view.response, W, H, "multiview_orientations: edge detector");
    // The silhouette minus a band around its outline, where the render meets the background
    // and every detector fires; Otsu over the positive strengths there (suppressed pixels are 0).
    const byte_image interior = remove_outer_boundary(silhouette, params.boundary, &silhouette);
    std::vector<float> level(interior.data.size(), 0.0f), values;
    std::vector<char> candidate(interior.data.size(), 0);
    for (std::size_t i = 0; i < interior.data.size(); ++i) {
      const float s = view.response.strength.data[i];
      if (!interior.data[i] || !std::isfinite(s) || !(s > 0)) continue;
      candidate[i] = 1;
      level[i] = params.log_threshold ? float(std::log(double(s))) : s;
      values.push_back(level[i]);
    }
    view.edges = byte_image(W, H, 1, 0);
    if (values.size() >= 2) {
      view.threshold = otsu_threshold(values);
      for (std::size_t i = 0; i < view.edges.data.size(); ++i)
        view.edges.data[i] = candidate[i] && double(level[i]) > view.threshold;
    }
    view.skeleton = skeletonize(view.edges);
    view.paths = extract_orientation_paths(view.skeleton, params.paths);
    // Line ids per pixel: the first path through it.
    std::vector<std::int64_t> ids(view.skeleton.pixel_count(), -1);
    for (std::size_t p = 0; p < view.paths.paths.size(); ++p)
      for (std::uint32_t px : view.paths.paths[p].pixels)
        if (ids[px] < 0) ids[px] = first_path_id + std::int64_t(p);
    first_path_id += std::int64_t(view.paths.paths.size());
    float_image angle = view.paths.angle;
    if (params.detector_orientation && !view.response.orientation.empty())
      for (std::size_t i = 0; i < angle.data.size(); ++i)
        if (std::isfinite(angle.data[i])) angle.data[i] = view.response.orientation.data[i];
    const float_image* confidence = view.response.confidence.empty() ? nullptr : &view.response.confidence;
    view.points = lift_orientations(view.cam, V, F, buffers, renderer.normals, angle, confidence, &ids, params.lift);
    all.append(view.points);
    if (on_view) on_view(k, view);
  }
  report_progress(progress, "2D orientations: views", cams.size(), cams.size());
  const double diagonal = (hi - lo).norm();
  if (params.voxel_fraction > 0 && all.size() > 0 && diagonal > 0)
    all = merge_oriented_points(all, params.voxel_fraction * diagonal);
  if (params.max_distance_fraction > 0 && all.size() > 0 && diagonal > 0) {
    const aabb_tree tree(V, F);
    all = keep_points_near_surface(
        all, [&](const Eigen::Vector3d& p) { return tree.unsigned_distance(p); },
        params.max_distance_fraction * diagonal);
  }
  return all;
}

}  // namespace geomhair
