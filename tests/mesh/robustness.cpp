// Broken files: every reader must raise geomhair::error naming the file and the line or byte
// offset, quickly and without allocating beyond what the file's size justifies (the sanitizer
// build turns a huge allocation into a failure).

#include <geomhair/core/random.hpp>
#include <geomhair/core/stopwatch.hpp>
#include <geomhair/mesh/halfedge_mesh.hpp>
#include <geomhair/mesh/primitives.hpp>
#include <geomhair/mesh/read_mesh.hpp>

#include "geomhair_test.hpp"

namespace {

const char* const ply_header_ascii =
    "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
    "element face 2\nproperty list uchar int vertex_indices\nend_header\n";

std::string valid_ply_ascii() {
  std::string s = ply_header_ascii;
  s.append("0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n");
  return s;
}

std::string binary_ply(const Eigen::MatrixXf& V, const std::vector<std::array<int, 3>>& F, long long vertex_count = -1,
                       long long face_count = -1) {
  std::string s = "ply\nformat binary_little_endian 1.0\nelement vertex " +
                  std::to_string(vertex_count >= 0 ? vertex_count : V.rows()) +
                  "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                  std::to_string(face_count >= 0 ? face_count : (long long)F.size()) +
                  "\nproperty list uchar int vertex_indices\nend_header\n";
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    for (int k = 0; k < 3; ++k) {
      const float x = V(i, k);
      s.append(reinterpret_cast<const char*>(&x), 4);
    }
  for (const auto& f : F) {
    s += char(3);
    s.append(reinterpret_cast<const char*>(f.data()), 12);
  }
  return s;
}

Eigen::MatrixXf square() {
  Eigen::MatrixXf V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  return V;
}
const std::vector<std::array<int, 3>> square_faces = {{0, 1, 2}, {0, 2, 3}};

std::string valid_obj() { return "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\nf 1 3 4\n"; }
std::string valid_off() { return "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n"; }

std::string garbage(std::size_t n, std::uint64_t seed) {
  geomhair::rng random(seed);
  std::string s(n, '\0');
  for (auto& c : s) c = char(random.below(256));
  return s;
}

// True when `what` continues after `path` with ":<line>:" or " (byte offset <n>):".
bool located_after(const std::string& what, const std::string& path) {
  if (what.compare(0, path.size(), path) != 0) return false;
  std::string rest = what.substr(path.size());
  std::string prefix = rest.rfind(":", 0) == 0 ? ":" : " (byte offset ";
  if (rest.compare(0, prefix.size(), prefix) != 0) return false;
  std::size_t i = prefix.size(), digits = 0;
  while (i < rest.size() && std::isdigit(static_cast<unsigned char>(rest[i]))) ++i, ++digits;
  const std::string end = prefix == ":" ? ":" : "):";
  return digits > 0 && rest.compare(i, end.size(), end) == 0;
}

// Reads `content` as file `name`; requires a geomhair::error whose text names the file and a
// line (file:N) or byte offset, and contains `expected`.
void expect_failure(const std::string& name, const std::string& content, const std::string& expected) {
  // One directory per case: CTest runs the test cases in parallel.
  geomhair_test::temp_dir dir("robustness-" + name + "-" + std::to_string(std::hash<std::string>()(content)));
  const std::string path = dir / name;
  geomhair_test::write_text(path, content);
  geomhair::stopwatch clock;
  try {
    const auto m = geomhair::read_mesh(path);
    FAIL("no error for " << name << " (" << m.V.rows() << " vertices, " << m.F.rows() << " faces)");
  } catch (const geomhair::error& e) {
    const std::string what = e.what();
    CAPTURE(what);
    CHECK(what.find(path) == 0);
    CHECK(located_after(what, path));
    CHECK(what.find(expected) != std::string::npos);
  }
  CHECK(clock.seconds() < 1.0);
}

}  // namespace

// --- PLY, ascii ---
TEST_CASE("robustness: ply ascii truncated") {
  const std::string s = valid_ply_ascii();
  expect_failure("t.ply", s.substr(0, s.size() - 4), "end of file");
}
TEST_CASE("robustness: ply ascii count larger than the file") {
  std::string s = valid_ply_ascii();
  s.replace(s.find("vertex 4"), 8, "vertex 4000000000000");
  expect_failure("c.ply", s, "more than the rest of the file");
}
TEST_CASE("robustness: ply ascii index out of range") {
  std::string s = valid_ply_ascii();
  s.replace(s.find("3 0 2 3"), 7, "3 0 2 4");
  expect_failure("i.ply", s, "not an index");
  s = valid_ply_ascii();
  s.replace(s.find("3 0 2 3"), 7, "3 0 -2 3");
  expect_failure("n.ply", s, "not an index");
}
TEST_CASE("robustness: ply ascii NaN and infinite coordinates") {
  std::string s = valid_ply_ascii();
  s.replace(s.find("1 1 0"), 5, "1 nan 0");
  expect_failure("nan.ply", s, "not finite");
  s = valid_ply_ascii();
  s.replace(s.find("1 1 0"), 5, "1 -inf 0");
  expect_failure("inf.ply", s, "not finite");
}
TEST_CASE("robustness: ply ascii empty") { expect_failure("e.ply", "", "not a PLY file"); }
TEST_CASE("robustness: ply ascii garbage") {
  expect_failure("g.ply", garbage(5000, 1), "not a PLY file");
  expect_failure("g2.ply", "ply\n" + garbage(5000, 2), "");
  std::string s = valid_ply_ascii();
  s.replace(s.find("1 0 0"), 5, "1 x 0");
  expect_failure("word.ply", s, "not a number");
}

