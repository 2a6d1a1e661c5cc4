#include <geomhair/core/parallel.hpp>
#include <geomhair/core/random.hpp>
#include <geomhair/render/rasterize.hpp>
#include <geomhair/render/shading.hpp>

#include <cstring>

#include "geomhair_test.hpp"
#include "render_test_meshes.hpp"

using geomhair::camera;

namespace {

// Depth (camera z) of the ray through pixel (x, y) hitting the sphere (c, r), or -1 on a miss.
double sphere_depth(const camera& cam, int x, int y, const Eigen::Vector3d& c, double r,
                    Eigen::Vector3d* hit = nullptr) {
  const Eigen::Vector3d d = cam.ray(x + 0.5, y + 0.5);
  const Eigen::Vector3d o = cam.center - c;
  const double b = o.dot(d), disc = b * b - (o.squaredNorm() - r * r);
  if (disc < 0) return -1;
  const double t = -b - std::sqrt(disc);
  const Eigen::Vector3d X = cam.center + t * d;
  if (hit) *hit = X;
  return cam.to_camera(X).z();
}

}  // namespace

TEST_CASE("rasterizer: depth and normals of a tessellated sphere match the analytic sphere") {
  const Eigen::Vector3d c(0.1, -0.05, 0.2);
  const double r = 0.5;
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  render_test::uv_sphere(c, r, 96, 192, V, F);
  const camera cam = geomhair::look_at(c + Eigen::Vector3d(0.3, 0.4, 2.0), c, {0, 1, 0}, 35, 96, 80);
  const auto buf = geomhair::rasterize_triangles(V, F, cam);
  const auto normals = geomhair::normal_image(V, F, render_test::sphere_normals(V, c), cam, buf);
  // The chord error of the tessellation bounds how far the mesh lies inside the sphere.
  // (half the angular step in each direction; a quad's centre sags about twice as much).
  const double sag = r * (1 - std::cos(3.14159265358979323846 / 192));
  int inside = 0, mismatched = 0;
  double worst_depth = 0, worst_angle = 0;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      Eigen::Vector3d hit = Eigen::Vector3d::Zero();
      const double z = sphere_depth(cam, x, y, c, r, &hit);
      const bool seen = buf.covered(x, y);
      const Eigen::Vector3d n_true = (hit - c).normalized();
      const double grazing = z > 0 ? -n_true.dot(cam.ray(x + 0.5, y + 0.5)) : 0;
      if (z > 0 && grazing > 0.2) {
        // Well inside the silhouette: must be covered, at the right depth and normal.
        ++inside;
        if (!seen) {
          ++mismatched;
          continue;
        }
        const double dz = std::abs(double(buf.depth[buf.index(x, y)]) - z);
        worst_depth = std::max(worst_depth, dz * grazing);  // distance along the normal
        const std::size_t i = buf.index(x, y);
        const Eigen::Vector3d n(normals.at_index(i, 0), normals.at_index(i, 1), normals.at_index(i, 2));
        worst_angle = std::max(worst_angle, std::acos(std::min(1.0, n.dot(n_true))));
        // The surface point from face + barycentrics reprojects into this pixel.
        const Eigen::Vector3d p = cam.project(geomhair::surface_point(V, F, buf, x, y));
        // (within the 1/256-pixel snapping of the vertices)
        CHECK(std::abs(p.x() - (x + 0.5)) < 4e-3);
        CHECK(std::abs(p.y() - (y + 0.5)) < 4e-3);
      } else if (z < 0) {
        // Clearly outside the sphere's silhouette: never covered.
        if (seen) ++mismatched;
      }
    }
  MESSAGE("sphere: " << inside << " pixels, worst depth error " << worst_depth << " (chord sag " << sag
                     << "), worst normal error " << worst_angle * 180 / 3.14159265358979323846 << " degrees");
  CHECK(inside > 2000);
  CHECK(mismatched == 0);
  CHECK(worst_depth < 2.5 * sag);
  CHECK(worst_angle < 0.5 * 3.14159265358979323846 / 180);  // interpolated vertex normals: < 0.5 degree
}

namespace {

// Coverage count of every pixel when each face is rasterized on its own.
std::vector<int> coverage_counts(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const camera& cam) {
  std::vector<int> count(std::size_t(cam.width * cam.height), 0);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::MatrixXi one = F.row(f);
    const auto buf = geomhair::rasterize_triangles(V, one, cam);
    for (std::size_t i = 0; i < count.size(); ++i) count[i] += buf.face[i] >= 0;
  }
  return count;
}

