// The loss components: values against hand computations, gradients against finite
// differences (and, for the orientation loss, against Eigen's forward-mode AutoDiff).

#include "geomhair_test.hpp"
#include "recon_test_support.hpp"

#include <unsupported/Eigen/AutoDiff>

#include <geomhair/core/random.hpp>
#include <geomhair/recon/chamfer_loss.hpp>
#include <geomhair/recon/orientation_loss.hpp>
#include <geomhair/recon/volume_loss.hpp>

using geomhair::point_rows;

namespace {

point_rows random_strands(int K, int L, std::uint64_t seed, double spread = 0.3) {
  geomhair::rng r(seed);
  point_rows P(K * L, 3);
  for (int k = 0; k < K; ++k) {
    Eigen::RowVector3d p(r.uniform(-1, 1), r.uniform(-1, 1), r.uniform(-1, 1));
    for (int j = 0; j < L; ++j) {
      P.row(k * L + j) = p;
      p += Eigen::RowVector3d(r.uniform(-spread, spread), r.uniform(-spread, spread), r.uniform(-spread, spread));
    }
  }
  return P;
}

geomhair::oriented_points random_guides(int n, std::uint64_t seed) {
  geomhair::rng r(seed);
  geomhair::oriented_points g;
  g.positions.resize(n, 3);
  g.directions.resize(n, 3);
  g.weights = Eigen::VectorXd::Ones(n);
  for (int i = 0; i < n; ++i) {
    g.positions.row(i) = Eigen::RowVector3d(r.uniform(-1.5, 1.5), r.uniform(-1.5, 1.5), r.uniform(-1.5, 1.5));
    g.directions.row(i) = Eigen::RowVector3d(r.normal(), r.normal(), r.normal()).normalized();
    g.line_ids.push_back(i);
  }
  return g;
}

}  // namespace

TEST_CASE("volume loss: value and gradient on a sphere") {
  const recon_test::sphere_field sphere(Eigen::Vector3d(0.1, -0.2, 0.3), 0.8);
  const point_rows P = random_strands(3, 5, 7);
  const double h = 0.7, w = 1.3;
  point_rows g = point_rows::Zero(P.rows(), 3);
  Eigen::VectorXd D;
  const auto t = geomhair::volume_loss(sphere, P, h, w, g, &D);
  double expect = 0;
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    const double d = std::abs((P.row(i).transpose() - sphere.center).norm() - sphere.radius);
    CHECK(D[i] == doctest::Approx(d).epsilon(1e-12));
    expect += d * d;
  }
  expect *= w / (double(P.rows()) * h * h);
  CHECK(t.terms == std::size_t(P.rows()));
  CHECK(t.value == doctest::Approx(expect).epsilon(1e-12));
  const point_rows fd = recon_test::numeric_gradient(
      [&](const point_rows& Q) {
        point_rows dummy = point_rows::Zero(Q.rows(), 3);
        return geomhair::volume_loss(sphere, Q, h, w, dummy).value;
      },
      P, 1e-6);
  CHECK((fd - g).cwiseAbs().maxCoeff() < 1e-7);
}

TEST_CASE("volume loss: bad arguments throw") {
  point_rows g = point_rows::Zero(2, 3);
  Eigen::VectorXd D(3);
  point_rows G(3, 3);
  CHECK_THROWS_AS(geomhair::volume_loss(D, G, 1.0, 1.0, g), geomhair::error);
  point_rows g3 = point_rows::Zero(3, 3);
  CHECK_THROWS_AS(geomhair::volume_loss(D, G, 0.0, 1.0, g3), geomhair::error);
}

TEST_CASE("chamfer loss: value and gradient") {
  const point_rows P = random_strands(4, 6, 11);
  geomhair::rng r(5);
  point_rows S(40, 3);
  for (Eigen::Index q = 0; q < S.rows(); ++q)
    S.row(q) = Eigen::RowVector3d(r.uniform(-1.5, 1.5), r.uniform(-1.5, 1.5), r.uniform(-1.5, 1.5));
  const double h = 0.5, w = 0.9;
  point_rows g = point_rows::Zero(P.rows(), 3);
  const auto t = geomhair::chamfer_loss(S, P, h, w, g);
  // Brute force.
  double expect = 0;
  for (Eigen::Index q = 0; q < S.rows(); ++q) {
    double best = 1e300;
    for (Eigen::Index i = 0; i < P.rows(); ++i) best = std::min(best, (S.row(q) - P.row(i)).squaredNorm());
    expect += best;
  }
  expect *= w / (double(S.rows()) * h * h);
  CHECK(t.terms == 40);
  CHECK(t.value == doctest::Approx(expect).epsilon(1e-12));
  const point_rows fd = recon_test::numeric_gradient(
      [&](const point_rows& Q) {
        point_rows dummy = point_rows::Zero(Q.rows(), 3);
        return geomhair::chamfer_loss(S, Q, h, w, dummy).value;
      },
      P, 1e-7);
  CHECK((fd - g).cwiseAbs().maxCoeff() < 1e-6);
}

