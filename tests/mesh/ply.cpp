#include <geomhair/core/random.hpp>
#include <geomhair/mesh/halfedge_mesh.hpp>
#include <geomhair/mesh/oriented_points_ply.hpp>
#include <geomhair/mesh/ply.hpp>
#include <geomhair/mesh/ply_mesh.hpp>
#include <geomhair/mesh/primitives.hpp>

#include "geomhair_test.hpp"

using geomhair::ply_data;
using geomhair::ply_element;
using geomhair::ply_format;
using geomhair::ply_type;

namespace {

// An element with one scalar of every type and two lists of different lengths per item.
ply_data every_type(std::size_t n, bool uniform_lists) {
  ply_data ply;
  ply.comments = {"every PLY type", "second comment"};
  ply.obj_info = {"geomhair test"};
  ply_element& e = ply.add_element("thing", n);
  std::vector<double> base(n);
  for (std::size_t i = 0; i < n; ++i) base[i] = double(i % 100);
  e.add_scalar("a", ply_type::int8, std::vector<std::int8_t>(n, -5));
  e.add_scalar("b", ply_type::uint8, base);
  e.add_scalar("c", ply_type::int16, std::vector<double>(n, -30000));
  e.add_scalar("d", ply_type::uint16, std::vector<double>(n, 65535));
  e.add_scalar("e", ply_type::int32, std::vector<double>(n, -2147483648.0));
  e.add_scalar("f", ply_type::uint32, std::vector<double>(n, 4294967295.0));
  std::vector<float> fl(n);
  std::vector<double> db(n);
  for (std::size_t i = 0; i < n; ++i) {
    fl[i] = 0.1f * float(i) - 3.25f;
    db[i] = 1.0 / 3.0 + double(i) * 1e-7;
  }
  e.add_scalar("g", fl);
  e.add_scalar("h", db);
  std::vector<std::uint64_t> offsets(n + 1, 0);
  std::vector<int> values;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t len = uniform_lists ? 3 : i % 5;
    for (std::size_t k = 0; k < len; ++k) values.push_back(int(i * 7 + k) - 20);
    offsets[i + 1] = values.size();
  }
  e.add_list("list_int", ply_type::uint8, ply_type::int32, offsets, values);
  std::vector<double> reals;
  for (int v : values) reals.push_back(v * 0.5);
  e.add_list("list_double", ply_type::uint16, ply_type::float64, offsets, reals);
  ply.add_element("empty", 0).add_scalar("x", std::vector<float>{});
  ply_element& tail = ply.add_element("tail", 2);
  tail.add_scalar("v", std::vector<double>{1.5, -2.5});
  return ply;
}

void check_same(const ply_data& a, const ply_data& b) {
  REQUIRE(a.elements.size() == b.elements.size());
  CHECK(a.comments == b.comments);
  CHECK(a.obj_info == b.obj_info);
  for (std::size_t e = 0; e < a.elements.size(); ++e) {
    const auto &x = a.elements[e], &y = b.elements[e];
    CHECK(x.name == y.name);
    CHECK(x.count == y.count);
    REQUIRE(x.properties.size() == y.properties.size());
    for (std::size_t p = 0; p < x.properties.size(); ++p) {
      CAPTURE(x.properties[p].name);
      CHECK(x.properties[p].name == y.properties[p].name);
      CHECK(x.properties[p].type == y.properties[p].type);
      CHECK(x.properties[p].is_list == y.properties[p].is_list);
      CHECK(x.properties[p].data == y.properties[p].data);
      CHECK(x.properties[p].offsets == y.properties[p].offsets);
    }
  }
}

}  // namespace

TEST_CASE("ply: every type round-trips through ascii, little and big endian") {
  for (const bool uniform : {true, false}) {
    const ply_data ply = every_type(57, uniform);
    for (const auto format : {ply_format::ascii, ply_format::binary_little_endian, ply_format::binary_big_endian}) {
      CAPTURE(int(format));
      CAPTURE(uniform);
      const std::string bytes = geomhair::ply_bytes(ply, format);
      const ply_data back = geomhair::parse_ply(bytes, "mem.ply");
      CHECK(back.format == format);
      check_same(ply, back);
    }
  }
  const ply_data ply = every_type(4, false);
  const auto& e = ply.require("thing");
  CHECK(e.require("a").value<int>(0) == -5);
  CHECK(e.require("d").values<int>()[3] == 65535);
  CHECK(e.require("list_int").list_size(3) == 3);
  CHECK(e.require("list_int").values<int>().size() == 0 + 1 + 2 + 3);
  CHECK(e.columns({"g", "b"})(2, 0) == doctest::Approx(0.2 - 3.25));
  CHECK_THROWS_AS(e.columns({"nope"}), geomhair::error);
  CHECK_THROWS_AS(e.columns({"list_int"}), geomhair::error);
  // Values that do not fit their type are refused when writing.
  ply_data bad;
  CHECK_THROWS_AS(bad.add_element("x", 1).add_scalar("v", ply_type::uint8, std::vector<double>{256}), geomhair::error);
  CHECK_THROWS_AS(bad.add_element("y", 1).add_scalar("v", ply_type::int32, std::vector<double>{0.5}), geomhair::error);
  CHECK_THROWS_AS(bad.add_element("z", 2).add_scalar("v", std::vector<double>{0.5}), geomhair::error);
}

