#pragma once
/// \file head_proxy.hpp
/// A simple head: an ellipsoidal cranium and a neck, in metres, Y-up, facing +Z (the frame of
/// FLAME, Neural Haircut and HAAR), for procedural hair to grow on and drape over.

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "marching_cubes.hpp"

namespace geomhair {

/// An ellipsoid (the cranium, which also stands in for the face) joined to a capsule (the neck).
/// The defaults are an adult head about 0.15 m wide, 0.2 m deep and 0.19 m high above the
/// chin, centred at the origin.
struct head_proxy {
  Eigen::Vector3d center = Eigen::Vector3d(0.0, 0.0, 0.0);
  Eigen::Vector3d radii = Eigen::Vector3d(0.076, 0.095, 0.1);  ///< half width, half height, half depth
  Eigen::Vector3d neck_top = Eigen::Vector3d(0.0, -0.05, -0.015);
  Eigen::Vector3d neck_bottom = Eigen::Vector3d(0.0, -0.24, -0.025);
  double neck_radius = 0.05;

  /// The implicit value of the ellipsoid: < 1 inside, 1 on the surface.
  double ellipsoid_level(const Eigen::Vector3d& p) const { return (p - center).cwiseQuotient(radii).squaredNorm(); }

  /// An approximate signed distance (negative inside) to the union of ellipsoid and neck; exact
  /// on the surface, within a few percent of the true distance near it.
  double signed_distance(const Eigen::Vector3d& p) const {
    return std::min(ellipsoid_distance(p, Eigen::Vector3d::Zero()), neck_distance(p, 0));
  }

  /// True when p is inside the head or neck grown by `margin`.
  bool inside(const Eigen::Vector3d& p, double margin = 0) const {
    return ellipsoid_level_grown(p, margin) < 1 || neck_distance(p, margin) < 0;
  }

  /// Moves p out of the head grown by `margin`: onto the grown ellipsoid along the ray from its
  /// centre, then onto the closest point of the grown neck. Points outside are returned
  /// unchanged.
  Eigen::Vector3d push_outside(const Eigen::Vector3d& p, double margin) const {
    Eigen::Vector3d q = p;
    const Eigen::Vector3d r = radii + Eigen::Vector3d::Constant(margin);
    const double level = (q - center).cwiseQuotient(r).norm();
    if (level < 1) {
      if (level > 1e-12) q = center + (q - center) / level * (1 + 1e-9);
      else q = center + Eigen::Vector3d(0, r.y() * (1 + 1e-9), 0);
    }
    const Eigen::Vector3d axis = neck_bottom - neck_top;
    const double t = std::clamp((q - neck_top).dot(axis) / axis.squaredNorm(), 0.0, 1.0);
    const Eigen::Vector3d c = neck_top + t * axis;
    const Eigen::Vector3d d = q - c;
    const double dist = d.norm(), want = neck_radius + margin;
    if (dist < want) {
      // The closest point of the grown capsule.
      const Eigen::Vector3d dir = dist > 1e-12 ? Eigen::Vector3d(d / dist) : Eigen::Vector3d(0, 0, -1);
      q = c + dir * want * (1 + 1e-9);
      // Leaving the neck may re-enter the cranium: push out of it again (the neck's top end is
      // inside the cranium, so this ends outside both).
      const double l2 = (q - center).cwiseQuotient(r).norm();
      if (l2 < 1) q = center + (q - center) / l2 * (1 + 1e-9);
    }
    return q;
  }

  /// Outward unit normal of the ellipsoid at (or towards) p.
  Eigen::Vector3d ellipsoid_normal(const Eigen::Vector3d& p) const {
    return (p - center).cwiseQuotient(radii.cwiseProduct(radii)).normalized();
  }

  /// The solid a scanner sees: the head and the neck cut flat at the neck's bottom end; > 0
  /// inside, about minus the distance to the surface outside.
  double solid_field(const Eigen::Vector3d& p) const { return std::min(-signed_distance(p), p.y() - neck_bottom.y()); }

  /// A closed triangle mesh of `solid_field` (marching cubes on a grid of the given spacing).
  void mesh(Eigen::MatrixXd& V, Eigen::MatrixXi& F, double spacing = 0.003) const {
    Eigen::Vector3d lo = center - radii, hi = center + radii;
    lo = lo.cwiseMin(neck_bottom - Eigen::Vector3d::Constant(neck_radius));
    hi = hi.cwiseMax(neck_bottom + Eigen::Vector3d::Constant(neck_radius));
    marching_cubes([&](const Eigen::Vector3d& p) { return solid_field(p); },
                   lo - Eigen::Vector3d::Constant(2 * spacing), hi + Eigen::Vector3d::Constant(2 * spacing), spacing, V,
                   F);
  }

 private:
  double ellipsoid_level_grown(const Eigen::Vector3d& p, double margin) const {
    return (p - center).cwiseQuotient(radii + Eigen::Vector3d::Constant(margin)).squaredNorm();
  }
  double ellipsoid_distance(const Eigen::Vector3d& p, const Eigen::Vector3d&) const {
    // Inigo Quilez's bound: k0 (k0 - 1) / k1 with k0 = |p/r|, k1 = |p/r^2|.
    const Eigen::Vector3d q = p - center;
    const double k0 = q.cwiseQuotient(radii).norm();
    const double k1 = q.cwiseQuotient(radii.cwiseProduct(radii)).norm();
    if (k1 <= 0) return -radii.minCoeff();
    return k0 * (k0 - 1.0) / k1;
  }
  double neck_distance(const Eigen::Vector3d& p, double margin) const {
    const Eigen::Vector3d axis = neck_bottom - neck_top;
    const double t = std::clamp((p - neck_top).dot(axis) / axis.squaredNorm(), 0.0, 1.0);
    return (p - (neck_top + t * axis)).norm() - neck_radius - margin;
  }
};

}  // namespace geomhair
