#pragma once
/// \file shading.hpp
/// Head-light shading: a point light at the camera centre, as in the GeomHair paper ("a
/// forward-facing point light ... most effective at highlighting fine mesh details").
/// Intensity = ambient + diffuse max(0, n.l) + specular max(0, n.h)^shininess, with l the unit
/// vector from the surface to the light and h = l (the viewer sits at the light), clamped to
/// [0, 1]; no distance fall-off (it would only darken the far side of the head).

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "camera.hpp"
#include "image.hpp"
#include "rasterize.hpp"

namespace geomhair {

/// Material and background of a head-light render.
struct headlight_params {
  double ambient = 0.0;     ///< constant term
  double diffuse = 1.0;     ///< Lambert weight
  double specular = 0.0;    ///< Blinn-Phong weight (0: pure Lambert)
  double shininess = 32.0;  ///< Blinn-Phong exponent
  float background = 0.0f;  ///< value where no surface is seen
};

/// Grey head-light shading (single channel) of the surface in `buffers` with unit normals
/// `normals` (3 channels, world space, facing the camera; see normal_image), into `out`
/// (resized; its memory reused when it fits).
inline void shade_headlight(const camera& cam, const raster_buffers& buffers, const float_image& normals,
                            const headlight_params& params, float_image& out) {
  if (normals.width != buffers.width || normals.height != buffers.height || normals.channels != 3 ||
      buffers.width != cam.width || buffers.height != cam.height)
    throw error("camera, buffers and normal image must have the same size", "shade_headlight");
  out.width = buffers.width;
  out.height = buffers.height;
  out.channels = 1;
  out.data.resize(buffers.pixel_count());
  parallel_for(
      0, std::size_t(buffers.height),
      [&](std::size_t y) {
        for (int x = 0; x < buffers.width; ++x) {
          const std::size_t i = buffers.index(x, int(y));
          if (buffers.face[i] < 0) {
            out.data[i] = params.background;
            continue;
          }
          const Eigen::Vector3d n(normals.at_index(i, 0), normals.at_index(i, 1), normals.at_index(i, 2));
          // The light is at the camera centre, so l is minus the pixel's ray direction.
          const Eigen::Vector3d l = -cam.ray(x + 0.5, double(y) + 0.5);
          const double ndotl = std::max(0.0, n.dot(l));
          double value = params.ambient + params.diffuse * ndotl;
          if (params.specular > 0 && ndotl > 0) value += params.specular * std::pow(ndotl, params.shininess);
          out.data[i] = float(std::clamp(value, 0.0, 1.0));
        }
      },
      rows_per_task(buffers.width));
}

/// Head-light shading in a fresh image (see the overload above).
inline float_image shade_headlight(const camera& cam, const raster_buffers& buffers, const float_image& normals,
                                   const headlight_params& params = {}) {
  float_image out;
  shade_headlight(cam, buffers, normals, params, out);
  return out;
}

/// Renders many views of one mesh, keeping its buffers between views so that only the first
/// view allocates (one renderer per thread: render() writes its members). After render(), `buffers`, `normals` and
/// `shaded` hold that view's raster buffers, normal image (see normal_image) and head-light shading.
struct headlight_renderer {
  raster_params raster;
  headlight_params shading;
  raster_buffers buffers;
  float_image normals;
  float_image shaded;

  /// Renders mesh (V, F) with normals N (empty: face normals; #V by 3: vertex normals; #F by 3:
  /// face normals) seen by `cam`; returns the shaded image.
  const float_image& render(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixXd& N,
                            const camera& cam) {
    rasterize_triangles(V, F, cam, raster, buffers);
    normal_image(V, F, N, cam, buffers, true, normals);
    shade_headlight(cam, buffers, normals, shading, shaded);
    return shaded;
  }
};

/// Rasterizes and shades in one go: head-light render of mesh (V, F) with normals N (see
/// headlight_renderer::render) seen by `cam`. Optionally returns the raster buffers.
inline float_image render_headlight(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixXd& N,
                                    const camera& cam, const headlight_params& params = {},
                                    raster_buffers* buffers_out = nullptr) {
  headlight_renderer renderer;
  renderer.shading = params;
  renderer.render(V, F, N, cam);
  if (buffers_out) *buffers_out = std::move(renderer.buffers);
  return std::move(renderer.shaded);
}

}  // namespace geomhair
