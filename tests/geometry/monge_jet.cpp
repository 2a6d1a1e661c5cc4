// Jet fitting on point sets sampled from analytic surfaces.
#include "geomhair_test.hpp"

#include <geomhair/core/random.hpp>
#include <geomhair/geometry/monge_jet.hpp>

#include <functional>

namespace {

// A graph z = f(x, y) with its derivatives up to order 2 (third-order truth by differences).
struct graph_surface {
  std::function<double(double, double)> f;
  // Derivatives by central differences of f (f is smooth and cheap; step chosen per order).
  double fx(double x, double y) const {
    const double h = 1e-5;
    return (f(x + h, y) - f(x - h, y)) / (2 * h);
  }
  double fy(double x, double y) const {
    const double h = 1e-5;
    return (f(x, y + h) - f(x, y - h)) / (2 * h);
  }
  double fxx(double x, double y) const {
    const double h = 1e-4;
    return (f(x + h, y) - 2 * f(x, y) + f(x - h, y)) / (h * h);
  }
  double fyy(double x, double y) const {
    const double h = 1e-4;
    return (f(x, y + h) - 2 * f(x, y) + f(x, y - h)) / (h * h);
  }
  double fxy(double x, double y) const {
    const double h = 1e-4;
    return (f(x + h, y + h) - f(x + h, y - h) - f(x - h, y + h) + f(x - h, y - h)) / (4 * h * h);
  }
  // Principal curvatures w.r.t. the downward normal (positive where the graph bends upwards)
  // and the unit 3D direction of the maximal one.
  void curvatures(double x, double y, double& kmax, double& kmin, Eigen::Vector3d& tmax) const {
    const double p = fx(x, y), q = fy(x, y);
    const double W = std::sqrt(1 + p * p + q * q);
    Eigen::Matrix2d I, II;
    I << 1 + p * p, p * q, p * q, 1 + q * q;
    II << fxx(x, y) / W, fxy(x, y) / W, fxy(x, y) / W, fyy(x, y) / W;
    Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::Matrix2d> es(II, I);
    kmin = es.eigenvalues()[0];
    kmax = es.eigenvalues()[1];
    const Eigen::Vector2d c = es.eigenvectors().col(1);
    tmax = Eigen::Vector3d(c.x(), c.y(), c.x() * p + c.y() * q).normalized();
  }
  Eigen::Vector3d point(double x, double y) const { return {x, y, f(x, y)}; }
  // e = dk/ds along the principal direction, by differences along the surface.
  void extremalities(double x, double y, double& emax, double& emin) const {
    double kmax, kmin;
    Eigen::Vector3d tmax;
    curvatures(x, y, kmax, kmin, tmax);
    const Eigen::Vector3d n = Eigen::Vector3d(fx(x, y), fy(x, y), -1).normalized();
    const Eigen::Vector3d tmin = n.cross(tmax);
    const double h = 2e-3;
    double a, b, c, d;
    Eigen::Vector3d t;
    curvatures(x + h * tmax.x(), y + h * tmax.y(), a, c, t);
    curvatures(x - h * tmax.x(), y - h * tmax.y(), b, d, t);
    emax = (a - b) / (2 * h);
    curvatures(x + h * tmin.x(), y + h * tmin.y(), a, c, t);
    curvatures(x - h * tmin.x(), y - h * tmin.y(), b, d, t);
    emin = (c - d) / (2 * h);
  }
};

// Random samples of the graph over a disk of `radius` around (x0, y0), the centre first.
std::vector<Eigen::Vector3d> sample_disk(const graph_surface& s, double x0, double y0, double radius, int count,
                                         std::uint64_t seed) {
  geomhair::rng random(seed);
  std::vector<Eigen::Vector3d> points{s.point(x0, y0)};
  while (int(points.size()) < count) {
    const double u = random.uniform(-1, 1), v = random.uniform(-1, 1);
    if (u * u + v * v > 1) continue;
    points.push_back(s.point(x0 + radius * u, y0 + radius * v));
  }
  return points;
}

}  // namespace

TEST_CASE("a cubic graph is fitted exactly in the Monge basis") {
  // h = 1/2 (k1 x² + k2 y²) + 1/6 (e0 x³ + 3 b1 x²y + 3 b2 xy² + e3 y³), seen from the downward normal.
  const double k1 = 3, k2 = -1, e0 = 2, b1 = -0.7, b2 = 0.4, e3 = 5;
  graph_surface s{[=](double x, double y) {
    return 0.5 * (k1 * x * x + k2 * y * y) +
           (e0 * x * x * x + 3 * b1 * x * x * y + 3 * b2 * x * y * y + e3 * y * y * y) / 6;
  }};
  const auto points = sample_disk(s, 0, 0, 0.2, 40, 1);
  for (bool linear : {false, true}) {
    geomhair::jet_fit_params params;
    params.fit_linear_terms = linear;
    const auto m = geomhair::fit_monge_jet(points.data(), points.size(), points[0], {0, 0, -1}, params);
    REQUIRE(m.reliable);
    CHECK(m.k_max == doctest::Approx(k1).epsilon(1e-9));
    CHECK(m.k_min == doctest::Approx(k2).epsilon(1e-9));
    const double sign = m.t_max.x() > 0 ? 1 : -1;  // e_max flips with t_max; e_min with t_min
    CHECK(std::abs(m.t_max.x()) == doctest::Approx(1).epsilon(1e-9));
    CHECK(sign * m.e_max == doctest::Approx(e0).epsilon(1e-8));
    const double sign_min = m.t_min.y() > 0 ? 1 : -1;
    CHECK(sign_min * m.e_min == doctest::Approx(e3).epsilon(1e-8));
    CHECK(sign_min * m.b1 == doctest::Approx(b1).epsilon(1e-8));
    CHECK(sign * m.b2 == doctest::Approx(b2).epsilon(1e-8));
    CHECK(m.normal.dot(Eigen::Vector3d(0, 0, -1)) == doctest::Approx(1).epsilon(1e-12));
    CHECK(std::abs(m.t_max.cross(m.t_min).dot(m.normal) - 1) < 1e-12);
  }
}

