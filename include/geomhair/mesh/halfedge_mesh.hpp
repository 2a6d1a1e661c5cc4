#pragma once
/// \file halfedge_mesh.hpp
/// `geomhair::HalfedgeMesh`: the built-in model of the half-edge mesh concept, built from
/// vertex and face arrays that may come from a messy scan.
///
/// A mesh is built from clean arrays only: `repair_triangle_soup` (repair_triangle_soup.hpp) makes
/// them from whatever a file holds, and the constructors from raw arrays call it first, so
/// `repairs()` counts every change and `vertex_origin()` / `face_origin()` map the result back to
/// the input. The result is a valid, possibly open, oriented 2-manifold triangle mesh.
///
/// Layout (fast and compact for triangle meshes): the halfedges of face f are 3f, 3f+1, 3f+2
/// (halfedge 3f+k runs from corner k to corner k+1 of F.row(f)), so `next`, `prev` and `face` are
/// arithmetic; border halfedges follow from index 3·#F on.
///
/// Thread safety: a constructed mesh is immutable; every member is const and may be called from
/// many threads at once.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "../core/error.hpp"
#include "../core/progress.hpp"
#include "detail/huge_pages.hpp"
#include "halfedge_mesh_concept.hpp"
#include "polygons.hpp"
#include "repair_triangle_soup.hpp"

namespace geomhair {

namespace detail {
/// A typed dense index: three distinct handle types that cannot be mixed up.
template <class Tag>
class mesh_index {
 public:
  constexpr mesh_index() = default;
  constexpr explicit mesh_index(int index) : index_(index) {}
  constexpr int idx() const { return index_; }
  constexpr bool is_valid() const { return index_ >= 0; }
  friend constexpr bool operator==(mesh_index a, mesh_index b) { return a.index_ == b.index_; }
  friend constexpr bool operator!=(mesh_index a, mesh_index b) { return a.index_ != b.index_; }
  friend constexpr bool operator<(mesh_index a, mesh_index b) { return a.index_ < b.index_; }

 private:
  int index_ = -1;
};
struct vertex_tag {};
struct halfedge_tag {};
struct face_tag {};
}  // namespace detail

/// A triangle mesh with half-edge connectivity (see the file comment).
class HalfedgeMesh {
 public:
  using vertex_handle = detail::mesh_index<detail::vertex_tag>;
  using halfedge_handle = detail::mesh_index<detail::halfedge_tag>;
  using face_handle = detail::mesh_index<detail::face_tag>;

  /// An empty mesh.
  HalfedgeMesh() = default;

  /// Builds from repaired arrays (repair_triangle_soup), reusing the connectivity the repair found.
  /// \throw error when the arrays are not clean: an index outside [0, #V), a vertex of several
  ///        fans of faces or of none (repair them first)
  explicit HalfedgeMesh(repaired_mesh clean, const progress_callback& progress = {}) {
    build(std::move(clean), progress);
  }

  /// Repairs and builds from triangles.
  /// \param V  #V by 3 vertex positions (finite)
  /// \param F  #F by 3 vertex indices into V (0-based); #F by k > 3 is read as k-gons
  /// \throw error on a non-finite position or an index outside [0, #V)
  HalfedgeMesh(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const halfedge_mesh_options& options = {},
               const progress_callback& progress = {})
      : HalfedgeMesh(repair_triangle_soup(V, F, options, progress), progress) {}

  /// Repairs and builds from polygons of any degree (triangulated first).
  HalfedgeMesh(const Eigen::MatrixXd& V, const polygon_list& polygons, const halfedge_mesh_options& options = {},
               const progress_callback& progress = {})
      : HalfedgeMesh(repair_polygon_soup(V, polygons, options, progress), progress) {}

  // --- counts ---------------------------------------------------------------------------
  std::size_t num_vertices() const { return static_cast<std::size_t>(V_.rows()); }
  std::size_t num_faces() const { return static_cast<std::size_t>(F_.rows()); }
  std::size_t num_halfedges() const { return to_vertex_.size(); }
  std::size_t num_edges() const { return to_vertex_.size() / 2; }
  std::size_t num_border_halfedges() const { return to_vertex_.size() - 3 * num_faces(); }
  bool empty() const { return F_.rows() == 0; }