TEST_CASE("orientation loss: hand-computed value") {
  // One strand along x, a guide at 60 degrees: 1 - cos 60 = 0.5 per segment.
  point_rows P(3, 3);
  P << 0, 0, 0, 1, 0, 0, 2, 0, 0;
  geomhair::oriented_points g;
  g.positions.resize(1, 3);
  g.positions << 1, 0, 0;
  g.directions.resize(1, 3);
  g.directions << -0.5, std::sqrt(3.0) / 2, 0;  // |cos| = 0.5 whichever way
  g.weights = Eigen::VectorXd::Ones(1);
  g.line_ids = {0};
  const geomhair::orientation_field field(g);
  point_rows grad = point_rows::Zero(3, 3);
  const auto t = geomhair::orientation_term(P, 3, field, Eigen::VectorXd(), 0, 2.0, grad);
  CHECK(t.terms == 2);
  CHECK(t.value == doctest::Approx(2.0 * 0.5));
  // Masking: distances above max_distance drop segments.
  Eigen::VectorXd D(3);
  D << 0.0, 0.0, 1.0;
  point_rows grad2 = point_rows::Zero(3, 3);
  const auto t2 = geomhair::orientation_term(P, 3, field, D, 0.4, 1.0, grad2);
  CHECK(t2.terms == 1);
  CHECK(t2.value == doctest::Approx(0.5));
}

TEST_CASE("orientation loss: gradient against finite differences and AutoDiff") {
  const int K = 3, L = 6;
  const point_rows P = random_strands(K, L, 3);
  const auto guides = random_guides(25, 9);
  const geomhair::orientation_field field(guides);
  point_rows g = point_rows::Zero(P.rows(), 3);
  const double w = 0.7;
  geomhair::orientation_term(P, L, field, Eigen::VectorXd(), 0, w, g);
  const point_rows fd = recon_test::numeric_gradient(
      [&](const point_rows& Q) {
        point_rows dummy = point_rows::Zero(Q.rows(), 3);
        return geomhair::orientation_term(Q, L, field, Eigen::VectorXd(), 0, w, dummy).value;
      },
      P, 1e-7);
  CHECK((fd - g).cwiseAbs().maxCoeff() < 1e-6);

  // Forward-mode AutoDiff of the same loss, segment by segment, with β held at the nearest
  // guide of the segment midpoint.
  using ad = Eigen::AutoDiffScalar<Eigen::Matrix<double, 6, 1>>;
  point_rows g_ad = point_rows::Zero(P.rows(), 3);
  const double scale = w / double(K * (L - 1));
  for (int k = 0; k < K; ++k)
    for (int m = 0; m + 1 < L; ++m) {
      const Eigen::Index i = k * L + m;
      const Eigen::Vector3d beta = field.direction_at(0.5 * (P.row(i) + P.row(i + 1)).transpose());
      ad x[6];
      for (int d = 0; d < 3; ++d) {
        x[d] = ad(P(i, d), 6, d);
        x[3 + d] = ad(P(i + 1, d), 6, 3 + d);
      }
      ad t0 = x[3] - x[0], t1 = x[4] - x[1], t2 = x[5] - x[2];
      ad len = sqrt(t0 * t0 + t1 * t1 + t2 * t2);
      ad c = (t0 * beta.x() + t1 * beta.y() + t2 * beta.z()) / len;
      ad f = 1.0 - abs(c);
      for (int d = 0; d < 3; ++d) {
        g_ad(i, d) += scale * f.derivatives()[d];
        g_ad(i + 1, d) += scale * f.derivatives()[3 + d];
      }
    }
  CHECK((g_ad - g).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("orientation loss: alpha mixes the fields, an empty field gives way") {
  const int K = 2, L = 5;
  const point_rows P = random_strands(K, L, 21);
  const geomhair::orientation_field f3(random_guides(10, 1)), f2(random_guides(10, 2)), none;
  point_rows g = point_rows::Zero(P.rows(), 3), g3 = g, g2 = g;
  const double v3 = geomhair::orientation_term(P, L, f3, Eigen::VectorXd(), 0, 1.0, g3).value;
  const double v2 = geomhair::orientation_term(P, L, f2, Eigen::VectorXd(), 0, 1.0, g2).value;
  geomhair::orientation_loss_params p;
  p.alpha = 0.25;
  geomhair::loss_term t3, t2;
  const auto t = geomhair::orientation_loss(P, L, f3, f2, Eigen::VectorXd(), p, 2.0, g, &t3, &t2);
  CHECK(t.value == doctest::Approx(2.0 * (0.25 * v3 + 0.75 * v2)));
  CHECK(t3.value == doctest::Approx(v3));
  CHECK(t2.value == doctest::Approx(v2));
  CHECK((g - 2.0 * (0.25 * g3 + 0.75 * g2)).cwiseAbs().maxCoeff() < 1e-12);
  point_rows gn = point_rows::Zero(P.rows(), 3);
  const auto only2 = geomhair::orientation_loss(P, L, none, f2, Eigen::VectorXd(), p, 1.0, gn);
  CHECK(only2.value == doctest::Approx(v2));
  point_rows gz = point_rows::Zero(P.rows(), 3);
  CHECK(geomhair::orientation_loss(P, L, none, none, Eigen::VectorXd(), p, 1.0, gz).value == 0.0);
  p.alpha = 1.5;
  CHECK_THROWS_AS(geomhair::orientation_loss(P, L, f3, f2, Eigen::VectorXd(), p, 1.0, gz), geomhair::error);
}

#include <geomhair/mesh/primitives.hpp>
#include <geomhair/recon/mesh_distance_field.hpp>

TEST_CASE("mesh distance field: bounded batch queries equal single queries") {
  const geomhair::triangle_mesh torus = geomhair::torus(1.0, 0.3, 40, 20);
  const geomhair::mesh_distance_field field(torus.V, torus.F);
  // Strand-like rows (consecutive points close) and scattered rows.
  point_rows P = random_strands(20, 30, 17, 0.05);
  P.bottomRows(100) = random_strands(100, 1, 18);
  Eigen::VectorXd D;
  point_rows G;
  field.distances(P, D, &G);
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    Eigen::Vector3d g;
    const double d = field.distance(P.row(i).transpose(), &g);
    CHECK(D[i] == d);
    CHECK((G.row(i).transpose() - g).norm() == 0.0);
  }
}