// --- PLY, binary ---
TEST_CASE("robustness: ply binary truncated") {
  const std::string s = binary_ply(square(), square_faces);
  expect_failure("t.ply", s.substr(0, s.size() - 5), "only 7 remain (truncated file or wrong length)");
  expect_failure("t2.ply", s.substr(0, s.size() - 40), "truncated file or wrong count");
  expect_failure("h.ply", s.substr(0, s.find("end_header")), "end_header");
}
TEST_CASE("robustness: ply binary counts larger than the file") {
  expect_failure("c.ply", binary_ply(square(), square_faces, 4000000000000000000LL), "truncated file or wrong count");
  expect_failure("f.ply", binary_ply(square(), square_faces, -1, 1LL << 40), "truncated file or wrong count");
  std::string s = binary_ply(square(), square_faces);
  s[s.size() - 13] = char(250);  // the last face claims 250 indices
  expect_failure("l.ply", s, "a list of 250 entries");
}
TEST_CASE("robustness: ply binary index out of range") {
  expect_failure("i.ply", binary_ply(square(), {{0, 1, 2}, {0, 2, 4}}), "not an index");
  expect_failure("n.ply", binary_ply(square(), {{0, 1, 2}, {-7, 2, 3}}), "not an index");
  expect_failure("big.ply", binary_ply(square(), {{0, 1, 2}, {2147483647, 2, 3}}), "not an index");
}
TEST_CASE("robustness: ply binary NaN and infinite coordinates") {
  Eigen::MatrixXf V = square();
  V(2, 1) = std::numeric_limits<float>::quiet_NaN();
  expect_failure("nan.ply", binary_ply(V, square_faces), "not finite");
  V(2, 1) = std::numeric_limits<float>::infinity();
  expect_failure("inf.ply", binary_ply(V, square_faces), "not finite");
}
TEST_CASE("robustness: ply binary empty body and header-only files") {
  expect_failure("e.ply", "", "not a PLY file");
  expect_failure("p.ply", "ply\n", "end_header");
  expect_failure(
      "b.ply", binary_ply(square(), square_faces).substr(0, binary_ply(square(), square_faces).find("end_header") + 11),
      "truncated file or wrong count");
}
TEST_CASE("robustness: ply binary garbage") {
  const std::string s = binary_ply(square(), square_faces);
  const std::size_t body = s.find("end_header\n") + 11;
  // Garbage body: random bytes where the records should be. Any geomhair::error is fine; it
  // must not crash or produce a mesh with bad indices.
  for (std::uint64_t seed = 0; seed < 50; ++seed) {
    const std::string broken = s.substr(0, body) + garbage(s.size() - body - 1, seed);
    geomhair_test::temp_dir dir("robustness_garbage");
    geomhair_test::write_text(dir / "g.ply", broken);
    try {
      const auto m = geomhair::read_mesh(dir / "g.ply");
      CHECK(m.V.allFinite());
      if (m.F.size()) CHECK((m.F.minCoeff() >= 0 && m.F.maxCoeff() < m.V.rows()));
    } catch (const geomhair::error& e) {
      CHECK(std::string(e.what()).find("byte offset") != std::string::npos);
    }
  }
  expect_failure("fmt.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n", "unknown PLY format");
  expect_failure("type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n",
                 "unknown property type");
  expect_failure("prop.ply", "ply\nformat ascii 1.0\nproperty float x\nend_header\n", "before any 'element'");
  expect_failure("flist.ply", "ply\nformat ascii 1.0\nelement face 1\nproperty list float int v\nend_header\n",
                 "length type");
}

