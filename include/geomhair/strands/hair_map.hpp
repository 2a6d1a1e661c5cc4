#pragma once
/// \file hair_map.hpp
/// The hair map: a texture over the scalp whose texels each hold a root, its tangent frame and
/// (optionally) a strand, as in GeomHair's and Neural Haircut's strand models.
///
/// Texel (column c, row r) covers u in [c, c+1) / W and v in [r, r+1) / H and is sampled at its
/// centre. The frame is t = the scalp's +u direction (made tangent), n = the surface normal,
/// b = n x t (see strand_frames.hpp); a strand attached to a texel is stored in world
/// coordinates in `strands` and can be expressed in the texel frame with `strands_to_local`.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "../core/error.hpp"
#include "../core/file_io.hpp"
#include "npy_format.hpp"
#include "scalp.hpp"
#include "strand_frames.hpp"
#include "strand_set.hpp"

namespace geomhair {

/// Roots, frames and strands per texel (see the file comment). #T = width * height, texel
/// index = row * width + column.
struct hair_map {
  int width = 0, height = 0;
  std::vector<unsigned char> valid;  ///< #T: 1 where the texel lies on the scalp
  Eigen::MatrixXd roots;             ///< #T by 3 root positions (texel centres)
  Eigen::MatrixXd tangents;          ///< #T by 3 unit t (UV +u direction)
  Eigen::MatrixXd bitangents;        ///< #T by 3 unit b = n x t
  Eigen::MatrixXd normals;           ///< #T by 3 unit n
  std::vector<int> strand;           ///< #T: index into `strands`, or -1
  strand_set strands;                ///< strands attached to texels (world coordinates)

  std::size_t texels() const { return std::size_t(width) * std::size_t(height); }
  std::size_t texel(int column, int row) const { return std::size_t(row) * std::size_t(width) + std::size_t(column); }
  /// The UV of a texel's centre.
  Eigen::Vector2d texel_uv(std::size_t t) const {
    return Eigen::Vector2d((double(t % std::size_t(width)) + 0.5) / width,
                           (double(t / std::size_t(width)) + 0.5) / height);
  }
  /// The texel containing uv (clamped to the map).
  std::size_t texel_at(const Eigen::Vector2d& uv) const {
    const int c = std::clamp(int(std::floor(uv.x() * width)), 0, width - 1);
    const int r = std::clamp(int(std::floor(uv.y() * height)), 0, height - 1);
    return texel(c, r);
  }
  root_frame frame(std::size_t t) const {
    root_frame f;
    const auto i = Eigen::Index(t);
    f.root = roots.row(i).transpose();
    f.t = tangents.row(i).transpose();
    f.b = bitangents.row(i).transpose();
    f.n = normals.row(i).transpose();
    return f;
  }
  std::size_t valid_count() const {
    std::size_t n = 0;
    for (unsigned char v : valid) n += v;
    return n;
  }

  void resize(int w, int h) {
    if (w < 1 || h < 1 || double(w) * double(h) > 1e8) throw error("invalid hair map size", "hair_map");
    width = w;
    height = h;
    const auto n = Eigen::Index(texels());
    valid.assign(texels(), 0);
    roots = Eigen::MatrixXd::Zero(n, 3);
    tangents = Eigen::MatrixXd::Zero(n, 3);
    bitangents = Eigen::MatrixXd::Zero(n, 3);
    normals = Eigen::MatrixXd::Zero(n, 3);
    strand.assign(texels(), -1);
    strands = strand_set();
  }
  void set_frame(std::size_t t, const root_frame& f) {
    const auto i = Eigen::Index(t);
    valid[t] = 1;
    roots.row(i) = f.root.transpose();
    tangents.row(i) = f.t.transpose();
    bitangents.row(i) = f.b.transpose();
    normals.row(i) = f.n.transpose();
  }
};

/// The hair map of an ellipsoid scalp: every texel is on the scalp, and all texels have the
/// same area on the head.
inline hair_map make_hair_map(const ellipsoid_scalp& scalp, int resolution = 256) {
  hair_map map;
  map.resize(resolution, resolution);
  for (std::size_t t = 0; t < map.texels(); ++t) {
    const Eigen::Vector2d uv = map.texel_uv(t);
    map.set_frame(t, scalp.frame(uv.x(), uv.y()));
  }
  return map;
}

/// The hair map of a scalp mesh with per-vertex UVs: texel centres inside a triangle's UV
/// image get the interpolated position, the face normal and the face's +u direction (where UV
/// triangles overlap, the first face wins).
/// \param V   #V by 3 vertex positions
/// \param F   #F by 3 triangles (counter-clockwise seen from outside)
/// \param UV  #V by 2 texture coordinates in [0, 1]
inline hair_map make_hair_map(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixXd& UV,
                              int resolution = 256) {
  if (UV.rows() != V.rows() || UV.cols() != 2) throw error("UV must be #V by 2", "make_hair_map");
  hair_map map;
  map.resize(resolution, resolution);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int k = 0; k < 3; ++k)
      if (F(f, k) < 0 || F(f, k) >= V.rows()) throw error("face index out of range", "make_hair_map");
    const Eigen::Vector3d p0 = V.row(F(f, 0)).transpose(), p1 = V.row(F(f, 1)).transpose(),
                          p2 = V.row(F(f, 2)).transpose();
    const Eigen::Vector2d q0 = UV.row(F(f, 0)).transpose(), q1 = UV.row(F(f, 1)).transpose(),
                          q2 = UV.row(F(f, 2)).transpose();
    const Eigen::Vector3d normal = (p1 - p0).cross(p2 - p0);
    const double du1 = q1.x() - q0.x(), dv1 = q1.y() - q0.y(), du2 = q2.x() - q0.x(), dv2 = q2.y() - q0.y();
    const double det = du1 * dv2 - du2 * dv1;
    if (!(normal.norm() > 0) || std::abs(det) < 1e-300) continue;
    // dP/du of the affine map from UV to the triangle.
    const Eigen::Vector3d dpdu = ((p1 - p0) * dv2 - (p2 - p0) * dv1) / det;
    const double umin = std::min({q0.x(), q1.x(), q2.x()}), umax = std::max({q0.x(), q1.x(), q2.x()});
    const double vmin = std::min({q0.y(), q1.y(), q2.y()}), vmax = std::max({q0.y(), q1.y(), q2.y()});
    const int c0 = std::max(0, int(std::floor(umin * resolution - 0.5))),
              c1 = std::min(resolution - 1, int(std::ceil(umax * resolution - 0.5)));
    const int r0 = std::max(0, int(std::floor(vmin * resolution - 0.5))),
              r1 = std::min(resolution - 1, int(std::ceil(vmax * resolution - 0.5)));
    for (int r = r0; r <= r1; ++r)
      for (int c = c0; c <= c1; ++c) {
        const std::size_t t = map.texel(c, r);
        if (map.valid[t]) continue;
        const Eigen::Vector2d uv = map.texel_uv(t);
        // Barycentric coordinates in UV.
        const double w1 = ((uv.x() - q0.x()) * dv2 - du2 * (uv.y() - q0.y())) / det;
        const double w2 = (du1 * (uv.y() - q0.y()) - (uv.x() - q0.x()) * dv1) / det;
        const double w0 = 1 - w1 - w2;
        const double tol = -1e-12;
        if (w0 < tol || w1 < tol || w2 < tol) continue;
        map.set_frame(t, make_root_frame(w0 * p0 + w1 * p1 + w2 * p2, normal, dpdu));
      }
  }
  return map;
}

