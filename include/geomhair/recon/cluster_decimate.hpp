#pragma once
/// \file cluster_decimate.hpp
/// Vertex-clustering decimation (Rossignac–Borrel): vertices are pooled on a uniform grid, each
/// occupied cell becomes one vertex at the mean of its members, and triangles whose corners
/// fall in three different cells survive (duplicates dropped). Linear time and memory, so it
/// brings a scan of several million faces down to what the orientation extractors need; the
/// exact distance field keeps using the original mesh. The result may be non-manifold where
/// thin parts collapse: HalfedgeMesh repairs it downstream.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"

namespace geomhair {

/// Decimates (V, F) to about `target_faces` triangles (meshes already below it are returned as
/// they are). The grid cell is chosen from the surface area: a cell of side s holds about
/// area / s² · 2 faces' worth of surface, refined by one correction round.
inline void cluster_decimate(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, std::size_t target_faces,
                             Eigen::MatrixXd& outV, Eigen::MatrixXi& outF) {
  if (target_faces < 4) throw error("the target must be at least 4 faces", "cluster_decimate");
  if (std::size_t(F.rows()) <= target_faces) {
    outV = V;
    outF = F;
    return;
  }
  double area = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int k = 0; k < 3; ++k)
      if (F(f, k) < 0 || F(f, k) >= V.rows()) throw error("face index out of range", "cluster_decimate");
    const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  if (!(area > 0) || !std::isfinite(area)) throw error("the mesh has no area", "cluster_decimate");
  const Eigen::Vector3d lo = V.colwise().minCoeff().transpose();
  // A regular triangulation with vertex spacing s has about 2·area/s² faces... after clustering
  // the cell side plays the part of the spacing (a cell holds one vertex).
  double cell = std::sqrt(2.0 * area / double(target_faces));
  for (int round = 0; round < 2; ++round) {
    std::unordered_map<std::uint64_t, int> index;
    index.reserve(std::size_t(V.rows()) / 4 + 16);
    std::vector<int> of(std::size_t(V.rows()));
    std::vector<Eigen::Vector3d> sum;
    std::vector<int> count;
    for (Eigen::Index v = 0; v < V.rows(); ++v) {
      const Eigen::Vector3d q = (V.row(v).transpose() - lo) / cell;
      const auto x = std::uint64_t(std::max(0.0, std::floor(q.x()))),
                 y = std::uint64_t(std::max(0.0, std::floor(q.y()))),
                 z = std::uint64_t(std::max(0.0, std::floor(q.z())));
      const std::uint64_t key = (x & 0x1fffff) | ((y & 0x1fffff) << 21) | ((z & 0x1fffff) << 42);
      auto it = index.emplace(key, int(sum.size())).first;
      if (it->second == int(sum.size())) {
        sum.push_back(Eigen::Vector3d::Zero());
        count.push_back(0);
      }
      of[std::size_t(v)] = it->second;
      sum[std::size_t(it->second)] += V.row(v).transpose();
      ++count[std::size_t(it->second)];
    }
    if (sum.size() >= (std::size_t(1) << 21)) throw error("too many clusters (target too large)", "cluster_decimate");
    std::vector<std::array<int, 3>> tris;
    std::unordered_map<std::uint64_t, char> seen;
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      const int a = of[std::size_t(F(f, 0))], b = of[std::size_t(F(f, 1))], c = of[std::size_t(F(f, 2))];
      if (a == b || b == c || a == c) continue;
      std::array<int, 3> s = {a, b, c};
      std::sort(s.begin(), s.end());
      const std::uint64_t key = std::uint64_t(s[0]) | (std::uint64_t(s[1]) << 21) | (std::uint64_t(s[2]) << 42);
      if (!seen.emplace(key, 1).second) continue;
      tris.push_back({a, b, c});
    }
    if (round == 0 && !tris.empty() && double(tris.size()) > 1.3 * double(target_faces)) {
      cell *= std::sqrt(double(tris.size()) / double(target_faces));
      continue;
    }
    outV.resize(Eigen::Index(sum.size()), 3);
    for (std::size_t i = 0; i < sum.size(); ++i) outV.row(Eigen::Index(i)) = (sum[i] / count[i]).transpose();
    outF.resize(Eigen::Index(tris.size()), 3);
    for (std::size_t i = 0; i < tris.size(); ++i) outF.row(Eigen::Index(i)) << tris[i][0], tris[i][1], tris[i][2];
    return;
  }
}

}  // namespace geomhair
