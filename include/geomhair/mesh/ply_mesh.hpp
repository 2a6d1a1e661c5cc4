#pragma once
/// \file ply_mesh.hpp
/// Triangle and polygon meshes in PLY files: `read_ply_mesh`, `write_ply_mesh`.
///
/// Reads `element vertex` (x y z; float or double), optional texture coordinates as `s t`,
/// `u v`, `texture_u texture_v` or `texture_s texture_t`, optional normals `nx ny nz`, and
/// `element face` with a list property `vertex_indices` (or `vertex_index`) of any integer
/// types; every other element and property is skipped. Coordinates must be finite and indices
/// in range; errors name the file and the byte offset or line.

#include <algorithm>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "detail/huge_pages.hpp"
#include "mesh_arrays.hpp"
#include "ply.hpp"

namespace geomhair {

namespace detail {
inline const char* const ply_uv_names[][2] = {
    {"s", "t"}, {"u", "v"}, {"texture_u", "texture_v"}, {"texture_s", "texture_t"}};
}

/// The mesh in already-parsed PLY data (`path` names it in errors).
inline mesh_arrays mesh_from_ply(const ply_data& ply, const std::string& path) {
  mesh_arrays m;
  const ply_element* vertex = ply.find("vertex");
  if (!vertex) throw error("PLY file has no 'vertex' element", path);
  for (const char* c : {"x", "y", "z"}) {
    const ply_property* p = vertex->find(c);
    if (!p) throw error(std::string("the vertex element has no property '") + c + "'", path);
    if (p->is_list) throw error(std::string("vertex property '") + c + "' is a list", path);
  }
  m.V = vertex->columns({"x", "y", "z"});
  for (const auto& names : detail::ply_uv_names) {
    const ply_property* u = vertex->find(names[0]);
    const ply_property* v = vertex->find(names[1]);
    if (u && v && !u->is_list && !v->is_list) {
      m.UV = vertex->columns({names[0], names[1]});
      break;
    }
  }
  const ply_property* nx = vertex->find("nx");
  if (nx && vertex->has("ny") && vertex->has("nz") && !nx->is_list) m.N = vertex->columns({"nx", "ny", "nz"});

  if (const ply_element* face = ply.find("face")) {
    const ply_property* indices = face->find("vertex_indices");
    if (!indices) indices = face->find("vertex_index");
    if (!indices || !indices->is_list) throw error("the face element has no list property 'vertex_indices'", path);
    if (indices->value_count() >= std::size_t(std::numeric_limits<int>::max()))
      throw error("too many face corners for int offsets", path);
    bool triangles = true;
    for (std::size_t i = 0; i < face->count && triangles; ++i)
      triangles = indices->offsets[i + 1] - indices->offsets[i] == 3;
    if (triangles) {
      // The common case: straight into F, no polygon list.
      detail::resize_huge(m.F, Eigen::Index(face->count), 3);
      detail::ply_dispatch(indices->type, [&](auto tag) {
        using S = decltype(tag);
        const unsigned char* src = indices->data.data();
        int* col[3] = {m.F.data(), m.F.data() + face->count, m.F.data() + 2 * face->count};
        for (std::size_t f = 0; f < face->count; ++f)
          for (int k = 0; k < 3; ++k, src += sizeof(S)) col[k][f] = static_cast<int>(detail::load_value<S>(src));
        return 0;
      });
      detail::resize_huge(m.face_origin, face->count);
      for (std::size_t f = 0; f < face->count; ++f) m.face_origin[f] = int(f);
      return m;
    }
    m.polygons.corners = indices->values<int>();
    m.polygons.offsets.resize(face->count + 1);
    for (std::size_t i = 0; i <= face->count; ++i) m.polygons.offsets[i] = int(indices->offsets[i]);
  }
  m.triangulate();
  return m;
}

/// Options for reading PLY meshes.
inline ply_read_options ply_mesh_read_options() {
  ply_read_options options;
  options.finite = {{"vertex", "x"}, {"vertex", "y"}, {"vertex", "z"}};
  options.indices = {{"face", "vertex_indices", "vertex"}, {"face", "vertex_index", "vertex"}};
  options.max_element_count = limits::max_mesh_elements();
  return options;
}

/// Reads a PLY mesh (or point cloud: then F is empty).
/// \throw error naming the file and the byte offset or line of the first problem
inline mesh_arrays read_ply_mesh(const std::string& path) {
  const std::vector<char> bytes = detail::read_file_buffer(path);
  const ply_data ply = parse_ply(std::string_view(bytes.data(), bytes.size()), path, ply_mesh_read_options());
  if (const ply_element* v = ply.find("vertex"))
    if (v->count >= std::size_t(std::numeric_limits<int>::max()))
      throw error("too many vertices for int indices", path);
  return mesh_from_ply(ply, path);
}

/// How `write_ply_mesh` stores a mesh.
struct ply_mesh_write_options {
  ply_format format = ply_format::binary_little_endian;
  bool double_precision = false;  ///< positions/UVs/normals as double instead of float
  std::vector<std::string> comments;
};

/// The mesh as PLY data: vertex (x y z [s t] [nx ny nz]) and face (list uchar int vertex_indices;
/// `m.polygons` when set, else the triangles of `m.F`).
inline ply_data mesh_to_ply(const mesh_arrays& m, const ply_mesh_write_options& options = {}) {
  ply_data ply;
  ply.comments = options.comments;
  const ply_type real = options.double_precision ? ply_type::float64 : ply_type::float32;
  ply_element& vertex = ply.add_element("vertex", std::size_t(m.V.rows()));
  vertex.add_columns({"x", "y", "z"}, real, m.V);
  if (m.has_uv()) vertex.add_columns({"s", "t"}, real, m.UV);
  if (m.has_normals()) vertex.add_columns({"nx", "ny", "nz"}, real, m.N);
  if (!m.polygons.empty()) {
    ply_element& face = ply.add_element("face", m.polygons.size());
    std::vector<std::uint64_t> offsets(m.polygons.offsets.begin(), m.polygons.offsets.end());
    int longest = 0;
    for (std::size_t f = 0; f < m.polygons.size(); ++f) longest = std::max(longest, m.polygons.degree(f));
    face.add_list("vertex_indices", longest < 256 ? ply_type::uint8 : ply_type::int32, ply_type::int32, offsets,
                  m.polygons.corners);
  } else {
    ply_element& face = ply.add_element("face", std::size_t(m.F.rows()));
    face.add_list("vertex_indices", ply_type::uint8, ply_type::int32, m.F);
  }
  return ply;
}

/// Writes a mesh as PLY, atomically (binary little endian and float by default).
inline void write_ply_mesh(const std::string& path, const mesh_arrays& m, const ply_mesh_write_options& options = {}) {
  write_ply(path, mesh_to_ply(m, options), options.format);
}

/// Writes V, F as a binary PLY mesh.
inline void write_ply_mesh(const std::string& path, const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                           const ply_mesh_write_options& options = {}) {
  mesh_arrays m;
  m.V = V;
  m.F = F;
  write_ply_mesh(path, m, options);
}

}  // namespace geomhair
