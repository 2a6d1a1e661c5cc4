// Crest lines against analytic truth, over the mesh concept.
#include "../geometry/test_meshes.hpp"
#include "geomhair_test.hpp"

#include <geomhair/crest/crest_lines.hpp>
#include <geomhair/crest/crest_orientations.hpp>
#include <geomhair/mesh/halfedge_mesh.hpp>

using geomhair_test::test_mesh;

namespace {
geomhair::HalfedgeMesh builtin(const geomhair_test::VF& m) { return geomhair::HalfedgeMesh(m.V, m.F); }
}  // namespace

namespace {

double max_abs_z(const geomhair::crest_line& line) {
  double z = 0;
  for (const auto& p : line.points) z = std::max(z, std::abs(p.z()));
  return z;
}

}  // namespace

TEST_CASE("ellipsoid: the crest is the ellipse of the two longest axes with strength 2 pi a b / c^2") {
  const double a = 1.0, b = 0.7, c = 0.4;
  const auto m = geomhair_test::ellipsoid(a, b, c, 6);  // 40962 vertices
  REQUIRE(m.V.rows() == 40962);
  const auto result = geomhair::crest_lines(builtin(m));
  REQUIRE(!result.lines.empty());
  const auto& line = result.lines[0];
  const double truth = 2 * M_PI * a * b / (c * c);
  MESSAGE("strongest line: " << line.points.size() << " points, strength " << line.strength << " (truth " << truth
                             << ", error " << 100 * std::abs(line.strength / truth - 1) << "%), max |z| / D "
                             << max_abs_z(line) / result.diagonal << ", lines kept " << result.lines.size() << " of "
                             << result.traced);
  CHECK(line.type == geomhair::crest_type::ridge);
  CHECK(line.closed);
  CHECK(std::abs(line.strength / truth - 1) < 0.02);
  CHECK(max_abs_z(line) < 0.002 * result.diagonal);
  // Every point is on the ellipse x²/a² + y²/b² = 1 of the z = 0 plane (to the same tolerance).
  double worst = 0;
  for (const auto& p : line.points) worst = std::max(worst, std::abs(std::hypot(p.x() / a, p.y() / b) - 1));
  CHECK(worst < 0.005);
  // Its length is the ellipse's perimeter (Ramanujan's approximation).
  const double h = (a - b) * (a - b) / ((a + b) * (a + b));
  const double perimeter = M_PI * (a + b) * (1 + 3 * h / (10 + std::sqrt(4 - 3 * h)));
  CHECK(line.length == doctest::Approx(perimeter).epsilon(0.01));
  for (const auto& other : result.lines) CHECK(other.strength <= line.strength);
}

TEST_CASE("noisy ellipsoid: the crest is still found with auto scale") {
  // Gaussian noise of 0.05% of the bounding-box diagonal on every coordinate.
  const double a = 1.0, b = 0.7, c = 0.4, truth = 2 * M_PI * a * b / (c * c);
#if defined(GEOMHAIR_SANITIZED)
  const std::vector<int> levels = {5};  // 10k vertices; the 40k case takes too long under the sanitizers
#else
  const std::vector<int> levels = {5, 6};
#endif
  for (int level : levels) {
    auto m = geomhair_test::ellipsoid(a, b, c, level);
    const double sigma = 0.0005 * geomhair_test::diagonal(m);
    geomhair_test::add_noise(m, sigma, 5);
    const auto result = geomhair::crest_lines(builtin(m));
    REQUIRE(!result.lines.empty());
    const auto& line = result.lines[0];
    MESSAGE(m.V.rows() << " vertices: noise estimated " << result.noise << " (true " << sigma << "), fits over "
                       << result.rings << " rings, " << result.smoothing_iterations
                       << " smoothing iterations; strongest line " << line.points.size() << " points, strength error "
                       << 100 * (line.strength / truth - 1) << "%, max |z| / D " << max_abs_z(line) / result.diagonal);
    CHECK(result.noise == doctest::Approx(sigma).epsilon(0.1));
    CHECK(result.rings > 2);
    CHECK(line.type == geomhair::crest_type::ridge);
    CHECK(line.closed);
    CHECK(std::abs(line.strength / truth - 1) < 0.05);
    CHECK(max_abs_z(line) < 0.01 * result.diagonal);
  }
  // Without auto scale the 2-ring fits drown in the noise: the crest falls apart.
  auto m = geomhair_test::ellipsoid(a, b, c, 5);
  geomhair_test::add_noise(m, 0.0005 * geomhair_test::diagonal(m), 5);
  geomhair::crest_params fixed;
  fixed.auto_scale = false;
  const auto broken = geomhair::crest_lines(builtin(m), fixed);
  CHECK((broken.lines.empty() || broken.lines[0].strength < 0.5 * truth));
}

