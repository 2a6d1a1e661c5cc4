// The cached grid distance field of the volume loss against the exact distance it samples:
// the stated error bound, the typical error, gradients, queries outside the grid, determinism.

#include "geomhair_test.hpp"

#include <geomhair/core/parallel.hpp>
#include <geomhair/core/random.hpp>
#include <geomhair/mesh/primitives.hpp>
#include <geomhair/mesh/sample_surface.hpp>
#include <geomhair/recon/grid_distance_field.hpp>
#include <geomhair/recon/mesh_distance_field.hpp>

using geomhair::point_rows;

namespace {

// Points on and near a torus (tube radius 0.3), as strand points sit on and near a scan.
point_rows near_surface(const geomhair::triangle_mesh& m, std::size_t count, double sigma, std::uint64_t seed) {
  const geomhair::surface_samples s = geomhair::sample_surface(m.V, m.F, count, seed);
  geomhair::rng r(seed + 1);
  point_rows P(Eigen::Index(count), 3);
  for (Eigen::Index i = 0; i < P.rows(); ++i) P.row(i) = s.positions.row(i) + sigma * r.normal() * s.normals.row(i);
  return P;
}

}  // namespace

TEST_CASE("grid distance field: within the stated bound of the exact distance, and far closer on average") {
  const geomhair::triangle_mesh torus = geomhair::torus(1.0, 0.3, 96, 48);
  const geomhair::mesh_distance_field exact(torus.V, torus.F);
  const double step = 0.01;  // the tube's diameter is 60 steps, as a head is ~300 steps at the default
  const geomhair::grid_distance_field grid(exact, Eigen::Vector3d(-1.4, -1.4, -0.4), Eigen::Vector3d(1.4, 1.4, 0.4),
                                           step);
  CHECK(grid.step() == step);
  CHECK(grid.error_bound() == doctest::Approx(std::sqrt(3.0) * step));
  const point_rows P = near_surface(torus, 20000, 0.02, 3);
  Eigen::VectorXd Dg, De;
  point_rows Gg, Ge;
  grid.distances(P, Dg, &Gg);
  exact.distances(P, De, &Ge);
  double worst = 0, sum = 0;
  int aligned = 0, far = 0;
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    const double e = std::abs(Dg[i] - De[i]);
    worst = std::max(worst, e);
    sum += e;
    if (De[i] > 3 * step) {
      ++far;
      aligned += Gg.row(i).normalized().dot(Ge.row(i)) > 0.99;
    }
  }
  MESSAGE("grid error: mean " << sum / double(P.rows()) / step << " steps, max " << worst / step << " steps");
  CHECK(worst <= grid.error_bound());
  CHECK(sum / double(P.rows()) < 0.2 * step);
  REQUIRE(far > 100);
  CHECK(aligned >= far * 99 / 100);
  // Only the cells the queries touched were computed: a thin shell around the surface.
  CHECK(grid.corners_computed() > 0);
  CHECK(grid.corners_computed() < grid.corner_count() / 2);
}

TEST_CASE("grid distance field: the gradient is the derivative of the interpolated distance") {
  const geomhair::triangle_mesh torus = geomhair::torus(1.0, 0.3, 48, 24);
  const geomhair::mesh_distance_field exact(torus.V, torus.F);
  const geomhair::grid_distance_field grid(exact, Eigen::Vector3d(-1.5, -1.5, -0.5), Eigen::Vector3d(1.5, 1.5, 0.5),
                                           0.05);
  geomhair::rng r(5);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3d q(r.uniform(-1.3, 1.3), r.uniform(-1.3, 1.3), r.uniform(-0.4, 0.4));
    Eigen::Vector3d g;
    grid.distance(q, &g);
    for (int a = 0; a < 3; ++a) {
      const double h = 1e-6;
      Eigen::Vector3d dq = Eigen::Vector3d::Zero();
      dq[a] = h;
      const double numeric = (grid.distance(q + dq) - grid.distance(q - dq)) / (2 * h);
      CHECK(g[a] == doctest::Approx(numeric).epsilon(1e-4).scale(1.0));
    }
  }
}

TEST_CASE(
    "grid distance field: outside the box the exact field answers and the values are the same on any thread count") {
  const geomhair::triangle_mesh torus = geomhair::torus(1.0, 0.3, 48, 24);
  const geomhair::mesh_distance_field exact(torus.V, torus.F);
  const point_rows P = near_surface(torus, 5000, 0.05, 9);
  // A box that covers only half the torus: the other half goes to the exact field.
  const Eigen::Vector3d lo(-1.4, -1.4, -0.4), hi(0.0, 1.4, 0.4);
  Eigen::VectorXd D1, D2, De;
  exact.distances(P, De);
  const int threads = geomhair::thread_count();
  {
    geomhair::set_thread_count(1);
    const geomhair::grid_distance_field grid(exact, lo, hi, 0.02);
    grid.distances(P, D1);
  }
  {
    geomhair::set_thread_count(std::max(2, threads));
    const geomhair::grid_distance_field grid(exact, lo, hi, 0.02);
    grid.distances(P, D2);
  }
  geomhair::set_thread_count(threads);
  int outside = 0;
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    CHECK(D1[i] == D2[i]);
    if (P(i, 0) > 0.01) {
      ++outside;
      CHECK(D1[i] == De[i]);
    }
  }
  CHECK(outside > 1000);
}

TEST_CASE("grid distance field: bad settings are refused, huge grids are coarsened to fit") {
  const geomhair::triangle_mesh torus = geomhair::torus(1.0, 0.3, 16, 8);
  const geomhair::mesh_distance_field exact(torus.V, torus.F);
  CHECK_THROWS(geomhair::grid_distance_field(exact, Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), 0.0));
  CHECK_THROWS(geomhair::grid_distance_field(exact, Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), -1.0));
  CHECK_THROWS(geomhair::grid_distance_field(exact, Eigen::Vector3d::Ones(), Eigen::Vector3d::Zero(), 0.1));
  const geomhair::grid_distance_field coarse(exact, Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), 1e-5);
  CHECK(coarse.corner_count() <= geomhair::grid_distance_field::max_corners);
  CHECK(coarse.step() > 1e-5);
}
