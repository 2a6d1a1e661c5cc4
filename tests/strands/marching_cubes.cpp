#include <geomhair/strands/marching_cubes.hpp>

#include <Eigen/Geometry>
#include <geomhair/core/random.hpp>
#include <geomhair/mesh/halfedge_mesh.hpp>

#include "geomhair_test.hpp"

namespace {
double signed_volume(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  double v = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)).transpose(), b = V.row(F(f, 1)).transpose(),
                          c = V.row(F(f, 2)).transpose();
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}
// A closed oriented manifold: nothing to repair, no border.
void check_closed_manifold(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, int euler) {
  const geomhair::HalfedgeMesh mesh(V, F);
  CHECK(mesh.repairs().total() == 0);
  CHECK(mesh.num_border_halfedges() == 0);
  CHECK(mesh.num_faces() == std::size_t(F.rows()));
  if (euler != 999) CHECK(long(mesh.num_vertices()) - long(mesh.num_edges()) + long(mesh.num_faces()) == euler);
}
}  // namespace

TEST_CASE("marching cubes: a sphere is a closed genus-0 manifold with the right volume, facing out") {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  const double r = 0.8;
  geomhair::marching_cubes([&](const Eigen::Vector3d& p) { return r - p.norm(); }, Eigen::Vector3d::Constant(-1),
                           Eigen::Vector3d::Constant(1), 0.05, V, F);
  REQUIRE(F.rows() > 1000);
  check_closed_manifold(V, F, 2);
  CHECK(signed_volume(V, F) == doctest::Approx(4.0 / 3.0 * 3.14159265358979 * r * r * r).epsilon(0.01));
  double worst = 0;
  for (Eigen::Index i = 0; i < V.rows(); ++i) worst = std::max(worst, std::abs(V.row(i).norm() - r));
  CHECK(worst < 0.01);
}

TEST_CASE("marching cubes: a torus has genus 1, two spheres two components") {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  geomhair::marching_cubes(
      [](const Eigen::Vector3d& p) {
        const double q = std::hypot(p.x(), p.y()) - 0.6;
        return 0.25 - std::hypot(q, p.z());
      },
      Eigen::Vector3d(-1, -1, -0.4), Eigen::Vector3d(1, 1, 0.4), 0.04, V, F);
  check_closed_manifold(V, F, 0);
  geomhair::marching_cubes(
      [](const Eigen::Vector3d& p) {
        return std::max(0.3 - (p - Eigen::Vector3d(-0.5, 0, 0)).norm(), 0.3 - (p - Eigen::Vector3d(0.5, 0, 0)).norm());
      },
      Eigen::Vector3d(-1, -0.5, -0.5), Eigen::Vector3d(1, 0.5, 0.5), 0.05, V, F);
  check_closed_manifold(V, F, 4);
}

TEST_CASE("marching cubes: random fields with many ambiguous faces stay closed manifolds") {
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    geomhair::sparse_grid grid(Eigen::Vector3d::Zero(), 1.0, [](const Eigen::Vector3d&) { return -1.0f; });
    geomhair::rng r(seed);
    for (int b = 0; b < 3; ++b) {
      float* v = grid.allocate(b, b % 2, 0, true, 0);
      for (int i = 0; i < 512; ++i) v[i] = float(r.uniform(-1, 1));
    }
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    geomhair::marching_cubes(grid, {}, V, F);
    REQUIRE(F.rows() > 100);
    check_closed_manifold(V, F, 999);
    CHECK(signed_volume(V, F) > 0);
  }
}

TEST_CASE("marching cubes: sparse blocks with a background close against it") {
  // A half-space background (inside below z = 3.5) and an allocated block with a bump.
  geomhair::sparse_grid grid(Eigen::Vector3d::Zero(), 1.0,
                             [](const Eigen::Vector3d& p) { return float(3.5 - p.z()) * (p.x() < 20 ? 1.0f : 1.0f); });
  float* v = grid.allocate(0, 0, 0);
  v[(5 * 8 + 4) * 8 + 4] = 1.0f;  // corner (4, 4, 5) inside: a bump above the plane
  CHECK(grid.at(4, 4, 5) == 1.0f);
  CHECK(grid.at(100, 4, 5) == -1.5f);
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  geomhair::marching_cubes(grid, {}, V, F);
  // Only the visited region has a surface, so the result is a patch with a border;
  // it must still be a clean manifold.
  const geomhair::HalfedgeMesh mesh(V, F);
  CHECK(mesh.repairs().total() == 0);
  double top = 0;
  for (Eigen::Index i = 0; i < V.rows(); ++i) top = std::max(top, V(i, 2));
  CHECK(top > 4.5);
}
