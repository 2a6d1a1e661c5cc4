#pragma once
/// \file teed_data.hpp
/// Training data for the TEED edge detector (nn/teed.hpp) made from procedural hair: head-light
/// renders of scan-like meshes of procedural hairstyles, labelled from the strands they were
/// made from.
///
/// A scene (`make_teed_scene`) is a randomised hairstyle (random_prior_hairstyle: every style,
/// length and parting, clump size and strength, noise, volume) on the head proxy and its
/// scan-like mesh (make_scan_mesh; half the scenes with the head, random smooth noise and
/// holes). A view (`make_teed_view`) is a camera framed as the 2D guides' view rig frames the
/// mesh (field of view 30°, margin 1.08) at a random direction and at a random full-view size
/// (384 to 640 pixels, the sizes the guides use), cropped to a `size`² window around a random
/// strand point; its input is the head-light render (the paper's light: Lambert shading from
/// the camera, black background; vertex or face normals at random, as orient2d and
/// reconstruct use each).
///
/// The label (`teed_strand_label`): where visible strand clumps run in the image. Every strand
/// segment is sampled at half-pixel steps; a sample counts in its pixel when the render sees a
/// surface there and the sample lies no deeper than `tolerance` behind it (the strands under
/// the scanned surface, not those behind the head or deep inside the hair). The count image,
/// blurred at the clump scale, keeps its ridges across the flow (the local direction from the
/// structure tensor of the projected strand directions; above its blur at a wider scale); they are thinned to one-pixel
/// lines (skeletonize) and short bits removed: TEED's labels are one-pixel edges.
///
/// Everything is a function of (seed, index): scenes and views are streamed, never stored.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/math.hpp"
#include "../core/random.hpp"
#include "../image/filters.hpp"
#include "../image/morphology.hpp"
#include "../image/skeletonize.hpp"
#include "../mesh/vertex_normals.hpp"
#include "../render/shading.hpp"
#include "../strands/hairstyle.hpp"
#include "../strands/head_proxy.hpp"
#include "../strands/scalp.hpp"
#include "../strands/scan_mesh.hpp"
#include "prior_data.hpp"

namespace geomhair {

/// How the label is made from the strands (see the file comment). Lengths in pixels.
struct teed_label_params {
  double sample_step = 0.5;       ///< strand samples per pixel of image length (inverse)
  double clump_sigma = 1.5;       ///< blur of the count image
  double background_sigma = 4.0;  ///< the wider blur its ridges must stand above
  double min_count = 0.05;        ///< blurred count below this is no line
  double across = 2.0;            ///< a ridge pixel beats the count this far to either side across the flow
  int min_pixels = 6;             ///< shorter line pieces are dropped
};

/// The label of one view: 1 where a visible strand clump runs, else 0 (`tolerance` in the
/// strands' units: how far behind the rendered surface a strand still counts as visible).
inline float_image teed_strand_label(const strand_set& strands, const camera& cam, const raster_buffers& buffers,
                                     double tolerance, const teed_label_params& p = {}) {
  const int W = cam.width, H = cam.height;
  if (buffers.width != W || buffers.height != H)
    throw error("raster buffers do not match the camera", "teed_strand_label");
  // Sample counts and the structure tensor of the projected strand directions, per pixel.
  float_image count(W, H, 1, 0.0f), txx(W, H, 1, 0.0f), txy(W, H, 1, 0.0f), tyy(W, H, 1, 0.0f);
  const std::vector<std::size_t> off = strands.offsets();
  for (std::size_t s = 0; s + 1 < off.size(); ++s)
    for (std::size_t i = off[s]; i + 1 < off[s + 1]; ++i) {
      const Eigen::Vector3d a = strands.points.row(Eigen::Index(i)).transpose();
      const Eigen::Vector3d b = strands.points.row(Eigen::Index(i + 1)).transpose();
      const Eigen::Vector3d pa = cam.project(a), pb = cam.project(b);
      if (!(pa.z() > 0) || !(pb.z() > 0)) continue;
      const double dx = pb.x() - pa.x(), dy = pb.y() - pa.y(), len = std::hypot(dx, dy);
      if (!(len > 0)) continue;
      const float ux = float(dx / len), uy = float(dy / len);
      const int n = std::max(1, int(std::ceil(len / p.sample_step)));
      for (int k = 0; k < n; ++k) {
        const double t = (double(k) + 0.5) / double(n);
        const Eigen::Vector3d q = cam.project(a + t * (b - a));
        const int x = int(std::floor(q.x())), y = int(std::floor(q.y()));
        if (x < 0 || y < 0 || x >= W || y >= H) continue;
        const std::size_t px = buffers.index(x, y);
        if (buffers.face[px] < 0 || !(q.z() <= double(buffers.depth[px]) + tolerance)) continue;
        count.data[px] += 1.0f;
        txx.data[px] += ux * ux;
        txy.data[px] += ux * uy;
        tyy.data[px] += uy * uy;
      }
    }
  // Ridges of the blurred count across the flow: at least its values half a clump to either
  // side (bilinear), and above the wider blur.
  const float_image fine = gaussian_blur(count, p.clump_sigma), wide = gaussian_blur(count, p.background_sigma);
  const float_image sxx = gaussian_blur(txx, p.clump_sigma), sxy = gaussian_blur(txy, p.clump_sigma),
                    syy = gaussian_blur(tyy, p.clump_sigma);
  auto sample = [&](double x, double y) { return sample_bilinear(fine, x, y); };
  byte_image ridge(W, H, 1, 0);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const std::size_t i = ridge.index(x, y);
      if (buffers.face[i] < 0 || !(fine.data[i] > float(p.min_count)) || !(fine.data[i] > wide.data[i])) continue;
      // The flow's angle: the structure tensor's major axis; the normal is perpendicular.
      const double theta = 0.5 * std::atan2(2.0 * sxy.data[i], double(sxx.data[i]) - double(syy.data[i]));
      const double nx = -std::sin(theta) * p.across, ny = std::cos(theta) * p.across;
      const double v = fine.data[i];
      ridge.data[i] = v >= sample(x + nx, y + ny) && v >= sample(x - nx, y - ny);
    }
  const byte_image lines = remove_small_components(skeletonize(ridge), std::size_t(std::max(1, p.min_pixels)));
  float_image label(W, H, 1, 0.0f);
  for (std::size_t i = 0; i < label.data.size(); ++i) label.data[i] = lines.data[i] ? 1.0f : 0.0f;
  return label;
}

