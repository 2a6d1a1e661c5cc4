#pragma once
/// \file view_rig.hpp
/// Rings of cameras around an object, framed on its bounding box: the multi-view renders that
/// the 2D orientation path looks at (the research code uses elevations -15, 15 and 30 degrees,
/// every 20 degrees of azimuth).

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/math.hpp"
#include "camera.hpp"

namespace geomhair {

/// Where the cameras of a view rig go.
struct view_rig_params {
  int views = 54;                                          ///< cameras in all, spread over the rings
  std::vector<double> elevations_degrees = {-15, 15, 30};  ///< one ring per elevation (above the equator)
  double vertical_fov_degrees = 30;                        ///< field of view of every camera
  int width = 512, height = 512;                           ///< image size
  double margin = 1.08;  ///< bounding sphere radius times this must fit in the narrower field of view
  Eigen::Vector3d up = Eigen::Vector3d(0, 1, 0);     ///< world up (elevation is measured towards it)
  Eigen::Vector3d front = Eigen::Vector3d(0, 0, 1);  ///< azimuth 0 looks from this side (made orthogonal to up)
  double azimuth_offset_degrees = 0;                 ///< rotates every ring
};

/// Axis-aligned bounding box of the rows of V (#V by 3); throws when V is empty or not finite.
inline void bounding_box(const Eigen::MatrixXd& V, Eigen::Vector3d& box_min, Eigen::Vector3d& box_max) {
  if (V.rows() == 0 || V.cols() != 3) throw error("need a non-empty #V by 3 matrix", "bounding_box");
  if (!V.allFinite()) throw error("vertex positions are not finite", "bounding_box");
  box_min = V.colwise().minCoeff().transpose();
  box_max = V.colwise().maxCoeff().transpose();
}

/// The cameras of a view rig around the box [box_min, box_max]: `views` cameras split over the
/// rings as evenly as possible (the first rings get one more when it does not divide), evenly
/// spaced in azimuth within a ring and staggered between rings, all looking at the box centre
/// from the distance at which the box's bounding sphere (times `margin`) fills the narrower
/// field of view. Order: ring by ring, azimuth increasing (counter-clockwise seen from above).
inline std::vector<camera> view_rig(const Eigen::Vector3d& box_min, const Eigen::Vector3d& box_max,
                                    const view_rig_params& params = {}) {
  if (params.views < 1) throw error("need at least one view", "view_rig");
  if (params.elevations_degrees.empty()) throw error("need at least one elevation", "view_rig");
  for (double e : params.elevations_degrees)
    if (!(e > -90 && e < 90)) throw error("elevations must be in (-90, 90) degrees", "view_rig");
  if (!(params.margin > 0)) throw error("margin must be positive", "view_rig");
  if (!box_min.allFinite() || !box_max.allFinite() || (box_max - box_min).minCoeff() < 0)
    throw error("bad bounding box", "view_rig");
  const double up_norm = params.up.norm();
  if (!(up_norm > 0)) throw error("up must be non-zero", "view_rig");
  const Eigen::Vector3d up = params.up / up_norm;
  Eigen::Vector3d front = params.front - params.front.dot(up) * up;
  if (!(front.norm() > 1e-9)) {
    // front parallel to up: take any direction orthogonal to up.
    front = std::abs(up.x()) < 0.9 ? Eigen::Vector3d::UnitX() - up.x() * up : Eigen::Vector3d::UnitY() - up.y() * up;
  }
  front.normalize();
  const Eigen::Vector3d side = up.cross(front);  // azimuth +90 degrees

  const Eigen::Vector3d centre = 0.5 * (box_min + box_max);
  double radius = 0.5 * (box_max - box_min).norm();
  if (!(radius > 0)) radius = 1;  // a single point: any distance frames it
  const double half_v = 0.5 * params.vertical_fov_degrees * pi / 180.0;
  if (!(half_v > 0 && half_v < 0.5 * pi)) throw error("field of view must be in (0, 180) degrees", "view_rig");
  if (params.width <= 0 || params.height <= 0) throw error("image size must be positive", "view_rig");
  const double half_h = std::atan(std::tan(half_v) * double(params.width) / double(params.height));
  const double distance = params.margin * radius / std::sin(std::min(half_v, half_h));

  std::vector<camera> cameras;
  const int rings = int(params.elevations_degrees.size());
  for (int r = 0; r < rings; ++r) {
    const int in_ring = params.views / rings + (r < params.views % rings ? 1 : 0);
    if (in_ring == 0) continue;
    const double elevation = params.elevations_degrees[std::size_t(r)] * pi / 180.0;
    const double step = 2 * pi / in_ring;
    for (int k = 0; k < in_ring; ++k) {
      const double azimuth = params.azimuth_offset_degrees * pi / 180.0 + k * step + step * double(r) / rings;
      const Eigen::Vector3d direction =
          std::cos(elevation) * (std::cos(azimuth) * front + std::sin(azimuth) * side) + std::sin(elevation) * up;
      cameras.push_back(
          look_at(centre + distance * direction, centre, up, params.vertical_fov_degrees, params.width, params.height));
    }
  }
  return cameras;
}

}  // namespace geomhair