  // --- connectivity ---------------------------------------------------------------------
  halfedge_handle next(halfedge_handle h) const {
    const int i = h.idx();
    if (i < interior_count()) return halfedge_handle(i % 3 == 2 ? i - 2 : i + 1);
    return halfedge_handle(border_next_[static_cast<std::size_t>(i - interior_count())]);
  }
  halfedge_handle prev(halfedge_handle h) const {
    const int i = h.idx();
    if (i < interior_count()) return halfedge_handle(i % 3 == 0 ? i + 2 : i - 1);
    return halfedge_handle(border_prev_[static_cast<std::size_t>(i - interior_count())]);
  }
  halfedge_handle opposite(halfedge_handle h) const {
    return halfedge_handle(opposite_[static_cast<std::size_t>(h.idx())]);
  }
  vertex_handle target(halfedge_handle h) const { return vertex_handle(to_vertex_[static_cast<std::size_t>(h.idx())]); }
  vertex_handle source(halfedge_handle h) const { return target(opposite(h)); }
  /// The face of h; invalid (idx -1) for a border halfedge.
  face_handle face(halfedge_handle h) const { return face_handle(h.idx() < interior_count() ? h.idx() / 3 : -1); }
  bool is_border(halfedge_handle h) const { return h.idx() >= interior_count(); }
  /// A halfedge ending at v; a border one when v is on a border. Invalid for isolated vertices
  /// (which construction never leaves).
  halfedge_handle halfedge(vertex_handle v) const {
    return halfedge_handle(vertex_halfedge_[static_cast<std::size_t>(v.idx())]);
  }
  bool is_isolated(vertex_handle v) const { return vertex_halfedge_[static_cast<std::size_t>(v.idx())] < 0; }
  bool is_border(vertex_handle v) const { return !is_isolated(v) && is_border(halfedge(v)); }
  /// The first halfedge of f, from corner 0 to corner 1 of F().row(f).
  halfedge_handle halfedge(face_handle f) const { return halfedge_handle(3 * f.idx()); }
  /// True when the edge of h has a border on either side.
  bool is_border_edge(halfedge_handle h) const { return is_border(h) || is_border(opposite(h)); }

  // --- geometry and arrays ----------------------------------------------------------------
  Eigen::Vector3d position(vertex_handle v) const { return V_.row(v.idx()).transpose(); }
  /// #V by 3 positions of the repaired mesh.
  const Eigen::MatrixXd& V() const { return V_; }
  /// #F by 3 triangles of the repaired mesh, counter-clockwise; row f is face f.
  const Eigen::MatrixXi& F() const { return F_; }
  /// #V: the input vertex each vertex came from (split copies share their origin).
  const std::vector<int>& vertex_origin() const { return vertex_origin_; }
  /// #F: the input face (polygon) each triangle came from.
  const std::vector<int>& face_origin() const { return face_origin_; }
  /// What the repair changed (all zero for a mesh built from arrays that were already clean).
  const mesh_repair_summary& repairs() const { return repairs_; }

 private:
  int interior_count() const { return static_cast<int>(3 * F_.rows()); }

  // True when `h` holds the interior connectivity of F (as the repair leaves it).
  static bool halfedges_match(const Eigen::MatrixXi& F, std::size_t nv, const detail::triangle_halfedges& h) {
    const std::size_t nf = static_cast<std::size_t>(F.rows()), nh = 3 * nf;
    if (h.to_vertex.size() != nh || h.opposite.size() != nh) return false;
    for (std::size_t f = 0; f < nf; ++f)
      if (h.to_vertex[3 * f] != F(Eigen::Index(f), 1) || h.to_vertex[3 * f + 1] != F(Eigen::Index(f), 2) ||
          h.to_vertex[3 * f + 2] != F(Eigen::Index(f), 0))
        return false;
    for (std::size_t e = 0; e < nh; ++e) {
      const int t = h.to_vertex[e];
      if (t < 0 || std::size_t(t) >= nv) return false;
      const int o = h.opposite[e];
      if (o < 0) continue;
      const std::size_t u = std::size_t(o);
      if (u >= nh || h.opposite[u] != int(e) || h.to_vertex[u] != h.to_vertex[detail::prv(e)] ||
          h.to_vertex[detail::prv(u)] != t)
        return false;
    }
    return true;
  }

