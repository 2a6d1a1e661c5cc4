#include <geomhair/strands/obj_strands_format.hpp>

#include "geomhair_test.hpp"
#include "strand_test_support.hpp"

using geomhair::strand_set;

namespace {
std::string obj_error_of(const std::string& text) {
  try {
    geomhair::read_obj_strands_text(text, "b.obj");
  } catch (const geomhair::error& e) {
    return e.what();
  }
  return {};
}
}  // namespace

TEST_CASE("obj strands: write, read, write again gives the same text, doubles survive exactly") {
  strand_set s = strands_test::small_set(false);
  s.points(3, 1) = 0.1 + 1e-17 * 3;  // not a float: OBJ text keeps doubles
  s.points(4, 0) = -1.0 / 3.0;
  const std::string text = geomhair::obj_strands_text(s);
  const strand_set r = geomhair::read_obj_strands_text(text, "m.obj");
  CHECK(strands_test::same_points(s, r));
  CHECK(geomhair::obj_strands_text(r) == text);
  strand_set c = strands_test::small_set(true);
  const strand_set rc = geomhair::read_obj_strands_text(geomhair::obj_strands_text(c), "c.obj");
  CHECK(rc.colors == c.colors);
}

TEST_CASE("obj strands: two-vertex line elements are chained, relative indices, other elements ignored") {
  const std::string text =
      "# comment\no hair\nv 0 0 0\nv 1 0 0\nv 2 0 0\nvn 0 1 0\nv 5 5 5\nv 6 6 6\n"
      "l 1 2\nl 2 3\nf 1 2 3\nl -2/1 -1/2\n";
  const strand_set r = geomhair::read_obj_strands_text(text, "m.obj");
  REQUIRE(r.num_strands() == 2);
  CHECK(r.counts[0] == 3);
  CHECK(r.counts[1] == 2);
  CHECK(r.points(2, 0) == 2.0);
  CHECK(r.points(3, 0) == 5.0);
}

TEST_CASE("obj strands: broken files name the file and line") {
  CHECK(obj_error_of("v 0 0 0\n").find("no polylines") != std::string::npos);
  CHECK(obj_error_of("v 0 0 0\nv 1 1 1\nl 1 3\n") == "b.obj:3: a vertex index 3 is out of range [-2, 2]");
  CHECK(obj_error_of("v 0 0 0\nv 1 1 1\nl 0 1\n").find("b.obj:3: vertex index 0") == 0);
  CHECK(obj_error_of("v 0 nan 0\nl 1\n") == "b.obj:1: a vertex coordinate is not finite ('nan')");
  CHECK(obj_error_of("v 0 0\nl 1\n").find("b.obj:1: unexpected end of file") == 0);
  CHECK(obj_error_of("v 0 0 0\nl\n").find("b.obj:2: a line element without vertices") == 0);
  CHECK(obj_error_of("v 0 0 0\nl 1 x\n").find("b.obj:2: expected a vertex index") == 0);
}
