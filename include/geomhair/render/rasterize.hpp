#pragma once
/// \file rasterize.hpp
/// Triangle rasterization: which face is visible at every pixel centre, at what depth, and
/// where on that face (perspective-correct barycentric coordinates).
///
/// Watertight: vertices are snapped to a 1/256-pixel grid and coverage is decided with exact
/// integer edge functions and a top-left tie rule, so along an edge shared by two triangles
/// every pixel centre is covered by exactly one of them (no cracks, no double coverage), and
/// a pixel centre on a shared vertex belongs to exactly one triangle of the fan.
///
/// Deterministic and parallel: the z-buffer holds (depth, face index) packed in one 64-bit key
/// updated with an atomic minimum, so the result does not depend on the order faces are drawn
/// or on the number of threads (equal depths go to the lower face index). Attributes are
/// computed afterwards per pixel, by intersecting the pixel's ray with the winning face.
///
/// Triangles crossing the near plane, or reaching far outside the image, are clipped in camera
/// space (against the near plane and a guard band 8192 pixels beyond the image).

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "camera.hpp"
#include "image.hpp"

namespace geomhair {

/// Options of rasterize_triangles.
struct raster_params {
  /// Faces (or parts of faces) nearer than this depth are clipped away. <= 0: automatic,
  /// 1e-6 times the largest depth of a vertex in front of the camera.
  double near_plane = 0;
  /// Skip faces whose front side (the side their normal (V1 - V0) x (V2 - V0) points to) faces
  /// away from the camera. Off by default: scans and hair meshes are rarely consistently oriented.
  bool cull_back_faces = false;
};

/// What rasterize_triangles sees at every pixel centre (pixel i = y * width + x).
struct raster_buffers {
  int width = 0, height = 0;
  std::vector<float> depth;        ///< #pixels: camera depth of the visible surface, +inf where none
  std::vector<std::int32_t> face;  ///< #pixels: index of the visible face, -1 where none
  std::vector<float> barycentric;  ///< 3 * #pixels: weights of the face's corners F(f,0..2), summing to 1
  /// The z-buffer of (depth, face) keys used while rasterizing; kept so that rendering many
  /// views into the same buffers allocates (and page-faults) only once.
  std::vector<std::uint64_t> scratch;
  /// Per vertex while rasterizing: fixed-point screen x, y (exact in float) and depth; the
  /// depth is -1 where the vertex needs clipping. Kept for the same reason as `scratch`.
  std::vector<float> vertex_scratch;

