#include <geomhair/mesh/halfedge_mesh.hpp>
#include <geomhair/mesh/primitives.hpp>

#include <geomhair/core/random.hpp>

#include "geomhair_test.hpp"
#include "mesh_checks.hpp"

using geomhair::HalfedgeMesh;

namespace {

double signed_volume(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  double volume = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    volume += a.dot(b.cross(c)) / 6.0;
  }
  return volume;
}

double total_area(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  double area = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

std::size_t border_halfedges(const HalfedgeMesh& m) {
  std::size_t n = 0;
  for (std::size_t h = 0; h < m.num_halfedges(); ++h) n += m.is_border(HalfedgeMesh::halfedge_handle(int(h)));
  return n;
}

Eigen::MatrixXd rows(std::initializer_list<std::initializer_list<double>> r) {
  Eigen::MatrixXd M(Eigen::Index(r.size()), 3);
  Eigen::Index i = 0;
  for (auto& row : r) {
    Eigen::Index j = 0;
    for (double x : row) M(i, j++) = x;
    ++i;
  }
  return M;
}
Eigen::MatrixXi faces(std::initializer_list<std::initializer_list<int>> r) {
  Eigen::MatrixXi M(Eigen::Index(r.size()), Eigen::Index(r.begin()->size()));
  Eigen::Index i = 0;
  for (auto& row : r) {
    Eigen::Index j = 0;
    for (int x : row) M(i, j++) = x;
    ++i;
  }
  return M;
}

}  // namespace

TEST_CASE("halfedge_mesh: closed primitives are clean oriented manifolds") {
  const std::vector<std::pair<const char*, geomhair::triangle_mesh>> meshes = {
      {"icosphere", geomhair::icosphere(3)},
      {"uv_sphere", geomhair::uv_sphere(12, 20)},
      {"ellipsoid", geomhair::ellipsoid(2, 1, 0.5, 2)},
      {"torus", geomhair::torus(1, 0.25, 24, 12)},
      {"capped cylinder", geomhair::cylinder(1, 2, 16, 4, true)}};
  for (const auto& [name, tm] : meshes) {
    CAPTURE(name);
    const HalfedgeMesh m(tm.V, tm.F);
    CHECK(mesh_checks::halfedge_invariants(m) == "");
    CHECK(m.repairs().clean());
    CHECK(m.V() == tm.V);
    CHECK(m.F() == tm.F);
    CHECK(border_halfedges(m) == 0);
    CHECK(m.num_halfedges() == 3 * m.num_faces());
    const long euler = long(m.num_vertices()) - long(m.num_edges()) + long(m.num_faces());
    CHECK(euler == (std::string(name) == "torus" ? 0 : 2));
    CHECK(signed_volume(tm.V, tm.F) > 0);  // outward orientation
  }
  const auto ico = geomhair::icosphere(2);
  CHECK(ico.V.rows() == 10 * 16 + 2);
  CHECK(ico.F.rows() == 20 * 16);
  CHECK(ico.V.rowwise().norm().minCoeff() == doctest::Approx(1.0));
  const auto sphere = geomhair::icosphere(5);
  CHECK(signed_volume(sphere.V, sphere.F) == doctest::Approx(4.0 / 3.0 * 3.14159265358979).epsilon(0.01));
  const auto tube = geomhair::torus(1, 0.25, 96, 48);
  CHECK(total_area(tube.V, tube.F) == doctest::Approx(4 * 3.14159265358979 * 3.14159265358979 * 0.25).epsilon(0.01));
}