TEST_CASE("sphere: umbilic curvature 1/R with outward normals and no extremality") {
  const double R = 2.5;
  geomhair::rng random(7);
  std::vector<Eigen::Vector3d> points;
  const Eigen::Vector3d c = Eigen::Vector3d(1, 2, 2).normalized() * R;
  points.push_back(c);
  while (points.size() < 30) {
    Eigen::Vector3d d(random.normal(), random.normal(), random.normal());
    d = d.normalized() * R;
    if ((d - c).norm() < 0.1) points.push_back(d);
  }
  const auto m = geomhair::fit_monge_jet(points.data(), points.size(), c, c + Eigen::Vector3d(0.1, -0.2, 0.05));
  REQUIRE(m.reliable);
  // A cubic cannot hold a sphere exactly: errors of order (r/R)² remain.
  CHECK(m.k_max == doctest::Approx(1 / R).epsilon(1e-3));
  CHECK(m.k_min == doctest::Approx(1 / R).epsilon(1e-3));
  CHECK(std::abs(m.e_max) < 2e-3);
  CHECK(std::abs(m.e_min) < 2e-3);
  CHECK(m.normal.dot(c.normalized()) == doctest::Approx(1).epsilon(1e-9));
  // An inward normal flips the signs.
  const auto inward = geomhair::fit_monge_jet(points.data(), points.size(), c, -c);
  CHECK(inward.k_max == doctest::Approx(-1 / R).epsilon(1e-3));
}

TEST_CASE("general surface: curvatures and extremalities converge and tilted normals are handled by the linear terms") {
  graph_surface s{[](double x, double y) {
    return 0.4 * std::sin(1.3 * x + 0.2) * std::cos(0.9 * y) + 0.3 * x * x * y + 0.1 * std::exp(0.5 * y);
  }};
  const double x0 = 0.31, y0 = -0.22;
  double kmax, kmin, emax, emin;
  Eigen::Vector3d tmax;
  s.curvatures(x0, y0, kmax, kmin, tmax);
  s.extremalities(x0, y0, emax, emin);
  const Eigen::Vector3d true_normal = Eigen::Vector3d(s.fx(x0, y0), s.fy(x0, y0), -1).normalized();
  // A hint 12 degrees off.
  const Eigen::Vector3d off = Eigen::AngleAxisd(12 * M_PI / 180, Eigen::Vector3d::UnitX()) * true_normal;
  double previous_error = 1e300;
  for (double radius : {0.08, 0.04, 0.02}) {
    const auto points = sample_disk(s, x0, y0, radius, 60, 3);
    geomhair::jet_fit_params with_linear, without_linear;
    without_linear.fit_linear_terms = false;
    const auto m = geomhair::fit_monge_jet(points.data(), points.size(), points[0], off, with_linear);
    const auto fixed = geomhair::fit_monge_jet(points.data(), points.size(), points[0], off, without_linear);
    REQUIRE(m.reliable);
    const double sign = m.t_max.dot(tmax) > 0 ? 1 : -1;
    const Eigen::Vector3d tmin = true_normal.cross(tmax);
    const double sign_min = m.t_min.dot(tmin) > 0 ? 1 : -1;
    const double error = std::abs(m.k_max - kmax) + std::abs(m.k_min - kmin) + 0.1 * std::abs(sign * m.e_max - emax) +
                         0.1 * std::abs(sign_min * m.e_min - emin);
    const double sign_f = fixed.t_max.dot(tmax) > 0 ? 1 : -1;
    const double error_fixed = std::abs(fixed.k_max - kmax) + 0.1 * std::abs(sign_f * fixed.e_max - emax);
    MESSAGE("r=" << radius << " kmax " << m.k_max << " vs " << kmax << "  emax " << sign * m.e_max << " vs " << emax
                 << "  emin " << sign_min * m.e_min << " vs " << emin << "  error " << error << " (fixed normal "
                 << error_fixed << ")");
    CHECK(error < previous_error);
    CHECK(error < 0.5 * error_fixed);
    CHECK(std::abs(m.t_max.dot(tmax)) > 0.999);
    previous_error = error;
  }
  CHECK(previous_error < 0.02);
}

TEST_CASE("degenerate neighbourhoods are unreliable and not errors") {
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 20; ++i) line.push_back({i * 0.1, 0, 0});
  auto m = geomhair::fit_monge_jet(line.data(), line.size(), line[0], {0, 0, 1});
  CHECK(!m.reliable);
  CHECK(std::isfinite(m.k_max));
  std::vector<Eigen::Vector3d> few{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m = geomhair::fit_monge_jet(few.data(), few.size(), few[0], {0, 0, 1});
  CHECK(!m.reliable);
  m = geomhair::fit_monge_jet(few.data(), 0, few[0], {0, 0, 1});
  CHECK(!m.reliable);
  m = geomhair::fit_monge_jet(few.data(), few.size(), few[0], {0, 0, 0});
  CHECK(!m.reliable);
  Eigen::MatrixXd bad(2, 2);
  CHECK_THROWS_AS(geomhair::fit_monge_jet(bad, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ()), geomhair::error);
}
