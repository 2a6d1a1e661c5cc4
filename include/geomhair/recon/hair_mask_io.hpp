#pragma once
/// \file hair_mask_io.hpp
/// Per-face hair labels of a mesh, as a PLY file: the mesh (vertex x y z, face
/// vertex_indices) with a face property `hair` (uchar, 1 = hair, 0 = not hair: face, ears,
/// neck, shoulders). `scan-mesh --hair-faces` writes the truth of a scan this way, and
/// `reconstruct` the segmentation it used (`hair_mask.ply`, hair_mask.hpp). `hair_mask_iou`
/// compares two labellings of the same mesh.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "../mesh/mesh_arrays.hpp"
#include "../mesh/ply.hpp"
#include "../mesh/ply_mesh.hpp"

#include "../core/error.hpp"

namespace geomhair {

/// A mesh with one label per face.
struct labelled_mesh {
  mesh_arrays mesh;
  std::vector<std::uint8_t> hair;  ///< #F: 1 hair, 0 not hair
};

/// Writes V, F and the per-face labels (atomically, binary PLY).
inline void write_hair_mask_ply(const std::string& path, const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                const std::vector<std::uint8_t>& hair) {
  if (hair.size() != std::size_t(F.rows()))
    throw error(std::to_string(hair.size()) + " labels for " + std::to_string(F.rows()) + " faces", path);
  mesh_arrays m;
  m.V = V;
  m.F = F;
  ply_data ply = mesh_to_ply(m);
  ply.comments.push_back("face property hair: 1 hair, 0 not hair (geomhair)");
  ply_element* face = ply.find("face");
  face->add_scalar("hair", ply_type::uint8, hair);
  write_ply(path, ply);
}

/// Reads a mesh with a per-face `hair` property (any scalar type; non-zero is hair).
/// \throw error naming the file when it has no triangles or no such property
inline labelled_mesh read_hair_mask_ply(const std::string& path) {
  const ply_data ply = read_ply(path, ply_mesh_read_options());
  labelled_mesh out;
  out.mesh = mesh_from_ply(ply, path);
  const ply_element* face = ply.find("face");
  const ply_property* p = face ? face->find("hair") : nullptr;
  if (!p || p->is_list) throw error("the face element has no scalar property 'hair' (a per-face hair label)", path);
  if (!out.mesh.polygons.empty() || std::size_t(out.mesh.F.rows()) != face->count)
    throw error("the hair labels need a triangle mesh", path);
  const std::vector<double> v = p->values<double>();
  out.hair.resize(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out.hair[i] = v[i] != 0 ? 1 : 0;
  return out;
}

/// Agreement of two labellings of the same faces.
struct hair_mask_agreement {
  double iou = 0;        ///< |truth ∩ mask| / |truth ∪ mask| (of the hair labels; area-weighted)
  double precision = 0;  ///< |truth ∩ mask| / |mask|
  double recall = 0;     ///< |truth ∩ mask| / |truth|
  double accuracy = 0;   ///< share of the area labelled the same
};

/// Area-weighted agreement of `mask` with `truth` over the faces of (V, F).
inline hair_mask_agreement hair_mask_iou(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                         const std::vector<std::uint8_t>& truth,
                                         const std::vector<std::uint8_t>& mask) {
  if (truth.size() != std::size_t(F.rows()) || mask.size() != std::size_t(F.rows()))
    throw error("the labellings do not have one label per face (" + std::to_string(truth.size()) + " and " +
                    std::to_string(mask.size()) + " for " + std::to_string(F.rows()) + " faces)",
                "hair_mask_iou");
  double both = 0, t = 0, m = 0, same = 0, total = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)).transpose(), b = V.row(F(f, 1)).transpose(),
                          c = V.row(F(f, 2)).transpose();
    const double area = 0.5 * (b - a).cross(c - a).norm();
    const bool x = truth[std::size_t(f)] != 0, y = mask[std::size_t(f)] != 0;
    both += x && y ? area : 0;
    t += x ? area : 0;
    m += y ? area : 0;
    same += x == y ? area : 0;
    total += area;
  }
  hair_mask_agreement r;
  const double uni = t + m - both;
  r.iou = uni > 0 ? both / uni : 1;
  r.precision = m > 0 ? both / m : 1;
  r.recall = t > 0 ? both / t : 1;
  r.accuracy = total > 0 ? same / total : 1;
  return r;
}

}  // namespace geomhair