/// Attaches strands to the texels their roots' UVs fall in (the first strand per texel wins).
/// \param strands  strands with `root_uv` set
inline void attach_strands(hair_map& map, const strand_set& strands) {
  if (strands.root_uv.rows() != Eigen::Index(strands.num_strands()))
    throw error("strands need root UVs to go into a hair map", "attach_strands");
  map.strands = strands;
  std::fill(map.strand.begin(), map.strand.end(), -1);
  for (std::size_t s = 0; s < strands.num_strands(); ++s) {
    const std::size_t t = map.texel_at(strands.root_uv.row(Eigen::Index(s)).transpose());
    if (map.strand[t] < 0) map.strand[t] = int(s);
  }
}

/// An uncompressed `.npz` of the map for training, loadable with `numpy.load`:
/// `valid` (H, W) uint8; `roots` (H, W, 3) float32; `frames` (H, W, 3, 3) float32 with rows
/// t, b, n; and, when the attached strands all have L points, `has_strand` (H, W) uint8 and
/// `strands` (H, W, L, 3) float32 in the texel's frame (zeros where a texel has none).
inline std::string hair_map_npz_bytes(const hair_map& map) {
  const std::uint64_t H = std::uint64_t(map.height), W = std::uint64_t(map.width);
  const std::size_t T = map.texels();
  std::vector<float> roots(T * 3), frames(T * 9);
  for (std::size_t t = 0; t < T; ++t) {
    const auto i = Eigen::Index(t);
    for (int k = 0; k < 3; ++k) {
      roots[3 * t + std::size_t(k)] = float(map.roots(i, k));
      frames[9 * t + std::size_t(k)] = float(map.tangents(i, k));
      frames[9 * t + 3 + std::size_t(k)] = float(map.bitangents(i, k));
      frames[9 * t + 6 + std::size_t(k)] = float(map.normals(i, k));
    }
  }
  std::vector<std::pair<std::string, std::string>> members;
  members.emplace_back("valid", npy_bytes({H, W}, "|u1", std::string(map.valid.begin(), map.valid.end())));
  members.emplace_back("roots", npy_bytes({H, W, 3}, "<f4", float32_bytes(roots.data(), roots.size())));
  members.emplace_back("frames", npy_bytes({H, W, 3, 3}, "<f4", float32_bytes(frames.data(), frames.size())));
  int L = 0;
  if (!map.strands.empty() && map.strands.is_uniform(&L) && L > 0) {
    const auto offsets = map.strands.offsets();
    std::vector<float> local(T * std::size_t(L) * 3, 0.0f);
    std::string has(T, '\0');
    for (std::size_t t = 0; t < T; ++t) {
      if (map.strand[t] < 0) continue;
      has[t] = 1;
      const root_frame f = map.frame(t);
      const std::size_t first = offsets[std::size_t(map.strand[t])];
      for (int j = 0; j < L; ++j) {
        const Eigen::Vector3d q = f.to_local(map.strands.points.row(Eigen::Index(first) + j).transpose());
        for (int k = 0; k < 3; ++k) local[(t * std::size_t(L) + std::size_t(j)) * 3 + std::size_t(k)] = float(q[k]);
      }
    }
    members.emplace_back("has_strand", npy_bytes({H, W}, "|u1", has));
    members.emplace_back("strands",
                         npy_bytes({H, W, std::uint64_t(L), 3}, "<f4", float32_bytes(local.data(), local.size())));
  }
  return npz_bytes(members);
}

/// Writes the map as an uncompressed `.npz` (atomically; see `hair_map_npz_bytes`).
inline void write_hair_map(const std::string& path, const hair_map& map) {
  write_file_atomically(path, hair_map_npz_bytes(map));
}

}  // namespace geomhair
