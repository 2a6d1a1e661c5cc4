#pragma once
/// \file scalp_map.hpp
/// Where a reconstruction's strands grow: a hair map (texels with a root and a frame, see
/// strands/hair_map.hpp) on a scalp, and the hair region, the texels under the scan's hair.
///
/// Two scalps:
/// - a user's scalp or head mesh with UVs (`--scalp`): texels are rasterised in UV space, the
///   frame is t = the UV +u direction, n = the face normal (faces are first oriented so that
///   normals point away from the mesh's centre), b = n × t;
/// - an automatic head proxy: an ellipsoid fitted under the hair (`fit_head_proxy`), with the
///   strands area's equal-area parametrisation, so that texels cover it evenly. The proxy lives
///   in a canonical frame (x to the side, y up, z to the front) rotated into the scan's axes.
///
/// The hair region is the set of scalp texels whose outward normal ray meets the scan
/// (sphere tracing of the scan's unsigned distance) between `t_min` and `t_max`; a ray that
/// starts on a surface (a head included in the scan) ignores it for the first `t_min`. One-
/// texel holes (rays slipping through a gap of a holey scan) are closed.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "../strands/hair_map.hpp"
#include "../strands/head_proxy.hpp"
#include "../strands/scalp.hpp"

#include "../core/error.hpp"
#include "../core/math.hpp"
#include "../core/parallel.hpp"
#include "../core/progress.hpp"
#include "distance_field.hpp"

namespace geomhair {

/// The scan's head axes: world = rotation() · canonical, canonical x = side, y = up, z = front.
struct head_axes {
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  Eigen::Vector3d front = Eigen::Vector3d::UnitZ();
  Eigen::Matrix3d rotation() const {
    const Eigen::Vector3d u = up.normalized();
    Eigen::Vector3d f = front - front.dot(u) * u;
    if (!(f.norm() > 1e-9)) throw error("the up and front axes must not be parallel", "head_axes");
    f.normalize();
    Eigen::Matrix3d R;
    R.col(0) = u.cross(f);
    R.col(1) = u;
    R.col(2) = f;
    return R;
  }
};

/// Settings of the head-proxy fit. Distances are fractions of the scan's bounding-box diagonal.
struct head_fit_params {
  int rays = 1500;                    ///< rays cast from the head's centre per round
  int rounds = 3;                     ///< re-centre and re-fit this many times
  double trim = 0.15;                 ///< share of the worst-fitting hits dropped before the final fit
  double open_scan_thickness = 0.12;  ///< an open scan's hair thickness, as a share of the head radius
  double epsilon = 0.0008;            ///< hit tolerance of the sphere tracing (× diagonal)
};

/// The fitted proxy and what the fit saw.
struct head_fit_result {
  head_proxy proxy;           ///< in the canonical frame (see head_axes)
  std::size_t hits = 0;       ///< rays that met the scan in the last round
  double closed_share = 0;    ///< share of those that met it a second time (a closed hair shell)
  bool closed_shell = false;  ///< true: the first hits are the inner side of the hair
};

namespace detail {

// Directions of a Fibonacci sphere.
inline std::vector<Eigen::Vector3d> fibonacci_directions(int n) {
  std::vector<Eigen::Vector3d> d;
  const double golden = pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double y = 1 - 2 * (i + 0.5) / n, r = std::sqrt(std::max(0.0, 1 - y * y)), a = golden * i;
    d.emplace_back(r * std::cos(a), y, r * std::sin(a));
  }
  return d;
}

// Least-squares axis-aligned ellipsoid A x² + B y² + C z² + D x + E y + F z = 1 through points
// (relative to `origin` for conditioning). False when the quadric is not an ellipsoid.
inline bool fit_ellipsoid(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& origin,
                          Eigen::Vector3d& center, Eigen::Vector3d& radii) {
  if (points.size() < 12) return false;
  Eigen::MatrixXd M(Eigen::Index(points.size()), 6);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d p = points[i] - origin;
    M.row(Eigen::Index(i)) << p.x() * p.x(), p.y() * p.y(), p.z() * p.z(), p.x(), p.y(), p.z();
  }
  const Eigen::VectorXd c = M.colPivHouseholderQr().solve(Eigen::VectorXd::Ones(M.rows()));
  if (!(c[0] > 0 && c[1] > 0 && c[2] > 0)) return false;
  const Eigen::Vector3d q(c[0], c[1], c[2]), l(c[3], c[4], c[5]);
  const Eigen::Vector3d ctr = -l.cwiseQuotient(2 * q);
  const double rhs = 1 + (l.cwiseProduct(l).cwiseQuotient(4 * q)).sum();
  if (!(rhs > 0)) return false;
  radii = (Eigen::Vector3d::Constant(rhs).cwiseQuotient(q)).cwiseSqrt();
  center = origin + ctr;
  return radii.allFinite() && center.allFinite();
}

}  // namespace detail

