#include <geomhair/core/random.hpp>
#include <geomhair/image/morphology.hpp>
#include <geomhair/image/threshold.hpp>

#include <cstdio>

#include "image_test_support.hpp"

using geomhair::byte_image;

namespace {
int count_on(const byte_image& img) {
  int n = 0;
  for (auto v : img.data) n += v != 0;
  return n;
}
}  // namespace

TEST_CASE("morphology: rectangle dilation, erosion and closing, odd and even windows") {
  byte_image dot(21, 21, 1, 0);
  dot(10, 10) = 1;
  const byte_image d7 = geomhair::dilate(dot, 7, 5);
  CHECK(count_on(d7) == 35);
  CHECK(d7(7, 8) == 1);
  CHECK(d7(13, 12) == 1);
  CHECK(d7(6, 10) == 0);
  CHECK(d7(10, 13) == 0);
  // Even window: offsets [-2, 1].
  const byte_image d4 = geomhair::dilate(dot, 4, 4);
  CHECK(count_on(d4) == 16);
  CHECK(d4(8, 8) == 1);
  CHECK(d4(11, 11) == 1);
  CHECK(d4(12, 12) == 0);
  // Erosion undoes the dilation of the dot; closing is dilation then the mirrored erosion.
  CHECK(geomhair::erode(d7, 7, 5).data == dot.data);
  CHECK(geomhair::erode(d4, 4, 4).data == dot.data);
  // Two blocks with a 3-pixel gap join under a 4-wide closing, not under a 3-wide one.
  byte_image blocks(30, 10, 1, 0);
  for (int y = 2; y < 8; ++y)
    for (int x = 2; x < 28; ++x) blocks(x, y) = x < 12 || x >= 15;
  CHECK(geomhair::close(blocks, 4, 1)(13, 5) == 1);
  CHECK(geomhair::close(blocks, 3, 1)(13, 5) == 0);
  // Closing does not shift, and treats the image as continuing with background.
  byte_image full(12, 12, 1, 1);
  CHECK(geomhair::close(full, 5, 5).data == full.data);
  byte_image corner(12, 12, 1, 0);
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 12; ++x) corner(x, y) = (x < 3 && y < 9) || (y < 3 && x < 9);
  const byte_image closed_corner = geomhair::close(corner, 4, 4);
  CHECK(closed_corner(0, 0) == 1);
  CHECK(closed_corner(5, 5) == 0);
  CHECK(count_on(geomhair::erode(full, 3, 3)) == 100);
  CHECK(count_on(geomhair::erode(full, 3, 3, true)) == 144);
}

TEST_CASE("morphology: holes, components and small-component removal") {
  byte_image ring(20, 20, 1, 0);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) {
      const double r = std::hypot(x - 9.5, y - 9.5);
      ring(x, y) = r > 4 && r < 7;
    }
  const byte_image disk = geomhair::fill_holes(ring);
  CHECK(disk(9, 9) == 1);
  CHECK(disk(0, 0) == 0);
  CHECK(count_on(disk) > count_on(ring));
  // Components: a diagonal pair is one 8-component and two 4-components.
  byte_image img(8, 8, 1, 0);
  img(1, 1) = img(2, 2) = 1;
  img(5, 5) = img(5, 6) = img(6, 6) = 1;
  int count = 0;
  auto labels = geomhair::connected_components(img, count);
  CHECK(count == 2);
  CHECK(labels[img.index(1, 1)] == labels[img.index(2, 2)]);
  CHECK(labels[img.index(0, 0)] == -1);
  geomhair::connected_components(img, count, 4);
  CHECK(count == 3);
  const byte_image big = geomhair::remove_small_components(img, 3);
  CHECK(count_on(big) == 3);
  CHECK(big(5, 6) == 1);
  CHECK(big(1, 1) == 0);
}

