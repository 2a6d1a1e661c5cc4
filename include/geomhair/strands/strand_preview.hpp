#pragma once
/// \file strand_preview.hpp
/// Preview pictures of strands: front, side and back views side by side, strands drawn as
/// depth-tested lines with Kajiya-Kay shading (or coloured by direction), over the head mesh
/// shaded by a head light when one is given.

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/math.hpp"
#include "../core/parallel.hpp"
#include "../render/camera.hpp"
#include "../render/image.hpp"
#include "../render/lines.hpp"
#include "../render/png.hpp"
#include "../render/shading.hpp"
#include "head_model.hpp"
#include "strand_set.hpp"

namespace geomhair {

/// How strands are coloured in a preview.
enum class strand_coloring {
  kajiya_kay,  ///< brown hair lit by a light at the camera (Kajiya-Kay diffuse and specular)
  direction    ///< RGB = the unit direction mapped from [-1, 1] to [0, 1]
};

/// Options of `render_strand_preview`.
struct strand_preview_options {
  std::vector<std::string> views = {"front", "side", "back"};  ///< of front, side, back, top
  int size = 512;                                              ///< pixels of one (square) view
  double line_width = 1.0;                                     ///< pixels
  strand_coloring coloring = strand_coloring::kajiya_kay;
  Eigen::Vector3d hair_color = Eigen::Vector3d(0.42, 0.27, 0.15);
  float background = 1.0f;  ///< grey level where nothing is drawn
  /// Up axis of the data: 'y' (geomhair, FLAME), 'z' or 'x'; 0 takes the strands' own, else 'y'.
  char up_axis = 0;
  /// Where the face looks ("+z", "-y", ...); empty: +z for y up, -y for z up, +z for x up (as
  /// `head_frame_axes`). hairutil's Bangs is x up, facing -y.
  std::string front;
};

/// The camera of a named view ("front" looks at the face, "side" from the subject's left,
/// "back", "top") framing the box [lo, hi], for data with the given up axis and front (see
/// `strand_preview_options`; Y-up faces +z, Z-up -y by default).
inline camera preview_camera(const std::string& view, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                             char up_axis, int size, const std::string& front_axis = "") {
  const head_frame axes = head_frame_axes(std::string(1, up_axis == 'z' || up_axis == 'x' ? up_axis : 'y'), front_axis);
  const Eigen::Vector3d up = axes.up, front = axes.front;
  const Eigen::Vector3d left = up.cross(front);  // the subject's right seen from the front is image left
  Eigen::Vector3d dir;
  Eigen::Vector3d cam_up = up;
  if (view == "front") dir = front;
  else if (view == "back") dir = -front;
  else if (view == "side") dir = -left;
  else if (view == "top") {
    dir = up;
    cam_up = front;
  } else {
    throw error("unknown view '" + view + "' (known: front, side, back, top)", "preview_camera");
  }
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  double radius = 0.5 * (hi - lo).norm();
  if (!(radius > 0)) radius = 1;
  const double fov = 30;
  const double distance = 1.02 * radius / std::sin(0.5 * fov * pi / 180.0);
  return look_at(centre + distance * dir, centre, cam_up, fov, size, size);
}

/// Renders `strands` (and the head mesh HV, HF when HF is not empty) from each view in
/// `options.views`, side by side, as an RGB image.
inline float_image render_strand_preview(const strand_set& strands, const Eigen::MatrixXd& HV,
                                         const Eigen::MatrixXi& HF, const strand_preview_options& options = {}) {
  strands.validate("render_strand_preview");
  if (options.views.empty()) throw error("at least one view is needed", "render_strand_preview");
  if (options.size < 16 || options.size > 8192)
    throw error("view size must be in [16, 8192] pixels", "render_strand_preview");
  const char up = options.up_axis ? options.up_axis : (strands.up_axis == 'z' ? 'z' : 'y');
  Eigen::Vector3d lo, hi;
  if (strands.num_points() > 0) {
    strand_bounding_box(strands, lo, hi);
  } else if (HV.rows() > 0) {
    lo = HV.colwise().minCoeff().transpose();
    hi = HV.colwise().maxCoeff().transpose();
  } else {
    lo = Eigen::Vector3d::Constant(-1);
    hi = Eigen::Vector3d::Constant(1);
  }
  if (HF.rows() > 0 && HV.rows() > 0) {
    lo = lo.cwiseMin(HV.colwise().minCoeff().transpose());
    hi = hi.cwiseMax(HV.colwise().maxCoeff().transpose());
  }
  const int S = options.size;
  const int W = S * int(options.views.size());
  float_image out(W, S, 3, options.background);
  const Eigen::MatrixXi E = polyline_edges(strands.counts);
  // Per-point unit tangents (central differences along each strand).
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(strands.points.rows(), 3);
  Eigen::VectorXd along = Eigen::VectorXd::Zero(strands.points.rows());
  {
    Eigen::Index row = 0;
    for (int c : strands.counts) {
      for (int i = 0; i < c; ++i) {
        const Eigen::Index a = row + std::max(0, i - 1), b = row + std::min(c - 1, i + 1);
        const Eigen::Vector3d d = (strands.points.row(b) - strands.points.row(a)).transpose();
        if (d.norm() > 0) T.row(row + i) = d.normalized().transpose();
        along[row + i] = c > 1 ? double(i) / (c - 1) : 0.0;
      }
      row += c;
    }
  }
  for (std::size_t v = 0; v < options.views.size(); ++v) {
    const camera cam = preview_camera(options.views[v], lo, hi, up, S, options.front);
    float_image view(S, S, 3, options.background);
    std::vector<float> depth;
    if (HF.rows() > 0) {
      headlight_params shading;
      shading.ambient = 0.15;
      shading.diffuse = 0.75;
      shading.background = options.background;
      raster_buffers buffers;
      const float_image grey = render_headlight(HV, HF, Eigen::MatrixXd(), cam, shading, &buffers);
      for (std::size_t i = 0; i < grey.pixel_count(); ++i) {
        // A skin tone for the head, the background elsewhere.
        const bool covered = buffers.face[i] >= 0;
        const float g = grey.at_index(i, 0);
        view.at_index(i, 0) = covered ? 0.93f * g : g;
        view.at_index(i, 1) = covered ? 0.80f * g : g;
        view.at_index(i, 2) = covered ? 0.70f * g : g;
      }
      depth = buffers.depth;
    }
    Eigen::MatrixXd C(strands.points.rows(), 3);
    const Eigen::Vector3d eye = cam.center;
    parallel_for(
        0, std::size_t(strands.points.rows()),
        [&](std::size_t i) {
          const Eigen::Vector3d t = T.row(Eigen::Index(i)).transpose();
          if (options.coloring == strand_coloring::direction) {
            C.row(Eigen::Index(i)) = (0.5 * (t + Eigen::Vector3d::Ones())).transpose();
            return;
          }
          // Kajiya-Kay with the light at the eye: diffuse sin(t, l), specular (cos cos + sin sin)^p.
          const Eigen::Vector3d l = (eye - strands.points.row(Eigen::Index(i)).transpose()).normalized();
          const double tl = std::clamp(t.dot(l), -1.0, 1.0);
          const double sin_tl = std::sqrt(std::max(0.0, 1 - tl * tl));
          const double spec = std::pow(std::max(0.0, tl * tl * -1 + sin_tl * sin_tl), 40.0);
          // Roots sit in the shadow of the hair above them.
          const double occlusion = 0.55 + 0.45 * std::sqrt(along[Eigen::Index(i)]);
          const Eigen::Vector3d c = options.hair_color * (0.25 + 0.85 * sin_tl) * occlusion +
                                    Eigen::Vector3d::Constant(0.35 * spec * occlusion);
          C.row(Eigen::Index(i)) = c.cwiseMin(1.0).transpose();
        },
        4096);
    line_params lp;
    lp.width = options.line_width;
    if (E.rows() > 0) rasterize_lines(cam, strands.points, E, C, view, depth, lp);
    for (int y = 0; y < S; ++y)
      for (int x = 0; x < S; ++x)
        for (int c = 0; c < 3; ++c) out(int(v) * S + x, y, c) = view(x, y, c);
  }
  return out;
}

/// Writes the preview of `render_strand_preview` as a PNG (atomically).
inline void write_strand_preview(const std::string& path, const strand_set& strands, const Eigen::MatrixXd& HV,
                                 const Eigen::MatrixXi& HF, const strand_preview_options& options = {}) {
  write_png(path, render_strand_preview(strands, HV, HF, options));
}

}  // namespace geomhair
