#pragma once
/// \file lines.hpp
/// Line rasterization with a depth test: polylines (hair strands, crest lines, guide curves)
/// drawn with per-vertex colours into an RGB image, over a shaded mesh render or alone.
///
/// A segment covers the pixels whose centres lie within width/2 of it, measured along its
/// minor axis (the digital-line rule: a width-1 line covers exactly one pixel per column of an
/// x-major segment, one per row of a y-major one). Depth is interpolated perspective-correctly (1/z is linear on
/// screen) and colour along the segment in 3D. Like the triangle rasterizer, the nearest sample wins through an atomic
/// minimum of a (depth, segment index) key, so the picture does not depend on the thread count; segments are clipped at
/// the near plane.
///
/// Strands over a shaded mesh:
/// \code
///   geomhair::headlight_renderer renderer;
///   const geomhair::float_image& grey = renderer.render(V, F, N, cam);      // mesh, head-light
///   geomhair::float_image picture = geomhair::grey_to_rgb(grey);
///   std::vector<float> depth = renderer.buffers.depth;                     // hide strands behind it
///   geomhair::rasterize_lines(cam, points, geomhair::polyline_edges(counts), colours, picture, depth);
///   geomhair::write_png("preview.png", picture);
/// \endcode

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "camera.hpp"
#include "image.hpp"
#include "rasterize.hpp"