/// Settings of the training data.
struct teed_data_params {
  int size = 128;         ///< side of a view's window in pixels (a multiple of 4)
  int strands = 3000;     ///< strands per hairstyle
  int points = 32;        ///< points per strand
  double voxel = 0.0016;  ///< scan mesh voxel in metres (the scan's detail; 0: make_scan_mesh's default)
  teed_label_params label;
};

/// One scene: strands and the scan-like mesh made from them.
struct teed_scene {
  strand_set strands;
  Eigen::MatrixXd V, N;  ///< N: vertex normals
  Eigen::MatrixXi F;
  double tolerance = 0;  ///< visibility tolerance of the labels (strands' units)
};

/// Scene `index` of the stream `seed` (see the file comment).
inline teed_scene make_teed_scene(std::uint64_t seed, std::uint64_t index, const teed_data_params& p = {}) {
  rng r = rng::stream(seed ^ 0x7465656453ULL, index);
  const hairstyle_options o = random_prior_hairstyle(seed ^ 0x74656564ULL, index, p.strands, p.points);
  const head_proxy head;
  const ellipsoid_scalp scalp(head);
  teed_scene s;
  s.strands = generate_hairstyle(head, scalp, o);
  scan_mesh_options so;
  so.voxel = p.voxel;
  so.iso_fraction = r.uniform(0.2, 0.45);
  so.seed = r();
  if (r.uniform() < 0.7) {
    so.noise = r.uniform(0.0, 0.0015);
    so.noise_wavelength = r.uniform(0.005, 0.03);
  }
  so.holes = int(r.below(4));
  so.hole_radius = r.uniform(0.005, 0.02);
  const bool with_head = r.uniform() < 0.5;
  const scan_mesh_report rep = make_scan_mesh(s.strands, with_head ? &head : nullptr, so, s.V, s.F);
  s.N = vertex_normals(s.V, s.F);
  s.tolerance = 1.5 * rep.strand_radius + so.noise;
  return s;
}

/// One training view: the render (in [0, 1], single channel) and its label.
struct teed_view {
  camera cam;
  float_image render, label;
};

/// View `index` of a scene (see the file comment); `r` draws the camera.
inline teed_view make_teed_view(const teed_scene& s, rng& r, const teed_data_params& p = {}) {
  if (p.size < 8 || p.size % 4) throw error("the view size must be a multiple of 4, at least 8", "make_teed_view");
  const Eigen::Vector3d lo = s.V.colwise().minCoeff().transpose(), hi = s.V.colwise().maxCoeff().transpose();
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  const double radius = 0.5 * (hi - lo).norm();
  const double elevation = r.uniform(-20.0, 50.0) * pi / 180, azimuth = r.uniform(0.0, 2 * pi);
  const Eigen::Vector3d dir(std::cos(elevation) * std::sin(azimuth), std::sin(elevation),
                            std::cos(elevation) * std::cos(azimuth));
  const double fov = 30, distance = 1.08 * radius / std::sin(0.5 * fov * pi / 180);
  const int full = int(r.uniform(384.0, 640.0));
  camera cam = look_at(centre + distance * dir, centre, Eigen::Vector3d::UnitY(), fov, full, full);
  // The window's centre: a random strand point in front of the camera (the image centre if none).
  double u = 0.5 * full, v = 0.5 * full;
  for (int attempt = 0; attempt < 20; ++attempt) {
    const Eigen::Vector3d q =
        cam.project(s.strands.points.row(Eigen::Index(r.below(s.strands.num_points()))).transpose());
    if (q.z() > 0 && q.x() >= 0 && q.y() >= 0 && q.x() < full && q.y() < full &&
        (q - cam.project(centre)).head<2>().norm() < 0.45 * full) {
      u = q.x();
      v = q.y();
      break;
    }
  }
  const double x0 = std::floor(u - 0.5 * p.size), y0 = std::floor(v - 0.5 * p.size);
  cam.cx -= x0;
  cam.cy -= y0;
  cam.width = cam.height = p.size;
  headlight_renderer renderer;
  const bool vertex_normals_view = r.uniform() < 0.5;
  teed_view out;
  out.cam = cam;
  out.render = renderer.render(s.V, s.F, vertex_normals_view ? s.N : Eigen::MatrixXd(), cam);
  out.label = teed_strand_label(s.strands, cam, renderer.buffers, s.tolerance, p.label);
  return out;
}

}  // namespace geomhair
