// Per-vertex jet fits on analytic meshes, over the concept.
#include "geomhair_test.hpp"
#include "test_meshes.hpp"

#include <geomhair/geometry/vertex_curvatures.hpp>

using geomhair_test::test_mesh;

TEST_CASE("mesh arrays: sorted rings and borders and triangles and normals") {
  auto patch = geomhair_test::graph_patch([](double, double) { return 0.0; }, 0, 1, 0, 1, 4, 4);
  const test_mesh mesh(patch);
  const auto a = geomhair::to_canonical_mesh(mesh);
  REQUIRE(a.num_vertices() == 25);
  CHECK(a.triangles.size() == 32);
  int borders = 0;
  for (std::size_t i = 0; i < 25; ++i) {
    borders += a.border[i];
    CHECK(std::is_sorted(a.ring_begin(i), a.ring_end(i)));
    CHECK((a.normals[i] - Eigen::Vector3d::UnitZ()).norm() < 1e-12);
  }
  CHECK(borders == 16);
  CHECK(a.edge_slot(0, 1) >= 0);
  CHECK(a.edge_slot(0, 24) == -1);
  for (const auto& t : a.triangles) CHECK((t[0] < t[1] && t[0] < t[2]));
}

TEST_CASE("sphere mesh: k = 1/R everywhere and e small") {
  auto m = geomhair_test::icosphere(4);
  m.V *= 2.0;
  const test_mesh mesh(m);
  const auto field = geomhair::vertex_curvatures(mesh);
  REQUIRE(field.size() == std::size_t(m.V.rows()));
  double worst = 0, worst_e = 0;
  for (std::size_t i = 0; i < field.size(); ++i) {
    CHECK(field.reliable[i] == 1);
    worst =
        std::max({worst, std::abs(field.k_max[Eigen::Index(i)] - 0.5), std::abs(field.k_min[Eigen::Index(i)] - 0.5)});
    worst_e = std::max({worst_e, std::abs(field.e_max[Eigen::Index(i)]), std::abs(field.e_min[Eigen::Index(i)])});
  }
  MESSAGE("sphere R=2: worst curvature error " << worst << ", worst |e| " << worst_e);
  CHECK(worst < 0.005);
  CHECK(worst_e < 0.05);
}

TEST_CASE("ellipsoid mesh: curvature at the tips of the axes") {
  const double a = 1.0, b = 0.7, c = 0.4;
  const auto m = geomhair_test::ellipsoid(a, b, c, 4);
  const test_mesh mesh(m);
  const auto field = geomhair::vertex_curvatures(mesh);
  // The vertex nearest (a, 0, 0): k_max = a/c², k_min = a/b².
  Eigen::Index best = 0;
  (m.V.rowwise() - Eigen::RowVector3d(a, 0, 0)).rowwise().squaredNorm().minCoeff(&best);
  MESSAGE("near tip: " << m.V.row(best) << " k " << field.k_max[best] << " " << field.k_min[best]);
  CHECK(field.k_max[best] == doctest::Approx(a / (c * c)).epsilon(0.03));
  CHECK(field.k_min[best] == doctest::Approx(a / (b * b)).epsilon(0.03));
  CHECK(std::abs(field.t_max(best, 2)) > 0.99);
}

TEST_CASE("open borders and isolated vertices do not fail") {
  auto patch = geomhair_test::graph_patch([](double x, double y) { return x * x - y * y; }, -1, 1, -1, 1, 3, 3);
  // An extra unreferenced vertex.
  patch.V.conservativeResize(patch.V.rows() + 1, 3);
  patch.V.row(patch.V.rows() - 1) << 5, 5, 5;
  const test_mesh mesh(patch);
  const auto field = geomhair::vertex_curvatures(mesh);
  CHECK(field.size() == 17);
  CHECK(field.reliable[16] == 0);
  CHECK(field.reliable[0] == 0);
  CHECK(field.reliable[5] == 1);
  CHECK(field.k_max.allFinite());
  CHECK(field.e_max.allFinite());
}

TEST_CASE("identical output whatever the halfedge numbering") {
  const auto m = geomhair_test::ellipsoid(1.0, 0.7, 0.4, 3);
  const auto f1 = geomhair::vertex_curvatures(test_mesh(m, false));
  const auto f2 = geomhair::vertex_curvatures(test_mesh(m, true));
  CHECK(f1.k_max == f2.k_max);
  CHECK(f1.e_max == f2.e_max);
  CHECK(f1.t_max == f2.t_max);
  CHECK(f1.normals == f2.normals);
}

TEST_CASE("geodesic test spheres are closed manifolds of 10 n2 + 2 vertices") {
  const auto m = geomhair_test::geodesic_sphere(7, geomhair_test::some_rotation());
  CHECK(m.V.rows() == 10 * 49 + 2);
  CHECK(m.F.rows() == 20 * 49);
  const auto a = geomhair::to_canonical_mesh(test_mesh(m));
  for (std::size_t i = 0; i < a.num_vertices(); ++i) {
    CHECK(a.border[i] == 0);
    CHECK(a.normals[i].dot(a.positions[i]) > 0.99);  // outward
  }
}
