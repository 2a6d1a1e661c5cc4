#include <geomhair/core/random.hpp>
#include <geomhair/image/lift.hpp>
#include <geomhair/image/multiview_orientations.hpp>
#include <geomhair/image/ridge_detector.hpp>

#include "grooved_mesh.hpp"
#include "image_test_support.hpp"

namespace {
using geomhair_test::pi;

double line_angle_degrees(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180 / pi;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 1e9 : v[v.size() / 2];
}
}  // namespace

TEST_CASE("lifting: a surface direction projected to the image lifts back to itself") {
  geomhair::rng random(4);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d eye(random.uniform(-2, 2), random.uniform(-2, 2), random.uniform(3, 5));
    const geomhair::camera cam = geomhair::look_at(eye, {random.uniform(-0.2, 0.2), 0, 0}, {0, 1, 0}, 40, 200, 150);
    // A surface point in front of the camera with a random normal facing it and a tangent.
    const Eigen::Vector3d P(random.uniform(-0.5, 0.5), random.uniform(-0.5, 0.5), random.uniform(-0.5, 0.5));
    Eigen::Vector3d n =
        (cam.center - P).normalized() + 0.6 * Eigen::Vector3d(random.normal(), random.normal(), random.normal());
    n.normalize();
    Eigen::Vector3d t = n.cross(Eigen::Vector3d(random.normal(), random.normal(), random.normal())).normalized();
    const Eigen::Vector3d p0 = cam.project(P), p1 = cam.project(P + 1e-6 * t);
    const double theta = std::atan2(p1.y() - p0.y(), p1.x() - p0.x());
    const Eigen::Vector3d lifted = geomhair::lift_direction(cam, p0.x(), p0.y(), theta, n, 0.05);
    if (lifted.squaredNorm() == 0) continue;                     // view plane and tangent plane too close: dropped
    CHECK(lifted.dot(t) == doctest::Approx(1.0).epsilon(1e-6));  // same line and same sense
    // The folded angle (theta + pi) gives the same line, opposite sense.
    const Eigen::Vector3d folded = geomhair::lift_direction(cam, p0.x(), p0.y(), theta + pi, n, 0.05);
    CHECK(folded.dot(t) == doctest::Approx(-1.0).epsilon(1e-6));
  }
}

TEST_CASE("lifting: voxel merge keeps a point per cube, averages directions as axes, keeps near-surface points") {
  geomhair::oriented_points pts;
  pts.positions.resize(5, 3);
  pts.directions.resize(5, 3);
  pts.weights.resize(5);
  pts.positions << 0.1, 0.1, 0.1, 0.15, 0.12, 0.11, 0.9, 0.1, 0.1, 0.12, 0.13, 0.14, 1.5, 1.5, 1.5;
  const double a = 10 * pi / 180;
  pts.directions << std::cos(a), std::sin(a), 0, -std::cos(a), std::sin(a), 0, 0, 0, 1, 1, 0, 0, 0, 1, 0;
  pts.weights << 1, 1, 0.5, 1, 0.25;
  pts.line_ids = {7, 8, 9, 10, 11};
  const auto merged = geomhair::merge_oriented_points(pts, 0.5);
  merged.validate();
  REQUIRE(merged.size() == 3);
  // First cube: three points; the axial mean of +10, -10 (as 170) and 0 degrees is 0 degrees.
  CHECK(std::abs(merged.directions(0, 0)) == doctest::Approx(1.0).epsilon(1e-9));
  CHECK(merged.line_ids[1] == 9);
  CHECK(merged.weights[0] == doctest::Approx(1.0));
  CHECK(merged.positions.row(1).isApprox(pts.positions.row(2)));
  // Points far from the "surface" (the plane z = 0.1 here) are dropped.
  const auto near = geomhair::keep_points_near_surface(
      pts, [](const Eigen::Vector3d& p) { return std::abs(p.z() - 0.1); }, 0.05);
  CHECK(near.size() == 4);
  CHECK_THROWS_AS(geomhair::merge_oriented_points(pts, 0), geomhair::error);
}

TEST_CASE("orientations from renders of a grooved cylinder agree with the grooves' known direction") {
  image_test::grooved_cylinder shape;
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  shape.build(V, F);
  const Eigen::MatrixXd N = image_test::simple_vertex_normals(V, F);
  geomhair::multiview_params params;
  params.rig.views = 4;
  params.rig.elevations_degrees = {0, 20};
  params.rig.width = params.rig.height = 192;
  params.rig.up = Eigen::Vector3d(0, 0, 1);
  params.rig.front = Eigen::Vector3d(1, 0, 0);
  std::size_t views_seen = 0, skeleton_pixels = 0;
  const auto points = geomhair::multiview_orientations(V, F, N, geomhair::ridge_detector(), params, {},
                                                       [&](std::size_t, const geomhair::multiview_view& view) {
                                                         ++views_seen;
                                                         for (auto v : view.skeleton.data) skeleton_pixels += v;
                                                       });
  points.validate();
  CHECK(views_seen == 4);
  CHECK(points.size() > 500);
  std::vector<double> errors;
  double worst_distance = 0;
  for (Eigen::Index i = 0; i < Eigen::Index(points.size()); ++i) {
    const Eigen::Vector3d p = points.positions.row(i).transpose();
    errors.push_back(line_angle_degrees(points.directions.row(i).transpose(), shape.direction(p)));
    worst_distance = std::max(worst_distance, std::abs(std::hypot(p.x(), p.y()) - shape.radius));
  }
  const double median_error = median(errors);
  MESSAGE("ridge detector: " << points.size() << " points, median angular error " << median_error << " degrees");
  CHECK(median_error < 10.0);
  // The points lie on the mesh (within the groove depth of the radius).
  CHECK(worst_distance <= shape.depth + 1e-9);
}
