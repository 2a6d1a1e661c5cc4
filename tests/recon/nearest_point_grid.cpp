// The grid of nearest-point candidates (nearest_point_grid.hpp) against the k-d tree it stands
// for: the same nearest point for queries on, near and far from a surface and outside the grid,
// on every thread count; the orientation field's answers with and without it.

#include "geomhair_test.hpp"

#include <geomhair/core/parallel.hpp>
#include <geomhair/core/random.hpp>
#include <geomhair/mesh/primitives.hpp>
#include <geomhair/mesh/sample_surface.hpp>
#include <geomhair/recon/nearest_point_grid.hpp>
#include <geomhair/recon/orientation_loss.hpp>

using geomhair::point_rows;

namespace {

// Points on a torus (as guides lie on a scan) and queries on, near and far from it.
struct grid_scene {
  point_rows guides, queries;
};

grid_scene torus_scene(std::size_t guides, std::size_t queries, std::uint64_t seed) {
  const geomhair::triangle_mesh torus = geomhair::torus(1.0, 0.3, 64, 32);
  grid_scene s;
  s.guides = geomhair::sample_surface(torus.V, torus.F, guides, seed).positions;
  const geomhair::surface_samples q = geomhair::sample_surface(torus.V, torus.F, queries, seed + 1);
  geomhair::rng r(seed + 2);
  s.queries.resize(Eigen::Index(queries), 3);
  for (Eigen::Index i = 0; i < s.queries.rows(); ++i) {
    const double k = double(i % 4);  // on, near, farther, far (outside the grid)
    const double sigma = k == 0 ? 0.0 : k == 1 ? 0.02 : k == 2 ? 0.2 : 3.0;
    s.queries.row(i) = q.positions.row(i) + sigma * r.normal() * q.normals.row(i) +
                       0.01 * Eigen::RowVector3d(r.normal(), r.normal(), r.normal());
  }
  return s;
}

}  // namespace

TEST_CASE("nearest point grid: the same point as the k-d tree, near and far, on 1 and 2 threads") {
  const grid_scene s = torus_scene(4000, 20000, 5);
  const geomhair::point_index tree(s.guides);
  geomhair::nearest_point_grid_params p;
  p.band_cells = 3;  // some queries beyond the band, some outside the grid
  for (const double factor : {0.5, 2.0}) {
    p.cell_factor = factor;
    geomhair::nearest_point_grid grid;
    grid.build(s.guides, tree, p);
    CHECK(grid.cells() > 0);
    std::vector<std::size_t> a(std::size_t(s.queries.rows())), b(a.size()), c(a.size());
    for (std::size_t i = 0; i < a.size(); ++i) a[i] = tree.nearest(s.queries.row(Eigen::Index(i)).transpose());
    for (std::size_t i = 0; i < a.size(); ++i) b[i] = grid.nearest(s.queries.row(Eigen::Index(i)).transpose());
    std::size_t wrong = 0;
    for (std::size_t i = 0; i < a.size(); ++i) wrong += a[i] != b[i];
    CHECK(wrong == 0);
    CHECK(grid.lists_made() > 0);
    const double mean = double(grid.candidates_kept()) / double(grid.lists_made());
    CHECK(mean >= 1);
    CHECK(mean < (factor < 1 ? 20 : 80));  // a few Voronoi neighbours, not the radius search's superset
    // A fresh grid filled by two threads at once answers the same.
    geomhair::nearest_point_grid again;
    again.build(s.guides, tree, p);
    const int threads = geomhair::thread_count();
    geomhair::set_thread_count(2);
    geomhair::parallel_for(
        0, c.size(), [&](std::size_t i) { c[i] = again.nearest(s.queries.row(Eigen::Index(i)).transpose()); }, 64);
    geomhair::set_thread_count(threads);
    CHECK(c == b);
    CHECK(again.lists_made() == grid.lists_made());
  }
}

TEST_CASE("nearest point grid: ties go to the lowest index, bad settings throw") {
  point_rows P(4, 3);
  P << 0, 0, 0, 1, 0, 0, 1, 0, 0, 0, 1, 0;  // points 1 and 2 coincide
  const geomhair::point_index tree(P);
  geomhair::nearest_point_grid grid;
  grid.build(P, tree);
  CHECK(grid.nearest(Eigen::Vector3d(0.9, 0.05, 0)) == 1);
  CHECK(grid.nearest(Eigen::Vector3d(0.1, 0.2, 0)) == 0);
  CHECK(grid.nearest(Eigen::Vector3d(0.1, 0.9, 0)) == 3);
  geomhair::nearest_point_grid_params bad;
  bad.cell_factor = 0;
  CHECK_THROWS(grid.build(P, tree, bad));
  geomhair::nearest_point_grid none;
  const point_rows empty(0, 3);
  const geomhair::point_index no_tree(empty);
  none.build(empty, no_tree);
  CHECK(none.empty());
  CHECK_THROWS(none.nearest(Eigen::Vector3d::Zero()));
}

TEST_CASE("orientation field: the grid and the tree give the same directions and loss") {
  const grid_scene s = torus_scene(3000, 4000, 9);
  geomhair::oriented_points g;
  g.positions = s.guides;
  g.directions.resize(s.guides.rows(), 3);
  geomhair::rng r(3);
  for (Eigen::Index i = 0; i < g.directions.rows(); ++i)
    g.directions.row(i) = Eigen::RowVector3d(r.normal(), r.normal(), r.normal()).normalized();
  g.weights = Eigen::VectorXd::Ones(g.positions.rows());
  for (Eigen::Index i = 0; i < g.positions.rows(); ++i) g.line_ids.push_back(int(i));
  const geomhair::orientation_field fast(g), exact(g, true);
  REQUIRE(fast.grid() != nullptr);
  CHECK(exact.grid() == nullptr);
  // 40 strands of 100 points (the queries, in order): the loss and gradient, byte for byte.
  const int L = 100;
  const point_rows P = s.queries.topRows(40 * L);
  point_rows ga = point_rows::Zero(P.rows(), 3), gb = point_rows::Zero(P.rows(), 3);
  const Eigen::VectorXd D;
  const geomhair::loss_term ta = geomhair::orientation_term(P, L, fast, D, 0, 1.0, ga);
  const geomhair::loss_term tb = geomhair::orientation_term(P, L, exact, D, 0, 1.0, gb);
  CHECK(ta.value == tb.value);
  CHECK(ta.terms == tb.terms);
  CHECK(ga == gb);
  double d2a = 0, d2b = 0;
  const Eigen::Vector3d q(0.3, 0.9, 0.1);
  CHECK(fast.nearest(q, &d2a) == exact.nearest(q, &d2b));
  CHECK(d2a == d2b);
}
