// Orientation guides on polylines.
#include "geomhair_test.hpp"

#include <geomhair/core/random.hpp>
#include <geomhair/crest/crest_orientations.hpp>

namespace {

std::vector<Eigen::Vector3d> circle(int n, double r) {
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) p.push_back({r * std::cos(2 * M_PI * i / n), r * std::sin(2 * M_PI * i / n), 0.3});
  return p;
}

}  // namespace

TEST_CASE("straight line: every direction is the line's") {
  std::vector<Eigen::Vector3d> p;
  const Eigen::Vector3d d = Eigen::Vector3d(1, 2, -0.5).normalized();
  for (int i = 0; i < 20; ++i) p.push_back(Eigen::Vector3d(0.1, 0.2, 0.3) + 0.01 * i * d);
  std::vector<Eigen::Vector3d> dirs;
  std::vector<double> weights;
  const auto r = geomhair::polyline_orientations(p, false, {}, dirs, weights);
  REQUIRE(r.kept);
  REQUIRE(dirs.size() == p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    CHECK(dirs[i].dot(d) == doctest::Approx(1).epsilon(1e-12));  // signed along the traversal
    CHECK(weights[i] == doctest::Approx(1).epsilon(1e-9));
  }
  CHECK(r.flips == 0);
}

TEST_CASE("closed circle: tangents with windows that wrap around") {
  const auto p = circle(40, 2.0);
  std::vector<Eigen::Vector3d> dirs;
  std::vector<double> weights;
  const auto r = geomhair::polyline_orientations(p, true, {}, dirs, weights);
  REQUIRE(r.kept);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector3d tangent(-p[i].y(), p[i].x(), 0);
    CHECK(std::abs(dirs[i].dot(tangent.normalized())) > 0.999);
    CHECK(dirs[i].norm() == doctest::Approx(1));
  }
  // Consistent signs all the way round, including across the start.
  for (std::size_t i = 0; i < p.size(); ++i) CHECK(dirs[i].dot(dirs[(i + 1) % p.size()]) > 0.9);
}

TEST_CASE("a fold is flipped and the flip carries on") {
  // Out along x, then straight back along the same line, offset a little.
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < 10; ++i) p.push_back({0.1 * i, 0, 0});
  for (int i = 9; i >= 0; --i) p.push_back({0.1 * i + 0.05, 0.002, 0});
  geomhair::crest_orientation_params params;
  params.max_dot_std = 10;  // keep it whatever the spread, to look at the flips
  std::vector<Eigen::Vector3d> dirs;
  std::vector<double> weights;
  const auto r = geomhair::polyline_orientations(p, false, params, dirs, weights);
  REQUIRE(r.kept);
  CHECK(r.flips >= 1);
  for (std::size_t i = 1; i < dirs.size(); ++i) CHECK(dirs[i].dot(dirs[i - 1]) > -0.8);
  CHECK(std::abs(dirs.back().x()) > 0.9);
}

TEST_CASE("line filters: too short or too jagged") {
  std::vector<Eigen::Vector3d> dirs;
  std::vector<double> weights;
  std::vector<Eigen::Vector3d> two{{0, 0, 0}, {1, 0, 0}};
  CHECK(!geomhair::polyline_orientations(two, false, {}, dirs, weights).kept);
  CHECK(dirs.empty());
  std::vector<Eigen::Vector3d> three{{0, 0, 0}, {1, 0, 0}, {2, 0.1, 0}};
  CHECK(geomhair::polyline_orientations(three, false, {}, dirs, weights).kept);
  // Random points: directions jump around.
  geomhair::rng random(3);
  std::vector<Eigen::Vector3d> jagged;
  for (int i = 0; i < 60; ++i) jagged.push_back({random.uniform(), random.uniform(), random.uniform()});
  const auto r = geomhair::polyline_orientations(jagged, false, {}, dirs, weights);
  MESSAGE("random polyline: dot std " << r.dot_std);
  CHECK(!r.kept);
  CHECK(r.dot_std >= 0.6);
}

TEST_CASE("adaptive windows: sharp corners use narrow windows") {
  // An L shape: the directions away from the corner are exact.
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i <= 10; ++i) p.push_back({0.1 * i, 0, 0});
  for (int i = 1; i <= 10; ++i) p.push_back({1.0, 0.1 * i, 0});
  std::vector<Eigen::Vector3d> dirs;
  std::vector<double> weights;
  const auto r = geomhair::polyline_orientations(p, false, {}, dirs, weights);
  REQUIRE(r.kept);
  CHECK(std::abs(dirs[3].x()) > 0.999);
  CHECK(std::abs(dirs[17].y()) > 0.999);
  CHECK(weights[10] < weights[3]);
}

TEST_CASE("crest_orientations: oriented points with line ids") {
  std::vector<geomhair::crest_line> lines(3);
  lines[0].points = circle(30, 1.0);
  lines[0].closed = true;
  lines[1].points = {{0, 0, 0}, {1, 0, 0}};  // too short: no guide
  for (int i = 0; i < 8; ++i) lines[2].points.push_back({0, 0.2 * i, 1});
  const auto guides = geomhair::crest_orientations(lines);
  CHECK_NOTHROW(guides.validate());
  REQUIRE(guides.size() == 38);
  CHECK(guides.line_ids.front() == 0);
  CHECK(guides.line_ids.back() == 2);
  CHECK(std::abs(guides.directions(37, 1)) == doctest::Approx(1));
}