  // Connectivity of arrays that did not come straight from the repair; refuses unclean ones.
  static detail::triangle_halfedges match_clean(const Eigen::MatrixXi& F, std::size_t nv) {
    const std::size_t nf = static_cast<std::size_t>(F.rows()), nh = 3 * nf;
    detail::triangle_halfedges h;
    h.to_vertex.resize(nh);
    for (std::size_t f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) {
        const int v = F(Eigen::Index(f), (k + 1) % 3);
        if (v < 0 || std::size_t(v) >= nv)
          throw error("face " + std::to_string(f) + " references vertex " + std::to_string(v) + ", but there are " +
                          std::to_string(nv) + " vertices",
                      "HalfedgeMesh");
        h.to_vertex[3 * f + std::size_t(k)] = v;
      }
    // Edges of more than two halfedges (the repair leaves such edges cut open where the faces on
    // them stay in one fan) pair as the repair pairs them; what must hold is one fan per vertex.
    detail::match_edges(nv, h.to_vertex, h.opposite, nullptr);
    std::vector<unsigned char> visited(nh, 0), fans(nv, 0);
    for (std::size_t h0 = 0; h0 < nh; ++h0) {
      if (visited[h0]) continue;
      std::size_t e = h0;
      bool closed = false;
      while (true) {
        visited[e] = 1;
        const int o = h.opposite[detail::nxt(e)];
        if (o < 0) break;
        e = std::size_t(o);
        if (e == h0) {
          closed = true;
          break;
        }
      }
      if (!closed)
        for (e = h0; h.opposite[e] >= 0;) {
          e = detail::prv(std::size_t(h.opposite[e]));
          visited[e] = 1;
        }
      const std::size_t v = std::size_t(h.to_vertex[h0]);
      if (fans[v]++)
        throw error("vertex " + std::to_string(v) + " has several fans of faces: repair the mesh first",
                    "HalfedgeMesh");
    }
    for (std::size_t v = 0; v < nv; ++v)
      if (!fans[v])
        throw error("vertex " + std::to_string(v) + " is used by no face: repair the mesh first", "HalfedgeMesh");
    return h;
  }

  void build(repaired_mesh m, const progress_callback& progress) {
    report_progress(progress, "half-edge mesh", 0, 1, "borders");
    detail::check_positions(m.V);
    if (m.F.rows() > 0 && m.F.cols() != 3)
      throw error("faces need 3 columns, got " + std::to_string(m.F.cols()) + ": repair the mesh first",
                  "HalfedgeMesh");
    if (m.F.rows() >= std::numeric_limits<int>::max() / 4) throw error("too many faces", "HalfedgeMesh");
    const std::size_t nv = static_cast<std::size_t>(m.V.rows()), nf = static_cast<std::size_t>(m.F.rows()), nh = 3 * nf;
    detail::triangle_halfedges hs = std::move(m.halfedges);
    if (!halfedges_match(m.F, nv, hs)) hs = match_clean(m.F, nv);
    std::vector<int>& to_vertex = hs.to_vertex;
    std::vector<int>& opposite = hs.opposite;

    // Border halfedges: one opposite each unmatched interior halfedge. Every vertex has one fan,
    // hence at most one outgoing border halfedge, which links them.
    std::size_t nb = 0;
    for (std::size_t h = 0; h < nh; ++h) nb += opposite[h] < 0;
    if (nh + nb >= static_cast<std::size_t>(std::numeric_limits<int>::max()))
      throw error("too many halfedges", "HalfedgeMesh");
    border_next_.assign(nb, -1);
    border_prev_.assign(nb, -1);
    if (nb > 0) {
      detail::resize_huge(to_vertex, nh + nb);
      detail::resize_huge(opposite, nh + nb);
      std::vector<int> border_out(nv, -1);
      std::size_t b = nh;
      for (std::size_t h = 0; h < nh; ++h) {
        if (opposite[h] >= 0) continue;
        to_vertex[b] = to_vertex[detail::prv(h)];  // the border halfedge runs target(h) -> source(h)
        opposite[b] = static_cast<int>(h);
        opposite[h] = static_cast<int>(b);
        int& out = border_out[static_cast<std::size_t>(to_vertex[h])];
        if (out >= 0)
          throw error("vertex " + std::to_string(to_vertex[h]) + " has several fans of faces: repair the mesh first",
                      "HalfedgeMesh");
        out = static_cast<int>(b);
        ++b;
      }
      for (std::size_t i = 0; i < nb; ++i) {
        const int n = border_out[static_cast<std::size_t>(to_vertex[nh + i])];
        border_next_[i] = n;
        border_prev_[static_cast<std::size_t>(n) - nh] = static_cast<int>(nh + i);
      }
    }
    // Vertex halfedges: the lowest interior halfedge into v, but a border one wins.
    detail::assign_huge(vertex_halfedge_, nv, -1);
    for (std::size_t h = nh; h-- > 0;) vertex_halfedge_[static_cast<std::size_t>(to_vertex[h])] = static_cast<int>(h);
    for (std::size_t h = nh; h < nh + nb; ++h)
      vertex_halfedge_[static_cast<std::size_t>(to_vertex[h])] = static_cast<int>(h);
    for (std::size_t v = 0; v < nv; ++v)
      if (vertex_halfedge_[v] < 0)
        throw error("vertex " + std::to_string(v) + " is used by no face: repair the mesh first", "HalfedgeMesh");
    V_ = std::move(m.V);
    F_ = std::move(m.F);
    to_vertex_ = std::move(to_vertex);
    opposite_ = std::move(opposite);
    vertex_origin_ = std::move(m.vertex_origin);
    face_origin_ = std::move(m.face_origin);
    if (vertex_origin_.size() != nv) {  // arrays made elsewhere: the identity
      vertex_origin_.resize(nv);
      for (std::size_t v = 0; v < nv; ++v) vertex_origin_[v] = static_cast<int>(v);
    }
    if (face_origin_.size() != nf) {
      face_origin_.resize(nf);
      for (std::size_t f = 0; f < nf; ++f) face_origin_[f] = static_cast<int>(f);
    }
    repairs_ = m.repairs;
    report_progress(progress, "half-edge mesh", 1, 1, "done");
  }

