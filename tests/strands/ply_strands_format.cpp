#include <geomhair/strands/ply_strands_format.hpp>

#include <cstring>
#include <limits>

#include "geomhair_test.hpp"
#include "strand_test_support.hpp"

using geomhair::strand_set;

namespace {
std::string ply_error_of(const std::string& bytes, int points_per_strand = 100) {
  try {
    geomhair::read_ply_strands_bytes(bytes, "b.ply", points_per_strand);
  } catch (const geomhair::error& e) {
    return e.what();
  }
  return {};
}
}  // namespace

TEST_CASE("ply strands: hairutil layout, binary and ascii, round-trips bit-exactly with attributes") {
  const strand_set s = strands_test::small_set(true);
  for (bool binary : {true, false}) {
    geomhair::ply_strands_options o;
    o.binary = binary;
    const std::string bytes = geomhair::ply_strands_bytes(s, o);
    CHECK(bytes.find("element strand 4") != std::string::npos);
    CHECK(bytes.find("element edge 7") != std::string::npos);
    const strand_set r = geomhair::read_ply_strands_bytes(bytes, "m.ply");
    CHECK(strands_test::same_points(s, r));
    CHECK(r.thickness == s.thickness);
    CHECK(r.transparency == s.transparency);
    // Colours go through uchar: read back as the nearest 1/255.
    CHECK((r.colors - s.colors).cwiseAbs().maxCoeff() <= 0.5 / 255 + 1e-12);
    CHECK(geomhair::ply_strands_bytes(r, o) == bytes);
  }
}

TEST_CASE("ply strands: the point-cloud layout of Neural Haircut and HAAR") {
  const strand_set s = strands_test::uniform_set(5, 4);
  geomhair::ply_strands_options o;
  o.point_cloud = true;
  const std::string bytes = geomhair::ply_strands_bytes(s, o);
  CHECK(bytes.find("element strand") == std::string::npos);
  const strand_set r = geomhair::read_ply_strands_bytes(bytes, "pc.ply", 4);
  CHECK(strands_test::same_points(s, r));
  CHECK(geomhair::ply_strands_bytes(r, o) == bytes);
  const strand_set two = geomhair::read_ply_strands_bytes(bytes, "pc.ply", 2);
  CHECK(two.num_strands() == 10);
  CHECK(ply_error_of(bytes, 3).find("not a whole number of strands of 3 points") != std::string::npos);
  CHECK_THROWS_AS(geomhair::ply_strands_bytes(strands_test::small_set(false), o), geomhair::error);
}

TEST_CASE("ply strands: broken files name the file and offset or line") {
  const strand_set s = strands_test::small_set(false);
  const std::string good = geomhair::ply_strands_bytes(s);
  CHECK(ply_error_of(good.substr(0, good.size() - 9)).find("b.ply") == 0);  // truncated
  CHECK(ply_error_of(good.substr(0, 20)).find("b.ply") == 0);               // truncated header
  std::string bad = good;
  bad.replace(bad.find("element vertex 11"), 17, "element vertex 99999999");
  CHECK(ply_error_of(bad).find("b.ply") == 0);  // count beyond the file
  bad = good;
  bad.replace(bad.find("element strand 4"), 16, "element strand 3");
  CHECK(!ply_error_of(bad).empty());  // the strand element is now shorter: the sum cannot match
  // Segment sum that does not match the vertex count (a valid PLY otherwise).
  strand_set wrong = s;
  geomhair::ply_data ply = geomhair::ply_strands_data(wrong);
  auto* nsegs = ply.find("strand")->find("nsegs");
  std::uint16_t v = 7;
  std::memcpy(nsegs->data.data(), &v, 2);
  CHECK(ply_error_of(geomhair::ply_bytes(ply)) ==
        "b.ply: the strands' segments (nsegs + 1 per strand) give 16 points but there are 11 vertices");
  // NaN coordinate.
  bad = good;
  const std::size_t body = bad.find("end_header\n") + 11;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&bad[body + 4], &nan, 4);
  const std::string e = ply_error_of(bad);
  CHECK(e.find("b.ply (byte offset " + std::to_string(body + 4) + ")") == 0);
  CHECK(e.find("not finite") != std::string::npos);
  // An edge pointing past the vertices.
  geomhair::ply_data edges = geomhair::ply_strands_data(s);
  int big = 50;
  std::memcpy(edges.find("edge")->find("vertex2")->data.data(), &big, 4);
  CHECK(ply_error_of(geomhair::ply_bytes(edges)).find("not an index") != std::string::npos);
  CHECK(ply_error_of(
            "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n3 0 1 2\n")
            .find("no vertex element") != std::string::npos);
}

TEST_CASE("ply strands: Bangs_100 ascii and binary load to the same 100 strands and 1165 points, Curly_100") {
  GEOMHAIR_REQUIRE_SHARED_DATA();
  const strand_set b = geomhair::read_ply_strands(geomhair_test::shared_data("hairutil/Bangs_100_binary.ply"));
  const strand_set a = geomhair::read_ply_strands(geomhair_test::shared_data("hairutil/Bangs_100_ascii.ply"));
  CHECK(b.num_strands() == 100);
  CHECK(b.num_points() == 1165);
  CHECK(strands_test::same_points(a, b));
  // Both files colour each strand, with different random colours (hairutil picks them anew).
  CHECK(a.colors.rows() == 1165);
  CHECK(b.colors.rows() == 1165);
  CHECK(b.colors.row(0) == b.colors.row(11));  // one colour per strand (12 points)
  CHECK(b.colors(0, 0) == 118.0 / 255);
  const strand_set c = geomhair::read_ply_strands(geomhair_test::shared_data("hairutil/Curly_100.ply"));
  CHECK(c.num_strands() == 100);
  CHECK(c.num_points() == 2528);
}
