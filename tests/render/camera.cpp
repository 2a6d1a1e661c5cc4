#include <geomhair/render/camera.hpp>
#include <geomhair/render/view_rig.hpp>

#include "geomhair_test.hpp"

using geomhair::camera;

TEST_CASE("look_at gives an orthonormal right-handed frame looking at the target") {
  const camera cam = geomhair::look_at({1, 2, 5}, {0, 0, 0}, {0, 1, 0}, 40, 320, 240);
  CHECK((cam.rotation * cam.rotation.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  CHECK(cam.rotation.determinant() == doctest::Approx(1.0));
  CHECK(cam.forward().isApprox(-Eigen::Vector3d(1, 2, 5).normalized(), 1e-12));
  // The target projects to the image centre; world up points up the image (negative v).
  const Eigen::Vector3d t = cam.project({0, 0, 0});
  CHECK(t.x() == doctest::Approx(160));
  CHECK(t.y() == doctest::Approx(120));
  CHECK(t.z() == doctest::Approx(std::sqrt(30.0)));
  CHECK(cam.project({0, 0.1, 0}).y() < 120);
  // The vertical field of view spans the image height.
  const double half = std::tan(20 * 3.14159265358979323846 / 180);
  const Eigen::Vector3d top = cam.unproject(160, 0, 1.0);
  CHECK(cam.to_camera(top).y() == doctest::Approx(-half));
}

TEST_CASE("project and unproject are inverse, ray points through the pixel") {
  const camera cam = geomhair::look_at({0.3, -0.2, 2}, {0.1, 0.1, 0}, {0, 1, 0.2}, 55, 64, 48);
  const Eigen::Vector3d X(0.25, -0.1, 0.4);
  const Eigen::Vector3d p = cam.project(X);
  CHECK(cam.unproject(p.x(), p.y(), p.z()).isApprox(X, 1e-12));
  const Eigen::Vector3d r = cam.ray(p.x(), p.y());
  CHECK(r.isApprox((X - cam.center).normalized(), 1e-12));
  const Eigen::Matrix4d E = cam.extrinsic_matrix();
  const Eigen::Vector4d Xc = E * X.homogeneous();
  const Eigen::Vector3d uvw = cam.intrinsic_matrix() * Xc.head<3>();
  CHECK((uvw.head<2>() / uvw.z()).isApprox(p.head<2>(), 1e-12));
}

TEST_CASE("look_at rejects degenerate input") {
  CHECK_THROWS_AS(geomhair::look_at({0, 0, 1}, {0, 0, 1}, {0, 1, 0}, 40, 10, 10), geomhair::error);
  CHECK_THROWS_AS(geomhair::look_at({0, 1, 0}, {0, 0, 0}, {0, 1, 0}, 40, 10, 10), geomhair::error);
  CHECK_THROWS_AS(geomhair::look_at({0, 0, 1}, {0, 0, 0}, {0, 1, 0}, 0, 10, 10), geomhair::error);
  CHECK_THROWS_AS(geomhair::look_at({0, 0, 1}, {0, 0, 0}, {0, 1, 0}, 40, 0, 10), geomhair::error);
}

TEST_CASE("camera JSON round trip") {
  const camera cam = geomhair::look_at({0.3, -0.2, 2}, {0.1, 0.1, 0}, {0, 1, 0}, 55, 64, 48);
  const camera back = geomhair::camera_from_json(geomhair::json::parse(geomhair::camera_to_json(cam).dump()));
  CHECK(back.width == 64);
  CHECK(back.height == 48);
  CHECK(back.rotation.isApprox(cam.rotation, 1e-15));
  CHECK(back.center.isApprox(cam.center, 1e-15));
  CHECK(back.fx == cam.fx);
  geomhair::json bad = geomhair::camera_to_json(cam);
  bad["rotation"] = geomhair::json::array({1, 0, 0, 0, 2, 0, 0, 0, 1});
  CHECK_THROWS_AS(geomhair::camera_from_json(bad), geomhair::error);
}

TEST_CASE("view_rig frames the box from every camera, ring by ring") {
  const Eigen::Vector3d lo(-1, -0.5, -0.8), hi(1.2, 1.5, 0.9);
  geomhair::view_rig_params params;
  params.views = 11;
  params.width = 200;
  params.height = 100;
  const auto cams = geomhair::view_rig(lo, hi, params);
  REQUIRE(cams.size() == 11);
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  const double distance = (cams[0].center - centre).norm();
  const double pi = 3.14159265358979323846;
  // 11 views over three rings: 4, 4, 3.
  const int ring_of[11] = {0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2};
  for (std::size_t k = 0; k < cams.size(); ++k) {
    const camera& c = cams[k];
    CHECK((c.center - centre).norm() == doctest::Approx(distance));
    const double elevation = std::asin((c.center - centre).normalized().y()) * 180 / pi;
    CHECK(elevation == doctest::Approx(params.elevations_degrees[std::size_t(ring_of[k])]));
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d X(corner & 1 ? hi.x() : lo.x(), corner & 2 ? hi.y() : lo.y(), corner & 4 ? hi.z() : lo.z());
      const Eigen::Vector3d p = c.project(X);
      CHECK(p.z() > 0);
      CHECK(p.x() >= 0);
      CHECK(p.x() <= 200);
      CHECK(p.y() >= 0);
      CHECK(p.y() <= 100);
    }
  }
  // Azimuth 0 of the first ring looks from +z (front).
  CHECK((cams[0].center - centre).x() == doctest::Approx(0).epsilon(1e-9));
  CHECK((cams[0].center - centre).z() > 0);
  CHECK_THROWS_AS(geomhair::view_rig(lo, hi, geomhair::view_rig_params{0}), geomhair::error);
}