  Eigen::MatrixXd V_;
  Eigen::MatrixXi F_;
  std::vector<int> to_vertex_;        // #H target vertex
  std::vector<int> opposite_;         // #H
  std::vector<int> border_next_;      // #border, indexed by h - 3#F
  std::vector<int> border_prev_;      // #border
  std::vector<int> vertex_halfedge_;  // #V an incoming halfedge (border one on borders)
  std::vector<int> vertex_origin_;
  std::vector<int> face_origin_;
  mesh_repair_summary repairs_;
};

/// `HalfedgeMesh` models the half-edge mesh concept.
template <>
struct halfedge_mesh_traits<HalfedgeMesh> {
  using mesh = HalfedgeMesh;
  using vertex_handle = HalfedgeMesh::vertex_handle;
  using halfedge_handle = HalfedgeMesh::halfedge_handle;
  using face_handle = HalfedgeMesh::face_handle;

  static std::size_t num_vertices(const mesh& m) { return m.num_vertices(); }
  static std::size_t num_halfedges(const mesh& m) { return m.num_halfedges(); }
  static std::size_t num_faces(const mesh& m) { return m.num_faces(); }
  static vertex_handle vertex_at(const mesh&, std::size_t i) { return vertex_handle(static_cast<int>(i)); }
  static halfedge_handle halfedge_at(const mesh&, std::size_t i) { return halfedge_handle(static_cast<int>(i)); }
  static face_handle face_at(const mesh&, std::size_t i) { return face_handle(static_cast<int>(i)); }
  static std::size_t vertex_index(const mesh&, vertex_handle v) { return static_cast<std::size_t>(v.idx()); }
  static std::size_t halfedge_index(const mesh&, halfedge_handle h) { return static_cast<std::size_t>(h.idx()); }
  static std::size_t face_index(const mesh&, face_handle f) { return static_cast<std::size_t>(f.idx()); }

  static halfedge_handle next(const mesh& m, halfedge_handle h) { return m.next(h); }
  static halfedge_handle prev(const mesh& m, halfedge_handle h) { return m.prev(h); }
  static halfedge_handle opposite(const mesh& m, halfedge_handle h) { return m.opposite(h); }
  static vertex_handle source(const mesh& m, halfedge_handle h) { return m.source(h); }
  static vertex_handle target(const mesh& m, halfedge_handle h) { return m.target(h); }
  static face_handle face(const mesh& m, halfedge_handle h) { return m.face(h); }
  static bool is_border(const mesh& m, halfedge_handle h) { return m.is_border(h); }
  static halfedge_handle halfedge(const mesh& m, vertex_handle v) { return m.halfedge(v); }
  static bool is_isolated(const mesh& m, vertex_handle v) { return m.is_isolated(v); }
  static halfedge_handle halfedge(const mesh& m, face_handle f) { return m.halfedge(f); }
  static Eigen::Vector3d position(const mesh& m, vertex_handle v) { return m.position(v); }
};

static_assert(is_halfedge_mesh_v<HalfedgeMesh>, "HalfedgeMesh must model the half-edge mesh concept");

}  // namespace geomhair
