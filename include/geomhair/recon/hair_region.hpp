#pragma once
/// \file hair_region.hpp
/// Roots only where hair grows: a refinement of the hair region (scalp_map.hpp) for heads that
/// are more than a scalp, and the region as a picture.
///
/// `find_hair_region` keeps every scalp texel whose normal ray meets the scan within t_max. On a
/// full head mesh (face, ears, neck, shoulders) that also keeps skin texels that merely *see*
/// hair: a forehead under bangs, a cheek beside hanging hair, a chin or shoulder under long
/// hair. What tells them apart is on which side of the hair surface the ray starts. A texel
/// under hair lies inside the hair volume: its ray *leaves* the volume at the first hit (the
/// hit face's outward normal points along the ray). A skin texel in the open lies in air: its
/// ray *enters* the hair (the outward normal faces the ray). `refine_hair_region` drops the
/// texels whose first hit is an entry, i.e. dot(outward normal, ray) < -`entry_cosine`, unless
/// all 4 neighbours stay hair (a ray slipping into a groove between wisps).
///
/// Outward: a scan's faces are oriented consistently by the mesh layer but not always
/// outward; the orientation is decided once for the whole scan, from the sign of the
/// area-weighted sum of dot(face normal, face centroid − head centre) (positive for a surface
/// around the head with outward normals), and flipped when negative. Texels dropped this way are
/// counted (`hair_region_refinement`).
///
/// `hair_region_picture` paints the scalp map: black off the scalp, grey on the scalp, the
/// hair region in orange, texels the refinement dropped in blue.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "../mesh/aabb_tree.hpp"
#include "../render/image.hpp"
#include "../strands/hair_map.hpp"

#include "../core/error.hpp"
#include "../core/json.hpp"
#include "../core/parallel.hpp"
#include "scalp_map.hpp"
#include "stray_pruning.hpp"

namespace geomhair {

struct hair_region_refinement_params {
  bool enabled = true;
  /// A first hit counts as an entry into the hair when dot(outward normal, ray) is below
  /// -entry_cosine (0: any face turned towards the ray).
  double entry_cosine = 0.0;
};

struct hair_region_refinement {
  std::size_t texels_in = 0, texels_out = 0, entered_from_air = 0;
  bool flipped_orientation = false;    ///< the scan's faces pointed inward overall
  std::vector<unsigned char> dropped;  ///< #T: 1 where the refinement dropped a texel

  json to_json() const {
    json j = json::object();
    j["texels_in"] = texels_in;
    j["texels_out"] = texels_out;
    j["dropped_rays_entering_hair"] = entered_from_air;
    j["scan_orientation_flipped"] = flipped_orientation;
    return j;
  }
};

/// Drops from `region` the texels whose normal ray enters the hair at its first hit (see the
/// file comment). `tree` is the scan's AABB tree over (V, F); `centre` the head's centre.
inline hair_region_refinement refine_hair_region(hair_region& region, const hair_map& map, const aabb_tree& tree,
                                                 const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                                 const Eigen::Vector3d& centre,
                                                 const hair_region_refinement_params& params = {}) {
  hair_region_refinement out;
  const std::size_t T = map.texels();
  if (region.hair.size() != T) throw error("the region does not match the map", "refine_hair_region");
  out.dropped.assign(T, 0);
  for (unsigned char h : region.hair) out.texels_in += h;
  out.texels_out = out.texels_in;
  if (!params.enabled || F.rows() == 0) return out;
  const double sign = outward_orientation(V, F, centre);
  out.flipped_orientation = sign < 0;
  parallel_for(
      0, T,
      [&](std::size_t t) {
        if (!region.hair[t]) return;
        const auto i = Eigen::Index(t);
        const Eigen::Vector3d n = map.normals.row(i).transpose();
        const Eigen::Vector3d hit = map.roots.row(i).transpose() + double(region.thickness[t]) * n;
        const closest_point_result c = tree.closest_point(hit);
        if (c.face < 0) return;
        const Eigen::Vector3d a = V.row(F(c.face, 0)).transpose(), b = V.row(F(c.face, 1)).transpose(),
                              d = V.row(F(c.face, 2)).transpose();
        const Eigen::Vector3d fn = (b - a).cross(d - a);
        const double len = fn.norm();
        if (!(len > 0)) return;
        if (sign * fn.dot(n) / len < -params.entry_cosine) out.dropped[t] = 1;
      },
      256);
  // A lone entry amid hair (a ray slipping into a groove or a gap between wisps) is no skin:
  // texels whose 4 neighbours all stay hair are kept.
  for (int r = 0; r < map.height; ++r)
    for (int c = 0; c < map.width; ++c) {
      const std::size_t t = map.texel(c, r);
      if (!out.dropped[t]) continue;
      int around = 0;
      const int dc[4] = {-1, 1, 0, 0}, dr[4] = {0, 0, -1, 1};
      for (int k = 0; k < 4; ++k) {
        const int cc = c + dc[k], rr = r + dr[k];
        if (cc < 0 || rr < 0 || cc >= map.width || rr >= map.height) continue;
        const std::size_t u = map.texel(cc, rr);
        around += region.hair[u] && !out.dropped[u] ? 1 : 0;
      }
      if (around == 4) out.dropped[t] = 2;  // kept
    }
  for (std::size_t t = 0; t < T; ++t) {
    if (out.dropped[t] == 2) {
      out.dropped[t] = 0;
      continue;
    }
    if (out.dropped[t]) {
      region.hair[t] = 0;
      region.thickness[t] = 0;
      ++out.entered_from_air;
    }
  }
  region.count = 0;
  for (unsigned char h : region.hair) region.count += h;
  out.texels_out = region.count;
  return out;
}

/// The scalp map as an RGB picture (see the file comment); row 0 is v = 0 (top of the picture).
/// Each texel is a square of `scale` pixels a side.
inline byte_image hair_region_picture(const hair_map& map, const hair_region& region,
                                      const std::vector<unsigned char>* dropped = nullptr, int scale = 1) {
  if (scale < 1 || scale > 64) throw error("the picture's scale must be in [1, 64]", "hair_region_picture");
  byte_image img(map.width * scale, map.height * scale, 3, 0);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const std::size_t t = map.texel(x / scale, y / scale);
      std::uint8_t rgb[3] = {0, 0, 0};
      if (region.hair.size() == map.texels() && region.hair[t]) {
        rgb[0] = 240, rgb[1] = 140, rgb[2] = 30;
      } else if (dropped && dropped->size() == map.texels() && (*dropped)[t]) {
        rgb[0] = 40, rgb[1] = 90, rgb[2] = 230;
      } else if (map.valid[t]) {
        rgb[0] = rgb[1] = rgb[2] = 110;
      }
      for (int k = 0; k < 3; ++k) img(x, y, k) = rgb[k];
    }
  return img;
}

}  // namespace geomhair