  std::size_t index(int x, int y) const { return std::size_t(y) * std::size_t(width) + std::size_t(x); }
  std::size_t pixel_count() const { return std::size_t(width) * std::size_t(height); }
  bool covered(int x, int y) const { return face[index(x, y)] >= 0; }
  /// Pixels with a visible face.
  std::size_t covered_count() const {
    std::size_t n = 0;
    for (std::int32_t f : face) n += f >= 0;
    return n;
  }
  /// 1 where a face is visible, 0 elsewhere.
  float_image mask() const {
    float_image m(width, height, 1, 0.0f);
    for (std::size_t i = 0; i < face.size(); ++i) m.data[i] = face[i] >= 0 ? 1.0f : 0.0f;
    return m;
  }
};

namespace detail {

constexpr int raster_subpixel_bits = 8;
constexpr std::int64_t raster_subpixel = std::int64_t(1) << raster_subpixel_bits;
constexpr double raster_guard_band = 8192;  // pixels beyond each image border
constexpr int raster_max_size = 16384;

// Atomic minimum on a plain 64-bit word (so the z-buffer can live in a reusable std::vector).
inline void atomic_min_u64(std::uint64_t& target, std::uint64_t value) {
#if defined(__GNUC__) || defined(__clang__)
  std::uint64_t current = __atomic_load_n(&target, __ATOMIC_RELAXED);
  while (value < current &&
         !__atomic_compare_exchange_n(&target, &current, value, true, __ATOMIC_RELAXED, __ATOMIC_RELAXED)) {}
#elif __cplusplus >= 202002L
  std::atomic_ref<std::uint64_t> word(target);
  std::uint64_t current = word.load(std::memory_order_relaxed);
  while (value < current && !word.compare_exchange_weak(current, value, std::memory_order_relaxed)) {}
#else
#error "geomhair's rasterizer needs GCC/Clang atomic builtins or C++20 std::atomic_ref"
#endif
}

// Floor division for a positive divisor.
inline std::int64_t raster_floor_div(std::int64_t a, std::int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

struct raster_target {
  int width, height;
  std::uint64_t* keys;
};

// The perturbation rule: a sample exactly on edge a->b counts as inside when the edge has
// dy < 0, or dy == 0 and dx > 0 (as if the sample sat infinitesimally right and below). The
// reversed edge gets the opposite answer, which is what makes shared edges watertight.
inline bool edge_includes_ties(std::int64_t dx, std::int64_t dy) { return dy < 0 || (dy == 0 && dx > 0); }

// Rasterizes one triangle given in fixed-point screen coordinates with camera depths z (> 0).
inline void raster_fixed_triangle(const raster_target& target, std::uint32_t face, std::int64_t x0, std::int64_t y0,
                                  double z0, std::int64_t x1, std::int64_t y1, double z1, std::int64_t x2,
                                  std::int64_t y2, double z2) {
  std::int64_t area = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0);
  if (area == 0) return;
  if (area < 0) {
    std::swap(x1, x2);
    std::swap(y1, y2);
    std::swap(z1, z2);
    area = -area;
  }
  const std::int64_t half = raster_subpixel / 2;
  const std::int64_t min_x = std::min({x0, x1, x2}), max_x = std::max({x0, x1, x2});
  const std::int64_t min_y = std::min({y0, y1, y2}), max_y = std::max({y0, y1, y2});
  // Pixels whose centre x * 256 + 128 lies in [min, max].
  std::int64_t px_lo = -raster_floor_div(-(min_x - half), raster_subpixel),
               px_hi = raster_floor_div(max_x - half, raster_subpixel);
  std::int64_t py_lo = -raster_floor_div(-(min_y - half), raster_subpixel),
               py_hi = raster_floor_div(max_y - half, raster_subpixel);
  px_lo = std::max<std::int64_t>(px_lo, 0);
  py_lo = std::max<std::int64_t>(py_lo, 0);
  px_hi = std::min<std::int64_t>(px_hi, target.width - 1);
  py_hi = std::min<std::int64_t>(py_hi, target.height - 1);
  if (px_lo > px_hi || py_lo > py_hi) return;

  // Edge a->b: E(p) = (b - a) x (p - a); the weight of a corner is the edge opposite it.
  const std::int64_t dx0 = x2 - x1, dy0 = y2 - y1;  // opposite v0
  const std::int64_t dx1 = x0 - x2, dy1 = y0 - y2;  // opposite v1
  const std::int64_t dx2 = x1 - x0, dy2 = y1 - y0;  // opposite v2
  const bool tie0 = edge_includes_ties(dx0, dy0), tie1 = edge_includes_ties(dx1, dy1),
             tie2 = edge_includes_ties(dx2, dy2);
  const double inv_area = 1.0 / double(area);
  const double iz0 = 1.0 / z0, iz1 = 1.0 / z1, iz2 = 1.0 / z2;
  for (std::int64_t py = py_lo; py <= py_hi; ++py) {
    const std::int64_t sy = py * raster_subpixel + half;
    for (std::int64_t px = px_lo; px <= px_hi; ++px) {
      const std::int64_t sx = px * raster_subpixel + half;
      const std::int64_t e0 = dx0 * (sy - y1) - dy0 * (sx - x1);
      const std::int64_t e1 = dx1 * (sy - y2) - dy1 * (sx - x2);
      const std::int64_t e2 = dx2 * (sy - y0) - dy2 * (sx - x0);
      if (e0 < 0 || e1 < 0 || e2 < 0) continue;
      if ((e0 == 0 && !tie0) || (e1 == 0 && !tie1) || (e2 == 0 && !tie2)) continue;
      // Screen-space weights interpolate 1/z exactly (perspective-correct depth).
      const double inv_z = (double(e0) * iz0 + double(e1) * iz1 + double(e2) * iz2) * inv_area;
      const float z = float(1.0 / inv_z);
      std::uint32_t bits;
      std::memcpy(&bits, &z, sizeof bits);
      const std::uint64_t key = (std::uint64_t(bits) << 32) | std::uint64_t(face);
      atomic_min_u64(target.keys[std::size_t(py) * std::size_t(target.width) + std::size_t(px)], key);
    }
  }
}

// Signed distance of camera-space point p to one of the clip planes (>= 0 inside).
struct clip_plane {
  double a, b, c;  // a x + b y + c z + d >= 0
  double d;
  double distance(const Eigen::Vector3d& p) const { return a * p.x() + b * p.y() + c * p.z() + d; }
};

inline bool lexicographic_less(const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
  if (p.x() != q.x()) return p.x() < q.x();
  if (p.y() != q.y()) return p.y() < q.y();
  return p.z() < q.z();
}

// Sutherland-Hodgman against one plane. The crossing point of an edge is computed from its
// lexicographically smaller end, so both triangles sharing the edge get the same point.
// `id` carries the mesh vertex index of every polygon corner (-1 for crossing points).
inline int clip_polygon(const Eigen::Vector3d* in, const int* in_id, int n, const clip_plane& plane,
                        Eigen::Vector3d* out, int* out_id) {
  int m = 0;
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    const Eigen::Vector3d& p = in[i];
    const Eigen::Vector3d& q = in[j];
    const double dp = plane.distance(p), dq = plane.distance(q);
    if (dp >= 0) {
      out_id[m] = in_id[i];
      out[m++] = p;
    }
    if ((dp >= 0) != (dq >= 0)) {
      const bool p_first = lexicographic_less(p, q);
      const Eigen::Vector3d& a = p_first ? p : q;
      const Eigen::Vector3d& b = p_first ? q : p;
      const double da = p_first ? dp : dq, db = p_first ? dq : dp;
      out_id[m] = -1;
      out[m++] = a + (da / (da - db)) * (b - a);
    }
  }
  return m;
}

// Rounds half away from zero, like std::llround, but inline (llround is a libm call and this
// runs three times per face). |x| is below 2^31 here.
inline std::int64_t round_to_int64(double x) { return std::int64_t(x + (x >= 0 ? 0.5 : -0.5)); }

// Fixed-point screen position of camera-space point p; false when p needs clipping (before
// the near plane or beyond the guard band). Every face computes its corners through this one
// function, so corners shared by faces get bit-identical positions.
inline bool raster_vertex(const camera& cam, const Eigen::Vector3d& p, double near_plane, std::int64_t& X,
                          std::int64_t& Y) {
  if (!(p.z() >= near_plane)) return false;
  const double u = cam.fx * p.x() / p.z() + cam.cx, v = cam.fy * p.y() / p.z() + cam.cy;
  const double G = raster_guard_band;
  if (!(u >= -G && u <= cam.width + G && v >= -G && v <= cam.height + G)) return false;
  X = round_to_int64(u * double(raster_subpixel));
  Y = round_to_int64(v * double(raster_subpixel));
  return true;
}

}  // namespace detail

