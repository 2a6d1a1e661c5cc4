// One generic algorithm, three models of the concept: geomhair::HalfedgeMesh, OpenMesh and
// CGAL::Surface_mesh built from the same arrays must give bit-identical results.

#include <geomhair/mesh/adapters/cgal_surface_mesh.hpp>
#include <geomhair/mesh/adapters/openmesh.hpp>
#include <geomhair/mesh/boundary_loops.hpp>
#include <geomhair/mesh/connected_components.hpp>
#include <geomhair/mesh/halfedge_mesh.hpp>
#include <geomhair/mesh/one_ring.hpp>
#include <geomhair/mesh/primitives.hpp>
#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/mesh/vertex_normals.hpp>

#include "geomhair_test.hpp"
#include "mesh_checks.hpp"

static_assert(geomhair::is_halfedge_mesh_v<geomhair::openmesh_triangle_mesh>);
static_assert(geomhair::is_halfedge_mesh_v<OpenMesh::TriMesh_ArrayKernelT<>>);
static_assert(geomhair::is_halfedge_mesh_v<geomhair::cgal_surface_mesh>);
static_assert(!geomhair::is_halfedge_mesh_v<int>);
#if defined(__cpp_concepts)
static_assert(geomhair::halfedge_mesh<geomhair::cgal_surface_mesh>);
#endif

namespace {

template <class Mesh>
std::vector<std::vector<std::size_t>> all_one_rings(const Mesh& m) {
  std::vector<std::vector<std::size_t>> rings(geomhair::halfedge_mesh_traits<Mesh>::num_vertices(m));
  for (std::size_t v = 0; v < rings.size(); ++v) geomhair::one_ring(m, v, rings[v]);
  return rings;
}

template <class Mesh>
std::vector<std::size_t> two_ring_sizes(const Mesh& m) {
  geomhair::k_ring_finder<Mesh> finder(m);
  std::vector<std::size_t> sizes;
  for (std::size_t v = 0; v < geomhair::halfedge_mesh_traits<Mesh>::num_vertices(m); ++v)
    sizes.push_back(finder(v, 2).size());
  return sizes;
}

void compare_models(const Eigen::MatrixXd& V_in, const Eigen::MatrixXi& F_in) {
  const geomhair::HalfedgeMesh ours(V_in, F_in);
  const Eigen::MatrixXd& V = ours.V();
  const Eigen::MatrixXi& F = ours.F();
  const auto om = geomhair::openmesh_from_arrays(V, F);
  const auto sm = geomhair::surface_mesh_from_arrays(V, F);
  CHECK(mesh_checks::halfedge_invariants(ours) == "");
  CHECK(mesh_checks::halfedge_invariants(om) == "");
  CHECK(mesh_checks::halfedge_invariants(sm) == "");
  CHECK(om.n_faces() == ours.num_faces());
  CHECK(sm.number_of_halfedges() == ours.num_halfedges());

  const auto rings = all_one_rings(ours);
  CHECK(all_one_rings(om) == rings);
  CHECK(all_one_rings(sm) == rings);
  CHECK(two_ring_sizes(om) == two_ring_sizes(ours));
  CHECK(two_ring_sizes(sm) == two_ring_sizes(ours));

  const Eigen::MatrixXd N = geomhair::vertex_normals(ours);
  CHECK(geomhair::vertex_normals(om) == N);  // exact: same bits
  CHECK(geomhair::vertex_normals(sm) == N);
  CHECK(geomhair::vertex_normals(V, F) == N);

  const auto loops = geomhair::boundary_loops(ours);
  CHECK(geomhair::boundary_loops(om) == loops);
  CHECK(geomhair::boundary_loops(sm) == loops);
  std::vector<int> a, b, c;
  CHECK(geomhair::connected_components(ours, a) == geomhair::connected_components(om, b));
  CHECK(geomhair::connected_components(sm, c) == geomhair::connected_components(ours, a));
  CHECK(a == b);
  CHECK(a == c);
}

}  // namespace

TEST_CASE("adapters: closed, open and multi-component meshes agree on all three models") {
  const auto ico = geomhair::icosphere(3);
  compare_models(ico.V, ico.F);
  const auto grid =
      geomhair::height_field_grid([](double x, double y) { return std::sin(x) * y; }, 12, 9, -1, 1, -1, 1, true);
  compare_models(grid.V, grid.F);
  const auto torus = geomhair::torus(1, 0.4, 20, 10);
  compare_models(torus.V, torus.F);
  const auto tube = geomhair::cylinder(0.5, 2, 14, 5, false);
  Eigen::MatrixXd V(torus.V.rows() + tube.V.rows(), 3);
  V << torus.V, tube.V;
  Eigen::MatrixXi F(torus.F.rows() + tube.F.rows(), 3);
  F << torus.F, (tube.F.array() + int(torus.V.rows())).matrix();
  compare_models(V, F);
}

TEST_CASE("adapters: a repaired non-manifold mesh is accepted by OpenMesh and CGAL") {
  // A bow tie plus a triangle dangling from an edge of a closed tetrahedron.
  Eigen::MatrixXd V(7, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, -1, 0.2, 0.1, -1, -0.3, 0.2, 0.5, 0.5, -1;
  Eigen::MatrixXi F(7, 3);
  F << 0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2, 0, 4, 5, 0, 1, 6, 1, 0, 6;
  const geomhair::HalfedgeMesh repaired(V, F);
  CHECK(repaired.repairs().non_manifold_edges + repaired.repairs().non_manifold_vertices > 0);
  compare_models(V, F);
}

TEST_CASE("adapters: Bangs_head.ply gives identical normals on all three models") {
  GEOMHAIR_REQUIRE_SHARED_DATA();
  const auto m = geomhair::read_mesh(geomhair_test::shared_data("hairutil/Bangs_head.ply"));
  compare_models(m.V, m.F);
}

TEST_CASE("adapters: OpenMesh with float points and refusals") {
  const auto ico = geomhair::icosphere(1);
  OpenMesh::TriMesh_ArrayKernelT<> single;
  geomhair::openmesh_from_arrays(ico.V, ico.F, single);
  CHECK(mesh_checks::halfedge_invariants(single) == "");
  const Eigen::MatrixXd N = geomhair::vertex_normals(single);
  CHECK((N - geomhair::vertex_normals(ico.V, ico.F)).cwiseAbs().maxCoeff() < 1e-6);
  Eigen::MatrixXi bad(1, 3);
  bad << 0, 1, 99;
  CHECK_THROWS_AS(geomhair::openmesh_from_arrays(ico.V, bad), geomhair::error);
  CHECK_THROWS_AS(geomhair::surface_mesh_from_arrays(ico.V, bad), geomhair::error);
}