/// Fits an ellipsoidal head under the hair of a scan (see the file comment): rays from an
/// estimated head centre over the hair-covered directions (up, back and sides; not the face)
/// meet the scan; an axis-aligned ellipsoid is fitted to the first hits, trimmed, re-centred.
/// When most rays meet the scan twice (the scan is a closed hair shell) the first hits are the
/// hair's inner side and the ellipsoid is the scalp; otherwise (an open outer surface) it is
/// shrunk by `open_scan_thickness`.
/// \param samples  #S by 3 points on the scan (world)
inline head_fit_result fit_head_proxy(const distance_field& scan, const point_rows& samples, const head_axes& axes,
                                      double diagonal, const head_fit_params& params = {}) {
  if (samples.rows() < 16) throw error("too few scan samples to fit a head", "fit_head_proxy");
  if (!(diagonal > 0)) throw error("the diagonal must be positive", "fit_head_proxy");
  const Eigen::Matrix3d R = axes.rotation();
  const point_rows S = samples * R;  // canonical coordinates (rows: Rᵀ·p)
  const Eigen::Vector3d lo = S.colwise().minCoeff().transpose(), hi = S.colwise().maxCoeff().transpose();
  // Initial guess: a sphere touching the top of the scan, as wide as the upper part of it.
  double radius = 0.4 * std::max(hi.x() - lo.x(), 1e-9);
  Eigen::Vector3d center(0.5 * (lo.x() + hi.x()), hi.y() - radius, 0.5 * (lo.z() + hi.z()));
  {
    Eigen::Vector3d slo = Eigen::Vector3d::Constant(1e300), shi = -slo;
    for (Eigen::Index i = 0; i < S.rows(); ++i)
      if (S(i, 1) > hi.y() - radius) {
        slo = slo.cwiseMin(S.row(i).transpose());
        shi = shi.cwiseMax(S.row(i).transpose());
      }
    if (shi.x() > slo.x()) {
      radius = 0.45 * std::max(shi.x() - slo.x(), shi.z() - slo.z());
      center = Eigen::Vector3d(0.5 * (slo.x() + shi.x()), hi.y() - radius, 0.5 * (slo.z() + shi.z()));
    }
  }
  Eigen::Vector3d radii = Eigen::Vector3d::Constant(radius);
  const std::vector<Eigen::Vector3d> all = detail::fibonacci_directions(std::max(64, params.rays));
  std::vector<Eigen::Vector3d> dirs;
  for (const auto& d : all)
    if (d.y() > -0.3 && !(d.z() > 0.55 && d.y() < 0.45)) dirs.push_back(d);  // hair-covered: not the face
  const double eps = params.epsilon * diagonal;
  head_fit_result result;
  for (int round = 0; round < std::max(1, params.rounds); ++round) {
    const double t_max = 3.0 * radii.maxCoeff();
    std::vector<double> first(dirs.size(), -1), second(dirs.size(), -1);
    parallel_for(
        0, dirs.size(),
        [&](std::size_t i) {
          const Eigen::Vector3d d = R * dirs[i], o = R * center;
          const ray_hit h = sphere_trace(scan, o, d, 0.0, t_max, eps);
          if (!h.hit) return;
          first[i] = h.t;
          const ray_hit h2 = sphere_trace_next(scan, o, d, h.t, h.t + 0.6 * radii.maxCoeff(), eps);
          if (h2.hit) second[i] = h2.t;
        },
        16);
    std::vector<Eigen::Vector3d> hits;
    std::size_t twice = 0;
    for (std::size_t i = 0; i < dirs.size(); ++i)
      if (first[i] > 0) {
        hits.push_back(center + first[i] * dirs[i]);
        twice += second[i] > 0;
      }
    result.hits = hits.size();
    result.closed_share = hits.empty() ? 0.0 : double(twice) / double(hits.size());
    Eigen::Vector3d c, r;
    if (!detail::fit_ellipsoid(hits, center, c, r)) break;
    // Trim the worst fits (rays through gaps, far hair) and fit again.
    std::vector<std::pair<double, std::size_t>> residual;
    for (std::size_t i = 0; i < hits.size(); ++i)
      residual.emplace_back(std::abs((hits[i] - c).cwiseQuotient(r).norm() - 1), i);
    std::sort(residual.begin(), residual.end());
    std::vector<Eigen::Vector3d> kept;
    const std::size_t keep = std::size_t(double(hits.size()) * (1 - params.trim));
    for (std::size_t k = 0; k < keep; ++k) kept.push_back(hits[residual[k].second]);
    const Eigen::Vector3d origin = c;
    if (detail::fit_ellipsoid(kept, origin, c, r)) {
      // Heads are not needles: keep the axes within a factor 1.6 of their mean.
      const double mean = r.mean();
      r = r.cwiseMax(Eigen::Vector3d::Constant(mean / 1.6)).cwiseMin(Eigen::Vector3d::Constant(mean * 1.6));
      center = c;
      radii = r;
    }
  }
  result.closed_shell = result.closed_share >= 0.5;
  if (!result.closed_shell) radii *= std::max(0.3, 1 - params.open_scan_thickness);
  result.proxy.center = center;
  result.proxy.radii = radii;
  // A neck below the cranium, for previews and collision tests; the reconstruction uses only
  // the ellipsoid.
  result.proxy.neck_top = center + Eigen::Vector3d(0, -0.5 * radii.y(), -0.2 * radii.z());
  result.proxy.neck_bottom = center + Eigen::Vector3d(0, -2.5 * radii.y(), -0.3 * radii.z());
  result.proxy.neck_radius = 0.68 * radii.x();
  return result;
}