TEST_CASE("halfedge_mesh: open grid and cylinder have the right borders") {
  const auto grid = geomhair::height_field_grid([](double x, double y) { return x * x - y * y; }, 9, 7);
  const HalfedgeMesh g(grid.V, grid.F);
  CHECK(mesh_checks::halfedge_invariants(g) == "");
  CHECK(g.repairs().clean());
  CHECK(border_halfedges(g) == 2 * 8 + 2 * 6);
  CHECK(long(g.num_vertices()) - long(g.num_edges()) + long(g.num_faces()) == 1);
  // The border loop closes after exactly its length steps.
  std::size_t start = 3 * g.num_faces();
  auto h = HalfedgeMesh::halfedge_handle(int(start));
  std::size_t steps = 0;
  do {
    CHECK(g.is_border(h));
    h = g.next(h);
    ++steps;
  } while (h.idx() != int(start) && steps < 100);
  CHECK(steps == 28);
  const auto alt = geomhair::height_field_grid({}, 5, 5, 0, 1, 0, 1, true);
  CHECK(HalfedgeMesh(alt.V, alt.F).repairs().clean());
  CHECK(signed_volume(alt.V, alt.F) == doctest::Approx(0.0));

  const auto tube = geomhair::cylinder(1, 1, 10, 3, false);
  const HalfedgeMesh c(tube.V, tube.F);
  CHECK(mesh_checks::halfedge_invariants(c) == "");
  CHECK(border_halfedges(c) == 20);
  std::size_t border_vertices = 0;
  for (std::size_t v = 0; v < c.num_vertices(); ++v)
    border_vertices += c.is_border(HalfedgeMesh::vertex_handle(int(v)));
  CHECK(border_vertices == 20);
}

TEST_CASE("halfedge_mesh: empty input and input errors") {
  const HalfedgeMesh empty(Eigen::MatrixXd(0, 3), Eigen::MatrixXi(0, 3));
  CHECK(empty.num_vertices() == 0);
  CHECK(empty.num_halfedges() == 0);
  CHECK(mesh_checks::halfedge_invariants(empty) == "");
  CHECK_THROWS_AS(HalfedgeMesh(rows({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}), faces({{0, 1, 3}})), geomhair::error);
  CHECK_THROWS_AS(HalfedgeMesh(rows({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}), faces({{0, 1, -1}})), geomhair::error);
  CHECK_THROWS_AS(HalfedgeMesh(rows({{0, 0, 0}, {1, 0, NAN}, {0, 1, 0}}), faces({{0, 1, 2}})), geomhair::error);
  CHECK_THROWS_AS(HalfedgeMesh(rows({{0, 0, 0}, {1, 0, INFINITY}, {0, 1, 0}}), faces({{0, 1, 2}})), geomhair::error);
  try {
    HalfedgeMesh(rows({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}), faces({{0, 1, 2}, {0, 2, 7}}));
    FAIL("expected an error");
  } catch (const geomhair::error& e) {
    CHECK(std::string(e.what()).find("face 1 references vertex 7") != std::string::npos);
  }
}

TEST_CASE("halfedge_mesh: degenerate, zero-area and duplicate faces are dropped") {
  const Eigen::MatrixXd V = rows({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {2, 0, 0}});
  const HalfedgeMesh m(V, faces({{0, 1, 2}, {1, 3, 2}, {0, 0, 1}, {2, 1, 0}, {1, 2, 3}, {0, 1, 4}}));
  CHECK(mesh_checks::halfedge_invariants(m) == "");
  CHECK(m.repairs().degenerate_faces == 1);
  CHECK(m.repairs().duplicate_faces == 2);  // {2,1,0} repeats face 0, {1,2,3} face 1
  CHECK(m.repairs().zero_area_faces == 1);  // 0,1,4 are collinear
  CHECK(m.repairs().unreferenced_vertices == 1);
  CHECK(m.num_faces() == 2);
  CHECK(m.num_vertices() == 4);
  CHECK(m.face_origin() == std::vector<int>{0, 1});
  CHECK(m.vertex_origin() == std::vector<int>{0, 1, 2, 3});
  geomhair::halfedge_mesh_options keep;
  keep.drop_zero_area_faces = false;
  const HalfedgeMesh k(V, faces({{0, 1, 2}, {0, 4, 1}}), keep);
  CHECK(k.num_faces() == 2);
  CHECK(k.repairs().zero_area_faces == 0);
  geomhair::halfedge_mesh_options area;
  area.min_face_area = 0.6;  // drops the triangle of area 0.5
  CHECK(HalfedgeMesh(V, faces({{0, 1, 2}}), area).num_faces() == 0);
}

