// The same crest lines on the three models of the concept: HalfedgeMesh, OpenMesh and CGAL's
// Surface_mesh (copies of the same V, F), bit for bit.
#include "../geometry/test_meshes.hpp"
#include "geomhair_test.hpp"

#include <geomhair/crest/crest_lines.hpp>
#include <geomhair/mesh/halfedge_mesh.hpp>

#if __has_include(<geomhair/mesh/adapters/openmesh.hpp>) && __has_include(<geomhair/mesh/adapters/cgal_surface_mesh.hpp>) && \
    defined(GEOMHAIR_TEST_ADAPTERS)
#include <geomhair/mesh/adapters/cgal_surface_mesh.hpp>
#include <geomhair/mesh/adapters/openmesh.hpp>
#define GEOMHAIR_CREST_HAVE_ADAPTERS 1
#endif

#ifdef GEOMHAIR_CREST_HAVE_ADAPTERS

namespace {

void require_identical(const geomhair::crest_lines_result& a, const geomhair::crest_lines_result& b) {
  CHECK(a.traced == b.traced);
  CHECK(a.rings == b.rings);
  CHECK(a.noise == b.noise);
  CHECK(a.field.k_max == b.field.k_max);
  CHECK(a.field.k_min == b.field.k_min);
  CHECK(a.field.e_max == b.field.e_max);
  CHECK(a.field.e_min == b.field.e_min);
  CHECK(a.field.t_max == b.field.t_max);
  REQUIRE(a.lines.size() == b.lines.size());
  for (std::size_t l = 0; l < a.lines.size(); ++l) {
    CHECK(a.lines[l].type == b.lines[l].type);
    CHECK(a.lines[l].closed == b.lines[l].closed);
    CHECK(a.lines[l].points == b.lines[l].points);
    CHECK(a.lines[l].strength == b.lines[l].strength);
  }
}

}  // namespace

TEST_CASE("crest lines are identical on HalfedgeMesh and OpenMesh and CGAL Surface_mesh") {
  std::vector<std::pair<std::string, geomhair_test::VF>> meshes;
  meshes.emplace_back("ellipsoid", geomhair_test::ellipsoid(1.0, 0.7, 0.4, 5));
  auto noisy = geomhair_test::ellipsoid(1.0, 0.7, 0.4, 4);
  geomhair_test::add_noise(noisy, 0.0005 * geomhair_test::diagonal(noisy), 3);
  meshes.emplace_back("noisy ellipsoid", noisy);
  auto patch =
      geomhair_test::graph_patch([](double x, double y) { return 2 * x * x + y * y; }, -1, 1, -1, 1, 40, 40, 0.2);
  for (Eigen::Index f = 0; f < patch.F.rows(); ++f) std::swap(patch.F(f, 1), patch.F(f, 2));
  meshes.emplace_back("paraboloid patch", patch);
  meshes.emplace_back("torus", geomhair_test::torus(1.0, 0.35, 80, 30));
  meshes.emplace_back("open cylinder", geomhair_test::cylinder(0.5, 2.0, 40, 40));
  for (const auto& [name, m] : meshes) {
    INFO(name);
    const geomhair::HalfedgeMesh builtin(m.V, m.F);
    const auto openmesh = geomhair::openmesh_from_arrays(builtin.V(), builtin.F());
    const auto cgal = geomhair::surface_mesh_from_arrays(builtin.V(), builtin.F());
    const auto r0 = geomhair::crest_lines(builtin);
    const auto r1 = geomhair::crest_lines(openmesh);
    const auto r2 = geomhair::crest_lines(cgal);
    MESSAGE(name << ": " << r0.lines.size() << " lines on all three models");
    require_identical(r0, r1);
    require_identical(r0, r2);
    // And the orientation-free parts of the pipeline on its own.
    const auto a0 = geomhair::to_canonical_mesh(builtin), a1 = geomhair::to_canonical_mesh(openmesh),
               a2 = geomhair::to_canonical_mesh(cgal);
    CHECK(a0.ring == a1.ring);
    CHECK(a0.ring == a2.ring);
    CHECK(a0.normals == a1.normals);
    CHECK(a0.normals == a2.normals);
    CHECK(a0.border == a2.border);
  }
}

#endif
