// Agreement of strands with orientation guides: undirected angles to the nearest guide within a radius.

#include "geomhair_test.hpp"

#include <geomhair/recon/guide_agreement.hpp>

TEST_CASE("guide agreement: strands along, across and far from the guides") {
  geomhair::oriented_points g;
  const int n = 50;
  g.positions.resize(n, 3);
  g.directions.resize(n, 3);
  g.weights = Eigen::VectorXd::Ones(n);
  g.line_ids.assign(n, 0);
  for (int i = 0; i < n; ++i) g.positions.row(i) << 0.01 * i, 0, 0, g.directions.row(i) << -1, 0, 0;  // sign ignored
  geomhair::strand_set s;
  s.points.resize(15, 3);
  for (int i = 0; i < 5; ++i) {
    s.points.row(i) << 0.1 * i, 0.001, 0;         // along
    s.points.row(5 + i) << 0.2, 0.01 * i, 0.001;  // across (y)
    s.points.row(10 + i) << 0.1 * i, 5, 0;        // far away
  }
  s.counts = {5, 5, 5};
  const geomhair::guide_agreement a = geomhair::measure_guide_agreement(s, g, 0.05);
  CHECK(a.segments == 12);
  CHECK(a.share_near_guides == doctest::Approx(8.0 / 12));
  // 4 segments at 0 and 4 at 90 degrees: the median (upper middle) is 90, the mean 45.
  CHECK(a.mean_angle_degrees == doctest::Approx(45).epsilon(0.02));
  CHECK(a.median_angle_degrees == doctest::Approx(90).epsilon(0.02));
  CHECK_THROWS_AS(geomhair::measure_guide_agreement(s, g, 0), geomhair::error);
}