TEST_CASE("morphology: the outer boundary of a silhouette is removed, inner strokes stay") {
  // An edge map: a circle's outline (the silhouette edge) with strokes inside.
  const int n = 120;
  byte_image edges(n, n, 1, 0);
  byte_image mask(n, n, 1, 0);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const double r = std::hypot(x - 60.0, y - 60.0);
      mask(x, y) = r < 45;
      if (std::abs(r - 45) < 1.5) edges(x, y) = 1;
      if (r < 35 && (x % 10 == 0)) edges(x, y) = 1;  // vertical strokes
    }
  const byte_image* const silhouettes[2] = {nullptr, &mask};
  for (const byte_image* silhouette : silhouettes) {
    const byte_image cleaned = geomhair::remove_outer_boundary(edges, {}, silhouette);
    int outline = 0, strokes = 0;
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double r = std::hypot(x - 60.0, y - 60.0);
        if (std::abs(r - 45) < 1.5) outline += cleaned(x, y);
        if (r < 35 && x % 10 == 0) strokes += cleaned(x, y);
      }
    CHECK_MESSAGE(outline == 0, "silhouette given: " << (silhouette != nullptr));
    CHECK(strokes == [&] {
      int s = 0;
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) s += std::hypot(x - 60.0, y - 60.0) < 35 && x % 10 == 0;
      return s;
    }());
  }
}

TEST_CASE("otsu: two well separated classes, constant images, masks") {
  std::vector<float> values;
  for (int i = 0; i < 300; ++i) values.push_back(0.1f + 0.0002f * float(i % 50));
  for (int i = 0; i < 100; ++i) values.push_back(0.8f + 0.0005f * float(i % 40));
  const double t = geomhair::otsu_threshold(values);
  for (std::size_t i = 0; i < values.size(); ++i) CHECK((double(values[i]) > t) == (i >= 300));
  CHECK(geomhair::otsu_threshold(std::vector<float>{0.5f, 0.5f}) == 0.5);
  CHECK_THROWS_AS(geomhair::otsu_threshold(std::vector<float>{}), geomhair::error);
  geomhair::float_image img(4, 1, 1);
  img.data = {0.0f, 0.2f, 0.9f, 5.0f};
  byte_image mask(4, 1, 1, 1);
  mask(3, 0) = 0;
  const double tm = geomhair::otsu_threshold(img, &mask);
  CHECK(tm < 0.9);
  const byte_image fg = geomhair::threshold_image(img, tm, &mask);
  CHECK(fg(0, 0) == 0);
  CHECK(fg(2, 0) == 1);
  CHECK(fg(3, 0) == 0);  // masked out
}

TEST_CASE("otsu matches scikit-image's threshold_otsu to the bit") {
  GEOMHAIR_REQUIRE_PYTHON("numpy skimage");
  geomhair_test::temp_dir dir("image_otsu_peer");
  geomhair::rng random(5);
  std::string list;
  std::vector<std::vector<float>> sets;
  for (int k = 0; k < 6; ++k) {
    std::vector<float> v;
    const int n = 500 + 300 * k;
    for (int i = 0; i < n; ++i) {
      const double x = random.uniform() < 0.3 + 0.1 * k ? random.normal(0.7, 0.05 + 0.02 * k) : random.normal(0.2, 0.1);
      v.push_back(float(x * (k + 1)));
    }
    sets.push_back(v);
  }
  // One line per set: the values as exact decimal floats.
  std::string text;
  for (const auto& v : sets) {
    for (float x : v) {
      char b[32];
      std::snprintf(b, sizeof b, "%.9g ", double(x));
      text += b;
    }
    text += "\n";
  }
  geomhair_test::write_text(dir / "values.txt", text);
  geomhair_test::write_text(dir / "otsu.py",
                            "import sys, numpy as np\nfrom skimage.filters import threshold_otsu\n"
                            "for line in open(sys.argv[1]):\n"
                            "    v = np.array([float(t) for t in line.split()], dtype=np.float32).astype(np.float64)\n"
                            "    print(repr(float(threshold_otsu(v))))\n");
  std::string output, command = "'";
  command.append(geomhair_test::python())
      .append("' '")
      .append(dir / "otsu.py")
      .append("' '")
      .append(dir / "values.txt")
      .append("'");
  REQUIRE(geomhair_test::run(command, &output) == 0);
  std::istringstream in(output);
  for (const auto& v : sets) {
    double theirs = 0;
    REQUIRE(static_cast<bool>(in >> theirs));
    CHECK(geomhair::otsu_threshold(v) == theirs);
  }
}