// A camera looking down -z at the plane z = 0 from z = 1, so world (x, y) maps to pixel
// (x * f + cx, -y * f + cy) exactly (f = 16: one world unit is 16 pixels).
camera plane_camera(int size) {
  camera cam = geomhair::look_at({0, 0, 1}, {0, 0, 0}, {0, 1, 0}, 90, size, size);
  cam.fx = cam.fy = 16;
  cam.cx = cam.cy = size / 2.0;
  return cam;
}

}  // namespace

TEST_CASE("rasterizer is watertight: shared edges and vertices cover every pixel exactly once") {
  // A jittered grid of triangles whose corners sit on pixel centres, edges on pixel rows and
  // columns, and diagonals through pixel centres: every tie case of the top-left rule.
  const int size = 48, n = 6;
  const camera cam = plane_camera(size);
  geomhair::rng random(3);
  Eigen::MatrixXd V((n + 1) * (n + 1), 3);
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) {
      // Pixel-centre positions (k + 0.5 pixels) from -1.5 to 1.5 world units, interior ones jittered by whole pixels.
      double px = -24 + 8.0 * j + 0.5, py = -24 + 8.0 * i + 0.5;
      if (i > 0 && i < n && j > 0 && j < n) {
        px += double(random.below(5)) - 2;
        py += double(random.below(5)) - 2;
      }
      V.row(i * (n + 1) + j) << px / 16, py / 16, 0;
    }
  Eigen::MatrixXi F(2 * n * n, 3);
  int f = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const int a = i * (n + 1) + j, b = a + 1, c = a + n + 2, d = a + n + 1;
      if ((i + j) % 2) {
        F.row(f++) << a, b, c;
        F.row(f++) << a, c, d;
      } else {
        F.row(f++) << a, b, d;
        F.row(f++) << b, c, d;
      }
    }
  const auto count = coverage_counts(V, F, cam);
  // Pixels strictly inside the grid's outline (x, y in [0.5, 47.5] covers the grid from -23.5 to 24.5 px).
  int total = 0;
  for (int y = 1; y < size - 1; ++y)
    for (int x = 1; x < size - 1; ++x) {
      CHECK_MESSAGE(count[std::size_t(y * size + x)] == 1, "pixel " << x << "," << y);
      total += count[std::size_t(y * size + x)];
    }
  CHECK(total == (size - 2) * (size - 2));
  // A fan of triangles around a vertex on a pixel centre covers that centre exactly once.
  Eigen::MatrixXd Vf(9, 3);
  Vf.row(0) << 0.5 / 16, 0.5 / 16, 0;
  for (int k = 0; k < 8; ++k) {
    const double a = k * 3.14159265358979323846 / 4;
    Vf.row(1 + k) << (0.5 + 10 * std::cos(a)) / 16, (0.5 + 10 * std::sin(a)) / 16, 0;
  }
  Eigen::MatrixXi Ff(8, 3);
  for (int k = 0; k < 8; ++k) Ff.row(k) << 0, 1 + k, 1 + (k + 1) % 8;
  const auto fan = coverage_counts(Vf, Ff, cam);
  for (int y = 20; y < 29; ++y)
    for (int x = 20; x < 29; ++x) CHECK(fan[std::size_t(y * size + x)] == 1);
}

TEST_CASE("rasterizer clips at the near plane and stays watertight there") {
  // A large quad (two triangles) in the plane y = -0.5 reaching behind the camera.
  const camera cam = geomhair::look_at({0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 90, 40, 40);
  Eigen::MatrixXd V(4, 3);
  V << -5, -0.5, 3, 5, -0.5, 3, 5, -0.5, -50, -5, -0.5, -50;
  Eigen::MatrixXi F(2, 3);
  F << 0, 1, 2, 0, 2, 3;
  const auto count = coverage_counts(V, F, cam);
  const auto buf = geomhair::rasterize_triangles(V, F, cam);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) {
      const Eigen::Vector3d d = cam.ray(x + 0.5, y + 0.5);
      // The ray meets the plane in front of the camera, within the quad, when it points down
      // enough; skip pixels near the far edge's horizon.
      const double t = d.y() < 0 ? -0.5 / d.y() : -1;
      const Eigen::Vector3d hit = t * d;
      const bool expected = t > 0 && std::abs(hit.x()) < 5 && hit.z() > -50;
      if (t > 0 && (std::abs(std::abs(hit.x()) - 5) < 0.3 || std::abs(hit.z() + 50) < 2)) continue;
      CHECK(count[std::size_t(y * 40 + x)] == (expected ? 1 : 0));
      if (expected) CHECK(double(buf.depth[buf.index(x, y)]) == doctest::Approx(-hit.z()).epsilon(1e-5));
    }
}

