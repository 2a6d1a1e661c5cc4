#include <geomhair/strands/usda_format.hpp>

#include "geomhair_test.hpp"
#include "strand_test_support.hpp"

using geomhair::strand_set;

namespace {
std::string usda_error_of(const std::string& text) {
  try {
    geomhair::read_usda_strands_text(text, "b.usda");
  } catch (const geomhair::error& e) {
    return e.what();
  }
  return {};
}
strand_set two_point_set() {
  strand_set s = strands_test::small_set(true);
  s.counts = {3, 2, 4, 2};
  s.root_uv.resize(4, 2);
  for (int i = 0; i < 4; ++i) s.root_uv.row(i) << double(float(0.1 * i)), double(float(1 - 0.2 * i));
  s.up_axis = 'z';
  s.meters_per_unit = 0.01;
  return s;
}
}  // namespace

TEST_CASE("usda: write, read, write again gives the same text with every attribute") {
  const strand_set s = two_point_set();
  const std::string text = geomhair::usda_strands_text(s);
  CHECK(text.find("uniform token type = \"linear\"") != std::string::npos);
  CHECK(text.find("upAxis = \"Z\"") != std::string::npos);
  CHECK(text.find("metersPerUnit = 0.01") != std::string::npos);
  CHECK(text.find("int[] curveVertexCounts = [3, 2, 4, 2]") != std::string::npos);
  const strand_set r = geomhair::read_usda_strands_text(text, "m.usda");
  CHECK(strands_test::same_points(s, r));
  CHECK(r.thickness == s.thickness);
  CHECK(r.colors == s.colors);
  CHECK(r.transparency == s.transparency);
  CHECK(r.root_uv == s.root_uv);
  CHECK(r.up_axis == 'z');
  CHECK(r.meters_per_unit == double(0.01f));
  CHECK(geomhair::usda_strands_text(r) == text);
}

TEST_CASE("usda: without thickness one constant width is written and no thickness read back") {
  strand_set s = strands_test::uniform_set(3, 4);
  const std::string text = geomhair::usda_strands_text(s);
  CHECK(text.find("interpolation = \"constant\"") != std::string::npos);
  CHECK(text.find("upAxis = \"Y\"") != std::string::npos);
  const strand_set r = geomhair::read_usda_strands_text(text, "m.usda");
  CHECK(strands_test::same_points(s, r));
  CHECK(r.thickness.size() == 0);
  CHECK(geomhair::usda_strands_text(r) == text);
}

TEST_CASE("usda: a hand-written layer with nested prims and comments") {
  const std::string text = R"(#usda 1.0
(
    upAxis = "Y"
    customLayerData = { string a = "b" }
)
def Xform "root" ( kind = "component" )
{
    double3 xformOp:translate = (0, 0, 0)
    uniform token[] xformOpOrder = ["xformOp:translate"]
    # a comment
    def BasisCurves "guides"
    {
        uniform token type = "linear"
        int[] curveVertexCounts = [2]
        point3f[] points = [(0, 0, 0), (1, 2, 3)]
        rel material:binding = </root/mat>
    }
    def BasisCurves "more"
    {
        int[] curveVertexCounts = [2, 2]
        point3f[] points = [(0, 0, 0), (1, 2, 3), (4, 5, 6), (7, 8, 9.5)]
    }
}
)";
  const strand_set r = geomhair::read_usda_strands_text(text, "h.usda");
  REQUIRE(r.num_strands() == 3);
  CHECK(r.points(5, 2) == 9.5);
  CHECK(r.up_axis == 'y');
}

TEST_CASE("usda: broken files name the file and line") {
  const std::string good = geomhair::usda_strands_text(two_point_set());
  CHECK(usda_error_of("hello").find("no \"#usda\" header") != std::string::npos);
  CHECK(usda_error_of(good.substr(0, good.size() / 2)).find("b.usda:") == 0);
  std::string bad = good;
  bad.replace(bad.find("[3, 2, 4, 2]"), 12, "[3, 2, 4, 9]");
  CHECK(usda_error_of(bad).find("curveVertexCounts sum to 18 but there are 11 points") != std::string::npos);
  bad = good;
  bad.replace(bad.find("[3, 2, 4, 2]"), 12, "[3, 2, 4, -2]");
  CHECK(usda_error_of(bad).find("not a count") != std::string::npos);
  bad = good;
  const auto p = bad.find("points = [(") + 11;
  bad.replace(p, bad.find(',', p) - p, "nan");
  CHECK(usda_error_of(bad).find("b.usda:14: a number is not finite ('nan')") == 0);
  bad = good;
  bad.replace(bad.find("\"linear\""), 8, "\"cubic\"");
  CHECK(usda_error_of(bad).find("only linear BasisCurves") != std::string::npos);
  CHECK(usda_error_of("#usda 1.0\ndef Xform \"x\" {\n}\n").find("no BasisCurves prim") != std::string::npos);
  CHECK(usda_error_of("#usda 1.0\ndef BasisCurves \"x\" {\n int[] curveVertexCounts = [2]\n point3f[] points = [(1, "
                      "2), (3, 4, 5)]\n}\n")
            .find("b.usda:4: expected ','") == 0);
  CHECK(usda_error_of("#usda 1.0\ndef BasisCurves \"x\" {\n point3f[] points.timeSamples = { 1: [] }\n}\n")
            .find("time-sampled") != std::string::npos);
}