/// Rasterizes the triangles F (#F by 3 vertex indices into V, #V by 3 world positions) seen by
/// `cam`, at every pixel centre of a cam.width by cam.height image, into `out` (whose memory
/// is reused when it already has the right size).
/// Throws on a face index out of range, a non-finite vertex, or an image larger than 16384².
inline void rasterize_triangles(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const camera& cam,
                                const raster_params& params, raster_buffers& out) {
  const char* where = "rasterize_triangles";
  if (cam.width <= 0 || cam.height <= 0 || cam.width > detail::raster_max_size || cam.height > detail::raster_max_size)
    throw error("image size must be in [1, 16384]", where);
  if (V.rows() > 0 && V.cols() != 3) throw error("V must be #V by 3", where);
  if (F.rows() > 0 && F.cols() != 3) throw error("F must be #F by 3 (triangles)", where);
  if (F.rows() > std::int64_t(std::numeric_limits<std::int32_t>::max())) throw error("too many faces", where);
  if (!V.allFinite()) throw error("vertex positions are not finite", where);
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()))
    throw error("a face refers to a vertex that does not exist", where);

  out.width = cam.width;
  out.height = cam.height;
  const std::size_t pixels = out.pixel_count();
  const std::uint64_t empty = std::numeric_limits<std::uint64_t>::max();
  out.depth.resize(pixels);
  out.face.resize(pixels);
  out.barycentric.resize(3 * pixels);
  out.scratch.resize(pixels);
  std::fill(out.scratch.begin(), out.scratch.end(), empty);
  const std::size_t nf = std::size_t(F.rows());

  auto corner = [&](Eigen::Index v) { return cam.to_camera(V.row(v).transpose()); };
  double near_plane = params.near_plane;
  if (!(near_plane > 0) && nf > 0) {
    // A depth-only pass: 1e-6 of the farthest vertex.
    const Eigen::Vector3d forward = cam.forward();
    const double offset = forward.dot(cam.center);
    double far = 0;
    for (Eigen::Index i = 0; i < V.rows(); ++i)
      far = std::max(far, forward.x() * V(i, 0) + forward.y() * V(i, 1) + forward.z() * V(i, 2) - offset);
    near_plane = 1e-6 * far;
  }
  const double scale = double(detail::raster_subpixel);
  const double W = cam.width, H = cam.height, G = detail::raster_guard_band;
  const detail::raster_target target{cam.width, cam.height, out.scratch.data()};
  const detail::clip_plane planes[5] = {
      {0, 0, 1, -near_plane},          {cam.fx, 0, cam.cx + G, 0},  // u >= -G
      {-cam.fx, 0, W + G - cam.cx, 0},                              // u <= W + G
      {0, cam.fy, cam.cy + G, 0},                                   // v >= -G
      {0, -cam.fy, H + G - cam.cy, 0},                              // v <= H + G
  };

  // Every vertex's fixed-point position, once: faces then only look them up, and corners
  // shared by faces get bit-identical positions (what makes the edges watertight).
  const std::size_t nv = std::size_t(V.rows());
  out.vertex_scratch.resize(3 * nv);
  float* const projected = out.vertex_scratch.data();
  if (near_plane > 0)
    parallel_for(
        0, nv,
        [&](std::size_t v) {
          const Eigen::Vector3d p = corner(Eigen::Index(v));
          std::int64_t X = 0, Y = 0;
          const bool inside = detail::raster_vertex(cam, p, near_plane, X, Y);
          projected[3 * v] = float(X);
          projected[3 * v + 1] = float(Y);
          projected[3 * v + 2] = inside ? std::max(float(p.z()), std::numeric_limits<float>::min()) : -1.0f;
        },
        8192);

  if (near_plane > 0)
    parallel_for(
        0, nf,
        [&](std::size_t f) {
          const Eigen::Index fi = Eigen::Index(f);
          const int a = F(fi, 0), b = F(fi, 1), c = F(fi, 2);
          const float *pa = projected + 3 * std::size_t(a), *pb = projected + 3 * std::size_t(b),
                      *pc = projected + 3 * std::size_t(c);
          const bool in_a = pa[2] > 0, in_b = pb[2] > 0, in_c = pc[2] > 0;
          if (in_a && in_b && in_c && !params.cull_back_faces) {
            detail::raster_fixed_triangle(target, std::uint32_t(f), std::int64_t(pa[0]), std::int64_t(pa[1]),
                                          double(pa[2]), std::int64_t(pb[0]), std::int64_t(pb[1]), double(pb[2]),
                                          std::int64_t(pc[0]), std::int64_t(pc[1]), double(pc[2]));
            return;
          }
          const Eigen::Vector3d A = corner(a), B = corner(b), C = corner(c);
          if (params.cull_back_faces) {
            const Eigen::Vector3d n = (B - A).cross(C - A);
            if (n.dot(A) >= 0) return;  // normal points away from the camera centre (the origin here)
            if (in_a && in_b && in_c) {
              detail::raster_fixed_triangle(target, std::uint32_t(f), std::int64_t(pa[0]), std::int64_t(pa[1]),
                                            double(pa[2]), std::int64_t(pb[0]), std::int64_t(pb[1]), double(pb[2]),
                                            std::int64_t(pc[0]), std::int64_t(pc[1]), double(pc[2]));
              return;
            }
          }
          std::int64_t X[9], Y[9];
          X[0] = in_a ? std::int64_t(pa[0]) : 0;
          Y[0] = in_a ? std::int64_t(pa[1]) : 0;
          X[1] = in_b ? std::int64_t(pb[0]) : 0;
          Y[1] = in_b ? std::int64_t(pb[1]) : 0;
          X[2] = in_c ? std::int64_t(pc[0]) : 0;
          Y[2] = in_c ? std::int64_t(pc[1]) : 0;
          if (A.z() < near_plane && B.z() < near_plane && C.z() < near_plane) return;
          Eigen::Vector3d poly[2][9];
          int ids[2][9];  // which original corner a polygon corner is (-1: a crossing point)
          poly[0][0] = A;
          poly[0][1] = B;
          poly[0][2] = C;
          ids[0][0] = 0;
          ids[0][1] = 1;
          ids[0][2] = 2;
          int n = 3, cur = 0;
          for (const auto& plane : planes) {
            n = detail::clip_polygon(poly[cur], ids[cur], n, plane, poly[1 - cur], ids[1 - cur]);
            cur = 1 - cur;
            if (n < 3) return;
          }
          const bool in[3] = {in_a, in_b, in_c};
          const std::int64_t X0[3] = {X[0], X[1], X[2]}, Y0[3] = {Y[0], Y[1], Y[2]};
          double Z[9];
          for (int i = 0; i < n; ++i) {
            const Eigen::Vector3d& p = poly[cur][i];
            const int id = ids[cur][i];
            Z[i] = std::max(p.z(), near_plane);
            if (id >= 0 && in[id]) {
              // An original corner: the very same fixed-point position the unclipped neighbours use.
              X[i] = X0[id];
              Y[i] = Y0[id];
            } else {
              X[i] = detail::round_to_int64((cam.fx * p.x() / Z[i] + cam.cx) * scale);
              Y[i] = detail::round_to_int64((cam.fy * p.y() / Z[i] + cam.cy) * scale);
            }
          }
          for (int i = 1; i + 1 < n; ++i)
            detail::raster_fixed_triangle(target, std::uint32_t(f), X[0], Y[0], Z[0], X[i], Y[i], Z[i], X[i + 1],
                                          Y[i + 1], Z[i + 1]);
        },
        16384);  // large chunks: neighbouring faces write neighbouring pixels, keep them on one thread

  // Attributes: intersect each pixel's ray with its face (camera space, so the ray starts at 0).
  parallel_for(
      0, std::size_t(cam.height),
      [&](std::size_t y) {
        for (int x = 0; x < cam.width; ++x) {
          const std::size_t i = out.index(x, int(y));
          const std::uint64_t key = out.scratch[i];
          if (key == empty) {
            out.face[i] = -1;
            out.depth[i] = std::numeric_limits<float>::infinity();
            out.barycentric[3 * i] = out.barycentric[3 * i + 1] = out.barycentric[3 * i + 2] = 0.0f;
            continue;
          }
          const std::uint32_t f = std::uint32_t(key & 0xffffffffu);
          const std::uint32_t bits = std::uint32_t(key >> 32);
          float key_depth;
          std::memcpy(&key_depth, &bits, sizeof key_depth);
          const Eigen::Index fi = Eigen::Index(f);
          const Eigen::Vector3d A = corner(F(fi, 0)), B = corner(F(fi, 1)), C = corner(F(fi, 2));
          const Eigen::Vector3d d((x + 0.5 - cam.cx) / cam.fx, (double(y) + 0.5 - cam.cy) / cam.fy, 1.0);
          const Eigen::Vector3d n = (B - A).cross(C - A);
          const double nn = n.squaredNorm(), nd = n.dot(d);
          double beta = 1.0 / 3, gamma = 1.0 / 3;
          Eigen::Vector3d P = double(key_depth) * d;
          if (nn > 0 && std::abs(nd) > 1e-12 * std::sqrt(nn) * d.norm()) P = (n.dot(A) / nd) * d;
          if (nn > 0) {
            beta = (P - A).cross(C - A).dot(n) / nn;
            gamma = (B - A).cross(P - A).dot(n) / nn;
          }
          double alpha = 1.0 - beta - gamma;
          // Samples within the snapping tolerance of an edge may land a hair outside the face.
          alpha = std::max(alpha, 0.0);
          beta = std::max(beta, 0.0);
          gamma = std::max(gamma, 0.0);
          const double sum = alpha + beta + gamma;
          if (sum > 0) {
            alpha /= sum;
            beta /= sum;
            gamma /= sum;
          } else {
            alpha = beta = gamma = 1.0 / 3;
          }
          const double z = alpha * A.z() + beta * B.z() + gamma * C.z();
          out.face[i] = std::int32_t(f);
          out.depth[i] = float(z > 0 ? z : double(key_depth));
          out.barycentric[3 * i] = float(alpha);
          out.barycentric[3 * i + 1] = float(beta);
          out.barycentric[3 * i + 2] = float(gamma);
        }
      },
      rows_per_task(cam.width, 16384));
}