TEST_CASE("halfedge_mesh: a non-manifold edge is cut into a manifold") {
  // Three triangles on edge 0-1 (a "book" with three pages), and a fourth running the same way.
  const Eigen::MatrixXd V = rows({{0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}, {0.5, -1, 0}, {0.5, 0, 1}, {0.5, 0, -1}});
  const HalfedgeMesh m(V, faces({{0, 1, 2}, {1, 0, 3}, {1, 0, 4}, {0, 1, 5}}));
  CHECK(mesh_checks::halfedge_invariants(m) == "");
  CHECK(m.repairs().non_manifold_edges == 1);
  CHECK(m.num_faces() == 4);
  // Two pairs glue (0 with 1, 3 with 2): two manifold edges between copies of 0 and 1.
  CHECK(m.repairs().non_manifold_vertices == 2);
  CHECK(m.repairs().vertices_added_by_splits == 2);
  CHECK(m.num_vertices() == 8);
  CHECK(m.vertex_origin()[6] == 0);
  CHECK(m.vertex_origin()[7] == 1);
  CHECK(border_halfedges(m) == 8);
  // Faces 0 and 1 share an interior edge.
  const auto h0 = m.halfedge(HalfedgeMesh::face_handle(0));
  CHECK(!m.is_border(m.opposite(h0)));
  CHECK(m.face(m.opposite(h0)).idx() == 1);
}

TEST_CASE("halfedge_mesh: bow-tie vertices are split, orientation conflicts cut") {
  // Two triangles touching at vertex 0 only.
  const Eigen::MatrixXd V = rows({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}});
  const HalfedgeMesh m(V, faces({{0, 1, 2}, {0, 3, 4}}));
  CHECK(mesh_checks::halfedge_invariants(m) == "");
  CHECK(m.repairs().non_manifold_vertices == 1);
  CHECK(m.repairs().vertices_added_by_splits == 1);
  CHECK(m.num_vertices() == 6);
  CHECK(m.F()(0, 0) == 0);
  CHECK(m.F()(1, 0) == 5);
  CHECK(m.V().row(5) == V.row(0));
  // Two triangles sharing edge 0-1 in the same direction (one is flipped).
  const Eigen::MatrixXd W = rows({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, -1, 0}});
  const HalfedgeMesh c(W, faces({{0, 1, 2}, {0, 1, 3}}));
  CHECK(mesh_checks::halfedge_invariants(c) == "");
  CHECK(c.repairs().orientation_conflicts == 1);
  CHECK(border_halfedges(c) == 6);
}

