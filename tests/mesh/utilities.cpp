#include <algorithm>

#include <geomhair/core/parallel.hpp>
#include <geomhair/core/random.hpp>
#include <geomhair/mesh/aabb_tree.hpp>
#include <geomhair/mesh/boundary_loops.hpp>
#include <geomhair/mesh/bounding_box.hpp>
#include <geomhair/mesh/connected_components.hpp>
#include <geomhair/mesh/face_areas.hpp>
#include <geomhair/mesh/halfedge_mesh.hpp>
#include <geomhair/mesh/one_ring.hpp>
#include <geomhair/mesh/primitives.hpp>
#include <geomhair/mesh/sample_surface.hpp>
#include <geomhair/mesh/vertex_normals.hpp>

#include "geomhair_test.hpp"

using geomhair::HalfedgeMesh;

namespace {
const double pi = 3.14159265358979323846;

geomhair::closest_point_result brute_force(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                           const Eigen::Vector3d& q) {
  geomhair::closest_point_result best;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    Eigen::Vector3d w;
    const Eigen::Vector3d p = geomhair::detail::closest_point_on_triangle(
        q, V.row(F(f, 0)).transpose(), V.row(F(f, 1)).transpose(), V.row(F(f, 2)).transpose(), w);
    const double d2 = (p - q).squaredNorm();
    if (d2 < best.squared_distance) {
      best.squared_distance = d2;
      best.point = p;
      best.face = int(f);
      best.barycentric = w;
    }
  }
  return best;
}

// A bumpy sphere plus a separate wavy open patch: boxes of very different shapes.
geomhair::triangle_mesh test_surface() {
  auto sphere = geomhair::icosphere(3);
  geomhair::rng random(5);
  for (Eigen::Index i = 0; i < sphere.V.rows(); ++i) sphere.V.row(i) *= 1.0 + 0.05 * random.uniform(-1, 1);
  auto patch = geomhair::height_field_grid([](double x, double y) { return 0.2 * std::sin(3 * x) * std::cos(2 * y); },
                                           20, 15, 1.5, 3.0, -1.0, 1.0);
  geomhair::triangle_mesh m;
  m.V.resize(sphere.V.rows() + patch.V.rows(), 3);
  m.V << sphere.V, patch.V;
  m.F.resize(sphere.F.rows() + patch.F.rows(), 3);
  m.F << sphere.F, (patch.F.array() + int(sphere.V.rows())).matrix();
  return m;
}
}  // namespace

TEST_CASE("face_areas, face_normals, bounding_box") {
  Eigen::MatrixXd V(4, 3);
  V << 0, 0, 0, 2, 0, 0, 0, 1, 0, 4, 0, 0;
  Eigen::MatrixXi F(2, 3);
  F << 0, 1, 2, 0, 1, 3;
  CHECK(geomhair::face_areas(V, F)[0] == 1.0);
  CHECK(geomhair::face_areas(V, F)[1] == 0.0);
  const Eigen::MatrixXd N = geomhair::face_normals(V, F);
  CHECK(N.row(0) == Eigen::RowVector3d(0, 0, 1));
  CHECK(N.row(1) == Eigen::RowVector3d(0, 0, 0));
  const auto sphere = geomhair::icosphere(5);
  CHECK(geomhair::face_areas(sphere.V, sphere.F).sum() == doctest::Approx(4 * pi).epsilon(2e-3));
  const auto box = geomhair::bounding_box(V);
  CHECK(box.min == Eigen::Vector3d(0, 0, 0));
  CHECK(box.max == Eigen::Vector3d(4, 1, 0));
  CHECK(box.diagonal() == doctest::Approx(std::sqrt(17.0)));
  CHECK(geomhair::bounding_box(Eigen::MatrixXd(0, 3)).empty());
  F(1, 2) = 9;
  CHECK_THROWS_AS(geomhair::face_areas(V, F), geomhair::error);
}

TEST_CASE("vertex_normals: sphere normals, arrays and half-edge versions agree bit for bit") {
  const auto sphere = geomhair::icosphere(4);
  const Eigen::MatrixXd N = geomhair::vertex_normals(sphere.V, sphere.F);
  const Eigen::MatrixXd radial = sphere.V.rowwise().normalized();
  CHECK((N - radial).rowwise().norm().maxCoeff() < 5e-3);  // the icosphere's triangles are not all alike
  const HalfedgeMesh m(sphere.V, sphere.F);
  CHECK(geomhair::vertex_normals(m) == N);
  const int threads = geomhair::thread_count();
  geomhair::set_thread_count(1);
  const Eigen::MatrixXd serial = geomhair::vertex_normals(m);
  geomhair::set_thread_count(threads);
  CHECK(serial == N);
  // Angle weighting: a vertex with one big and many thin faces on two planes.
  const auto grid = geomhair::height_field_grid([](double x, double) { return x > 0 ? x : 0.0; }, 3, 3);
  const Eigen::MatrixXd G = geomhair::vertex_normals(grid.V, grid.F);
  CHECK(G.row(0) == Eigen::RowVector3d(0, 0, 1));
  CHECK(G(4, 0) < 0);  // the ridge vertex leans away from +x
  CHECK(G.row(4).norm() == doctest::Approx(1.0));
}