/// How to make hair maps of any resolution on one scalp.
struct scalp_source {
  enum class kind { mesh, proxy };
  kind type = kind::proxy;
  // kind::mesh
  Eigen::MatrixXd V;   ///< #V by 3
  Eigen::MatrixXi F;   ///< #F by 3, oriented outwards
  Eigen::MatrixXd UV;  ///< #V by 2
  // kind::proxy
  head_proxy proxy;                                        ///< canonical frame
  scalp_region region;                                     ///< where texels may be (the hair region is found by rays)
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< world = rotation · canonical

  /// A scalp mesh with UVs; faces are flipped if their normals point inwards on average.
  static scalp_source from_mesh(const Eigen::MatrixXd& V, Eigen::MatrixXi F, const Eigen::MatrixXd& UV) {
    if (V.rows() == 0 || F.rows() == 0) throw error("the scalp mesh is empty", "scalp_source");
    if (UV.rows() != V.rows() || UV.cols() != 2) throw error("the scalp mesh has no per-vertex UVs", "scalp_source");
    const Eigen::RowVector3d centre = V.colwise().mean();
    double outward = 0;
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      for (int k = 0; k < 3; ++k)
        if (F(f, k) < 0 || F(f, k) >= V.rows()) throw error("scalp face index out of range", "scalp_source");
      const Eigen::RowVector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
      outward += (b - a).cross(c - a).dot((a + b + c) / 3 - centre);
    }
    if (outward < 0) F.col(1).swap(F.col(2));
    scalp_source s;
    s.type = kind::mesh;
    s.V = V;
    s.F = std::move(F);
    s.UV = UV;
    return s;
  }
  /// A fitted head proxy with a generous region (up to the forehead, down to the nape).
  static scalp_source from_proxy(const head_proxy& proxy, const head_axes& axes) {
    scalp_source s;
    s.type = kind::proxy;
    s.proxy = proxy;
    s.region.front_degrees = 12;
    s.region.back_degrees = 245;
    s.region.side_limit = 0.93;
    s.rotation = axes.rotation();
    return s;
  }
};

