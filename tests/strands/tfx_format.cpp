// TressFX .tfx: the real files under ../shared/data/real (counts and bounds from an independent
// numpy parse), bit-exact round trips, resampling to a fixed vertex count, and refused bad files.

#include <geomhair/core/file_io.hpp>
#include <geomhair/strands/strand_io.hpp>
#include <geomhair/strands/tfx_format.hpp>

#include <cmath>
#include <cstring>

#include "geomhair_test.hpp"
#include "strand_test_support.hpp"

using geomhair::strand_set;

namespace {

void check_bounds(const strand_set& s, Eigen::RowVector3d lo, Eigen::RowVector3d hi) {
  const Eigen::RowVector3d a = s.points.colwise().minCoeff(), b = s.points.colwise().maxCoeff();
  for (int k = 0; k < 3; ++k) {
    CHECK(a[k] == doctest::Approx(lo[k]).epsilon(1e-6));
    CHECK(b[k] == doctest::Approx(hi[k]).epsilon(1e-6));
  }
}

void put_u32(std::string& bytes, std::size_t at, std::uint32_t v) { std::memcpy(&bytes[at], &v, 4); }
void put_f32(std::string& bytes, std::size_t at, float v) { std::memcpy(&bytes[at], &v, 4); }

}  // namespace

TEST_CASE("tfx: Sintel, Ratboy and the ponytail read with their counts and bounds") {
  GEOMHAIR_REQUIRE_SHARED_DATA();
  const std::string real = geomhair_test::shared_data("real/");
  const strand_set sintel = geomhair::read_strands(real + "sintel/sintel_hair.tfx");
  CHECK(sintel.num_strands() == 11400);
  CHECK(sintel.is_uniform());
  CHECK(sintel.counts[0] == 16);
  CHECK(sintel.up_axis == 'y');
  check_bounds(sintel, {-0.11609931, 1.3956724, -0.13035846}, {0.10258378, 1.6748861, 0.13344525});
  const strand_set ratboy = geomhair::read_strands(real + "tressfx_ratboy/Ratboy_mohawk.tfx");
  CHECK(ratboy.num_strands() == 2226);
  CHECK(ratboy.counts[0] == 32);
  CHECK(ratboy.root_uv.rows() == 2226);
  check_bounds(ratboy, {-9.5123415, 21.427559, -33.579575}, {11.732943, 110.98685, 27.092316});
  // TressFX 3: the four ponytail parts.
  std::size_t strands = 0;
  for (const char* part : {"back", "front_top", "side", "tail"}) {
    const strand_set p = geomhair::read_strands(real + "tressfx_ponytail/" + part + ".tfx");
    CHECK(p.counts[0] == 16);
    strands += p.num_strands();
  }
  CHECK(strands == 4933);
  check_bounds(geomhair::read_strands(real + "tressfx_ponytail/tail.tfx"), {-4.4926825, -3.1180267, 45.21832},
               {12.320174, 83.24697, 77.99547});
}

TEST_CASE("tfx: assets and strands round-trip to the same bytes") {
  GEOMHAIR_REQUIRE_SHARED_DATA();
  geomhair_test::temp_dir dir("tfx_round_trip");
  const std::string real = geomhair_test::shared_data("real/");
  for (const char* name : {"sintel/sintel_hair.tfx", "tressfx_ratboy/Ratboy_mohawk.tfx"}) {
    INFO(name);
    const std::string bytes = geomhair::read_file(real + name);
    CHECK(geomhair::tfx_asset_bytes(geomhair::read_tfx_asset_bytes(bytes, name)) == bytes);
  }
  // Through a strand set: Ratboy (AMD's sample: two fixed root vertices, strand UVs) at the
  // defaults, Sintel (one fixed root vertex) with fixed_root_vertices = 1.
  const std::string ratboy = real + "tressfx_ratboy/Ratboy_mohawk.tfx";
  geomhair::write_strands(dir / "ratboy.tfx", geomhair::read_strands(ratboy));
  CHECK(geomhair::read_file(dir / "ratboy.tfx") == geomhair::read_file(ratboy));
  const std::string sintel = real + "sintel/sintel_hair.tfx";
  geomhair::tfx_write_options one;
  one.fixed_root_vertices = 1;
  geomhair::write_tfx(dir / "sintel.tfx", geomhair::read_tfx(sintel), one);
  CHECK(geomhair::read_file(dir / "sintel.tfx") == geomhair::read_file(sintel));
  // TressFX 3 in, TressFX 4 out: the same points.
  const strand_set tail = geomhair::read_strands(real + "tressfx_ponytail/tail.tfx");
  geomhair::write_strands(dir / "tail.tfx", tail);
  CHECK(strands_test::same_points(geomhair::read_strands(dir / "tail.tfx"), tail));
  // And to the other formats and back.
  geomhair::write_strands(dir / "tail.hair", tail);
  geomhair::write_strands(dir / "tail_again.tfx", geomhair::read_strands(dir / "tail.hair"));
  CHECK(geomhair::read_file(dir / "tail_again.tfx") == geomhair::read_file(dir / "tail.tfx"));
}

