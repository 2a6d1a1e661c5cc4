#include <geomhair/strands/strand_io.hpp>
#include <geomhair/strands/transform_strands.hpp>

#include "geomhair_test.hpp"
#include "strand_test_support.hpp"

using geomhair::strand_set;

TEST_CASE("strand io: the four Bangs_100 files (.hair, .data, binary and ascii PLY) hold the same points") {
  GEOMHAIR_REQUIRE_SHARED_DATA();
  const std::string dir = geomhair_test::shared_data("hairutil/");
  const strand_set hair = geomhair::read_strands(dir + "Bangs_100.hair");
  CHECK(hair.num_strands() == 100);
  CHECK(hair.num_points() == 1165);
  for (const char* name : {"Bangs_100.data", "Bangs_100_binary.ply", "Bangs_100_ascii.ply", "Bangs_100.bin"}) {
    INFO(name);
    CHECK(strands_test::same_points(geomhair::read_strands(dir + name), hair));
  }
}

TEST_CASE("strand io: every format writes and reads back the same points, and conversions between all preserve them") {
  geomhair_test::temp_dir dir("strands_io_conversions");
  // Uniform strands so that .npy and point-cloud PLY can hold them too.
  const strand_set s = strands_test::uniform_set(6, 5);
  const std::vector<std::string> names = {"a.hair", "a.ply", "a.data", "a.bin", "a.obj", "a.npy", "a.usda"};
  for (const auto& from : names) {
    geomhair::write_strands(dir / from, s);
    const strand_set r = geomhair::read_strands(dir / from, {5});
    INFO(from);
    CHECK(strands_test::same_points(r, s));
    // Write again: the same bytes.
    geomhair::write_strands(dir / ("again_" + from), r);
    CHECK(geomhair::read_file(dir / from) == geomhair::read_file(dir / ("again_" + from)));
    for (const auto& to : names) {
      geomhair::write_strands(dir / ("c_" + to), r);
      INFO(from << " -> " << to);
      CHECK(strands_test::same_points(geomhair::read_strands(dir / ("c_" + to), {5}), s));
    }
  }
  // Point-cloud PLY.
  geomhair::strand_write_options w;
  w.ply_point_cloud = true;
  geomhair::write_strands(dir / "pc.ply", s, w);
  CHECK(strands_test::same_points(geomhair::read_strands(dir / "pc.ply", {5}), s));
}

TEST_CASE("strand io: Bangs converts between every format that holds non-uniform strands") {
  GEOMHAIR_REQUIRE_SHARED_DATA();
  geomhair_test::temp_dir dir("strands_io_bangs");
  const strand_set bangs = geomhair::read_strands(geomhair_test::shared_data("hairutil/Bangs_100.hair"));
  for (const char* to : {"b.hair", "b.ply", "b.data", "b.bin", "b.obj", "b.usda"}) {
    geomhair::write_strands(dir / to, bangs);
    INFO(to);
    CHECK(strands_test::same_points(geomhair::read_strands(dir / to), bangs));
  }
  CHECK_THROWS_AS(geomhair::write_strands(dir / "b.npy", bangs), geomhair::error);
}

TEST_CASE("strand io: formats by content and by name, unknown extensions") {
  geomhair_test::temp_dir dir("strands_io_names");
  const strand_set s = strands_test::small_set(false);
  geomhair::write_strands(dir / "x.hair", s);
  std::filesystem::rename(dir / "x.hair", dir / "x.data");  // the HAIR magic wins over the name
  CHECK(strands_test::same_points(geomhair::read_strands(dir / "x.data"), s));
  CHECK(geomhair::strand_format_from_path("A/B.C/hair.USDA") == geomhair::strand_format::usda);
  CHECK_THROWS_AS(geomhair::strand_format_from_path("x.abc"), geomhair::error);
  CHECK_THROWS_AS(geomhair::strand_format_from_path("noext"), geomhair::error);
  geomhair_test::write_text(dir / "bad.hair", "not hair");
  CHECK_THROWS_WITH_AS(geomhair::read_strands(dir / "bad.hair"), doctest::Contains("signature"), geomhair::error);
  CHECK_THROWS_AS(geomhair::read_strands(dir / "missing.hair"), geomhair::error);
}

TEST_CASE("strand transforms: up axis and scale") {
  strand_set s = strands_test::small_set(true);
  const strand_set original = s;
  geomhair::convert_up_axis(s, 'y', 'z');
  CHECK(s.points(3, 0) == original.points(3, 0));
  CHECK(s.points(3, 1) == -original.points(3, 2));
  CHECK(s.points(3, 2) == original.points(3, 1));
  CHECK(s.up_axis == 'z');
  geomhair::convert_up_axis(s, 'z', 'y');
  CHECK(s.points == original.points);
  s.meters_per_unit = 0.001;
  geomhair::scale_strands(s, 0.001);
  CHECK(s.points(4, 1) == doctest::Approx(original.points(4, 1) * 0.001));
  CHECK(s.thickness[2] == doctest::Approx(original.thickness[2] * 0.001));
  CHECK(s.meters_per_unit == doctest::Approx(1.0));
  CHECK_THROWS_AS(geomhair::scale_strands(s, 0), geomhair::error);
  CHECK_THROWS_AS(geomhair::convert_up_axis(s, 'x', 'y'), geomhair::error);
}