TEST_CASE("inward normals turn the ellipsoid's ridge into a ravine of the same strength") {
  auto m = geomhair_test::ellipsoid(1.0, 0.7, 0.4, 5);
  const auto outward = geomhair::crest_lines(builtin(m));
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) std::swap(m.F(f, 1), m.F(f, 2));
  const auto inward = geomhair::crest_lines(builtin(m));
  REQUIRE(!outward.lines.empty());
  REQUIRE(outward.lines.size() == inward.lines.size());
  CHECK(outward.lines[0].type == geomhair::crest_type::ridge);
  CHECK(inward.lines[0].type == geomhair::crest_type::ravine);
  CHECK(inward.lines[0].strength == doctest::Approx(outward.lines[0].strength).epsilon(1e-9));
  CHECK(inward.lines[0].points.size() == outward.lines[0].points.size());
}

TEST_CASE("paraboloid z = 2x2 + y2: a crest on x = 0 and ridges on x = 0 and y = 0") {
  auto patch =
      geomhair_test::graph_patch([](double x, double y) { return 2 * x * x + y * y; }, -1, 1, -1, 1, 60, 60, 0.2);
  for (Eigen::Index f = 0; f < patch.F.rows(); ++f) std::swap(patch.F(f, 1), patch.F(f, 2));  // normals down: convex
  const auto arrays = geomhair::to_canonical_mesh(builtin(patch));
  const auto crest = geomhair::crest_lines(arrays, arrays.normals);
  const double tolerance = 0.03;  // under a grid cell (2/60)
  // Crest lines: maxima of k_max with k_max > |k_min|: only x = 0 qualifies.
  REQUIRE(crest.lines.size() == 1);
  double worst_x = 0, extent_y = 0;
  for (const auto& p : crest.lines[0].points) {
    worst_x = std::max(worst_x, std::abs(p.x()));
    extent_y = std::max(extent_y, std::abs(p.y()));
  }
  CHECK(worst_x < tolerance);
  CHECK(extent_y > 0.9);
  // All extrema (Porteous ridges): x = 0 (maximum of k_max), y = 0 beyond the umbilics at
  // (±1/4, 0) (minimum of k_max) and y = 0 between them (extremum of k_min).
  // Beyond the umbilics k_max varies slowly across y = 0 (a shallow minimum), so e is smoothed
  // once there.
  geomhair::crest_params smoothed;
  smoothed.smoothing_iterations = 1;
  const auto field = geomhair::crest_lines(arrays, arrays.normals, smoothed).field;
  geomhair::crest_trace_params all;
  all.crests_only = false;
  const auto lines = geomhair::trace_crest_lines(arrays, field, all);
  double covered_x_axis = 0, covered_y_axis = 0;
  for (const auto& line : lines) {
    if (line.length < 0.3) continue;
    double max_x = 0, max_y = 0;
    for (const auto& p : line.points) {
      max_x = std::max(max_x, std::abs(p.x()));
      max_y = std::max(max_y, std::abs(p.y()));
    }
    const bool on_x0 = max_x < tolerance, on_y0 = max_y < tolerance;
    INFO("line of type " << int(line.type) << " length " << line.length << " max |x| " << max_x << " max |y| "
                         << max_y);
    CHECK((on_x0 || on_y0));
    if (on_x0) covered_y_axis += line.length;
    if (on_y0) {
      double x_span = 0;
      for (const auto& p : line.points) x_span = std::max(x_span, std::abs(p.x()));
      covered_x_axis += line.length;
    }
  }
  MESSAGE("ridge length on x = 0: " << covered_y_axis << ", on y = 0: " << covered_x_axis);
  CHECK(covered_y_axis > 2.5);  // the curve (0, y, y²), |y| < 0.95, is 2.9 long
  CHECK(covered_x_axis > 3.0);  // (x, 0, 2x²), |x| < 0.95: 4.4 long, less the gaps at the umbilics
}

TEST_CASE("Dupin cyclides: torus and cylinder give no line after filtering") {
  for (int which = 0; which < 2; ++which) {
    const auto m = which == 0 ? geomhair_test::torus(1.0, 0.35, 160, 60) : geomhair_test::cylinder(0.5, 2.0, 80, 80);
    const auto result = geomhair::crest_lines(builtin(m));
    MESSAGE(std::string(which == 0 ? "torus" : "cylinder")
            << ":"
            << ": traced " << result.traced << ", kept " << result.lines.size());
    CHECK(result.lines.empty());
    // They are removed by the cyclideness filter, not for want of candidates.
    geomhair::crest_params loose;
    loose.filter.min_cyclideness = 0;
    const auto unfiltered = geomhair::crest_lines(builtin(m), loose);
    CHECK(!unfiltered.lines.empty());
  }
}

TEST_CASE("crest lines do not depend on the halfedge numbering or the thread count") {
  const auto m = geomhair_test::ellipsoid(1.0, 0.7, 0.4, 4);
  const auto r1 = geomhair::crest_lines(builtin(m));
  const auto r2 = geomhair::crest_lines(test_mesh(m, true));  // another model, other halfedge numbers
  const int threads = geomhair::thread_count();
  geomhair::set_thread_count(1);
  const auto r3 = geomhair::crest_lines(test_mesh(m, true));
  geomhair::set_thread_count(threads);
  for (const auto* r : {&r2, &r3}) {
    REQUIRE(r->lines.size() == r1.lines.size());
    for (std::size_t l = 0; l < r1.lines.size(); ++l) {
      CHECK(r->lines[l].points == r1.lines[l].points);
      CHECK(r->lines[l].strength == r1.lines[l].strength);
    }
  }
}