TEST_CASE("tfx: strands of other lengths are resampled to a power-of-two count, roots, tips and UVs kept") {
  geomhair_test::temp_dir dir("tfx_resample");
  strand_set s = strands_test::uniform_set(6, 5);
  s.counts = {5, 5, 5, 5, 5, 5};
  s.root_uv = Eigen::MatrixXd::Random(6, 2).cwiseAbs();
  geomhair::write_strands(dir / "a.tfx", s);
  const strand_set r = geomhair::read_strands(dir / "a.tfx");
  REQUIRE(r.num_strands() == 6);
  CHECK(r.counts[0] == 32);
  const auto o = s.offsets(), ro = r.offsets();
  for (std::size_t k = 0; k < 6; ++k) {
    CHECK((r.points.row(Eigen::Index(ro[k])) - s.points.row(Eigen::Index(o[k]))).norm() < 1e-6);
    CHECK((r.points.row(Eigen::Index(ro[k + 1] - 1)) - s.points.row(Eigen::Index(o[k + 1] - 1))).norm() < 1e-5);
    CHECK((r.root_uv.row(Eigen::Index(k)) - s.root_uv.row(Eigen::Index(k))).norm() < 1e-6);
  }
  geomhair::tfx_write_options eight;
  eight.points_per_strand = 8;
  geomhair::write_tfx(dir / "b.tfx", s, eight);
  CHECK(geomhair::read_strands(dir / "b.tfx").counts[0] == 8);
  eight.points_per_strand = 12;
  CHECK_THROWS_WITH_AS(geomhair::write_tfx(dir / "c.tfx", s, eight), doctest::Contains("4, 8, 16, 32 or 64"),
                       geomhair::error);
}

TEST_CASE("tfx: truncated, overlapping, non-finite and unknown files are refused, naming the file") {
  geomhair_test::temp_dir dir("tfx_bad");
  strand_set s = strands_test::uniform_set(3, 4);
  s.counts = {4, 4, 4};
  geomhair::tfx_write_options four;
  four.points_per_strand = 4;
  const std::string good = geomhair::tfx_asset_bytes(geomhair::strands_to_tfx(s, four));
  auto refused = [&](const std::string& bytes, const char* words) {
    geomhair::write_file_atomically(dir / "bad.tfx", bytes);
    CHECK_THROWS_WITH_AS(geomhair::read_strands(dir / "bad.tfx"), doctest::Contains(words), geomhair::error);
    try {
      geomhair::read_strands(dir / "bad.tfx");
    } catch (const geomhair::error& e) {
      CHECK(std::string(e.what()).find("bad.tfx") != std::string::npos);
    }
  };
  refused(good.substr(0, 100), "header");
  refused(good.substr(0, good.size() - 4), "vertex positions");
  std::string b = good;
  put_f32(b, 0, 7.0f);
  refused(b, "version");
  b = good;
  put_u32(b, 8, 0);
  refused(b, "vertices per strand");
  b = good;
  put_u32(b, 4, 0x40000000u);  // a billion strands in a tiny file: refused before allocating
  refused(b, "vertex positions");
  b = good;
  put_u32(b, 16, 160);  // strand UVs on top of the positions
  refused(b, "overlap");
  b = good;
  put_u32(b, 12, 20);  // positions inside the header
  refused(b, "inside the header");
  b = good;
  put_f32(b, 160 + 4, std::nanf(""));
  refused(b, "not finite");
}