/// The hair map of a scalp at a resolution (roots and frames in world coordinates).
inline hair_map make_scalp_hair_map(const scalp_source& source, int resolution) {
  if (resolution < 2 || resolution > 4096)
    throw error("hair map resolution must be in [2, 4096]", "make_scalp_hair_map");
  if (source.type == scalp_source::kind::mesh) return make_hair_map(source.V, source.F, source.UV, resolution);
  hair_map map = make_hair_map(ellipsoid_scalp(source.proxy, source.region), resolution);
  const Eigen::Matrix3d Rt = source.rotation.transpose();
  map.roots = map.roots * Rt;
  map.tangents = map.tangents * Rt;
  map.bitangents = map.bitangents * Rt;
  map.normals = map.normals * Rt;
  return map;
}

/// Settings of the hair-region search (fractions of the scan's bounding-box diagonal).
struct hair_region_params {
  double t_min = 0.004;     ///< surfaces closer than this along the ray are the scalp itself
  double t_max = 0.15;      ///< hair farther than this above the scalp does not grow here
  double epsilon = 0.0008;  ///< sphere-tracing hit tolerance
  bool close_holes = true;  ///< fill texels whose 4 neighbours are all hair
};

/// The hair region of a map (see the file comment).
struct hair_region {
  std::vector<unsigned char> hair;  ///< #T: 1 where a strand grows
  std::vector<float> thickness;     ///< #T: distance along the normal to the scan (hair texels)
  std::size_t count = 0;
};

inline hair_region find_hair_region(const hair_map& map, const distance_field& scan, double diagonal,
                                    const hair_region_params& params = {}, const progress_callback& progress = {}) {
  if (!(diagonal > 0)) throw error("the diagonal must be positive", "find_hair_region");
  hair_region out;
  const std::size_t T = map.texels();
  out.hair.assign(T, 0);
  out.thickness.assign(T, 0.0f);
  const double t_min = params.t_min * diagonal, t_max = params.t_max * diagonal, eps = params.epsilon * diagonal;
  const std::size_t rows = std::size_t(map.height), W = std::size_t(map.width);
  for (std::size_t r0 = 0; r0 < rows; r0 += 16) {
    const std::size_t r1 = std::min(rows, r0 + 16);
    parallel_for(
        r0 * W, r1 * W,
        [&](std::size_t t) {
          if (!map.valid[t]) return;
          const Eigen::Vector3d o = map.roots.row(Eigen::Index(t)).transpose(),
                                n = map.normals.row(Eigen::Index(t)).transpose();
          const ray_hit h = sphere_trace(scan, o, n, t_min, t_max, eps);
          if (h.hit) {
            out.hair[t] = 1;
            out.thickness[t] = float(h.t);
          }
        },
        64);
    report_progress(progress, "hair region", r1, rows);
  }
  if (params.close_holes) {
    std::vector<unsigned char> filled = out.hair;
    for (int r = 0; r < map.height; ++r)
      for (int c = 0; c < map.width; ++c) {
        const std::size_t t = map.texel(c, r);
        if (out.hair[t] || !map.valid[t]) continue;
        int around = 0;
        float thick = 0;
        const int dc[4] = {-1, 1, 0, 0}, dr[4] = {0, 0, -1, 1};
        for (int k = 0; k < 4; ++k) {
          const int cc = c + dc[k], rr = r + dr[k];
          if (cc < 0 || rr < 0 || cc >= map.width || rr >= map.height) continue;
          const std::size_t n = map.texel(cc, rr);
          if (out.hair[n]) ++around, thick += out.thickness[n];
        }
        if (around == 4) {
          filled[t] = 1;
          out.thickness[t] = thick / 4;
        }
      }
    out.hair.swap(filled);
  }
  for (unsigned char h : out.hair) out.count += h;
  return out;
}

}  // namespace geomhair
