// Strand sets: invariants, selection and appending, arc-length resampling, smoothing,
// length and curvature statistics, root-local frames.

#include <geomhair/core/random.hpp>
#include <geomhair/strands/resample_strands.hpp>
#include <geomhair/strands/strand_frames.hpp>
#include <geomhair/strands/strand_set.hpp>
#include <geomhair/strands/strand_statistics.hpp>

#include <cmath>
#include <vector>

#include "geomhair_test.hpp"
#include "strand_test_support.hpp"

namespace {

constexpr double pi = 3.14159265358979323846;

// An arc of radius r over `angle` radians in the xy plane, n points, starting at (r, 0, 0).
Eigen::MatrixXd arc(double r, double angle, int n) {
  Eigen::MatrixXd p(n, 3);
  for (int i = 0; i < n; ++i) {
    const double a = angle * i / (n - 1);
    p.row(i) << r * std::cos(a), r * std::sin(a), 0;
  }
  return p;
}

}  // namespace

TEST_CASE("strand set: offsets, validation, selection and appending keep attributes") {
  geomhair::strand_set s = strands_test::small_set();
  const auto o = s.offsets();
  CHECK(o == std::vector<std::size_t>{0, 3, 4, 9, 11});
  s.validate();
  int L = -1;
  CHECK_FALSE(s.is_uniform(&L));
  CHECK(strands_test::uniform_set(3, 7).is_uniform(&L));
  CHECK(L == 7);

  geomhair::strand_set bad = s;
  bad.counts[0] = 4;
  CHECK_THROWS_AS(bad.validate(), geomhair::error);
  bad = s;
  bad.points(5, 1) = std::nan("");
  CHECK_THROWS_AS(bad.validate(), geomhair::error);
  bad = s;
  bad.thickness.conservativeResize(10);
  CHECK_THROWS_AS(bad.validate(), geomhair::error);
  bad = s;
  bad.root_uv = Eigen::MatrixXd::Zero(3, 2);
  CHECK_THROWS_AS(bad.validate(), geomhair::error);

  // Selecting strands 2 and 0 copies their points and attributes in that order.
  const geomhair::strand_set picked = geomhair::select_strands(s, {2, 0});
  REQUIRE(picked.counts == std::vector<int>{5, 3});
  CHECK(picked.points.topRows(5) == s.points.middleRows(4, 5));
  CHECK(picked.points.bottomRows(3) == s.points.topRows(3));
  CHECK(picked.thickness.head(5) == s.thickness.segment(4, 5));
  CHECK(picked.colors.bottomRows(3) == s.colors.topRows(3));
  CHECK_THROWS_AS(geomhair::select_strands(s, {4}), geomhair::error);

  // Appending: attributes both sides have survive, one-sided ones are dropped.
  geomhair::strand_set joined = s;
  geomhair::append_strands(joined, picked);
  joined.validate();
  CHECK(joined.num_strands() == 6);
  CHECK(joined.thickness.size() == 19);
  geomhair::append_strands(joined, strands_test::small_set(false));
  joined.validate();
  CHECK(joined.num_strands() == 10);
  CHECK(joined.thickness.size() == 0);
  CHECK(joined.colors.size() == 0);
  geomhair::strand_set empty;
  geomhair::append_strands(empty, s);
  CHECK(empty.thickness == s.thickness);
}