// --- OBJ ---
TEST_CASE("robustness: obj truncated") {
  const std::string s = valid_obj();
  expect_failure("t.obj", s.substr(0, s.size() - 4), "at least 3 corners");
  expect_failure("v.obj", "v 0 0 0\nv 1 0", "missing z coordinate");
}
TEST_CASE("robustness: obj counts (OBJ has none): a face longer than the vertex list") {
  // OBJ declares no counts; the nearest failure is a face that refers past every vertex.
  expect_failure("c.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 4 5 6 7 8 9 10\n", "does not exist");
}
TEST_CASE("robustness: obj index out of range") {
  expect_failure("i.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "does not exist");
  expect_failure("z.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "index 0");
  expect_failure("n.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n", "before the first");
  expect_failure("t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n", "does not exist");
  expect_failure("h.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999\n", "too large");
}
TEST_CASE("robustness: obj NaN and infinite coordinates") {
  expect_failure("nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", "not finite");
  expect_failure("inf.obj", "v 0 0 0\nv 1 0 inf\nv 0 1 0\nf 1 2 3\n", "not finite");
  expect_failure("word.obj", "v 0 0 0\nv 1 zero 0\nv 0 1 0\nf 1 2 3\n", "not a number");
}
TEST_CASE("robustness: obj empty") {
  expect_failure("e.obj", "", "empty file");
  expect_failure("c.obj", "# only a comment\n\n", "no vertices");
}
TEST_CASE("robustness: obj garbage") {
  expect_failure("g.obj", garbage(5000, 3), "");
  expect_failure("b.obj", "v 0 0 0\n\x01\x02\x03 binary\n", "binary data");
  expect_failure("k.obj", "v 0 0 0\n\xff\xfe junk\n", "unexpected statement");
}

// --- OFF ---
TEST_CASE("robustness: off truncated") {
  const std::string s = valid_off();
  expect_failure("t.off", s.substr(0, s.size() - 8), "file ends after 1 of 2 faces");
  expect_failure("v.off", "OFF\n4 2 0\n0.000 0.000 0.000\n1.000 0.000 0.000\n", "file ends after 2 of 4 vertices");
  expect_failure("f.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n", "fewer corners");
}
TEST_CASE("robustness: off counts larger than the file") {
  expect_failure("c.off", "OFF\n400000000000 2 0\n0 0 0\n", "larger than the file");
  expect_failure("f.off", "OFF\n3 100000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "larger than the file");
  expect_failure("n.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2000000000 0 1 2\n", "fewer corners");
  expect_failure("m.off", "OFF\n-3 1 0\n", "not a non-negative integer");
}
TEST_CASE("robustness: off index out of range") {
  expect_failure("i.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "references vertex 3");
  expect_failure("n.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", "references vertex -1");
}
TEST_CASE("robustness: off NaN and infinite coordinates") {
  expect_failure("nan.off", "OFF\n3 1 0\n0 0 0\n1 NaN 0\n0 1 0\n3 0 1 2\n", "non-finite");
  expect_failure("inf.off", "OFF\n3 1 0\n0 0 0\n1 0 -inf\n0 1 0\n3 0 1 2\n", "non-finite");
}
TEST_CASE("robustness: off empty") {
  expect_failure("e.off", "", "empty file");
  expect_failure("h.off", "OFF\n", "no counts");
}
TEST_CASE("robustness: off garbage") {
  expect_failure("g.off", garbage(5000, 4), "");
  expect_failure("x.off", "PLY\n3 1 0\n", "not an OFF file");
}

TEST_CASE("robustness: random mutations of valid files raise geomhair::error or read correctly") {
  geomhair_test::temp_dir dir("mutations");
  const auto ico = geomhair::icosphere(1);
  geomhair::write_mesh(dir / "ico.ply", ico.V, ico.F);
  geomhair::mesh_arrays with_uv;
  with_uv.V = ico.V;
  with_uv.F = ico.F;
  with_uv.UV = ico.V.leftCols(2);
  geomhair::write_obj(dir / "ico.obj", with_uv);
  geomhair::write_mesh(dir / "ico.off", ico.V, ico.F);
  geomhair::ply_mesh_write_options ascii;
  ascii.format = geomhair::ply_format::ascii;
  geomhair::write_ply_mesh(dir / "ascii.ply", with_uv, ascii);
  geomhair::rng random(11);
  std::size_t errors = 0, reads = 0;
  for (const char* name : {"ico.ply", "ico.obj", "ico.off", "ascii.ply"}) {
    const std::string original = geomhair_test::read_text(dir / name);
    const std::string ext = std::string(name).substr(std::string(name).find('.'));
    for (int trial = 0; trial < 150; ++trial) {
      std::string s = original;
      const int edits = 1 + int(random.below(4));
      for (int e = 0; e < edits; ++e) {
        const std::size_t at = std::size_t(random.below(s.size()));
        switch (random.below(4)) {
          case 0:
            s[at] = char(random.below(256));
            break;
          case 1:
            s[at] = "0123456789-. e\n/"[random.below(16)];
            break;
          case 2:
            s.resize(at);
            break;
          default:
            s.insert(at, 1, char(random.below(256)));
            break;
        }
        if (s.empty()) break;
      }
      const std::string path = dir / ("mutant" + ext);
      geomhair_test::write_text(path, s);
      try {
        const auto m = geomhair::read_mesh(path);
        ++reads;
        CHECK(m.V.allFinite());
        if (m.F.size()) CHECK((m.F.minCoeff() >= 0 && m.F.maxCoeff() < m.V.rows()));
        const geomhair::HalfedgeMesh hm(m.V, m.F);  // whatever was read builds a valid mesh
        CHECK(hm.num_faces() <= std::size_t(m.F.rows()));
      } catch (const geomhair::error& e) {
        ++errors;
        CHECK(std::string(e.what()).find(path) == 0);
      }
    }
  }
  CHECK(errors > 100);
  CHECK(reads > 20);
}
