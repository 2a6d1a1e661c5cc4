#pragma once
/// \file math.hpp
/// Small math shared by every area: π, and the two vector helpers that the procedural hair
/// generators both need (a random direction, a perpendicular of a direction).

#include <cmath>

#include <Eigen/Core>

#include "random.hpp"

namespace geomhair {

/// π to double precision (the value of POSIX's M_PI, which C++17 does not have).
inline constexpr double pi = 3.14159265358979323846;

/// A direction uniformly distributed on the unit sphere (three normal draws, normalised);
/// +z in the measure-zero case of a zero draw.
inline Eigen::Vector3d random_unit_vector(rng& g) {
  const Eigen::Vector3d v(g.normal(), g.normal(), g.normal());
  const double n = v.norm();
  return n > 0 ? Eigen::Vector3d(v / n) : Eigen::Vector3d::UnitZ();
}

/// A unit vector perpendicular to the unit vector t (from x, or y when t is close to x).
inline Eigen::Vector3d any_perpendicular(const Eigen::Vector3d& t) {
  const Eigen::Vector3d a = std::abs(t.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return (a - a.dot(t) * t).normalized();
}

}  // namespace geomhair