TEST_CASE("resample: L points evenly spaced by arc length, ends kept, attributes interpolated") {
  // An L-shape of uneven segments (arc lengths 0, 1, 1.5, 4) and a finely sampled half circle.
  Eigen::MatrixXd p(4, 3);
  p << 0, 0, 0, 1, 0, 0, 1, 0.5, 0, 1, 3, 0;
  geomhair::strand_set s = geomhair::make_strand_set({p, arc(2.0, pi, 181)});
  s.thickness.resize(185);
  for (int i = 0; i < 185; ++i) s.thickness[i] = i;
  const geomhair::strand_set r = geomhair::resample_strands(s, 9);
  r.validate();
  REQUIRE(r.counts == std::vector<int>{9, 9});
  // The L-shape has length 4: points every 0.5 along it.
  for (int j = 0; j < 9; ++j) {
    const double t = 0.5 * j;
    const Eigen::RowVector3d expected = t <= 1 ? Eigen::RowVector3d(t, 0, 0) : Eigen::RowVector3d(1, t - 1, 0);
    CHECK((r.points.row(j) - expected).norm() < 1e-12);
  }
  // Thickness follows the arc: 0 at the root, 1 at the corner (t = 1), 2 at y = 0.5, 3 at the
  // tip, and a fifth of the way from 2 to 3 at t = 2.
  CHECK(r.thickness[0] == doctest::Approx(0));
  CHECK(r.thickness[2] == doctest::Approx(1));
  CHECK(r.thickness[3] == doctest::Approx(2));
  CHECK(r.thickness[4] == doctest::Approx(2.2));
  CHECK(r.thickness[8] == doctest::Approx(3));
  // The arc: root and tip exact, the chords all equal.
  CHECK(r.points.row(9) == s.points.row(4));
  CHECK(r.points.row(17) == s.points.row(184));
  const double chord = (r.points.row(10) - r.points.row(9)).norm();
  for (int j = 10; j < 18; ++j)
    CHECK((r.points.row(j) - r.points.row(j - 1)).norm() == doctest::Approx(chord).epsilon(1e-3));
  // Lengths: the L-shape keeps its length exactly (its corner is a sample), the arc loses little.
  const Eigen::VectorXd len = geomhair::strand_lengths(r);
  CHECK(len[0] == doctest::Approx(4.0));
  CHECK(len[1] == doctest::Approx(geomhair::strand_lengths(s)[1]).epsilon(0.01));

  // Default L = 100, as the research code; single points and zero-length strands become copies.
  Eigen::MatrixXd single(1, 3), still(3, 3);
  single << 1, 2, 3;
  still.rowwise() = Eigen::RowVector3d(4, 5, 6);
  const geomhair::strand_set d = geomhair::resample_strands(geomhair::make_strand_set({p, single, still}));
  CHECK(d.counts == std::vector<int>(3, 100));
  CHECK(d.points.row(100) == Eigen::RowVector3d(1, 2, 3));
  CHECK(d.points.row(299) == Eigen::RowVector3d(4, 5, 6));
  CHECK_THROWS_AS(geomhair::resample_strands(s, 1), geomhair::error);
  CHECK_THROWS_AS(geomhair::resample_strands(geomhair::make_strand_set({Eigen::MatrixXd(0, 3)})), geomhair::error);
}

TEST_CASE("smooth: ends fixed, straight strands unchanged, kinks reduced") {
  Eigen::MatrixXd line(5, 3), zigzag(9, 3);
  for (int i = 0; i < 5; ++i) line.row(i) << i, 2 * i, -i;
  for (int i = 0; i < 9; ++i) zigzag.row(i) << i, (i % 2) ? 1.0 : 0.0, 0;
  geomhair::strand_set s = geomhair::make_strand_set({line, zigzag});
  const geomhair::strand_set before = s;
  geomhair::smooth_strands(s, 4, 0.5);
  CHECK((s.points.topRows(5) - line).norm() < 1e-12);
  CHECK(s.points.row(5) == before.points.row(5));
  CHECK(s.points.row(13) == before.points.row(13));
  const Eigen::VectorXd k0 = geomhair::strand_point_curvature(before), k1 = geomhair::strand_point_curvature(s);
  CHECK(k1.segment(5, 9).maxCoeff() < 0.5 * k0.segment(5, 9).maxCoeff());
  geomhair::smooth_strands(s, 0, 0.5);  // no passes: nothing moves
  CHECK_THROWS_AS(geomhair::smooth_strands(s, 1, 0.0), geomhair::error);
  CHECK_THROWS_AS(geomhair::smooth_strands(s, -1, 0.5), geomhair::error);
}

