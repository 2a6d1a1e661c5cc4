#pragma once
/// \file lift.hpp
/// Lifting 2D orientations to 3D oriented points, and merging the points of many views.
///
/// A path pixel with image direction theta sees the surface point P (from the rendered face and
/// barycentric coordinates, so exactly on the mesh) with rendered normal n. The 3D directions
/// that project onto the image line through the pixel along theta fill the plane through the
/// camera centre spanned by the pixel's ray and that line (the "view plane", normal m); the
/// surface direction is the one that also lies in the tangent plane, t = m x n. (The research
/// code instead projects (cos theta, sin theta, 1) taken to world space onto the tangent plane,
/// which tilts t whenever the surface is not square to the view.) t is signed so that it moves
/// along +theta on screen. Where the view plane and the tangent plane nearly coincide (the
/// surface seen edge-on) the direction is unreliable and the pixel is dropped.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numeric>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "../core/error.hpp"
#include "../core/oriented_points.hpp"
#include "../render/camera.hpp"
#include "../render/image.hpp"
#include "../render/rasterize.hpp"

namespace geomhair {

/// Settings of lift_orientations.
struct lift_params {
  /// Pixels where |n . view direction| is below this are dropped (surface seen edge-on).
  double min_facing = 0.2;
  /// Pixels where the view plane and the tangent plane meet at less than this sine are dropped.
  double min_plane_angle_sine = 0.2;
};

/// Direction of the surface line through pixel centre (u, v) at image angle theta, on the
/// tangent plane of normal n (world); zero when the planes nearly coincide.
inline Eigen::Vector3d lift_direction(const camera& cam, double u, double v, double theta, const Eigen::Vector3d& n,
                                      double min_plane_angle_sine = 0.2) {
  // Camera-space: the pixel's ray a0 and the image line's direction a1 span the view plane.
  const Eigen::Vector3d a0((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
  const Eigen::Vector3d a1(std::cos(theta) / cam.fx, std::sin(theta) / cam.fy, 0.0);
  const Eigen::Vector3d m = cam.rotation.transpose() * a0.cross(a1).normalized();
  Eigen::Vector3d t = m.cross(n.normalized());
  const double s = t.norm();
  if (!(s >= min_plane_angle_sine)) return Eigen::Vector3d::Zero();
  t /= s;
  // Sign: moving along t must move along +theta on screen, i.e. towards a1 (camera space).
  const Eigen::Vector3d tc = cam.rotation * t;
  // d(u, v) ~ (fx (tc.x - a0.x tc.z), fy (tc.y - a0.y tc.z)) up to a positive factor.
  const double du = cam.fx * (tc.x() - a0.x() * tc.z()), dv = cam.fy * (tc.y() - a0.y() * tc.z());
  if (du * std::cos(theta) + dv * std::sin(theta) < 0) t = -t;
  return t;
}

/// Oriented points of one view: every pixel with a finite `angle` (radians, image line
/// direction; e.g. orientation_paths::angle) that sees the mesh (V, F) in `buffers`, with the
/// rendered `normals` (3 channels, see normal_image). `weights` (optional, single channel)
/// multiplies each point's weight, which is otherwise |n . view direction|; `path_ids`
/// (optional, one per pixel) gives the line id of each point (-1 elsewhere).
inline oriented_points lift_orientations(const camera& cam, const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                         const raster_buffers& buffers, const float_image& normals,
                                         const float_image& angle, const float_image* weights = nullptr,
                                         const std::vector<std::int64_t>* path_ids = nullptr,
                                         const lift_params& params = {}) {
  const char* where = "lift_orientations";
  const int W = buffers.width, H = buffers.height;
  if (cam.width != W || cam.height != H || normals.width != W || normals.height != H || normals.channels != 3 ||
      angle.width != W || angle.height != H || angle.channels != 1)
    throw error("camera, buffers, normals and angles must have the same size", where);
  if (weights && (weights->width != W || weights->height != H || weights->channels != 1))
    throw error("weights must be a single-channel image of the same size", where);
  if (path_ids && path_ids->size() != buffers.pixel_count())
    throw error("path ids must have one entry per pixel", where);
  std::vector<Eigen::Vector3d> P, D;
  std::vector<double> w;
  std::vector<std::int64_t> ids;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const std::size_t i = buffers.index(x, y);
      const float theta = angle.data[i];
      const int f = buffers.face[i];
      if (!std::isfinite(theta) || f < 0) continue;
      if (f >= F.rows()) throw error("buffers refer to a face that does not exist", where);
      const Eigen::Vector3d n(normals.at_index(i, 0), normals.at_index(i, 1), normals.at_index(i, 2));
      if (!(n.norm() > 0.5)) continue;
      const Eigen::Vector3d ray = cam.ray(x + 0.5, y + 0.5);
      const double facing = std::abs(n.dot(ray)) / n.norm();
      if (facing < params.min_facing) continue;
      const Eigen::Vector3d t = lift_direction(cam, x + 0.5, y + 0.5, theta, n, params.min_plane_angle_sine);
      if (t.squaredNorm() == 0) continue;
      P.push_back(surface_point(V, F, buffers, x, y));
      D.push_back(t);
      double weight = facing;
      if (weights) weight *= std::clamp(double(weights->data[i]), 0.0, 1.0);
      w.push_back(weight);
      ids.push_back(path_ids ? (*path_ids)[i] : -1);
    }
  oriented_points out;
  out.positions.resize(Eigen::Index(P.size()), 3);
  out.directions.resize(Eigen::Index(P.size()), 3);
  out.weights.resize(Eigen::Index(P.size()));
  for (std::size_t k = 0; k < P.size(); ++k) {
    out.positions.row(Eigen::Index(k)) = P[k].transpose();
    out.directions.row(Eigen::Index(k)) = D[k].transpose();
    out.weights[Eigen::Index(k)] = w[k];
  }
  out.line_ids = std::move(ids);
  return out;
}

/// Merges oriented points that fall in the same cube of a voxel grid of side `voxel_size`:
/// each occupied cube keeps the point nearest the cube's weighted mean position (so points
/// stay where they were, e.g. on the mesh), with the weighted axial mean direction (the
/// principal eigenvector of the sum of w d d^T, signed like the kept point's own direction),
/// the mean weight and the kept point's line id. Cubes come out in the order of their first
/// point, so the result does not depend on anything but the input order.
inline oriented_points merge_oriented_points(const oriented_points& points, double voxel_size) {
  if (!(voxel_size > 0)) throw error("voxel size must be positive", "merge_oriented_points");
  const std::size_t n = points.size();
  oriented_points out;
  if (n == 0) {
    out.positions.resize(0, 3);
    out.directions.resize(0, 3);
    return out;
  }
  struct keyed {
    std::int64_t x, y, z;
    std::size_t index;
  };
  std::vector<keyed> keys(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::RowVector3d p = points.positions.row(Eigen::Index(i)) / voxel_size;
    keys[i] = {std::int64_t(std::floor(p.x())), std::int64_t(std::floor(p.y())), std::int64_t(std::floor(p.z())), i};
  }
  std::vector<keyed> sorted = keys;
  std::sort(sorted.begin(), sorted.end(), [](const keyed& a, const keyed& b) {
    if (a.x != b.x) return a.x < b.x;
    if (a.y != b.y) return a.y < b.y;
    if (a.z != b.z) return a.z < b.z;
    return a.index < b.index;
  });
  struct group {
    std::size_t first, begin, end;
  };
  std::vector<group> groups;
  for (std::size_t b = 0; b < n;) {
    std::size_t e = b + 1;
    while (e < n && sorted[e].x == sorted[b].x && sorted[e].y == sorted[b].y && sorted[e].z == sorted[b].z) ++e;
    groups.push_back({sorted[b].index, b, e});
    b = e;
  }
  std::sort(groups.begin(), groups.end(), [](const group& a, const group& b) { return a.first < b.first; });
  out.positions.resize(Eigen::Index(groups.size()), 3);
  out.directions.resize(Eigen::Index(groups.size()), 3);
  out.weights.resize(Eigen::Index(groups.size()));
  out.line_ids.resize(groups.size());
  for (std::size_t g = 0; g < groups.size(); ++g) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    Eigen::Matrix3d tensor = Eigen::Matrix3d::Zero();
    double total = 0;
    for (std::size_t k = groups[g].begin; k < groups[g].end; ++k) {
      const Eigen::Index i = Eigen::Index(sorted[k].index);
      const double w = std::max(points.weights[i], 1e-12);
      mean += w * points.positions.row(i).transpose();
      const Eigen::Vector3d d = points.directions.row(i).transpose();
      tensor += w * d * d.transpose();
      total += w;
    }
    mean /= total;
    std::size_t keep = sorted[groups[g].begin].index;
    double best = 1e300;
    for (std::size_t k = groups[g].begin; k < groups[g].end; ++k) {
      const double d = (points.positions.row(Eigen::Index(sorted[k].index)).transpose() - mean).squaredNorm();
      if (d < best) {
        best = d;
        keep = sorted[k].index;
      }
    }
    Eigen::Vector3d direction = points.directions.row(Eigen::Index(keep)).transpose();
    if (groups[g].end - groups[g].begin > 1) {
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(tensor);
      Eigen::Vector3d principal = solver.eigenvectors().col(2);
      if (principal.dot(direction) < 0) principal = -principal;
      direction = principal.normalized();
    }
    out.positions.row(Eigen::Index(g)) = points.positions.row(Eigen::Index(keep));
    out.directions.row(Eigen::Index(g)) = direction.transpose();
    out.weights[Eigen::Index(g)] = total / double(groups[g].end - groups[g].begin);
    out.line_ids[g] = points.line_ids.empty() ? -1 : points.line_ids[keep];
  }
  return out;
}

/// Keeps the points whose distance to a surface, as `distance` reports it (for a mesh: its
/// unsigned distance, e.g. from mesh/aabb_tree.hpp), is at most `max_distance`.
inline oriented_points keep_points_near_surface(const oriented_points& points,
                                                const std::function<double(const Eigen::Vector3d&)>& distance,
                                                double max_distance) {
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < Eigen::Index(points.size()); ++i)
    if (distance(points.positions.row(i).transpose()) <= max_distance) keep.push_back(i);
  oriented_points out;
  out.positions.resize(Eigen::Index(keep.size()), 3);
  out.directions.resize(Eigen::Index(keep.size()), 3);
  out.weights.resize(Eigen::Index(keep.size()));
  for (std::size_t k = 0; k < keep.size(); ++k) {
    out.positions.row(Eigen::Index(k)) = points.positions.row(keep[k]);
    out.directions.row(Eigen::Index(k)) = points.directions.row(keep[k]);
    out.weights[Eigen::Index(k)] = points.weights[keep[k]];
    out.line_ids.push_back(points.line_ids.empty() ? -1 : points.line_ids[std::size_t(keep[k])]);
  }
  return out;
}

}  // namespace geomhair
