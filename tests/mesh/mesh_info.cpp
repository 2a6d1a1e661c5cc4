// The driver's mesh-info command.

#include <geomhair/core/json.hpp>
#include <geomhair/mesh/primitives.hpp>
#include <geomhair/mesh/read_mesh.hpp>

#include "geomhair_test.hpp"

namespace {
std::string cli() { return std::string("'") + GEOMHAIR_CLI + "'"; }
std::size_t lines(const std::string& s) { return std::size_t(std::count(s.begin(), s.end(), '\n')); }
}  // namespace

TEST_CASE("mesh-info: Bangs_head.ply summary and JSON") {
  GEOMHAIR_REQUIRE_SHARED_DATA();
  geomhair_test::temp_dir dir("mesh_info_bangs");
  const std::string mesh = geomhair_test::shared_data("hairutil/Bangs_head.ply");
  std::string out;
  REQUIRE(geomhair_test::run(cli() + " mesh-info '" + mesh + "' --json '" + (dir / "info.json") + "'", &out) == 0);
  CHECK(out.find("vertices:       3943") != std::string::npos);
  CHECK(out.find("faces:          7694 triangles") != std::string::npos);
  CHECK(out.find("attributes:     uv") != std::string::npos);
  const auto j = geomhair::json::parse_file(dir / "info.json");
  CHECK(j.at("vertices").as_number() == 3943);
  CHECK(j.at("faces").as_number() == 7694);
  CHECK(j.at("has_uv").as_bool());
  CHECK(j.at("components").as_number() >= 1);
  CHECK(j.at("boundary_loops").as_number() >= 1);  // a scalp cap is open
  CHECK(j.at("bounding_box").at("diagonal").as_number() > 0);
  CHECK(j.at("repairs").at("non_manifold_vertices").as_number() == 0);
  // Euler characteristic from the JSON is consistent.
  CHECK(j.at("euler_characteristic").as_number() ==
        j.at("vertices").as_number() - j.at("edges").as_number() + j.at("faces").as_number());
}

TEST_CASE("mesh-info: counts of a generated mesh, repairs listed") {
  geomhair_test::temp_dir dir("mesh_info_gen");
  const auto tube = geomhair::cylinder(1, 2, 10, 3, false);
  geomhair::write_mesh(dir / "tube.obj", tube.V, tube.F);
  std::string out;
  REQUIRE(geomhair_test::run(
              cli() + " mesh-info '" + (dir / "tube.obj") + "' --json '" + (dir / "t.json") + "' --quiet", &out) == 0);
  const auto j = geomhair::json::parse_file(dir / "t.json");
  CHECK(j.at("vertices").as_number() == 40);
  CHECK(j.at("faces").as_number() == 60);
  CHECK(j.at("boundary_loops").as_number() == 2);
  CHECK(j.at("components").as_number() == 1);
  CHECK(j.at("bounding_box").at("max")[2].as_number() == 2.0);
  CHECK(out.find("repairs:        none") != std::string::npos);
  // A soup with a duplicate face, a quad and an unused vertex.
  geomhair_test::write_text(dir / "messy.obj",
                            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 5 5 5\nf 1 2 3 4\nf 1 2 3\nf 1 2 3\n");
  REQUIRE(geomhair_test::run(cli() + " mesh-info '" + (dir / "messy.obj") + "' --json '" + (dir / "m.json") + "'",
                             &out) == 0);
  const auto m = geomhair::json::parse_file(dir / "m.json");
  CHECK(m.at("repairs").at("polygons_triangulated").as_number() == 1);
  CHECK(m.at("repairs").at("duplicate_faces").as_number() == 1);  // the second "f 1 2 3"
  CHECK(m.at("repairs").at("unreferenced_vertices").as_number() == 1);
  CHECK(out.find("duplicate_faces") != std::string::npos);
  // --weld joins a triangle soup.
  geomhair_test::write_text(dir / "soup.obj",
                            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 4 5 6\n");
  REQUIRE(geomhair_test::run(
              cli() + " mesh-info '" + (dir / "soup.obj") + "' --weld 0 --json '" + (dir / "s.json") + "'", &out) == 0);
  const auto s = geomhair::json::parse_file(dir / "s.json");
  CHECK(s.at("vertices").as_number() == 4);
  CHECK(s.at("boundary_edges").as_number() == 4);
}

TEST_CASE("mesh-info: errors are one line with exit 1, bad arguments exit 2") {
  geomhair_test::temp_dir dir("mesh_info_errors");
  std::string out;
  CHECK(geomhair_test::run(cli() + " mesh-info '" + (dir / "missing.ply") + "'", &out) == 1);
  CHECK(lines(out) == 1);
  CHECK(out.find("missing.ply") != std::string::npos);
  geomhair_test::write_text(dir / "bad.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  CHECK(geomhair_test::run(cli() + " mesh-info '" + (dir / "bad.off") + "'", &out) == 1);
  CHECK(lines(out) == 1);
  CHECK(out.find("bad.off:6") != std::string::npos);
  geomhair_test::write_text(dir / "x.stl", "solid\n");
  CHECK(geomhair_test::run(cli() + " mesh-info '" + (dir / "x.stl") + "'", &out) == 1);
  CHECK(geomhair_test::run(cli() + " mesh-info", &out) == 2);
  CHECK(geomhair_test::run(cli() + " mesh-info a.ply b.ply", &out) == 2);
  CHECK(geomhair_test::run(cli() + " mesh-info a.ply --bogus", &out) == 2);
  CHECK(geomhair_test::run(cli() + " mesh-info a.ply --weld abc", &out) == 2);
  CHECK(geomhair_test::run(cli() + " mesh-info a.ply --json", &out) == 2);
  CHECK(geomhair_test::run(cli() + " mesh-info --help", &out) == 0);
  CHECK(out.find("--json OUT") != std::string::npos);
}