TEST_CASE("statistics: lengths, circle curvature 1/r, summary") {
  const double r = 0.05;
  Eigen::MatrixXd two(2, 3);
  two << 0, 0, 0, 0, 0, 0.3;
  const geomhair::strand_set s = geomhair::make_strand_set({arc(r, pi, 181), two, Eigen::MatrixXd(0, 3)});
  const Eigen::VectorXd len = geomhair::strand_lengths(s);
  REQUIRE(len.size() == 3);
  CHECK(len[0] == doctest::Approx(pi * r).epsilon(1e-4));
  CHECK(len[1] == doctest::Approx(0.3));
  CHECK(len[2] == 0);
  const Eigen::VectorXd k = geomhair::strand_point_curvature(s);
  REQUIRE(k.size() == 183);
  CHECK(k[0] == 0);
  CHECK(k[180] == 0);
  for (int i = 1; i < 180; ++i) CHECK(k[i] == doctest::Approx(1 / r).epsilon(1e-3));
  const geomhair::strand_summary sum = geomhair::summarize_strands(s);
  CHECK(sum.strands == 3);
  CHECK(sum.points == 183);
  CHECK(sum.points_per_strand.max == 181);
  CHECK(sum.points_per_strand.median == 2);
  CHECK(sum.length.max == doctest::Approx(0.3));
  CHECK(sum.length.min == 0);
  CHECK(sum.segment_length.max == doctest::Approx(0.3));
  CHECK(sum.curvature.median == doctest::Approx(1 / r).epsilon(1e-3));
  CHECK(sum.box_max.z() == doctest::Approx(0.3));
  const geomhair::json j = sum.to_json();
  CHECK(j.contains("length"));
  CHECK(j.contains("bounding_box"));
}

TEST_CASE("root frames: orthonormal right-handed, t along UV u, local and world invert") {
  const Eigen::Vector3d root(0.1, 0.2, 0.3), normal(0, 0, 2), u(1, 0, 0.5);
  const geomhair::root_frame f = geomhair::make_root_frame(root, normal, u);
  CHECK((f.n - Eigen::Vector3d::UnitZ()).norm() < 1e-15);
  CHECK((f.t - Eigen::Vector3d::UnitX()).norm() < 1e-15);
  CHECK((f.b - Eigen::Vector3d::UnitY()).norm() < 1e-15);
  // Any normal and u: orthonormal, right-handed.
  geomhair::rng g(7);
  std::vector<geomhair::root_frame> frames;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d n(g.uniform(-1, 1), g.uniform(-1, 1), g.uniform(-1, 1));
    const geomhair::root_frame fr =
        geomhair::make_root_frame(Eigen::Vector3d(i, 0, 0), n, i == 2 ? n : Eigen::Vector3d(1, 1, 0));
    const Eigen::Matrix3d m = fr.basis();
    CHECK((m.transpose() * m - Eigen::Matrix3d::Identity()).norm() < 1e-12);
    CHECK(m.determinant() == doctest::Approx(1));
    CHECK((fr.n - n.normalized()).norm() < 1e-12);
    frames.push_back(fr);
  }
  CHECK_THROWS_AS(geomhair::make_root_frame(root, Eigen::Vector3d::Zero(), u), geomhair::error);
  // A strand growing along the normal is along +z locally; world -> local -> world is the identity.
  Eigen::MatrixXd out(3, 3);
  for (int i = 0; i < 3; ++i) out.row(i) = (frames[0].root + 0.1 * i * frames[0].n).transpose();
  const geomhair::strand_set s = geomhair::make_strand_set({out, arc(1, 1, 4), arc(2, 2, 5)});
  const geomhair::strand_set local = geomhair::strands_to_local(s, frames);
  for (int i = 0; i < 3; ++i) CHECK((local.points.row(i) - Eigen::RowVector3d(0, 0, 0.1 * i)).norm() < 1e-12);
  const geomhair::strand_set back = geomhair::strands_to_world(local, frames);
  CHECK((back.points - s.points).norm() < 1e-12);
  CHECK_THROWS_AS(geomhair::strands_to_local(s, {frames[0]}), geomhair::error);
}
