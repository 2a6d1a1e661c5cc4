#pragma once
/// \file transform_strands.hpp
/// Axis and scale conversion of strand sets (Y-up <-> Z-up, units).

#include <cmath>
#include <string>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "strand_set.hpp"

namespace geomhair {

/// Rotates `set` from up axis `from` to up axis `to` ('y' or 'z'), right-handed, keeping x:
/// Y-up to Z-up maps (x, y, z) to (x, -z, y) (what Blender's importers do), Z-up to Y-up maps
/// (x, y, z) to (x, z, -y). Sets `set.up_axis = to`. Equal axes leave the points alone.
inline void convert_up_axis(strand_set& set, char from, char to) {
  if ((from != 'y' && from != 'z') || (to != 'y' && to != 'z'))
    throw error("up axes must be 'y' or 'z'", "convert_up_axis");
  if (from != to) {
    for (Eigen::Index i = 0; i < set.points.rows(); ++i) {
      const double y = set.points(i, 1), z = set.points(i, 2);
      if (to == 'z') {
        set.points(i, 1) = -z;
        set.points(i, 2) = y;
      } else {
        set.points(i, 1) = z;
        set.points(i, 2) = -y;
      }
    }
  }
  set.up_axis = to;
}

/// Multiplies positions and thickness by `factor` (> 0); a declared metres-per-unit is divided
/// by it, so the set still says what its units are.
inline void scale_strands(strand_set& set, double factor) {
  if (!(factor > 0) || !std::isfinite(factor))
    throw error("the scale factor must be positive and finite", "scale_strands");
  set.points *= factor;
  if (set.thickness.size()) set.thickness *= factor;
  if (set.meters_per_unit > 0) set.meters_per_unit /= factor;
}

}  // namespace geomhair
