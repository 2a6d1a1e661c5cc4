#include <geomhair/core/oriented_points.hpp>

#include "geomhair_test.hpp"

TEST_CASE("oriented_points: append and validate") {
  geomhair::oriented_points a, b;
  a.positions = Eigen::MatrixXd::Zero(2, 3);
  a.directions = Eigen::MatrixXd::Zero(2, 3);
  a.directions.col(0).setOnes();
  a.weights = Eigen::VectorXd::Ones(2);
  a.line_ids = {0, 0};
  b = a;
  b.line_ids = {1, 1};
  a.append(b);
  CHECK(a.size() == 4);
  CHECK(a.line_ids[3] == 1);
  CHECK_NOTHROW(a.validate());
  a.directions(1, 0) = 2.0;
  CHECK_THROWS_AS(a.validate(), geomhair::error);
  a.directions(1, 0) = 1.0;
  a.weights.resize(3);
  CHECK_THROWS_AS(a.validate(), geomhair::error);
}