TEST_CASE("ply: header variants: CRLF, sized type names, comments, unknown elements kept") {
  const std::string text =
      "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nelement vertex 2\r\nproperty float32 x\r\n"
      "property float32 y\r\nproperty float32 z\r\nproperty uint8 red\r\nelement weird 1\r\nproperty list int8 uint32 "
      "ids\r\n"
      "end_header\r\n0 1 2 255\r\n3.5 -4 5e1 0\r\n2 7 8\r\n";
  const ply_data ply = geomhair::parse_ply(text, "crlf.ply");
  CHECK(ply.comments == std::vector<std::string>{"made by hand"});
  const Eigen::MatrixXd V = ply.require("vertex").columns({"x", "y", "z"});
  CHECK(V(1, 2) == 50.0);
  CHECK(ply.require("vertex").require("red").value<int>(0) == 255);
  CHECK(ply.require("weird").require("ids").values<int>() == std::vector<int>{7, 8});
  CHECK(ply.require("weird").require("ids").count_type == ply_type::int8);
}

TEST_CASE("ply: index and finiteness checks name the byte offset") {
  ply_data ply;
  Eigen::MatrixXd V(3, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  ply.add_element("vertex", 3).add_columns({"x", "y", "z"}, ply_type::float32, V);
  Eigen::MatrixXi F(1, 3);
  F << 0, 1, 3;
  ply.add_element("face", 1).add_list("vertex_indices", ply_type::uint8, ply_type::int32, F);
  const std::string bytes = geomhair::ply_bytes(ply);
  try {
    geomhair::parse_ply(bytes, "bad.ply", geomhair::ply_mesh_read_options());
    FAIL("expected an error");
  } catch (const geomhair::error& e) {
    const std::size_t body = bytes.find("end_header\n") + 11;
    const std::size_t offset = body + 3 * 12 + 1 + 8;  // vertices, the list length, two indices
    CHECK(std::string(e.what()).find("bad.ply (byte offset " + std::to_string(offset) + ")") != std::string::npos);
    CHECK(std::string(e.what()).find("vertex_indices") != std::string::npos);
  }
  CHECK_NOTHROW(geomhair::parse_ply(bytes, "fine-without-checks.ply"));
}

TEST_CASE("ply: meshes round-trip, polygons kept, UV names recognised") {
  geomhair_test::temp_dir dir("ply_mesh");
  const auto ico = geomhair::icosphere(2);
  geomhair::mesh_arrays m;
  m.V = ico.V;
  m.F = ico.F;
  m.UV = ico.V.leftCols(2);
  m.N = ico.V;
  for (const auto format : {ply_format::ascii, ply_format::binary_little_endian, ply_format::binary_big_endian}) {
    geomhair::ply_mesh_write_options options;
    options.format = format;
    options.double_precision = true;
    geomhair::write_ply_mesh(dir / "ico.ply", m, options);
    const auto back = geomhair::read_ply_mesh(dir / "ico.ply");
    CHECK(back.V == m.V);
    CHECK(back.F == m.F);
    CHECK(back.UV == m.UV);
    CHECK(back.N == m.N);
  }
  geomhair::write_ply_mesh(dir / "float.ply", m.V, m.F);
  const auto single = geomhair::read_ply_mesh(dir / "float.ply");
  CHECK((single.V - m.V).cwiseAbs().maxCoeff() < 1e-6);
  CHECK(!single.has_uv());
  // Quads and a pentagon, with texture_u/texture_v names and an unknown face property.
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 6\nproperty double x\nproperty double y\nproperty double z\n"
      "property float texture_u\nproperty float texture_v\nproperty uchar alpha\n"
      "element face 2\nproperty list uchar uint vertex_index\nproperty int flags\nend_header\n"
      "0 0 0 0 0 9\n1 0 0 1 0 9\n1 1 0 1 1 9\n0 1 0 0 1 9\n2 0 0 0.5 0.5 9\n2 1 0 0.25 0.75 9\n"
      "4 0 1 2 3 7\n4 1 4 5 2 8\n";
  geomhair_test::write_text(dir / "quads.ply", text);
  const auto quads = geomhair::read_ply_mesh(dir / "quads.ply");
  CHECK(quads.polygons.size() == 2);
  CHECK(quads.F.rows() == 4);
  CHECK(quads.face_origin == std::vector<int>{0, 0, 1, 1});
  CHECK(quads.UV(5, 1) == doctest::Approx(0.75));
  const geomhair::HalfedgeMesh hm(quads.V, quads.polygons);
  CHECK(hm.repairs().polygons_triangulated == 2);
}

TEST_CASE("ply: Bangs_head.ply gives 3943 vertices, 7694 faces and its UVs") {
  GEOMHAIR_REQUIRE_SHARED_DATA();
  const std::string path = geomhair_test::shared_data("hairutil/Bangs_head.ply");
  const auto m = geomhair::read_ply_mesh(path);
  CHECK(m.V.rows() == 3943);
  CHECK(m.F.rows() == 7694);
  REQUIRE(m.has_uv());
  CHECK(m.UV.minCoeff() >= 0.0);
  CHECK(m.UV.maxCoeff() <= 1.0);
  CHECK(m.UV.col(0).maxCoeff() - m.UV.col(0).minCoeff() > 0.5);  // UVs spread over the atlas, not constant
  const geomhair::ply_data raw = geomhair::read_ply(path);
  CHECK(raw.require("vertex").require("s").type == ply_type::float64);
  CHECK(raw.require("vertex").require("x").type == ply_type::float32);
  const geomhair::HalfedgeMesh hm(m.V, m.F);
  CHECK(hm.num_faces() == 7694);
  MESSAGE("Bangs_head repairs: " << hm.repairs().to_json().dump(-1));
  // A peer: numpy reads the same binary layout.
  GEOMHAIR_REQUIRE_PYTHON("numpy");
  std::string out;
  const std::string script = geomhair_test::source_dir() + "/tests/mesh/ply_peer.py";
  REQUIRE(geomhair_test::run("'" + geomhair_test::python() + "' '" + script + "' '" + path + "'", &out) == 0);
  std::istringstream in(out);
  double sx, sy, sz, ss, st, sf;
  in >> sx >> sy >> sz >> ss >> st >> sf;
  CHECK(m.V.col(0).sum() == doctest::Approx(sx).epsilon(1e-12));
  CHECK(m.V.col(1).sum() == doctest::Approx(sy).epsilon(1e-12));
  CHECK(m.V.col(2).sum() == doctest::Approx(sz).epsilon(1e-12));
  CHECK(m.UV.col(0).sum() == doctest::Approx(ss).epsilon(1e-12));
  CHECK(m.UV.col(1).sum() == doctest::Approx(st).epsilon(1e-12));
  CHECK(double(m.F.cast<long long>().sum()) == sf);
}

TEST_CASE("ply: hairutil strand files read the same from ascii and binary") {
  GEOMHAIR_REQUIRE_SHARED_DATA();
  const auto a = geomhair::read_ply(geomhair_test::shared_data("hairutil/Bangs_100_ascii.ply"));
  const auto b = geomhair::read_ply(geomhair_test::shared_data("hairutil/Bangs_100_binary.ply"));
  const Eigen::MatrixXd pa = a.require("vertex").columns({"x", "y", "z"});
  const Eigen::MatrixXd pb = b.require("vertex").columns({"x", "y", "z"});
  CHECK(pa.rows() == 1165);
  CHECK((pa - pb).cwiseAbs().maxCoeff() < 1e-5);
  const auto segs = b.require("strand").require("nsegs").values<int>();
  CHECK(segs.size() == 100);
  long points = 0;
  for (int s : segs) points += s + 1;
  CHECK(points == 1165);
  CHECK(a.require("strand").require("nsegs").values<int>() == segs);
}

TEST_CASE("ply: oriented points round-trip") {
  geomhair_test::temp_dir dir("oriented_ply");
  geomhair::oriented_points p;
  const int n = 50;
  p.positions = Eigen::MatrixXd::Random(n, 3);
  const Eigen::MatrixXd raw = Eigen::MatrixXd::Random(n, 3);  // Random() is re-drawn on each evaluation
  p.directions = raw.rowwise().normalized();
  p.weights = (Eigen::VectorXd::Random(n).array() * 0.5 + 0.5).matrix();
  for (int i = 0; i < n; ++i) p.line_ids.push_back(i / 7 - 1);
  geomhair::oriented_points_ply_options options;
  options.double_precision = true;
  geomhair::write_oriented_points_ply(dir / "p.ply", p, options);
  const auto q = geomhair::read_oriented_points_ply(dir / "p.ply");
  CHECK(q.positions == p.positions);
  CHECK((q.directions - p.directions).cwiseAbs().maxCoeff() < 1e-15);
  CHECK((q.weights - p.weights).cwiseAbs().maxCoeff() < 1e-7);  // weights are float
  CHECK(q.line_ids == p.line_ids);
  const auto header = geomhair_test::read_text(dir / "p.ply").substr(0, 300);
  CHECK(header.find("property double nx") != std::string::npos);
  CHECK(header.find("property int line") != std::string::npos);
  // A plain point cloud with normals (no weight, no line).
  geomhair_test::write_text(dir / "plain.ply",
                            "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                            "property float z\nproperty float nx\nproperty float ny\nproperty float nz\nend_header\n"
                            "1 2 3 0 0 2\n");
  const auto plain = geomhair::read_oriented_points_ply(dir / "plain.ply");
  CHECK(plain.directions(0, 2) == 1.0);
  CHECK(plain.weights[0] == 1.0);
  CHECK(plain.line_ids[0] == -1);
}