TEST_CASE("one_ring and k_ring") {
  const auto ico = geomhair::icosphere(2);
  const HalfedgeMesh m(ico.V, ico.F);
  std::vector<std::size_t> ring;
  // The truth: every vertex sharing a face edge with v, from the face list.
  std::vector<std::vector<std::size_t>> truth(std::size_t(ico.V.rows()));
  for (Eigen::Index f = 0; f < ico.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      truth[std::size_t(ico.F(f, k))].push_back(std::size_t(ico.F(f, (k + 1) % 3)));
      truth[std::size_t(ico.F(f, (k + 1) % 3))].push_back(std::size_t(ico.F(f, k)));
    }
  std::size_t valence5 = 0;
  for (std::size_t v = 0; v < m.num_vertices(); ++v) {
    geomhair::one_ring(m, v, ring);
    valence5 += ring.size() == 5;
    CHECK((ring.size() == 5 || ring.size() == 6));
    std::sort(truth[v].begin(), truth[v].end());
    truth[v].erase(std::unique(truth[v].begin(), truth[v].end()), truth[v].end());
    CHECK(truth[v] == ring);
  }
  CHECK(valence5 == 12);
  const auto grid = geomhair::height_field_grid({}, 9, 9);
  const HalfedgeMesh g(grid.V, grid.F);
  geomhair::k_ring_finder<HalfedgeMesh> finder(g);
  const std::size_t centre = 4 * 9 + 4;
  CHECK(finder(centre, 0).size() == 1);
  CHECK(finder(centre, 1).size() == 7);
  CHECK(finder(centre, 2).size() == 19);  // 1 + 3k(k+1) on a regular triangle lattice
  CHECK(finder(centre, 3).size() == 37);
  CHECK(finder(0, 1).size() == 4);  // corner (0,0) lies on its cell's diagonal
  CHECK(finder(8, 1).size() == 3);  // corner (8,0) does not
  CHECK(geomhair::k_ring(g, centre, 1) == finder(centre, 1));
  CHECK(finder(centre, 100).size() == g.num_vertices());
  std::vector<HalfedgeMesh::halfedge_handle> around;
  geomhair::incoming_halfedges(g, HalfedgeMesh::vertex_handle(int(centre)), around);
  CHECK(around.size() == 6);
  for (auto h : around) CHECK(g.target(h).idx() == int(centre));
}

TEST_CASE("boundary_loops and connected_components") {
  const auto grid = geomhair::height_field_grid({}, 6, 4);
  const HalfedgeMesh g(grid.V, grid.F);
  const auto loops = geomhair::boundary_loops(g);
  REQUIRE(loops.size() == 1);
  CHECK(loops[0].size() == 2 * 5 + 2 * 3);
  CHECK(loops[0].front() == 0);
  double area = 0;  // the border runs clockwise seen from +z, the faces' side
  for (std::size_t i = 0; i < loops[0].size(); ++i) {
    const Eigen::Vector3d a = grid.V.row(Eigen::Index(loops[0][i])),
                          b = grid.V.row(Eigen::Index(loops[0][(i + 1) % loops[0].size()]));
    area += 0.5 * (a.x() * b.y() - b.x() * a.y());
  }
  CHECK(area == doctest::Approx(-2.0 * 2.0));
  const auto tube = geomhair::cylinder(1, 1, 12, 3);
  CHECK(geomhair::boundary_loops(HalfedgeMesh(tube.V, tube.F)).size() == 2);
  const auto ico = geomhair::icosphere(1);
  CHECK(geomhair::boundary_loops(HalfedgeMesh(ico.V, ico.F)).empty());

  const auto both = test_surface();
  const HalfedgeMesh m(both.V, both.F);
  std::vector<int> components;
  CHECK(geomhair::connected_components(m, components) == 2);
  CHECK(components.front() == 0);
  CHECK(components.back() == 1);
  std::vector<int> vertex_labels;
  CHECK(geomhair::vertex_components(both.F, std::size_t(both.V.rows()) + 1, vertex_labels) == 3);  // + one isolated
  // A bow tie: one vertex-connected component, two edge-connected ones once split.
  Eigen::MatrixXd V(5, 3);
  V << 0, 0, 0, 1, 0, 0, 1, 1, 0, -1, 0, 0, -1, -1, 0;
  Eigen::MatrixXi F(2, 3);
  F << 0, 1, 2, 0, 3, 4;
  CHECK(geomhair::vertex_components(F, 5, vertex_labels) == 1);
  CHECK(geomhair::connected_components(HalfedgeMesh(V, F), components) == 2);
}

