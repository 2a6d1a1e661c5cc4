// MakeHuman .mhclo fitting: barycentric weights of body vertices plus offsets scaled by the
// body's size against the reference body's.

#include "geomhair_test.hpp"

#include <filesystem>
#include <sstream>

#include <geomhair/core/file_io.hpp>
#include <geomhair/mesh/mhclo.hpp>

TEST_CASE("mhclo: parse and fit, offsets scaled per axis by the scale references") {
  const std::string text =
      "# a comment\n"
      "name test\nobj_file test.obj\n"
      "x_scale 0 1 2.0\ny_scale 0 2 1.0\nz_scale 0 3 0.5\n"
      "z_depth 50\nverts 0\n"
      "0 1 2 0.5 0.25 0.25 1.0 0.0 0.0\n"
      "3\n"
      "1 2 3 0.2 0.3 0.5 0.0 1.0 2.0\n"
      "material test.mhmat\n";
  const geomhair::mhclo_fit m = geomhair::parse_mhclo(text, "test.mhclo");
  CHECK(m.obj_file == "test.obj");
  REQUIRE(m.body_vertices.rows() == 3);
  Eigen::MatrixXd body(4, 3);
  body << 0, 0, 0, 4, 0, 0, 0, 3, 0, 0, 0, 1;  // x: 4 (file 2) -> 2; y: 3 (file 1) -> 3; z: 1 (file 0.5) -> 2
  const Eigen::MatrixXd V = geomhair::fit_mhclo(m, body);
  CHECK((V.row(0) - Eigen::RowVector3d(0.5 * 0 + 0.25 * 4 + 2 * 1.0, 0.25 * 3, 0)).norm() < 1e-12);
  CHECK((V.row(1) - body.row(3)).norm() < 1e-12);
  CHECK((V.row(2) - Eigen::RowVector3d(0.2 * 4, 0.3 * 3 + 3 * 1.0, 0.5 * 1 + 2 * 2.0)).norm() < 1e-12);
  // A body with too few vertices, a malformed row: errors naming the problem.
  CHECK_THROWS_WITH_AS(geomhair::fit_mhclo(m, body.topRows(2)), doctest::Contains("body vertex"), geomhair::error);
  CHECK_THROWS_WITH_AS(geomhair::parse_mhclo("verts 0\n1 2 3 0.5\n", "bad.mhclo"), doctest::Contains("9 numbers"),
                       geomhair::error);
}

TEST_CASE("mhclo: a MakeHuman hair fitted on its base body lies where its OBJ puts it (short04)") {
  const std::string dir = geomhair_test::shared_data("real/makehuman/");
  if (!std::filesystem::exists(dir + "short04.mhclo")) GEOMHAIR_SKIP("no ../shared/data/real/makehuman");
  const geomhair::mhclo_fit m = geomhair::read_mhclo(dir + "short04.mhclo");
  // The base body's vertices (the fit reads only `v` lines).
  Eigen::MatrixXd body;
  {
    std::vector<Eigen::Vector3d> v;
    std::istringstream in(geomhair::read_file(dir + "base_hm08.obj"));
    std::string line;
    while (std::getline(in, line))
      if (line.rfind("v ", 0) == 0) {
        std::istringstream ls(line.substr(2));
        Eigen::Vector3d p;
        ls >> p.x() >> p.y() >> p.z();
        v.push_back(p);
      }
    body.resize(Eigen::Index(v.size()), 3);
    for (std::size_t i = 0; i < v.size(); ++i) body.row(Eigen::Index(i)) = v[i].transpose();
  }
  const Eigen::MatrixXd V = geomhair::fit_mhclo(m, body);
  std::vector<double> first;
  std::istringstream in(geomhair::read_file(dir + "short04.obj"));
  std::string line;
  Eigen::Index i = 0;
  double worst = 0;
  while (std::getline(in, line))
    if (line.rfind("v ", 0) == 0) {
      std::istringstream ls(line.substr(2));
      Eigen::RowVector3d p;
      ls >> p.x() >> p.y() >> p.z();
      REQUIRE(i < V.rows());
      worst = std::max(worst, (V.row(i) - p).norm());
      ++i;
    }
  CHECK(i == V.rows());
  CHECK(worst < 1e-3);  // decimetres: 0.1 mm
}
