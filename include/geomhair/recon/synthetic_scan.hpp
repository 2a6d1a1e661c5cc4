#pragma once
/// \file synthetic_scan.hpp
/// A scan with known strands, for the demo and the benchmarks: a procedural hairstyle on the
/// head proxy (the ground truth) and the scan-like mesh a structured-light scanner would give
/// of it, segmented to the hair (as the paper segments real scans before reconstructing them),
/// plus the head and a scalp mesh with the equal-area UVs of the proxy's scalp.

#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

#include "../mesh/mesh_arrays.hpp"
#include "../strands/hairstyle.hpp"
#include "../strands/head_proxy.hpp"
#include "../strands/scalp.hpp"
#include "../strands/scan_mesh.hpp"

#include "../core/error.hpp"
#include "../core/progress.hpp"

namespace geomhair {

struct synthetic_scan_params {
  hairstyle_options hair;     ///< style, length, seed, strand count (metres, Y-up)
  scan_mesh_options scan;     ///< the scan-like mesh
  bool include_head = false;  ///< scan the face and neck too (unsegmented)
  int scalp_grid = 96;        ///< vertices per side of the UV scalp mesh
};

struct synthetic_scan {
  head_proxy head;
  strand_set ground_truth;
  mesh_arrays scan;        ///< V, F
  mesh_arrays head_mesh;   ///< V, F
  mesh_arrays scalp_mesh;  ///< V, F, UV: the proxy's scalp region with its (u, v)
  scan_mesh_report scan_report;
};

/// The scalp region of an ellipsoid scalp as a triangle mesh whose UVs are the scalp's (u, v),
/// an n by n grid.
inline mesh_arrays scalp_uv_mesh(const ellipsoid_scalp& scalp, int n) {
  if (n < 2) throw error("the scalp grid needs at least 2 vertices per side", "scalp_uv_mesh");
  mesh_arrays m;
  m.V.resize(Eigen::Index(n) * n, 3);
  m.UV.resize(Eigen::Index(n) * n, 2);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double u = double(i) / (n - 1), v = double(j) / (n - 1);
      m.V.row(Eigen::Index(j) * n + i) = scalp.at(u, v).position.transpose();
      m.UV.row(Eigen::Index(j) * n + i) << u, v;
    }
  m.F.resize(Eigen::Index(n - 1) * (n - 1) * 2, 3);
  Eigen::Index f = 0;
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i, b = a + 1, c = a + n, d = c + 1;
      m.F.row(f++) << a, b, d;
      m.F.row(f++) << a, d, c;
    }
  // Outward: the (u, v) orientation may be either way round on the head.
  const Eigen::RowVector3d e1 = m.V.row(m.F(0, 1)) - m.V.row(m.F(0, 0)), e2 = m.V.row(m.F(0, 2)) - m.V.row(m.F(0, 0));
  if (e1.cross(e2).dot(m.V.row(m.F(0, 0)) - scalp.head().center.transpose()) < 0) m.F.col(1).swap(m.F.col(2));
  return m;
}

/// Makes the hairstyle and its scan (see the file comment).
inline synthetic_scan make_synthetic_scan(const synthetic_scan_params& p, const progress_callback& progress = {}) {
  synthetic_scan s;
  const ellipsoid_scalp scalp(s.head);
  s.ground_truth = generate_hairstyle(s.head, scalp, p.hair, progress);
  s.scan_report =
      make_scan_mesh(s.ground_truth, p.include_head ? &s.head : nullptr, p.scan, s.scan.V, s.scan.F, progress);
  s.head.mesh(s.head_mesh.V, s.head_mesh.F);
  s.scalp_mesh = scalp_uv_mesh(scalp, p.scalp_grid);
  return s;
}

}  // namespace geomhair
