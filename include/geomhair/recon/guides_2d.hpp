#pragma once
/// \file guides_2d.hpp
/// The 2D orientation guides of a reconstruction: head-light renders from a ring of views, a
/// line detector, skeleton paths and their lifting to 3D (the image area's
/// multiview_orientations), packaged as a `guide_extractor`.
///
/// The default detector is the multi-scale Hessian ridge detector (TEED, the paper's choice,
/// plugs in as another `edge_detector`). The rig is lighter than the image area's default (54
/// views of 512²): `views` views keep the extraction to seconds on a laptop; the merge on a
/// voxel grid removes what views see twice.

#include <cstddef>

#include <Eigen/Core>

#include "../image/multiview_orientations.hpp"
#include "../image/ridge_detector.hpp"

#include "reconstruct.hpp"

namespace geomhair {

/// Settings of the 2D guides.
struct guides_2d_params {
  int views = 24;
  int size = 512;
  head_axes axes;  ///< the rings go round the up axis
};

/// The multi-view extractor with a given detector (default: ridges).
inline guide_extractor multiview_guides(const guides_2d_params& p = {}, edge_detector detector = {}) {
  multiview_params mp;
  mp.rig.views = p.views;
  mp.rig.width = mp.rig.height = p.size;
  mp.rig.up = p.axes.up;
  mp.rig.front = p.axes.front;
  if (!detector) detector = ridge_detector();
  return [mp, detector](const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const progress_callback& progress) {
    return multiview_orientations(V, F, Eigen::MatrixXd(), detector, mp, progress);
  };
}

}  // namespace geomhair
