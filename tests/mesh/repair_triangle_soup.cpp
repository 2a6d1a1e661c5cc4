// repair_triangle_soup: the repair alone gives clean arrays; a HalfedgeMesh built from them equals
// one built from the raw soup; clean arrays build without a repair; unclean ones given as clean are
// refused with the reason; arrays edited after the repair are matched afresh.

#include <geomhair/core/random.hpp>
#include <geomhair/mesh/halfedge_mesh.hpp>
#include <geomhair/mesh/primitives.hpp>
#include <geomhair/mesh/repair_triangle_soup.hpp>

#include <string>

#include "geomhair_test.hpp"
#include "mesh_checks.hpp"

using geomhair::HalfedgeMesh;

namespace {
bool same_mesh(const HalfedgeMesh& a, const HalfedgeMesh& b) {
  if (a.V() != b.V() || a.F() != b.F() || a.num_halfedges() != b.num_halfedges()) return false;
  if (a.vertex_origin() != b.vertex_origin() || a.face_origin() != b.face_origin()) return false;
  for (std::size_t h = 0; h < a.num_halfedges(); ++h) {
    const auto e = HalfedgeMesh::halfedge_handle(int(h));
    if (a.opposite(e) != b.opposite(e) || a.next(e) != b.next(e) || a.target(e) != b.target(e)) return false;
  }
  for (std::size_t v = 0; v < a.num_vertices(); ++v)
    if (a.halfedge(HalfedgeMesh::vertex_handle(int(v))) != b.halfedge(HalfedgeMesh::vertex_handle(int(v))))
      return false;
  return a.repairs().to_json().dump(-1) == b.repairs().to_json().dump(-1);
}
std::string what_of(const geomhair::repaired_mesh& m) {
  try {
    const HalfedgeMesh built(m);
  } catch (const geomhair::error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("repair_triangle_soup: the repair, then the mesh, equals the mesh of the raw soup") {
  geomhair::rng random(5);
  for (int trial = 0; trial < 30; ++trial) {
    const int nv = 5 + int(random.below(20));
    Eigen::MatrixXd V(nv, 3);
    for (int i = 0; i < nv; ++i) V.row(i) << random.uniform(), random.uniform(), random.uniform();
    const int nf = 1 + int(random.below(60));
    Eigen::MatrixXi F(nf, 3);
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) F(f, k) = int(random.below(std::uint64_t(nv)));
    CAPTURE(trial);
    const geomhair::repaired_mesh r = geomhair::repair_triangle_soup(V, F);
    const HalfedgeMesh direct(V, F), from_repair(r);
    CHECK(mesh_checks::halfedge_invariants(from_repair) == "");
    CHECK(same_mesh(direct, from_repair));
    // The clean arrays alone (no cached connectivity, no origins) build the same connectivity.
    geomhair::repaired_mesh bare;
    bare.V = r.V;
    bare.F = r.F;
    const HalfedgeMesh again(bare);
    CHECK(again.F() == direct.F());
    CHECK(again.repairs().clean());
    CHECK(mesh_checks::halfedge_invariants(again) == "");
    // Repairing the repaired arrays changes nothing (an edge left cut open inside one fan is
    // counted again, but stays as it is).
    const geomhair::repaired_mesh twice = geomhair::repair_triangle_soup(r.V, r.F);
    CHECK(twice.V == r.V);
    CHECK(twice.F == r.F);
    CHECK(twice.repairs.vertices_added_by_splits == 0);
    CHECK(twice.repairs.duplicate_faces + twice.repairs.degenerate_faces + twice.repairs.unreferenced_vertices == 0);
  }
}

TEST_CASE("repair_triangle_soup: unclean arrays given as clean are refused, edited ones matched afresh") {
  const auto box = geomhair::icosphere(1);
  geomhair::repaired_mesh r = geomhair::repair_triangle_soup(box.V, box.F);
  CHECK(r.repairs.clean());
  CHECK(what_of(r) == "");
  // A non-manifold edge: a third face on edge (F(0,0), F(0,1)), a second fan at its ends.
  geomhair::repaired_mesh book = r;
  book.F.conservativeResize(book.F.rows() + 1, 3);
  book.V.conservativeResize(book.V.rows() + 1, 3);
  book.V.row(book.V.rows() - 1) << 0, 0, 3;
  book.F.row(book.F.rows() - 1) << r.F(0, 1), r.F(0, 0), int(book.V.rows() - 1);
  CHECK(what_of(book).find("several fans of faces: repair the mesh first") != std::string::npos);
  // A vertex no face uses.
  geomhair::repaired_mesh lonely = r;
  lonely.V.conservativeResize(lonely.V.rows() + 1, 3);
  lonely.V.row(lonely.V.rows() - 1) << 5, 5, 5;
  CHECK(what_of(lonely).find("used by no face") != std::string::npos);
  // Two triangles touching at one vertex.
  geomhair::repaired_mesh bowtie;
  bowtie.V.resize(5, 3);
  bowtie.V << 0, 0, 0, 1, 0, 0, 1, 1, 0, -1, 0, 0, -1, -1, 0;
  bowtie.F.resize(2, 3);
  bowtie.F << 0, 1, 2, 0, 3, 4;
  CHECK(what_of(bowtie).find("several fans") != std::string::npos);
  // An index out of range.
  geomhair::repaired_mesh wild = r;
  wild.halfedges = {};
  wild.F(3, 2) = 99999;
  CHECK(what_of(wild).find("references vertex 99999") != std::string::npos);
  // Faces flipped after the repair: the stale connectivity is not used, the mesh is still valid.
  geomhair::repaired_mesh flipped = r;
  for (Eigen::Index f = 0; f < flipped.F.rows(); ++f) std::swap(flipped.F(f, 1), flipped.F(f, 2));
  const HalfedgeMesh m(flipped);
  CHECK(mesh_checks::halfedge_invariants(m) == "");
  CHECK(m.F() == flipped.F);
}
