#include <geomhair/strands/npy_format.hpp>

#include <cstdio>
#include <cstring>
#include <limits>

#include "geomhair_test.hpp"
#include "strand_test_support.hpp"

using geomhair::strand_set;

namespace {
std::string npy_error_of(const std::string& bytes, int points_per_strand = 0) {
  try {
    geomhair::read_npy_strands_bytes(bytes, "b.npy", points_per_strand);
  } catch (const geomhair::error& e) {
    return e.what();
  }
  return {};
}
}  // namespace

TEST_CASE("npy strands: write, read, write again gives the same bytes, the header is aligned") {
  const strand_set s = strands_test::uniform_set(5, 7);
  const std::string bytes = geomhair::npy_strands_bytes(s);
  CHECK((bytes.size() - 5 * 7 * 3 * 4) % 64 == 0);
  CHECK(bytes.find("'shape': (5, 7, 3)") != std::string::npos);
  const strand_set r = geomhair::read_npy_strands_bytes(bytes, "m.npy");
  CHECK(strands_test::same_points(s, r));
  CHECK(geomhair::npy_strands_bytes(r) == bytes);
  CHECK_THROWS_AS(geomhair::npy_strands_bytes(strands_test::small_set(false)), geomhair::error);
}

TEST_CASE("npy strands: float64, big-endian and Fortran order arrays read the same points") {
  const strand_set s = strands_test::uniform_set(2, 3);
  // float64 big-endian C order.
  std::string raw;
  for (Eigen::Index i = 0; i < s.points.rows(); ++i)
    for (int k = 0; k < 3; ++k) {
      double v = s.points(i, k);
      unsigned char b[8];
      std::memcpy(b, &v, 8);
      for (int j = 7; j >= 0; --j) raw.push_back(char(b[j]));
    }
  std::string bytes = geomhair::npy_bytes({2, 3, 3}, ">f8", raw);
  CHECK(strands_test::same_points(geomhair::read_npy_strands_bytes(bytes, "be.npy"), s));
  // Fortran order float32: the first index varies fastest.
  std::vector<float> f(18);
  for (int a = 0; a < 2; ++a)
    for (int l = 0; l < 3; ++l)
      for (int k = 0; k < 3; ++k) f[std::size_t(a + 2 * l + 6 * k)] = float(s.points(a * 3 + l, k));
  bytes = geomhair::npy_bytes({2, 3, 3}, "<f4", geomhair::float32_bytes(f.data(), f.size()));
  bytes.replace(bytes.find("False"), 5, "True ");
  CHECK(strands_test::same_points(geomhair::read_npy_strands_bytes(bytes, "f.npy"), s));
  // A flat (N*L, 3) array with a given strand length.
  std::vector<float> flat(18);
  for (int i = 0; i < 18; ++i) flat[std::size_t(i)] = float(s.points(i / 3, i % 3));
  bytes = geomhair::npy_bytes({6, 3}, "<f4", geomhair::float32_bytes(flat.data(), flat.size()));
  CHECK(strands_test::same_points(geomhair::read_npy_strands_bytes(bytes, "flat.npy", 3), s));
  CHECK(npy_error_of(bytes, 4).find("not a whole number of strands") != std::string::npos);
  CHECK(npy_error_of(bytes, 0).find("N x L x 3") != std::string::npos);
}

TEST_CASE("npy strands: broken files") {
  const std::string good = geomhair::npy_strands_bytes(strands_test::uniform_set(3, 4));
  CHECK(npy_error_of(good.substr(0, 5)).find("b.npy (byte offset 0): file is truncated") == 0);
  CHECK(npy_error_of(good.substr(0, good.size() - 4)).find("count 36 of array elements needs more bytes") !=
        std::string::npos);
  std::string bad = good;
  bad.replace(bad.find("(3, 4, 3)"), 9, "(9, 4, 3)");
  CHECK(npy_error_of(bad).find("needs more bytes than the file holds") != std::string::npos);
  bad = good;
  bad.replace(bad.find("(3, 4, 3)"), 9, "(3, 999999999999, 3)");
  CHECK(!npy_error_of(bad).empty());
  bad = good;
  bad.replace(bad.find("<f4"), 3, "<i4");
  CHECK(npy_error_of(bad).find("float32 or float64") != std::string::npos);
  bad = good;
  bad.replace(bad.find("<f4"), 3, "<c8");
  CHECK(npy_error_of(bad).find("unsupported .npy dtype") != std::string::npos);
  bad = good;
  bad[6] = 9;
  CHECK(npy_error_of(bad).find("unsupported .npy format version 9") != std::string::npos);
  bad = good;
  bad[0] = 'X';
  CHECK(npy_error_of(bad).find("bad magic") != std::string::npos);
  bad = good;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::size_t data = good.size() - 36 * 4;
  std::memcpy(&bad[data + 8], &nan, 4);
  CHECK(npy_error_of(bad).find("b.npy (byte offset " + std::to_string(data + 8) +
                               "): a point coordinate is not finite") == 0);
}

TEST_CASE("npz: a stored ZIP archive that numpy can load") {
  STRANDS_REQUIRE_NUMPY();
  geomhair_test::temp_dir dir("strands_npz");
  const float values[6] = {1, 2, 3, 4, 5, 6.5f};
  const std::string a = geomhair::npy_bytes({2, 3}, "<f4", geomhair::float32_bytes(values, 6));
  const std::string mask = geomhair::npy_bytes({3}, "|u1", std::string("\x01\x00\x01", 3));
  geomhair::write_file_atomically(dir / "m.npz", geomhair::npz_bytes({{"a", a}, {"mask", mask}}));
  std::string out;
  std::string code = "import numpy as np; d = np.load('";
  code += dir / "m.npz";
  code += "'); print(d['a'].sum(), d['mask'].tolist(), d['a'].shape)";
  const int rc = strands_test::run_python(code, &out);
  CHECK(rc == 0);
  CHECK(out.find("21.5 [1, 0, 1] (2, 3)") != std::string::npos);
}
