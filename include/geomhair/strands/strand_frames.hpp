#pragma once
/// \file strand_frames.hpp
/// Root-local frames: strands expressed relative to their root and the scalp's tangent frame.
///
/// As in the research code's strand model, the frame at a root is t = the scalp's UV +u
/// direction (made tangent), n = the scalp normal, b = n x t. Local coordinates (x, y, z) are
/// the components along (t, b, n): a strand growing straight out of the scalp points along +z,
/// and world = root + x t + y b + z n.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "strand_set.hpp"

namespace geomhair {

/// An orthonormal right-handed frame at a root.
struct root_frame {
  Eigen::Vector3d root = Eigen::Vector3d::Zero();
  Eigen::Vector3d t = Eigen::Vector3d::UnitX();  ///< UV +u direction, tangent to the scalp
  Eigen::Vector3d b = Eigen::Vector3d::UnitY();  ///< n x t
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();  ///< scalp normal

  /// Columns t, b, n: world offset = basis() * local.
  Eigen::Matrix3d basis() const {
    Eigen::Matrix3d m;
    m.col(0) = t;
    m.col(1) = b;
    m.col(2) = n;
    return m;
  }
  Eigen::Vector3d to_local(const Eigen::Vector3d& world) const { return basis().transpose() * (world - root); }
  Eigen::Vector3d to_world(const Eigen::Vector3d& local) const { return root + basis() * local; }
};

/// The frame at `root` from a surface normal and the UV +u direction: n normalised, t = u
/// projected onto the tangent plane and normalised, b = n x t. When u is (nearly) parallel
/// to n, any tangent is chosen deterministically.
inline root_frame make_root_frame(const Eigen::Vector3d& root, const Eigen::Vector3d& normal,
                                  const Eigen::Vector3d& u_direction) {
  root_frame f;
  f.root = root;
  const double nn = normal.norm();
  if (!(nn > 0) || !std::isfinite(nn)) throw error("a root frame needs a non-zero normal", "make_root_frame");
  f.n = normal / nn;
  Eigen::Vector3d t = u_direction - u_direction.dot(f.n) * f.n;
  if (!(t.norm() > 1e-9 * std::max(1.0, u_direction.norm()))) {
    const Eigen::Vector3d axis = std::abs(f.n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    t = axis - axis.dot(f.n) * f.n;
  }
  f.t = t.normalized();
  f.b = f.n.cross(f.t);
  return f;
}

/// Expresses strands in their roots' frames: point j of strand s becomes frames[s].to_local(p).
/// \param set     #S strands
/// \param frames  #S frames (roots need not be the strands' first points)
inline strand_set strands_to_local(const strand_set& set, const std::vector<root_frame>& frames) {
  if (frames.size() != set.num_strands()) throw error("one frame per strand is needed", "strands_to_local");
  strand_set out = set;
  const auto offsets = set.offsets();
  parallel_for(
      0, set.num_strands(),
      [&](std::size_t s) {
        const Eigen::Matrix3d bt = frames[s].basis().transpose();
        for (std::size_t i = offsets[s]; i < offsets[s + 1]; ++i)
          out.points.row(Eigen::Index(i)) =
              (bt * (set.points.row(Eigen::Index(i)).transpose() - frames[s].root)).transpose();
      },
      256);
  return out;
}

/// The inverse of `strands_to_local`.
inline strand_set strands_to_world(const strand_set& local, const std::vector<root_frame>& frames) {
  if (frames.size() != local.num_strands()) throw error("one frame per strand is needed", "strands_to_world");
  strand_set out = local;
  const auto offsets = local.offsets();
  parallel_for(
      0, local.num_strands(),
      [&](std::size_t s) {
        const Eigen::Matrix3d m = frames[s].basis();
        for (std::size_t i = offsets[s]; i < offsets[s + 1]; ++i)
          out.points.row(Eigen::Index(i)) =
              (frames[s].root + m * local.points.row(Eigen::Index(i)).transpose()).transpose();
      },
      256);
  return out;
}

}  // namespace geomhair
