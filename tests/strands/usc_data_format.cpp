#include <geomhair/strands/usc_data_format.hpp>

#include <cstring>
#include <limits>

#include "geomhair_test.hpp"
#include "strand_test_support.hpp"

using geomhair::strand_set;

namespace {
template <class F>
std::string usc_error_of(F&& read) {
  try {
    read();
  } catch (const geomhair::error& e) {
    return e.what();
  }
  return {};
}
void set_i32(std::string& b, std::size_t at, std::int32_t v) { std::memcpy(&b[at], &v, 4); }
}  // namespace

TEST_CASE("usc data and ct2hair bin: write, read, write again gives the same bytes") {
  strand_set s = strands_test::small_set(false);
  s.counts.push_back(0);  // an empty strand: both formats hold it
  const std::string data = geomhair::usc_data_bytes(s);
  CHECK(data.size() == 4 + 5 * 4 + 11 * 12);
  const strand_set r = geomhair::read_usc_data_bytes(data, "m.data");
  CHECK(strands_test::same_points(s, r));
  CHECK(geomhair::usc_data_bytes(r) == data);
  const std::string bin = geomhair::ct2hair_bytes(s);
  CHECK(bin.size() == 4 + 5 * 4 + 11 * 28);
  const strand_set b = geomhair::read_ct2hair_bytes(bin, "m.bin");
  CHECK(strands_test::same_points(s, b));
  CHECK(geomhair::ct2hair_bytes(b) == bin);
}

TEST_CASE("usc data: broken files name the file and offset") {
  const std::string good = geomhair::usc_data_bytes(strands_test::small_set(false));
  auto read = [](const std::string& bytes) {
    return usc_error_of([&] { geomhair::read_usc_data_bytes(bytes, "b.data"); });
  };
  CHECK(read(good.substr(0, 2)).find("b.data (byte offset 0): file is truncated") == 0);
  CHECK(read(good.substr(0, good.size() - 1)).find("more than the file holds") != std::string::npos);
  std::string bad = good;
  set_i32(bad, 0, 1 << 30);  // strand count beyond the file
  CHECK(read(bad).find("needs more bytes than the file holds") != std::string::npos);
  bad = good;
  set_i32(bad, 0, -1);
  CHECK(read(bad).find("negative strand count") != std::string::npos);
  bad = good;
  set_i32(bad, 4, 1 << 28);  // point count beyond the file
  CHECK(read(bad).find("b.data (byte offset 4): strand 0 announces") == 0);
  bad = good;
  set_i32(bad, 4, 2);  // point counts no longer cover the file
  CHECK(!read(bad).empty());
  bad = good + "xx";
  CHECK(read(bad).find("bytes after the last strand") != std::string::npos);
  bad = good;
  const float inf = std::numeric_limits<float>::infinity();
  std::memcpy(&bad[8 + 4], &inf, 4);
  CHECK(read(bad).find("b.data (byte offset 12): a point coordinate of strand 0 is not finite") == 0);
}

TEST_CASE("ct2hair bin: broken files") {
  const std::string good = geomhair::ct2hair_bytes(strands_test::small_set(false));
  auto read = [](const std::string& bytes) {
    return usc_error_of([&] { geomhair::read_ct2hair_bytes(bytes, "b.bin"); });
  };
  CHECK(read(good.substr(0, good.size() - 5)).find("more than the file holds") != std::string::npos);
  std::string bad = good;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&bad[8 + 28 + 8], &nan, 4);
  CHECK(read(bad).find("(byte offset 44)") != std::string::npos);
  // NaN in the four values geomhair ignores is not an error.
  bad = good;
  std::memcpy(&bad[8 + 12], &nan, 4);
  CHECK(read(bad).empty());
}

TEST_CASE("usc data and ct2hair bin: the Bangs files hold the strands of Bangs_100.hair") {
  GEOMHAIR_REQUIRE_SHARED_DATA();
  const strand_set data = geomhair::read_usc_data(geomhair_test::shared_data("hairutil/Bangs_100.data"));
  const strand_set bin = geomhair::read_ct2hair(geomhair_test::shared_data("hairutil/Bangs_100.bin"));
  CHECK(data.num_strands() == 100);
  CHECK(data.num_points() == 1165);
  CHECK(strands_test::same_points(data, bin));
  CHECK(geomhair::usc_data_bytes(data) == geomhair::read_file(geomhair_test::shared_data("hairutil/Bangs_100.data")));
}
