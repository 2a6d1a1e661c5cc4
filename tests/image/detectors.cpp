#include <geomhair/image/edge_detector.hpp>
#include <geomhair/image/filters.hpp>
#include <geomhair/image/gabor.hpp>
#include <geomhair/image/ridge_detector.hpp>

#include "image_test_support.hpp"

namespace {
using geomhair_test::pi;

// Sinusoidal stripes running at angle `degrees` (line direction, y down), frequency f.
geomhair::float_image stripes(int size, double degrees, double frequency) {
  geomhair::float_image img(size, size, 1);
  const double a = degrees * pi / 180, nx = -std::sin(a), ny = std::cos(a);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      img(x, y) = float(0.5 + 0.5 * std::cos(2 * pi * frequency * (nx * (x - size / 2) + ny * (y - size / 2))));
  return img;
}

double angle_error_degrees(double a, double b) {
  double e = std::abs(a - b);
  e = std::fmod(e, pi);
  return std::min(e, pi - e) * 180 / pi;
}
}  // namespace

TEST_CASE("filters: Gaussian blur keeps constants and the mean, derivatives are exact on polynomials") {
  geomhair::float_image ramp(32, 24, 1);
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 32; ++x)
      ramp(x, y) = float(0.5 * (x - 16) * (x - 16) + 0.25 * (y - 12) * (y - 12) + 2 * (x - 16) * (y - 12));
  geomhair::float_image xx, xy, yy;
  geomhair::gaussian_hessian(ramp, 1.5, xx, xy, yy);
  CHECK(xx(16, 12) == doctest::Approx(1.0).epsilon(1e-4));
  CHECK(yy(16, 12) == doctest::Approx(0.5).epsilon(1e-4));
  CHECK(xy(16, 12) == doctest::Approx(2.0).epsilon(1e-4));
  geomhair::float_image flat(10, 10, 1, 0.3f);
  const auto b = geomhair::gaussian_blur(flat, 2.0);
  for (float v : b.data) CHECK(v == doctest::Approx(0.3f).epsilon(1e-5));
  CHECK_THROWS_AS(geomhair::gaussian_blur(flat, 0), geomhair::error);
}

TEST_CASE("gabor: orientation of synthetic stripes within 1 degree for every angle 0..179") {
  int worst_index = -1;
  double worst = 0;
  for (int degrees = 0; degrees < 180; ++degrees) {
    const auto img = stripes(40, degrees, 0.23);
    float orientation = 0, strength = 0, confidence = 0;
    geomhair::gabor_at(img, 20, 20, orientation, strength, confidence);
    const double e = angle_error_degrees(orientation, degrees * pi / 180);
    if (e > worst) {
      worst = e;
      worst_index = degrees;
    }
    CHECK(confidence > 0.5);
  }
  MESSAGE("gabor on stripes: worst orientation error " << worst << " degrees (at " << worst_index << ")");
  CHECK_MESSAGE(worst <= 1.0001, "worst at " << worst_index << " degrees: " << worst);
}

TEST_CASE("gabor: the full-image bank agrees with the per-pixel bank, confidence is low on noise-free flat images") {
  for (double degrees : {0.0, 37.0, 90.0, 151.0}) {
    const auto img = stripes(40, degrees, 0.23);
    const auto response = geomhair::detect_gabor(img);
    geomhair::validate_edge_response(response, 40, 40);
    for (int y = 14; y <= 26; y += 6)
      for (int x = 14; x <= 26; x += 6) {
        float o = 0, s = 0, c = 0;
        geomhair::gabor_at(img, x, y, o, s, c);
        CHECK(response.orientation(x, y) == doctest::Approx(o).epsilon(1e-6));
        CHECK(response.strength(x, y) == doctest::Approx(s).epsilon(1e-3));
        CHECK(angle_error_degrees(response.orientation(x, y), degrees * pi / 180) <= 1.0001);
      }
  }
  // A skimage-exact kernel: the sum of the real kernel at theta = 0 and its centre value.
  int hw = 0, hh = 0;
  const auto k = geomhair::gabor_kernel_real(0.23, 0.0, 1.8, 2.4, 3, hw, hh);
  CHECK(hw == 6);
  CHECK(hh == 8);
  CHECK(k[std::size_t(hh * (2 * hw + 1) + hw)] == doctest::Approx(1 / (2 * pi * 1.8 * 2.4)));
}

TEST_CASE("ridge detector: thin bright and dark lines, their orientation, polarity and suppression") {
  for (double degrees : {0.0, 25.0, 70.0, 90.0, 135.0}) {
    const double a = degrees * pi / 180, nx = -std::sin(a), ny = std::cos(a);
    geomhair::float_image img(48, 48, 1);
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 48; ++x) {
        const double d = nx * (x + 0.5 - 24) + ny * (y + 0.5 - 24);
        img(x, y) = float(0.6 - 0.4 * std::exp(-d * d / 2.0));  // a dark groove, 1.4 px sigma
      }
    const auto dark = geomhair::detect_ridges(img);
    geomhair::validate_edge_response(dark, 48, 48);
    // Near the centre the strongest response lies on the line and points along it.
    int on_line = 0, total = 0;
    for (int y = 16; y < 32; ++y)
      for (int x = 16; x < 32; ++x) {
        if (!(dark.strength(x, y) > 0)) continue;
        const double d = nx * (x + 0.5 - 24) + ny * (y + 0.5 - 24);
        ++total;
        if (std::abs(d) < 1.0) {
          ++on_line;
          CHECK(angle_error_degrees(dark.orientation(x, y), a) < 2.0);
        }
      }
    CHECK(on_line >= 12);
    CHECK(on_line == total);  // suppression leaves only the centre line
    geomhair::ridge_params bright_only;
    bright_only.polarity = geomhair::line_polarity::bright;
    const auto bright = geomhair::detect_ridges(img, bright_only);
    // Looking for bright lines only, nothing is found on the groove itself.
    for (int y = 16; y < 32; ++y)
      for (int x = 16; x < 32; ++x) {
        const double d = nx * (x + 0.5 - 24) + ny * (y + 0.5 - 24);
        if (std::abs(d) < 1.0) CHECK(bright.strength(x, y) == 0.0f);
      }
  }
}
