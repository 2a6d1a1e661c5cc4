// The `geomhair crest-lines` driver command: files it writes, errors it gives.
#include "../geometry/test_meshes.hpp"
#include "geomhair_test.hpp"

#include <geomhair/core/json.hpp>
#include <geomhair/mesh/oriented_points_ply.hpp>
#include <geomhair/mesh/ply.hpp>
#include <geomhair/mesh/read_mesh.hpp>

#ifdef GEOMHAIR_CLI

TEST_CASE("crest-lines writes LINES.ply and SUMMARY.json and ORIENT.ply") {
  geomhair_test::temp_dir dir("crest_lines_cli");
  const auto m = geomhair_test::ellipsoid(1.0, 0.7, 0.4, 5);
  geomhair::write_mesh(dir / "ellipsoid.ply", m.V, m.F);
  std::string out;
  const int status = geomhair_test::run(std::string(GEOMHAIR_CLI) + " crest-lines " + dir / "ellipsoid.ply" + " -o " +
                                            dir / "lines.ply" + " --json " + dir / "summary.json" + " --orientations " +
                                            dir / "orient.ply" + " --quiet",
                                        &out);
  INFO(out);
  REQUIRE(status == 0);
  const auto summary = geomhair::json::parse_file(dir / "summary.json");
  CHECK(summary.at("vertices").as_number() == double(m.V.rows()));
  CHECK(summary.at("seconds").as_number() > 0);
  const auto& lines = summary.at("lines").as_array();
  REQUIRE(!lines.empty());
  const auto& first = lines[0];
  CHECK(first.at("type").as_string() == "ridge");
  CHECK(first.at("strength").as_number() == doctest::Approx(2 * M_PI * 0.7 / 0.16).epsilon(0.02));
  CHECK(first.at("length").as_number() > 4);
  CHECK(first.at("closed").as_bool());
  CHECK(first.at("points").as_number() > 100);
  std::size_t points = 0, segments = 0;
  for (const auto& line : lines) {
    const std::size_t k = std::size_t(line.at("points").as_number());
    points += k;
    segments += line.at("closed").as_bool() ? k : k - 1;
  }

  const auto ply = geomhair::read_ply(dir / "lines.ply");
  const auto& vertex = ply.require("vertex");
  const auto& edge = ply.require("edge");
  CHECK(vertex.count == points);
  CHECK(edge.count == segments);
  for (const char* p : {"x", "y", "z", "type", "strength", "line"}) CHECK(vertex.has(p));
  CHECK(vertex.require("type").type == geomhair::ply_type::uint8);
  CHECK(vertex.require("line").value<int>(0) == 0);
  CHECK(vertex.require("strength").value<double>(0) == doctest::Approx(first.at("strength").as_number()).epsilon(1e-6));
  const auto v1 = edge.require("vertex1").values<int>(), v2 = edge.require("vertex2").values<int>();
  for (std::size_t e = 0; e < v1.size(); ++e) {
    CHECK(v1[e] < int(points));
    CHECK(v2[e] < int(points));
  }

  const auto guides = geomhair::read_oriented_points_ply(dir / "orient.ply");
  CHECK(guides.size() == std::size_t(first.at("points").as_number()));
  const auto orient_ply = geomhair::read_ply(dir / "orient.ply");
  for (const char* p : {"x", "y", "z", "nx", "ny", "nz"}) CHECK(orient_ply.require("vertex").has(p));
  // Directions on the z = 0 ellipse are horizontal.
  for (std::size_t i = 0; i < guides.size(); ++i) CHECK(std::abs(guides.directions(Eigen::Index(i), 2)) < 0.05);
}

TEST_CASE("crest-lines: usage errors exit 2 and bad files exit 1") {
  geomhair_test::temp_dir dir("crest_lines_cli_errors");
  const std::string cli = GEOMHAIR_CLI;
  std::string out;
  CHECK(geomhair_test::run(cli + " crest-lines", &out) == 2);
  geomhair_test::write_text(dir / "bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2 7\n");
  CHECK(geomhair_test::run(cli + " crest-lines " + dir / "bad.obj" + " --quiet", &out) == 2);  // no -o
  CHECK(geomhair_test::run(cli + " crest-lines " + dir / "bad.obj" + " -o " + dir / "l.ply --quiet", &out) == 1);
  CHECK(out.find("bad.obj") != std::string::npos);
  CHECK(geomhair_test::run(cli + " crest-lines " + dir / "missing.ply" + " -o " + dir / "l.ply --quiet", &out) == 1);
  CHECK(geomhair_test::run(cli + " crest-lines " + dir / "bad.obj" + " -o " + dir / "l.ply --smoothing -3", &out) == 2);
  // An open, non-manifold, noisy patch (the mesh layer repairs it) runs and writes its files.
  auto patch = geomhair_test::graph_patch([](double x, double y) { return std::sin(4 * x) * std::cos(3 * y); }, -1, 1,
                                          -1, 1, 30, 30, 0.3);
  geomhair_test::add_noise(patch, 0.002, 9);
  // A fin: a triangle glued to an interior edge makes that edge non-manifold.
  patch.V.conservativeResize(patch.V.rows() + 1, 3);
  patch.V.row(patch.V.rows() - 1) << 0, 0, 1;
  patch.F.conservativeResize(patch.F.rows() + 1, 3);
  patch.F.row(patch.F.rows() - 1) << patch.F(100, 0), patch.F(100, 1), int(patch.V.rows() - 1);
  geomhair::write_mesh(dir / "scan.obj", patch.V, patch.F);
  CHECK(geomhair_test::run(cli + " crest-lines " + dir / "scan.obj" + " -o " + dir / "l.ply --json " + dir / "s.json",
                           &out) == 0);
  INFO(out);
  CHECK(out.find("mesh repairs") != std::string::npos);
  CHECK(geomhair::json::parse_file(dir / "s.json").at("vertices").as_number() > 900);
}

#endif
