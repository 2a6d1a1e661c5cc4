#include <geomhair/strands/hair_map.hpp>
#include <geomhair/strands/head_proxy.hpp>
#include <geomhair/strands/scalp.hpp>

#include <geomhair/core/random.hpp>
#include <geomhair/mesh/halfedge_mesh.hpp>
#include <geomhair/mesh/primitives.hpp>

#include "geomhair_test.hpp"
#include "strand_test_support.hpp"

TEST_CASE("head proxy: inside tests, pushing out, and a closed mesh") {
  const geomhair::head_proxy head;
  CHECK(head.inside(head.center));
  CHECK(head.inside(Eigen::Vector3d(0, -0.15, -0.025)));  // in the neck
  CHECK(!head.inside(Eigen::Vector3d(0, 0.2, 0)));
  CHECK(head.signed_distance(head.center + Eigen::Vector3d(head.radii.x(), 0, 0)) == doctest::Approx(0).epsilon(1e-12));
  CHECK(head.signed_distance(Eigen::Vector3d(0, 0.105, 0)) == doctest::Approx(0.01).epsilon(0.05));
  geomhair::rng r(3);
  int still_inside = 0, moved_outside = 0;
  for (int i = 0; i < 5000; ++i) {
    const Eigen::Vector3d p(r.uniform(-0.12, 0.12), r.uniform(-0.3, 0.12), r.uniform(-0.12, 0.12));
    const Eigen::Vector3d q = head.push_outside(p, 0.002);
    still_inside += head.inside(q, 0.002 * 0.999);
    moved_outside += !head.inside(p, 0.002) && q != p;
  }
  CHECK(still_inside == 0);
  CHECK(moved_outside == 0);
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  head.mesh(V, F, 0.006);
  const geomhair::HalfedgeMesh mesh(V, F);
  CHECK(mesh.repairs().total() == 0);
  CHECK(mesh.num_border_halfedges() == 0);
  CHECK(V.col(0).maxCoeff() == doctest::Approx(head.radii.x()).epsilon(0.05));
}

TEST_CASE("scalp: points on the ellipsoid, orthonormal right-handed frames along +x") {
  const geomhair::ellipsoid_scalp scalp;
  for (double u : {0.0, 0.1, 0.5, 0.77, 1.0})
    for (double v : {0.0, 0.3, 0.5, 0.9, 1.0}) {
      const geomhair::root_frame f = scalp.frame(u, v);
      CHECK(scalp.head().ellipsoid_level(f.root) == doctest::Approx(1.0).epsilon(1e-9));
      CHECK(f.t.norm() == doctest::Approx(1.0));
      CHECK(std::abs(f.t.dot(f.n)) < 1e-9);
      CHECK((f.t.cross(f.b) - f.n).norm() < 1e-9);
      CHECK(f.t.x() > 0.3);  // +u runs from the left ear side to the right
      CHECK(f.n.dot(f.root - scalp.head().center) > 0);
    }
  // v runs from the forehead (front, +z) over the top to the nape (back, low).
  CHECK(scalp.at(0.5, 0.0).position.z() > 0.07);
  CHECK(scalp.at(0.5, 0.35).position.y() > 0.09);
  CHECK(scalp.at(0.5, 1.0).position.z() < -0.04);
  CHECK(scalp.at(0.5, 1.0).position.y() < -0.05);
  CHECK(scalp.at(0.0, 0.5).position.x() < -0.06);
  // Plausible scalp area for an adult (about 0.05 m^2 with the nape).
  CHECK(scalp.area() > 0.04);
  CHECK(scalp.area() < 0.07);
}

TEST_CASE("scalp: texels of a hair map all cover the same area") {
  const geomhair::ellipsoid_scalp scalp;
  const int n = 48;
  double lo = 1e9, hi = 0, total = 0;
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      // Area of the texel from a 4 x 4 subdivision into small quads.
      double a = 0;
      const int k = 4;
      for (int y = 0; y < k; ++y)
        for (int x = 0; x < k; ++x) {
          const double u0 = (c + double(x) / k) / n, u1 = (c + double(x + 1) / k) / n;
          const double v0 = (r + double(y) / k) / n, v1 = (r + double(y + 1) / k) / n;
          const Eigen::Vector3d p00 = scalp.at(u0, v0).position, p10 = scalp.at(u1, v0).position;
          const Eigen::Vector3d p01 = scalp.at(u0, v1).position, p11 = scalp.at(u1, v1).position;
          a += 0.5 * ((p10 - p00).cross(p01 - p00).norm() + (p10 - p11).cross(p01 - p11).norm());
        }
      lo = std::min(lo, a);
      hi = std::max(hi, a);
      total += a;
    }
  MESSAGE("texel area ratio max/min = " << hi / lo);
  CHECK(hi / lo < 1.03);
  CHECK(total == doctest::Approx(scalp.area()).epsilon(0.01));
}

TEST_CASE("hair map: from the ellipsoid scalp and from a mesh with UVs, npz for numpy") {
  const geomhair::ellipsoid_scalp scalp;
  geomhair::hair_map map = geomhair::make_hair_map(scalp, 16);
  CHECK(map.valid_count() == 256);
  const geomhair::root_frame f = map.frame(map.texel(3, 5));
  const geomhair::root_frame g = scalp.frame(3.5 / 16, 5.5 / 16);
  CHECK((f.root - g.root).norm() < 1e-12);
  CHECK((f.t - g.t).norm() < 1e-12);
  // A flat patch z = 0 over [0, 2] x [0, 1] with UV = (x / 2, y): t = +x, n = +z, roots on it.
  const auto grid = geomhair::height_field_grid([](double, double) { return 0.0; }, 5, 5, 0, 2, 0, 1);
  Eigen::MatrixXd UV(grid.V.rows(), 2);
  UV.col(0) = grid.V.col(0) / 2;
  UV.col(1) = grid.V.col(1);
  geomhair::hair_map flat = geomhair::make_hair_map(grid.V, grid.F, UV, 8);
  CHECK(flat.valid_count() == 64);
  const geomhair::root_frame h = flat.frame(flat.texel(2, 6));
  CHECK((h.root - Eigen::Vector3d(2 * 2.5 / 8, 6.5 / 8, 0)).norm() < 1e-12);
  CHECK((h.t - Eigen::Vector3d::UnitX()).norm() < 1e-12);
  CHECK((h.n - Eigen::Vector3d::UnitZ()).norm() < 1e-12);
  // Strands attach by root UV; the npz holds them in texel frames.
  geomhair::strand_set s = strands_test::uniform_set(2, 3);
  s.root_uv.resize(2, 2);
  s.root_uv << 0.2, 0.3, 0.9, 0.95;
  geomhair::attach_strands(map, s);
  CHECK(map.strand[map.texel(3, 4)] == 0);
  CHECK(map.strand[map.texel(14, 15)] == 1);
  STRANDS_REQUIRE_NUMPY();
  geomhair_test::temp_dir dir("strands_hair_map");
  geomhair::write_hair_map(dir / "map.npz", map);
  std::string out;
  std::string code = "import numpy as np; d = np.load('";
  code += dir / "map.npz";
  code +=
      "'); print(d['valid'].sum(), d['roots'].shape, d['frames'].shape, d['strands'].shape, "
      "d['has_strand'].sum(), abs(np.linalg.norm(d['frames'], axis=3) - 1).max() < 1e-6)";
  CHECK(strands_test::run_python(code, &out) == 0);
  CHECK(out.find("256 (16, 16, 3) (16, 16, 3, 3) (16, 16, 3, 3) 2 True") != std::string::npos);
}
