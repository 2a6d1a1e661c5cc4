#include <geomhair/mesh/halfedge_mesh.hpp>
#include <geomhair/mesh/primitives.hpp>
#include <geomhair/mesh/read_mesh.hpp>

#include "geomhair_test.hpp"

TEST_CASE("obj: v/vt/vn forms, negative indices, comments, CRLF, polygons") {
  const std::string text =
      "# a comment\r\nmtllib x.mtl\r\no square\r\nv 0 0 0\r\nv 1 0 0 1.0\r\nv 1 1 0 0.5 0.5 0.5\r\nv 0 1 0\r\n"
      "vt 0 0\r\nvt 1 0\r\nvt 1 1\r\nvt 0 1\r\nvn 0 0 1\r\n\r\n  # indented comment\r\ng group\r\ns off\r\nusemtl m\r\n"
      "f 1/1/1 2/2/1 3/3/1 4/4/1 # trailing comment\r\n"
      "v 2 0 0\r\nvt 0.5 0.25\r\nf -4/-4/-1 -1/-1/-1 -3/-3/-1\r\nl 1 2\r\n";
  const auto m = geomhair::parse_obj(text, "square.obj");
  CHECK(m.V.rows() == 5);
  CHECK(m.polygons.size() == 2);
  CHECK(m.F.rows() == 3);
  CHECK(m.face_origin == std::vector<int>{0, 0, 1});
  CHECK(m.polygons.corners == std::vector<int>{0, 1, 2, 3, 1, 4, 2});
  REQUIRE(m.has_uv());
  CHECK(m.UV(4, 0) == 0.5);
  CHECK(m.UV(4, 1) == 0.25);
  CHECK(m.UV(2, 0) == 1.0);
  REQUIRE(m.has_normals());
  CHECK(m.N(3, 2) == 1.0);
  CHECK(m.attribute_conflicts == 0);
  // Forms without vt, and without anything.
  const auto plain = geomhair::parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\nf 1 3 2\n", "p.obj");
  CHECK(plain.F.rows() == 2);
  CHECK(!plain.has_uv());
  CHECK(plain.has_normals());
  // Forward references are allowed (checked once the file is read).
  const auto forward = geomhair::parse_obj("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n", "forward.obj");
  CHECK(forward.F.rows() == 1);
}

TEST_CASE("obj: texture seams keep the first value, or split vertices when asked") {
  // Two triangles sharing edge 2-3 whose second uses other texture coordinates there.
  const std::string text =
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\nvt 0.7 0.7\n"
      "f 1/1 2/2 3/3\nf 1/5 3/6 4/4\n";
  const auto keep = geomhair::parse_obj(text, "seam.obj");
  CHECK(keep.V.rows() == 4);
  CHECK(keep.attribute_conflicts == 2);
  CHECK(keep.UV(0, 0) == 0.0);
  geomhair::obj_read_options split;
  split.split_attribute_seams = true;
  const auto cut = geomhair::parse_obj(text, "seam.obj", split);
  CHECK(cut.V.rows() == 6);
  CHECK(cut.attribute_conflicts == 2);
  CHECK(cut.F.row(1) == Eigen::RowVector3i(4, 5, 3));
  CHECK(cut.UV(4, 0) == 0.5);
  CHECK(cut.UV(5, 0) == 0.7);
  CHECK(cut.V.row(4) == cut.V.row(0));
  // Equal values under different vt indices are not a seam.
  const auto same =
      geomhair::parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 0 0\nf 1/1 2/1 3/1\nf 1/2 3/1 2/1\n", "s.obj");
  CHECK(same.attribute_conflicts == 0);
}

TEST_CASE("off: plain, counts on the keyword line, COFF, NOFF, STOFF, comments") {
  const auto plain =
      geomhair::parse_off("OFF\n# comment\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n", "a.off");
  CHECK(plain.V.rows() == 4);
  CHECK(plain.F.rows() == 2);
  const auto inline_counts = geomhair::parse_off("OFF 4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3 255 0 0\n", "b.off");
  CHECK(inline_counts.F.rows() == 2);
  CHECK(inline_counts.polygons.size() == 1);
  const auto coloured =
      geomhair::parse_off("COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n3 0 1 2\n", "c.off");
  CHECK(coloured.V(1, 0) == 1.0);
  const auto normals =
      geomhair::parse_off("NOFF\r\n3 1 0\r\n0 0 0 0 0 1\r\n1 0 0 0 0 1\r\n0 1 0 0 0 1\r\n3 0 1 2\r\n", "n.off");
  REQUIRE(normals.has_normals());
  CHECK(normals.N(2, 2) == 1.0);
  const auto textured = geomhair::parse_off("STOFF\n3 1 0\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 0.5\n3 0 1 2\n", "t.off");
  REQUIRE(textured.has_uv());
  CHECK(textured.UV(2, 1) == 0.5);
  CHECK_THROWS_AS(geomhair::parse_off("4OFF\n1 0 0\n0 0 0 0\n", "4d.off"), geomhair::error);
}

TEST_CASE("read_mesh: every format round-trips through write_mesh") {
  geomhair_test::temp_dir dir("mesh_io");
  const auto torus = geomhair::torus(1, 0.3, 12, 8);
  for (const char* name : {"t.obj", "t.OBJ", "t.off", "t.ply"}) {
    CAPTURE(name);
    geomhair::write_mesh(dir / name, torus.V, torus.F);
    const auto m = geomhair::read_mesh(dir / name);
    CHECK(m.F == torus.F);
    const double tolerance = std::string(name) == "t.ply" ? 1e-6 : 0.0;  // PLY is float by default
    CHECK((m.V - torus.V).cwiseAbs().maxCoeff() <= tolerance);
  }
  geomhair::mesh_arrays textured;
  textured.V = torus.V;
  textured.F = torus.F;
  textured.UV = torus.V.leftCols(2);
  textured.N = torus.V;
  geomhair::write_obj(dir / "uv.obj", textured);
  const auto back = geomhair::read_obj(dir / "uv.obj");
  CHECK(back.UV == textured.UV);
  CHECK(back.N == textured.N);
  CHECK(back.attribute_conflicts == 0);
  CHECK_THROWS_AS(geomhair::read_mesh(dir / "t.stl"), geomhair::error);
  CHECK_THROWS_AS(geomhair::write_mesh(dir / "t.xyz", torus.V, torus.F), geomhair::error);
  CHECK_THROWS_AS(geomhair::read_mesh(dir / "missing.obj"), geomhair::error);
}

TEST_CASE("read_mesh: Bangs_head.ply through read_mesh and back as OBJ") {
  GEOMHAIR_REQUIRE_SHARED_DATA();
  geomhair_test::temp_dir dir("bangs_obj");
  const auto m = geomhair::read_mesh(geomhair_test::shared_data("hairutil/Bangs_head.ply"));
  CHECK(m.V.rows() == 3943);
  CHECK(m.F.rows() == 7694);
  CHECK(m.has_uv());
  geomhair::write_obj(dir / "head.obj", m);
  const auto back = geomhair::read_mesh(dir / "head.obj");
  CHECK(back.V == m.V);
  CHECK(back.F == m.F);
  CHECK(back.UV == m.UV);
}