TEST_CASE("sample_surface: on the surface, area-weighted, seeded, thread-independent") {
  const auto sphere = geomhair::icosphere(3);
  const auto samples = geomhair::sample_surface(sphere.V, sphere.F, 20000, 42);
  CHECK(samples.positions.rows() == 20000);
  const geomhair::aabb_tree tree(sphere.V, sphere.F);
  Eigen::VectorXd D;
  tree.unsigned_distances(samples.positions, D);
  CHECK(D.maxCoeff() < 1e-12);
  CHECK((samples.barycentric.rowwise().sum().array() - 1.0).abs().maxCoeff() < 1e-12);
  CHECK(samples.barycentric.minCoeff() >= 0.0);
  // Each octant holds about an eighth of the samples.
  for (int octant = 0; octant < 8; ++octant) {
    int inside = 0;
    for (Eigen::Index i = 0; i < samples.positions.rows(); ++i) {
      const auto p = samples.positions.row(i);
      inside +=
          ((p.x() > 0) == bool(octant & 1)) && ((p.y() > 0) == bool(octant & 2)) && ((p.z() > 0) == bool(octant & 4));
    }
    CHECK(double(inside) / 20000 == doctest::Approx(0.125).epsilon(0.08));
  }
  const auto again = geomhair::sample_surface(sphere.V, sphere.F, 20000, 42);
  CHECK(again.positions == samples.positions);
  const int threads = geomhair::thread_count();
  geomhair::set_thread_count(1);
  const auto serial = geomhair::sample_surface(sphere.V, sphere.F, 20000, 42);
  geomhair::set_thread_count(threads);
  CHECK(serial.positions == samples.positions);
  CHECK(geomhair::sample_surface(sphere.V, sphere.F, 100, 43).positions != samples.positions.topRows(100));
  CHECK_THROWS_AS(geomhair::sample_surface(Eigen::MatrixXd::Zero(3, 3), Eigen::MatrixXi::Zero(0, 3), 10, 1),
                  geomhair::error);
}

TEST_CASE("aabb_tree: closest points match brute force, also on vertices and edges") {
  const auto m = test_surface();
  const geomhair::aabb_tree tree(m.V, m.F);
  CHECK(tree.num_triangles() == std::size_t(m.F.rows()));
  geomhair::rng random(9);
  std::vector<Eigen::Vector3d> queries;
  for (int i = 0; i < 1500; ++i)
    queries.emplace_back(random.uniform(-2, 4), random.uniform(-2, 2), random.uniform(-2, 2));
  for (int i = 0; i < 100; ++i)
    queries.emplace_back(random.uniform(-50, 50), random.uniform(-50, 50), random.uniform(-50, 50));
  for (Eigen::Index v = 0; v < m.V.rows(); v += 7) queries.emplace_back(m.V.row(v).transpose());
  for (Eigen::Index f = 0; f < m.F.rows(); f += 11) {
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    queries.push_back(0.5 * (a + b));                                    // on an edge
    queries.push_back((a + b + c) / 3.0);                                // inside a face
    queries.push_back((a + b + c) / 3.0 + 1e-3 * (b - a).cross(c - a));  // just above it
  }
  std::size_t exact_zero = 0;
  for (const auto& q : queries) {
    const auto hit = tree.closest_point(q);
    const auto truth = brute_force(m.V, m.F, q);
    CAPTURE(q.transpose());
    CHECK(hit.squared_distance <= truth.squared_distance * (1 + 1e-12) + 1e-30);
    CHECK(hit.squared_distance >= truth.squared_distance * (1 - 1e-12) - 1e-30);
    CHECK((hit.point - q).squaredNorm() == doctest::Approx(hit.squared_distance));
    // The reported face and weights reproduce the point.
    const Eigen::Vector3d rebuilt = hit.barycentric[0] * m.V.row(m.F(hit.face, 0)).transpose() +
                                    hit.barycentric[1] * m.V.row(m.F(hit.face, 1)).transpose() +
                                    hit.barycentric[2] * m.V.row(m.F(hit.face, 2)).transpose();
    CHECK((rebuilt - hit.point).norm() < 1e-12);
    exact_zero += hit.squared_distance == 0.0;
  }
  CHECK(exact_zero >= std::size_t(m.V.rows() / 7));  // every vertex query is exactly on the surface
  for (Eigen::Index v = 0; v < m.V.rows(); v += 7) CHECK(tree.unsigned_distance(m.V.row(v).transpose()) == 0.0);
  // A bounded search reports nothing beyond its radius.
  const auto far = tree.closest_point(Eigen::Vector3d(40, 0, 0), 1.0);
  CHECK(far.face == -1);
}

