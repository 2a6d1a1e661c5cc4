// Crest lines on scan-like input: open, noisy, non-manifold meshes that the mesh layer repairs,
// and the real head mesh of the shared test data.
#include "../geometry/test_meshes.hpp"
#include "geomhair_test.hpp"

#include <geomhair/crest/crest_lines.hpp>
#include <geomhair/crest/crest_orientations.hpp>
#include <geomhair/mesh/halfedge_mesh.hpp>
#include <geomhair/mesh/read_mesh.hpp>

namespace {

bool finite_lines(const geomhair::crest_lines_result& r) {
  for (const auto& line : r.lines) {
    if (!std::isfinite(line.strength) || !std::isfinite(line.length)) return false;
    for (const auto& p : line.points)
      if (!p.allFinite()) return false;
  }
  return true;
}

}  // namespace

TEST_CASE("messy scan: an open noisy ellipsoid with a fin, a bow tie, duplicates and flipped faces keeps its crest") {
  const double a = 1.0, b = 0.7, c = 0.4, truth = 2 * M_PI * a * b / (c * c);
  auto m = geomhair_test::ellipsoid(a, b, c, 5);
  geomhair_test::add_noise(m, 0.0005 * geomhair_test::diagonal(m), 11);
  // Open: drop the cap z > 0.3 (far from the crest on z = 0), like a scan's missing top.
  std::vector<Eigen::RowVector3i> faces;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    double z = 0;
    for (int k = 0; k < 3; ++k) z += m.V(m.F(f, k), 2) / 3;
    if (z < 0.3) faces.push_back(m.F.row(f));
  }
  const Eigen::Index n = m.V.rows();
  // Near the bottom pole (z ≈ -c) pick a face to hang a fin on and a vertex for the bow tie.
  std::size_t low = 0;
  for (std::size_t f = 0; f < faces.size(); ++f)
    if (m.V(faces[f](0), 2) < m.V(faces[low](0), 2)) low = f;
  const Eigen::RowVector3i base = faces[low];
  m.V.conservativeResize(n + 4, 3);
  m.V.row(n) << 0, 0, -1;                                                  // fin tip: a third face on an edge
  m.V.row(n + 1) = m.V.row(base(0)) + Eigen::RowVector3d(0.05, 0, -0.05);  // bow tie: a triangle
  m.V.row(n + 2) = m.V.row(base(0)) + Eigen::RowVector3d(0, 0.05, -0.05);  // touching at one vertex
  m.V.row(n + 3) = m.V.row(base(1));                                       // a duplicated vertex (welded)
  faces.push_back(Eigen::RowVector3i(base(0), base(1), int(n)));
  faces.push_back(Eigen::RowVector3i(base(0), int(n + 1), int(n + 2)));
  for (int k = 0; k < 20; ++k) faces.push_back(faces[std::size_t(k) * 97]);  // duplicate faces
  faces.push_back(Eigen::RowVector3i(base(1), base(1), base(2)));            // a degenerate face
  // Flipped faces (their edges disagree with the neighbours', so the mesh layer cuts them open),
  // away from the crest so that it stays one closed line.
  for (std::size_t f = 7, flipped = 0; f < faces.size() && flipped < 5; f += 13) {
    double z = 0;
    for (int k = 0; k < 3; ++k) z += m.V(faces[f](k), 2) / 3;
    if (z > -0.15 || f == low) continue;
    std::swap(faces[f](1), faces[f](2));
    ++flipped;
  }
  // A face on the duplicated vertex: welding glues it back.
  for (auto& f : faces)
    if (&f != &faces[low] && f(0) == base(1)) {
      f(0) = int(n + 3);
      break;
    }
  m.F.resize(Eigen::Index(faces.size()), 3);
  for (std::size_t f = 0; f < faces.size(); ++f) m.F.row(Eigen::Index(f)) = faces[f];

  geomhair::halfedge_mesh_options options;
  options.weld_vertices = true;
  const geomhair::HalfedgeMesh mesh(m.V, m.F, options);
  const auto& repairs = mesh.repairs();
  CHECK(repairs.vertices_welded >= 1);
  CHECK(repairs.duplicate_faces >= 20);
  CHECK(repairs.degenerate_faces >= 1);
  CHECK(repairs.non_manifold_edges + repairs.orientation_conflicts >= 6);
  CHECK(repairs.non_manifold_vertices >= 1);
  geomhair::crest_lines_result result;
  REQUIRE_NOTHROW(result = geomhair::crest_lines(mesh));
  CHECK(finite_lines(result));
  REQUIRE(!result.lines.empty());
  const auto& line = result.lines[0];
  double max_z = 0;
  for (const auto& p : line.points) max_z = std::max(max_z, std::abs(p.z()));
  MESSAGE("repairs " << repairs.to_json().dump(-1) << "; " << result.lines.size() << " lines, strongest "
                     << line.points.size() << " points, strength error " << 100 * (line.strength / truth - 1)
                     << "%, max |z| / D " << max_z / result.diagonal);
  CHECK(line.type == geomhair::crest_type::ridge);
  CHECK(line.closed);
  CHECK(std::abs(line.strength / truth - 1) < 0.05);
  CHECK(max_z < 0.01 * result.diagonal);
  CHECK_NOTHROW(geomhair::crest_orientations(result.lines));
}

TEST_CASE("the shared head mesh: crest lines and guides without errors") {
  GEOMHAIR_REQUIRE_SHARED_DATA();
  const auto file = geomhair::read_mesh(geomhair_test::shared_data("hairutil/Bangs_head.ply"));
  const geomhair::HalfedgeMesh mesh(file.V, file.F);
  geomhair::crest_lines_result result;
  REQUIRE_NOTHROW(result = geomhair::crest_lines(mesh));
  CHECK(finite_lines(result));
  const auto guides = geomhair::crest_orientations(result.lines);
  std::size_t ridges = 0;
  for (const auto& line : result.lines) ridges += line.type == geomhair::crest_type::ridge;
  MESSAGE(mesh.num_vertices() << " vertices: " << result.lines.size() << " lines (" << ridges << " ridges) of "
                              << result.traced << " traced, " << guides.size() << " guides, fits over " << result.rings
                              << " rings");
  // A head has crest lines (nose, brows, ears, chin) and they give guides.
  CHECK(result.lines.size() >= 3);
  CHECK(guides.size() > 20);
  for (std::size_t i = 0; i < guides.size(); ++i)
    CHECK(guides.directions.row(Eigen::Index(i)).norm() == doctest::Approx(1.0).epsilon(1e-9));
}