TEST_CASE("rasterizer output does not depend on the thread count, ties go to the lower face") {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  render_test::uv_sphere({0, 0, 0}, 1, 24, 48, V, F);
  // A second copy of the sphere: every pixel ties, the lower face index must win.
  Eigen::MatrixXd V2(2 * V.rows(), 3);
  V2 << V, V;
  Eigen::MatrixXi F2(2 * F.rows(), 3);
  F2 << F, (F.array() + int(V.rows())).matrix();
  const camera cam = geomhair::look_at({0, 0.5, 3}, {0, 0, 0}, {0, 1, 0}, 45, 64, 64);
  geomhair::set_thread_count(1);
  const auto one = geomhair::rasterize_triangles(V2, F2, cam);
  geomhair::set_thread_count(2);
  const auto two = geomhair::rasterize_triangles(V2, F2, cam);
  geomhair::set_thread_count(0);
  CHECK(one.face == two.face);
  CHECK(std::memcmp(one.depth.data(), two.depth.data(), one.depth.size() * sizeof(float)) == 0);
  CHECK(one.covered_count() > 1000);
  for (std::int32_t f : one.face) CHECK(f < F.rows());
}

TEST_CASE("rasterizer culls back faces on request and rejects bad input") {
  const camera cam = geomhair::look_at({0, 0, 3}, {0, 0, 0}, {0, 1, 0}, 45, 32, 32);
  Eigen::MatrixXd V(3, 3);
  V << -1, -1, 0, 1, -1, 0, 0, 1, 0;
  Eigen::MatrixXi front(1, 3), back(1, 3);
  front << 0, 1, 2;  // counter-clockwise seen from +z: normal +z, towards the camera
  back << 0, 2, 1;
  geomhair::raster_params cull;
  cull.cull_back_faces = true;
  CHECK(geomhair::rasterize_triangles(V, front, cam, cull).covered_count() > 100);
  CHECK(geomhair::rasterize_triangles(V, back, cam, cull).covered_count() == 0);
  CHECK(geomhair::rasterize_triangles(V, back, cam).covered_count() > 100);
  Eigen::MatrixXi bad(1, 3);
  bad << 0, 1, 3;
  CHECK_THROWS_AS(geomhair::rasterize_triangles(V, bad, cam), geomhair::error);
  Eigen::MatrixXd nan = V;
  nan(0, 0) = std::nan("");
  CHECK_THROWS_AS(geomhair::rasterize_triangles(nan, front, cam), geomhair::error);
  // Everything behind the camera: nothing drawn.
  const camera away = geomhair::look_at({0, 0, 3}, {0, 0, 6}, {0, 1, 0}, 45, 32, 32);
  CHECK(geomhair::rasterize_triangles(V, front, away).covered_count() == 0);
}

TEST_CASE("head-light shading of a sphere is Lambert's cosine law seen from the light") {
  const Eigen::Vector3d c(0, 0, 0);
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  render_test::uv_sphere(c, 1, 64, 128, V, F);
  const camera cam = geomhair::look_at({0, 0, 4}, c, {0, 1, 0}, 40, 64, 64);
  geomhair::headlight_params params;
  params.ambient = 0.05;
  params.diffuse = 0.7;
  params.specular = 0.25;
  params.shininess = 8;
  params.background = 0.5f;
  geomhair::raster_buffers buf;
  const auto img = geomhair::render_headlight(V, F, render_test::sphere_normals(V, c), cam, params, &buf);
  REQUIRE(img.channels == 1);
  double worst = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      Eigen::Vector3d hit = Eigen::Vector3d::Zero();
      const double z = sphere_depth(cam, x, y, c, 1, &hit);
      const float v = img(x, y);
      if (!buf.covered(x, y)) {
        CHECK(v == 0.5f);
        continue;
      }
      if (z < 0) continue;
      const double ndotl = (hit - c).normalized().dot((cam.center - hit).normalized());
      if (ndotl < 0.3) continue;
      const double expected = 0.05 + 0.7 * ndotl + 0.25 * std::pow(ndotl, 8);
      worst = std::max(worst, std::abs(v - expected));
    }
  CHECK(worst < 5e-3);
  CHECK(img(32, 32) == doctest::Approx(1.0).epsilon(1e-3));
}