TEST_CASE("halfedge_mesh: welding merges duplicated vertices") {
  // A triangle soup of two triangles of a square: corners repeated.
  const Eigen::MatrixXd V = rows({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 0, 0}, {1, 1, 1e-9}, {0, 1, 0}});
  const Eigen::MatrixXi F = faces({{0, 1, 2}, {3, 4, 5}});
  CHECK(border_halfedges(HalfedgeMesh(V, F)) == 6);
  geomhair::halfedge_mesh_options exact;
  exact.weld_vertices = true;
  const HalfedgeMesh e(V, F, exact);
  CHECK(e.repairs().vertices_welded == 1);  // only vertex 3 is an exact copy
  CHECK(e.repairs().unreferenced_vertices == 0);
  CHECK(e.repairs().non_manifold_vertices == 1);  // the two triangles now touch at vertex 0 only
  CHECK(e.num_vertices() == 6);
  geomhair::halfedge_mesh_options near = exact;
  near.weld_tolerance = 1e-6;
  const HalfedgeMesh w(V, F, near);
  CHECK(mesh_checks::halfedge_invariants(w) == "");
  CHECK(w.repairs().vertices_welded == 2);
  CHECK(w.repairs().unreferenced_vertices == 0);
  CHECK(w.num_vertices() == 4);
  CHECK(border_halfedges(w) == 4);
  CHECK(w.vertex_origin() == std::vector<int>{0, 1, 2, 5});
  // A welded icosphere soup is the icosphere again.
  const auto ico = geomhair::icosphere(2);
  Eigen::MatrixXd soup(3 * ico.F.rows(), 3);
  Eigen::MatrixXi soup_faces(ico.F.rows(), 3);
  for (Eigen::Index f = 0; f < ico.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      soup.row(3 * f + k) = ico.V.row(ico.F(f, k)) + Eigen::RowVector3d::Constant(1e-10 * k);
      soup_faces(f, k) = int(3 * f + k);
    }
  const HalfedgeMesh welded(soup, soup_faces, near);
  CHECK(mesh_checks::halfedge_invariants(welded) == "");
  CHECK(welded.num_vertices() == std::size_t(ico.V.rows()));
  CHECK(border_halfedges(welded) == 0);
}

TEST_CASE("halfedge_mesh: polygons are triangulated, also concave ones") {
  // A concave "L" hexagon in the plane z = 1 and a quad.
  const Eigen::MatrixXd V =
      rows({{0, 0, 1}, {2, 0, 1}, {2, 1, 1}, {1, 1, 1}, {1, 2, 1}, {0, 2, 1}, {3, 0, 1}, {3, 1, 1}});
  geomhair::polygon_list P;
  P.add({0, 1, 2, 3, 4, 5});
  P.add({1, 6, 7, 2});
  P.add({0, 1});
  const HalfedgeMesh m(V, P);
  CHECK(mesh_checks::halfedge_invariants(m) == "");
  CHECK(m.num_faces() == 6);
  CHECK(m.repairs().polygons_triangulated == 2);
  CHECK(m.repairs().small_polygons_dropped == 1);
  CHECK(total_area(m.V(), m.F()) == doctest::Approx(3.0 + 1.0));
  CHECK(m.face_origin() == std::vector<int>{0, 0, 0, 0, 1, 1});
  for (Eigen::Index f = 0; f < m.F().rows(); ++f) {  // all keep the polygon's +z orientation
    const Eigen::Vector3d a = m.V().row(m.F()(f, 0)), b = m.V().row(m.F()(f, 1)), c = m.V().row(m.F()(f, 2));
    CHECK((b - a).cross(c - a).z() > 0);
  }
  CHECK(border_halfedges(m) == 8);
  // A quad matrix is read as polygons.
  const HalfedgeMesh q(V, faces({{1, 6, 7, 2}}));
  CHECK(q.num_faces() == 2);
}

TEST_CASE("halfedge_mesh: repaired meshes of random soups are valid manifolds") {
  geomhair::rng random(7);
  for (int trial = 0; trial < 30; ++trial) {
    const int nv = 5 + int(random.below(20));
    Eigen::MatrixXd V(nv, 3);
    for (int i = 0; i < nv; ++i) V.row(i) << random.uniform(), random.uniform(), random.uniform();
    const int nf = 1 + int(random.below(60));
    Eigen::MatrixXi F(nf, 3);
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) F(f, k) = int(random.below(std::uint64_t(nv)));
    const HalfedgeMesh m(V, F);
    CAPTURE(trial);
    CHECK(mesh_checks::halfedge_invariants(m) == "");
    for (std::size_t f = 0; f < m.num_faces(); ++f)
      for (int k = 0; k < 3; ++k)
        CHECK(m.vertex_origin()[std::size_t(m.F()(Eigen::Index(f), k))] == F(m.face_origin()[f], k));
  }
}
