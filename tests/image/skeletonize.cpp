#include <geomhair/image/skeletonize.hpp>

#include "image_test_support.hpp"

TEST_CASE("skeletonize is bit-identical to scikit-image on blobs, holes, lines, diagonals, staircases and noise") {
  GEOMHAIR_REQUIRE_PYTHON("numpy scipy skimage");
  geomhair_test::temp_dir dir("image_skeleton_peer");
  std::string output;
  REQUIRE_MESSAGE(image_test::run_skeleton_peer("cases '" + dir / "cases.bin" + "'", &output) == 0, output);
  const auto cases = image_test::read_ghsk(dir / "cases.bin", 2);
  REQUIRE(cases.size() >= 110);
  for (const auto& c : cases) {
    const geomhair::byte_image ours = geomhair::skeletonize(c.images[0]);
    std::size_t differ = 0, on = 0;
    for (std::size_t i = 0; i < ours.data.size(); ++i) {
      differ += ours.data[i] != c.images[1].data[i];
      on += c.images[1].data[i];
    }
    CHECK_MESSAGE(differ == 0, c.name << ": " << differ << " pixels differ from scikit-image (" << on << " on)");
  }
}

TEST_CASE("skeletonize: a bar thins to its centre line, the skeleton is stable and inside the input") {
  geomhair::byte_image bar(30, 11, 1, 0);
  for (int y = 3; y < 8; ++y)
    for (int x = 2; x < 28; ++x) bar(x, y) = 255;
  const auto skel = geomhair::skeletonize(bar);
  int count = 0, off_centre = 0;
  for (int y = 0; y < 11; ++y)
    for (int x = 0; x < 30; ++x) {
      CHECK(skel(x, y) <= 1);
      if (skel(x, y)) {
        off_centre += y != 5;  // only where the line turns into the bar's corners
        CHECK(bar(x, y) != 0);
        ++count;
      }
    }
  CHECK(count >= 20);
  CHECK(off_centre <= 4);
  CHECK(geomhair::skeletonize(skel).data == skel.data);
  CHECK(geomhair::skeletonize(geomhair::byte_image()).empty());
  CHECK_THROWS_AS(geomhair::skeletonize(geomhair::byte_image(4, 4, 3)), geomhair::error);
}