/// Rasterizes into fresh buffers (see the overload above).
inline raster_buffers rasterize_triangles(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const camera& cam,
                                          const raster_params& params = {}) {
  raster_buffers out;
  rasterize_triangles(V, F, cam, params, out);
  return out;
}

/// World position of the surface seen at pixel (x, y) (from its face and barycentric
/// coordinates, so it lies exactly on the mesh); throws when the pixel sees nothing.
inline Eigen::Vector3d surface_point(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const raster_buffers& buffers,
                                     int x, int y) {
  if (x < 0 || y < 0 || x >= buffers.width || y >= buffers.height) throw error("pixel out of range", "surface_point");
  const std::size_t i = buffers.index(x, y);
  const int f = buffers.face[i];
  if (f < 0) throw error("no surface at this pixel", "surface_point");
  return double(buffers.barycentric[3 * i]) * V.row(F(f, 0)).transpose() +
         double(buffers.barycentric[3 * i + 1]) * V.row(F(f, 1)).transpose() +
         double(buffers.barycentric[3 * i + 2]) * V.row(F(f, 2)).transpose();
}

/// Unit normals of the visible surface, as a 3-channel world-space image (0 where nothing is
/// seen). N may be empty (face normals), #V by 3 (vertex normals, interpolated with the
/// barycentric coordinates and renormalized) or #F by 3 (face normals given). With
/// `face_camera`, normals pointing away from the camera are flipped (two-sided surfaces).
/// `out` is resized to buffers.width by buffers.height by 3 (its memory reused when it fits).
inline void normal_image(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixXd& N,
                         const camera& cam, const raster_buffers& buffers, bool face_camera, float_image& out) {
  const char* where = "normal_image";
  const bool per_vertex = N.rows() > 0 && N.rows() == V.rows() && N.rows() != F.rows();
  const bool per_face = N.rows() > 0 && N.rows() == F.rows();
  if (N.rows() > 0 && ((!per_vertex && !per_face) || N.cols() != 3))
    throw error("N must be empty, #V by 3 or #F by 3", where);
  if (buffers.width != cam.width || buffers.height != cam.height) throw error("buffers do not match the camera", where);
  out.width = buffers.width;
  out.height = buffers.height;
  out.channels = 3;
  out.data.resize(3 * buffers.pixel_count());
  parallel_for(
      0, std::size_t(buffers.height),
      [&](std::size_t y) {
        for (int x = 0; x < buffers.width; ++x) {
          const std::size_t i = buffers.index(x, int(y));
          const int f = buffers.face[i];
          out.at_index(i, 0) = out.at_index(i, 1) = out.at_index(i, 2) = 0.0f;
          if (f < 0) continue;
          if (f >= F.rows()) throw error("buffers refer to a face that does not exist", where);
          Eigen::Vector3d n;
          if (per_vertex) {
            n = double(buffers.barycentric[3 * i]) * N.row(F(f, 0)).transpose() +
                double(buffers.barycentric[3 * i + 1]) * N.row(F(f, 1)).transpose() +
                double(buffers.barycentric[3 * i + 2]) * N.row(F(f, 2)).transpose();
          } else if (per_face) {
            n = N.row(f).transpose();
          } else {
            const Eigen::Vector3d A = V.row(F(f, 0)).transpose(), B = V.row(F(f, 1)).transpose(),
                                  C = V.row(F(f, 2)).transpose();
            n = (B - A).cross(C - A);
          }
          const double len = n.norm();
          if (!(len > 0) || !std::isfinite(len)) continue;
          n /= len;
          if (face_camera) {
            const Eigen::Vector3d ray = cam.ray(x + 0.5, double(y) + 0.5);
            if (n.dot(ray) > 0) n = -n;
          }
          for (int k = 0; k < 3; ++k) out.at_index(i, k) = float(n[k]);
        }
      },
      rows_per_task(buffers.width));
}

/// Normal image in a fresh image (see the overload above).
inline float_image normal_image(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixXd& N,
                                const camera& cam, const raster_buffers& buffers, bool face_camera = true) {
  float_image out;
  normal_image(V, F, N, cam, buffers, face_camera, out);
  return out;
}

}  // namespace geomhair
