#include <geomhair/core/parallel.hpp>
#include <geomhair/render/lines.hpp>
#include <geomhair/render/rasterize.hpp>

#include <cstring>

#include "geomhair_test.hpp"

using geomhair::camera;

namespace {
// Looks down -z from z = 1 with 16 pixels per world unit: world (x, y) -> pixel (16 x + 16, 16 - 16 y).
camera flat_camera() {
  camera cam = geomhair::look_at({0, 0, 1}, {0, 0, 0}, {0, 1, 0}, 90, 32, 32);
  cam.fx = cam.fy = 16;
  cam.cx = cam.cy = 16;
  return cam;
}
// The world point seen at pixel position (u, v) at camera depth `depth` (1: the plane z = 0).
Eigen::Vector3d world(double u, double v, double depth = 1) { return flat_camera().unproject(u, v, depth); }
}  // namespace

TEST_CASE("lines: a width-1 line covers one pixel per column, colours interpolate along it") {
  const camera cam = flat_camera();
  Eigen::MatrixXd P(2, 3);
  P.row(0) = world(2.5, 10.5).transpose();
  P.row(1) = world(28.5, 16.5).transpose();
  Eigen::MatrixXi E(1, 2);
  E << 0, 1;
  Eigen::MatrixXd C(2, 3);
  C << 1, 0, 0, 0, 0, 1;
  geomhair::float_image img(32, 32, 3, 0.0f);
  std::vector<float> depth;
  geomhair::rasterize_lines(cam, P, E, C, img, depth);
  for (int x = 0; x < 32; ++x) {
    int hits = 0;
    for (int y = 0; y < 32; ++y) hits += img(x, y, 0) + img(x, y, 2) > 0;
    CHECK(hits == (x >= 2 && x <= 28 ? 1 : 0));
  }
  // The line's middle is the centre of pixel (15, 13): half red, half blue.
  CHECK(img(15, 13, 0) == doctest::Approx(0.5).epsilon(1e-6));
  CHECK(img(15, 13, 2) == doctest::Approx(0.5).epsilon(1e-6));
  CHECK(depth[13 * 32 + 15] == doctest::Approx(1.0));
  // Width 3 covers three pixels per column.
  geomhair::float_image thick(32, 32, 3, 0.0f);
  std::vector<float> d2;
  Eigen::MatrixXd H(2, 3);
  H.row(0) = world(2.5, 16.5).transpose();
  H.row(1) = world(28.5, 16.5).transpose();
  geomhair::line_params wide;
  wide.width = 3;
  geomhair::rasterize_lines(cam, H, E, Eigen::MatrixXd::Ones(1, 3), thick, d2, wide);
  int column = 0;
  for (int y = 0; y < 32; ++y) column += thick(10, y, 1) > 0;
  CHECK(column == 3);
}

TEST_CASE("lines: the depth test hides lines behind a surface and shows lines on it") {
  const camera cam = flat_camera();
  // A square at z = 0 covering the left half of the picture.
  Eigen::MatrixXd V(4, 3);
  V << -1, -1, 0, 0, -1, 0, 0, 1, 0, -1, 1, 0;
  Eigen::MatrixXi F(2, 3);
  F << 0, 1, 2, 0, 2, 3;
  const auto buf = geomhair::rasterize_triangles(V, F, cam);
  Eigen::MatrixXd P(4, 3);
  P.row(0) = world(1.5, 8.5, 1.2).transpose();  // behind the square on the left, in front of nothing on the right
  P.row(1) = world(30.5, 8.5, 1.2).transpose();
  P.row(2) = world(1.5, 20.5, 1.0).transpose();  // on the square's plane
  P.row(3) = world(30.5, 20.5, 1.0).transpose();
  const Eigen::MatrixXi E = geomhair::polyline_edges({2, 2});
  REQUIRE(E.rows() == 2);
  geomhair::float_image img(32, 32, 3, 0.0f);
  std::vector<float> depth = buf.depth;
  geomhair::rasterize_lines(cam, P, E, Eigen::MatrixXd::Ones(1, 3), img, depth);
  CHECK(img(5, 8, 0) == 0.0f);   // hidden
  CHECK(img(25, 8, 0) == 1.0f);  // nothing in front
  CHECK(img(5, 20, 0) == 1.0f);  // lies on the surface: within the depth tolerance
  CHECK(depth[8 * 32 + 25] == doctest::Approx(1.2));
}

TEST_CASE("lines: near clipping, thread-count independence and bad input") {
  const camera cam = geomhair::look_at({0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 90, 48, 48);
  // Many segments criss-crossing, some reaching behind the camera.
  const int n = 300;
  Eigen::MatrixXd P(2 * n, 3);
  Eigen::MatrixXd C(2 * n, 3);
  for (int i = 0; i < n; ++i) {
    const double a = i * 0.37, b = i * 0.11;
    P.row(2 * i) << std::cos(a), std::sin(a), -1 - 0.5 * std::sin(b);
    P.row(2 * i + 1) << -std::cos(a + 1), std::sin(b), (i % 7 == 0) ? 2.0 : -2 + std::cos(a);
    C.row(2 * i) << (i % 3) / 2.0, 0.5, 1;
    C.row(2 * i + 1) << 1, (i % 5) / 4.0, 0;
  }
  Eigen::MatrixXi E(n, 2);
  for (int i = 0; i < n; ++i) E.row(i) << 2 * i, 2 * i + 1;
  auto draw = [&](int threads) {
    geomhair::set_thread_count(threads);
    geomhair::float_image img(48, 48, 3, 0.0f);
    std::vector<float> depth;
    geomhair::rasterize_lines(cam, P, E, C, img, depth);
    return img;
  };
  const auto one = draw(1), two = draw(2);
  geomhair::set_thread_count(0);
  CHECK(std::memcmp(one.data.data(), two.data.data(), one.data.size() * sizeof(float)) == 0);
  int drawn = 0;
  for (std::size_t i = 0; i < one.pixel_count(); ++i) drawn += one.at_index(i, 2) + one.at_index(i, 0) > 0;
  CHECK(drawn > 200);
  geomhair::float_image img(48, 48, 3, 0.0f);
  std::vector<float> depth;
  Eigen::MatrixXi bad(1, 2);
  bad << 0, 2 * n;
  CHECK_THROWS_AS(geomhair::rasterize_lines(cam, P, bad, C, img, depth), geomhair::error);
  geomhair::float_image wrong(10, 10, 3, 0.0f);
  CHECK_THROWS_AS(geomhair::rasterize_lines(cam, P, E, C, wrong, depth), geomhair::error);
}