TEST_CASE("aabb_tree: distance gradient, batches, concurrent queries, degenerate triangles") {
  const auto m = test_surface();
  const geomhair::aabb_tree tree(m.V, m.F);
  geomhair::rng random(3);
  Eigen::MatrixXd Q(4000, 3);
  for (Eigen::Index i = 0; i < Q.rows(); ++i)
    Q.row(i) << random.uniform(-2, 4), random.uniform(-2, 2), random.uniform(-2, 2);
  Eigen::VectorXd D, D2;
  Eigen::MatrixXd G, C;
  Eigen::VectorXi I;
  tree.unsigned_distances(Q, D, &G);
  tree.closest_points(Q, D2, I, C);
  const int threads = geomhair::thread_count();
  geomhair::set_thread_count(1);
  Eigen::VectorXd serial;
  tree.unsigned_distances(Q, serial);
  geomhair::set_thread_count(threads);
  CHECK(serial == D);
  CHECK((D.array().square() - D2.array()).abs().maxCoeff() < 1e-12);
  // Batches (Morton order, seeded searches) give exactly what single queries give.
  std::size_t same = 0;
  for (Eigen::Index i = 0; i < Q.rows(); ++i) {
    const auto hit = tree.closest_point(Q.row(i).transpose());
    same += hit.squared_distance == D2[i] && hit.face == I[i] && hit.point == C.row(i).transpose();
  }
  CHECK(same == std::size_t(Q.rows()));
  // Queries exactly on shared vertices pick the lowest face index among the equally close.
  for (Eigen::Index v = 0; v < 50; ++v) {
    int lowest = int(m.F.rows());
    for (Eigen::Index f = 0; f < m.F.rows(); ++f)
      if (m.F(f, 0) == v || m.F(f, 1) == v || m.F(f, 2) == v) lowest = std::min(lowest, int(f));
    CHECK(tree.closest_point(m.V.row(v).transpose()).face == lowest);
  }
  int checked = 0;
  for (Eigen::Index i = 0; i < Q.rows(); i += 40) {
    if (D[i] < 1e-3) continue;
    CHECK(G.row(i).norm() == doctest::Approx(1.0));
    // Central differences of the distance, away from the medial axis in practice.
    const double h = 1e-6;
    Eigen::Vector3d numeric;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d a = Q.row(i).transpose(), b = a;
      a[k] += h;
      b[k] -= h;
      numeric[k] = (tree.unsigned_distance(a) - tree.unsigned_distance(b)) / (2 * h);
    }
    checked += (numeric - G.row(i).transpose()).norm() < 1e-4;
  }
  CHECK(checked >= 90);
  Eigen::Vector3d g;
  CHECK(tree.unsigned_distance(m.V.row(0).transpose(), &g) == 0.0);
  CHECK(g == Eigen::Vector3d::Zero());
  // Degenerate triangles: collinear and coincident corners.
  Eigen::MatrixXd V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 2, 0, 0, 1, 1, 0;
  Eigen::MatrixXi F(2, 3);
  F << 0, 1, 2, 3, 3, 3;
  const geomhair::aabb_tree flat(V, F);
  CHECK(flat.unsigned_distance(Eigen::Vector3d(1.5, 2, 0)) == doctest::Approx(std::sqrt(0.25 + 1)));
  CHECK(flat.unsigned_distance(Eigen::Vector3d(1.5, -3, 0)) == doctest::Approx(3.0));
  CHECK(flat.unsigned_distance(Eigen::Vector3d(3, 0, 0)) == doctest::Approx(1.0));
  const geomhair::aabb_tree none;
  CHECK(none.closest_point(Eigen::Vector3d::Zero()).face == -1);
  F(1, 0) = 7;
  CHECK_THROWS_AS(geomhair::aabb_tree(V, F), geomhair::error);
}