namespace geomhair {

/// Options of rasterize_lines.
struct line_params {
  double width = 1.0;  ///< line width in pixels (> 0), along the segment's minor axis
  /// A line sample is hidden by the depth already in the buffer (a mesh) only when it lies
  /// behind it by more than this fraction of that depth, so curves lying on the surface show.
  double relative_depth_tolerance = 1e-3;
  /// Samples nearer than this depth are clipped away (<= 0: 1e-6 of the largest point depth).
  double near_plane = 0;
};

/// Edges (#E by 2) joining consecutive points of polylines stored one after another:
/// polyline k has counts[k] points; a polyline of fewer than 2 points has no edge.
inline Eigen::MatrixXi polyline_edges(const std::vector<int>& counts) {
  std::size_t edges = 0;
  for (int c : counts) {
    if (c < 0) throw error("negative point count", "polyline_edges");
    edges += c > 1 ? std::size_t(c - 1) : 0;
  }
  Eigen::MatrixXi E(Eigen::Index(edges), 2);
  std::size_t row = 0;
  long long start = 0;
  for (int c : counts) {
    for (int k = 0; k + 1 < c; ++k, ++row) {
      E(Eigen::Index(row), 0) = int(start + k);
      E(Eigen::Index(row), 1) = int(start + k + 1);
    }
    start += c;
  }
  return E;
}

namespace detail {

// A segment after near clipping, on screen.
struct screen_segment {
  bool visible = false;
  double u0, v0, z0, u1, v1, z1;  // clipped ends on screen, with depths
  double lambda0, lambda1;        // the clipped ends as parameters of the 3D segment
};

inline screen_segment project_segment(const camera& cam, const Eigen::Vector3d& P0, const Eigen::Vector3d& P1,
                                      double near_plane) {
  screen_segment s;
  Eigen::Vector3d a = cam.to_camera(P0), b = cam.to_camera(P1);
  double la = 0, lb = 1;
  if (a.z() < near_plane && b.z() < near_plane) return s;
  if (a.z() < near_plane || b.z() < near_plane) {
    const double t = (near_plane - a.z()) / (b.z() - a.z());
    const Eigen::Vector3d c = a + t * (b - a);
    if (a.z() < near_plane) {
      a = c;
      la = t;
    } else {
      b = c;
      lb = t;
    }
  }
  s.z0 = std::max(a.z(), near_plane);
  s.z1 = std::max(b.z(), near_plane);
  s.u0 = cam.fx * a.x() / s.z0 + cam.cx;
  s.v0 = cam.fy * a.y() / s.z0 + cam.cy;
  s.u1 = cam.fx * b.x() / s.z1 + cam.cx;
  s.v1 = cam.fy * b.y() / s.z1 + cam.cy;
  s.lambda0 = la;
  s.lambda1 = lb;
  s.visible = std::isfinite(s.u0) && std::isfinite(s.v0) && std::isfinite(s.u1) && std::isfinite(s.v1);
  return s;
}

// Calls visit(x, y, t) for every covered pixel; t in [0, 1] is the screen parameter of the
// sample along the clipped segment.
template <class Visit>
void walk_segment(const screen_segment& s, int width, int height, double line_width, Visit&& visit) {
  const double du = s.u1 - s.u0, dv = s.v1 - s.v0;
  const bool x_major = std::abs(du) >= std::abs(dv);
  const double major0 = x_major ? s.u0 : s.v0, major1 = x_major ? s.u1 : s.v1;
  const double minor0 = x_major ? s.v0 : s.u0;
  const double d_major = x_major ? du : dv, d_minor = x_major ? dv : du;
  const int major_size = x_major ? width : height, minor_size = x_major ? height : width;
  if (d_major == 0) return;  // a point: covers no pixel centre span
  const double half = 0.5 * line_width;
  const double lo = std::min(major0, major1), hi = std::max(major0, major1);
  // Pixel centres m + 0.5 in [lo, hi].
  double first = std::ceil(lo - 0.5), last = std::floor(hi - 0.5);
  first = std::max(first, 0.0);
  last = std::min(last, double(major_size - 1));
  for (double m = first; m <= last; m += 1) {
    const double t = (m + 0.5 - major0) / d_major;
    const double c = minor0 + t * d_minor;
    // Minor centres n + 0.5 in [c - half, c + half).
    double n0 = std::ceil(c - half - 0.5), n1 = std::ceil(c + half - 0.5) - 1;
    n0 = std::max(n0, 0.0);
    n1 = std::min(n1, double(minor_size - 1));
    for (double n = n0; n <= n1; n += 1) {
      if (x_major) visit(int(m), int(n), std::clamp(t, 0.0, 1.0));
      else visit(int(n), int(m), std::clamp(t, 0.0, 1.0));
    }
  }
}

}  // namespace detail

/// Draws the segments E (#E by 2 indices into P) of points P (#P by 3, world) seen by `cam`
/// into `img` (cam.width by cam.height, 1, 3 or 4 channels; RGB gets the colour, one channel
/// its mean, alpha 1), with colours C (#P by 3 per point, or 1 by 3 for all, in [0, 1]).
/// `depth` (cam.width * cam.height camera depths, e.g. raster_buffers::depth of a mesh render;
/// +inf where empty) hides lines behind it and receives the depths of the drawn line pixels.
/// An empty `depth` is treated as all +inf and filled.
inline void rasterize_lines(const camera& cam, const Eigen::MatrixXd& P, const Eigen::MatrixXi& E,
                            const Eigen::MatrixXd& C, float_image& img, std::vector<float>& depth,
                            const line_params& params = {}) {
  const char* where = "rasterize_lines";
  if (img.width != cam.width || img.height != cam.height) throw error("image size differs from the camera's", where);
  if (img.channels == 2) throw error("image needs 1, 3 or 4 channels", where);
  const std::size_t pixels = img.pixel_count();
  if (depth.empty()) depth.assign(pixels, std::numeric_limits<float>::infinity());
  if (depth.size() != pixels) throw error("depth buffer size differs from the image's", where);
  if (P.rows() > 0 && P.cols() != 3) throw error("P must be #P by 3", where);
  if (E.rows() > 0 && E.cols() != 2) throw error("E must be #E by 2", where);
  if (E.size() > 0 && (E.minCoeff() < 0 || E.maxCoeff() >= P.rows()))
    throw error("an edge refers to a missing point", where);
  if (!(C.cols() == 3 && (C.rows() == P.rows() || C.rows() == 1))) throw error("C must be #P by 3 or 1 by 3", where);
  if (!(params.width > 0 && params.width < 1024)) throw error("line width must be in (0, 1024) pixels", where);
  if (!P.allFinite()) throw error("points are not finite", where);
  if (E.rows() > std::int64_t(std::numeric_limits<std::uint32_t>::max())) throw error("too many segments", where);
  const std::size_t ne = std::size_t(E.rows());
  if (ne == 0) return;

  double near_plane = params.near_plane;
  if (!(near_plane > 0)) {
    double far = 0;
    for (Eigen::Index i = 0; i < P.rows(); ++i) far = std::max(far, cam.to_camera(P.row(i).transpose()).z());
    if (!(far > 0)) return;
    near_plane = 1e-6 * far;
  }
  const double tolerance = 1.0 + std::max(0.0, params.relative_depth_tolerance);

  const std::uint64_t empty = std::numeric_limits<std::uint64_t>::max();
  std::vector<std::uint64_t> keys(pixels, empty);

  auto segment = [&](std::size_t e) {
    return detail::project_segment(cam, P.row(E(Eigen::Index(e), 0)).transpose(),
                                   P.row(E(Eigen::Index(e), 1)).transpose(), near_plane);
  };
  parallel_for(
      0, ne,
      [&](std::size_t e) {
        const detail::screen_segment s = segment(e);
        if (!s.visible) return;
        const double iz0 = 1.0 / s.z0, iz1 = 1.0 / s.z1;
        detail::walk_segment(s, img.width, img.height, params.width, [&](int x, int y, double t) {
          const std::size_t i = std::size_t(y) * std::size_t(img.width) + std::size_t(x);
          const float z = float(1.0 / ((1 - t) * iz0 + t * iz1));
          if (!(double(z) <= double(depth[i]) * tolerance)) return;
          std::uint32_t bits;
          std::memcpy(&bits, &z, sizeof bits);
          detail::atomic_min_u64(keys[i], (std::uint64_t(bits) << 32) | std::uint64_t(e));
        });
      },
      4096);

  parallel_for(
      0, std::size_t(img.height),
      [&](std::size_t y) {
        for (int x = 0; x < img.width; ++x) {
          const std::size_t i = std::size_t(y) * std::size_t(img.width) + std::size_t(x);
          const std::uint64_t key = keys[i];
          if (key == empty) continue;
          const std::size_t e = std::size_t(key & 0xffffffffu);
          const std::uint32_t bits = std::uint32_t(key >> 32);
          float z;
          std::memcpy(&z, &bits, sizeof z);
          const detail::screen_segment s = segment(e);
          // Screen parameter of the pixel centre, then the 3D parameter (1/z is linear on screen).
          const double du = s.u1 - s.u0, dv = s.v1 - s.v0, len2 = du * du + dv * dv;
          double t = len2 > 0 ? ((x + 0.5 - s.u0) * du + (double(y) + 0.5 - s.v0) * dv) / len2 : 0.0;
          t = std::clamp(t, 0.0, 1.0);
          const double w = t / s.z1 / ((1 - t) / s.z0 + t / s.z1);
          const double lambda = s.lambda0 + (s.lambda1 - s.lambda0) * w;
          const Eigen::Index a = E(Eigen::Index(e), 0), b = E(Eigen::Index(e), 1);
          Eigen::Vector3d colour =
              C.rows() == 1 ? Eigen::Vector3d(C.row(0).transpose())
                            : Eigen::Vector3d((1 - lambda) * C.row(a).transpose() + lambda * C.row(b).transpose());
          if (img.channels == 1) {
            img.data[i] = float(colour.mean());
          } else {
            for (int k = 0; k < 3; ++k) img.at_index(i, k) = float(colour[k]);
            if (img.channels == 4) img.at_index(i, 3) = 1.0f;
          }
          depth[i] = z;
        }
      },
      rows_per_task(img.width));
}

}  // namespace geomhair
