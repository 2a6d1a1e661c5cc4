#include <geomhair/strands/hair_format.hpp>

#include <cstring>
#include <limits>

#include "geomhair_test.hpp"
#include "strand_test_support.hpp"

using geomhair::strand_set;

namespace {
std::string hair_error_of(const std::string& bytes, const std::string& name = "broken.hair") {
  try {
    geomhair::read_hair_bytes(bytes, name);
  } catch (const geomhair::error& e) {
    return e.what();
  }
  return {};
}
void set_u32(std::string& b, std::size_t at, std::uint32_t v) { std::memcpy(&b[at], &v, 4); }
}  // namespace

TEST_CASE("hair: write then read gives the same strands and attributes, and the same bytes again") {
  const strand_set s = strands_test::small_set();
  const std::string bytes = geomhair::hair_bytes(s, "geomhair test");
  geomhair::hair_file_header h;
  const strand_set r = geomhair::read_hair_bytes(bytes, "mem.hair", &h);
  CHECK(strands_test::same_points(s, r));
  CHECK(r.thickness == s.thickness);
  CHECK(r.transparency == s.transparency);
  CHECK(r.colors == s.colors);
  CHECK(h.info == "geomhair test");
  CHECK(h.arrays == 31);
  CHECK(geomhair::hair_bytes(r, "geomhair test") == bytes);
  // Without attributes only segments and points are stored.
  const strand_set plain = strands_test::small_set(false);
  const std::string plain_bytes = geomhair::hair_bytes(plain);
  CHECK(plain_bytes.size() == 128 + 2 * 4 + 12 * 11);
  const strand_set p = geomhair::read_hair_bytes(plain_bytes, "mem.hair");
  CHECK(p.thickness.size() == 0);
  CHECK(p.colors.size() == 0);
}

TEST_CASE("hair: default segment count when there is no segments array") {
  strand_set s = strands_test::uniform_set(3, 4);
  std::string bytes = geomhair::hair_bytes(s);
  // Drop the segments array, clear its flag, announce 3 default segments.
  bytes.erase(128, 6);
  set_u32(bytes, 12, 2);
  set_u32(bytes, 16, 3);
  const strand_set r = geomhair::read_hair_bytes(bytes, "d.hair");
  CHECK(strands_test::same_points(s, r));
  set_u32(bytes, 16, 4);
  CHECK(hair_error_of(bytes).find("default segment count") != std::string::npos);
}

TEST_CASE("hair: broken files name the file and offset") {
  const std::string good = geomhair::hair_bytes(strands_test::small_set());
  CHECK(hair_error_of(good.substr(0, 100)).find("broken.hair (byte offset 0): file is truncated") == 0);
  CHECK(hair_error_of(good.substr(0, good.size() - 3)).find("more than the file holds") != std::string::npos);
  std::string bad = good;
  bad[0] = 'X';
  CHECK(hair_error_of(bad).find("signature") != std::string::npos);
  bad = good;
  set_u32(bad, 8, 0x7fffffff);  // point count beyond the file
  CHECK(hair_error_of(bad).find("more than the file holds") != std::string::npos);
  bad = good;
  set_u32(bad, 4, 0xffffffff);  // strand count beyond the file
  CHECK(hair_error_of(bad).find("more than the file holds") != std::string::npos);
  bad = good;
  set_u32(bad, 8, 10);  // segments sum to 11 points, header says 10
  CHECK(hair_error_of(bad).find("segments array gives 11 points") != std::string::npos);
  bad = good;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&bad[128 + 8 + 4 * 4], &nan, 4);  // the fifth coordinate
  const std::string e = hair_error_of(bad);
  CHECK(e.find("(byte offset 152)") != std::string::npos);
  CHECK(e.find("not finite") != std::string::npos);
  bad = good;
  set_u32(bad, 12, 1);  // no points array
  CHECK(hair_error_of(bad).find("no points array") != std::string::npos);
  bad = good;
  set_u32(bad, 12, 64 | 3);
  CHECK(hair_error_of(bad).find("unknown array flags") != std::string::npos);
}

TEST_CASE("hair: strands that HAIR cannot hold are refused by the writer") {
  strand_set s;
  s.counts = {0};
  CHECK_THROWS_AS(geomhair::hair_bytes(s), geomhair::error);
  s.counts = {2};
  s.points = Eigen::MatrixXd::Zero(3, 3);  // counts and points disagree
  CHECK_THROWS_AS(geomhair::hair_bytes(s), geomhair::error);
}

TEST_CASE("hair: Bangs_100.hair loads and our writer reproduces its bytes") {
  GEOMHAIR_REQUIRE_SHARED_DATA();
  const std::string path = geomhair_test::shared_data("hairutil/Bangs_100.hair");
  geomhair::hair_file_header h;
  const strand_set s = geomhair::read_hair(path, &h);
  CHECK(s.num_strands() == 100);
  CHECK(s.num_points() == 1165);
  CHECK(h.arrays == 3);
  CHECK(s.counts[0] == 12);
  // The file holds cyHairFile's default header values, which are also ours.
  CHECK(geomhair::hair_bytes(s) == geomhair::read_file(path));
}