TEST_CASE("open and tiny and degenerate meshes run without errors") {
  // An open patch with a hole-free border, an isolated vertex and a sliver.
  auto patch = geomhair_test::graph_patch([](double x, double y) { return std::sin(3 * x) * std::cos(2 * y); }, -1, 1,
                                          -1, 1, 20, 20, 0.3);
  patch.V.conservativeResize(patch.V.rows() + 1, 3);
  patch.V.row(patch.V.rows() - 1) << 9, 9, 9;
  CHECK_NOTHROW(geomhair::crest_lines(test_mesh(patch)));
  // A single triangle, a tetrahedron, an empty mesh.
  geomhair_test::VF tri;
  tri.V.resize(3, 3);
  tri.V << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  tri.F.resize(1, 3);
  tri.F << 0, 1, 2;
  CHECK(geomhair::crest_lines(test_mesh(tri)).lines.empty());
  geomhair_test::VF tet;
  tet.V.resize(4, 3);
  tet.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  tet.F.resize(4, 3);
  tet.F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  CHECK(geomhair::crest_lines(test_mesh(tet)).lines.empty());
  geomhair_test::VF empty;
  empty.V.resize(0, 3);
  empty.F.resize(0, 3);
  CHECK(geomhair::crest_lines(test_mesh(empty)).lines.empty());
  // Flat patch: no curvature, no line.
  const auto flat = geomhair_test::graph_patch([](double, double) { return 0.0; }, 0, 1, 0, 1, 10, 10, 0.3);
  CHECK(geomhair::crest_lines(test_mesh(flat)).lines.empty());
}

TEST_CASE("hair-like grooves: ridges and ravines along the grooves give guides along the strands") {
  // A unit sphere with 16 grooves running pole to pole, r = 1 + 0.02 w sin(16 phi) with w the
  // distance to the axis: ridges and ravines lie on meridians, like strands combed from the crown.
  for (double noise : {0.0, 0.0003}) {
    auto m = geomhair_test::icosphere(5);
    for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
      const Eigen::Vector3d p = m.V.row(i).transpose();
      const double w = std::sqrt(std::max(0.0, 1 - p.z() * p.z()));
      m.V.row(i) = (p * (1 + 0.02 * w * std::sin(16 * std::atan2(p.y(), p.x())))).transpose();
    }
    geomhair_test::add_noise(m, noise * geomhair_test::diagonal(m), 4);
    const auto result = geomhair::crest_lines(builtin(m));
    const auto guides = geomhair::crest_orientations(result.lines);
    std::size_t ridges = 0, along = 0, counted = 0;
    for (const auto& line : result.lines) ridges += line.type == geomhair::crest_type::ridge;
    // Analytic truth: the surface is mirror-symmetric about the meridian planes through the
    // groove crests (sin 16 phi = 1) and troughs (sin 16 phi = -1), so ridges lie on the first
    // and ravines on the second. Distance along the parallel to the nearest such meridian:
    double worst = 0, mean = 0;
    std::size_t near = 0;
    for (const auto& line : result.lines) {
      const double phase = line.type == geomhair::crest_type::ridge ? M_PI / 2 : -M_PI / 2;
      for (const auto& p : line.points) {
        if (std::abs(p.z()) > 0.6) continue;
        const double off = std::remainder(16 * std::atan2(p.y(), p.x()) - phase, 2 * M_PI) / 16;
        const double d = std::abs(off) * std::hypot(p.x(), p.y());
        worst = std::max(worst, d);
        mean += d;
        ++near;
      }
    }
    REQUIRE(near > 500);
    mean /= double(near);
    MESSAGE("noise " << noise << ": distance of line points to their meridian: mean "
                     << mean / geomhair_test::diagonal(m) << " D, worst " << worst / geomhair_test::diagonal(m)
                     << " D (groove period " << 2 * M_PI / 16 << ")");
    CHECK(mean < 0.002 * geomhair_test::diagonal(m));
    CHECK(worst < 0.01 * geomhair_test::diagonal(m));
    for (std::size_t i = 0; i < guides.size(); ++i) {
      const Eigen::Vector3d p = guides.positions.row(Eigen::Index(i)).transpose();
      if (std::abs(p.z()) > 0.6) continue;  // the grooves meet at the poles
      const Eigen::Vector3d east = Eigen::Vector3d(-p.y(), p.x(), 0).normalized();
      const Eigen::Vector3d north = p.normalized().cross(east);
      ++counted;
      along += std::abs(guides.directions.row(Eigen::Index(i)).dot(north)) > 0.9;
    }
    MESSAGE("noise " << noise << ": " << result.lines.size() << " lines (" << ridges << " ridges), fits over "
                     << result.rings << " rings; " << along << " of " << counted << " guides along the meridians");
    CHECK(ridges >= 15);
    CHECK(ridges <= 17);
    CHECK(result.lines.size() - ridges >= 14);
    REQUIRE(counted > 1000);
    CHECK(double(along) > 0.98 * double(counted));
  }
}
