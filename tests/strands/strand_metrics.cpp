#include <geomhair/strands/strand_metrics.hpp>

#include <geomhair/core/random.hpp>

#include "geomhair_test.hpp"
#include "strand_test_support.hpp"

using geomhair::strand_set;

namespace {
// A straight strand along +x from `start`, `n` points `step` apart.
Eigen::MatrixXd line(const Eigen::Vector3d& start, int n, double step,
                     const Eigen::Vector3d& dir = Eigen::Vector3d::UnitX()) {
  Eigen::MatrixXd p(n, 3);
  for (int i = 0; i < n; ++i) p.row(i) = (start + dir.normalized() * step * i).transpose();
  return p;
}
strand_set random_strands(std::uint64_t seed, int strands, int L, double extent = 0.01) {
  geomhair::rng r(seed);
  std::vector<Eigen::MatrixXd> lines;
  for (int s = 0; s < strands; ++s) {
    Eigen::MatrixXd p(L, 3);
    Eigen::Vector3d x(r.uniform(-extent, extent), r.uniform(-extent, extent), r.uniform(-extent, extent));
    Eigen::Vector3d d(r.normal(), r.normal(), r.normal());
    for (int i = 0; i < L; ++i) {
      p.row(i) = x.transpose();
      d = (d.normalized() + 0.3 * Eigen::Vector3d(r.normal(), r.normal(), r.normal())).normalized();
      x += 0.002 * d;
    }
    lines.push_back(p);
  }
  return geomhair::make_strand_set(lines);
}
}  // namespace

TEST_CASE("metrics: a set against itself scores 1 everywhere, consistency included") {
  const strand_set s = random_strands(1, 200, 30);
  const auto m = geomhair::evaluate_strands(s, s);
  REQUIRE(m.thresholds.size() == 4);
  CHECK(m.predicted_points == 200 * 29);
  for (const auto& t : m.thresholds) {
    CHECK(t.precision == 1.0);
    CHECK(t.recall == 1.0);
    CHECK(t.f1 == 1.0);
    CHECK(t.strand_consistency == 1.0);
  }
  const auto j = m.to_json();
  CHECK(j.at("thresholds")[0].at("mm").as_number() == 2);
  CHECK(j.at("thresholds")[0].at("deg").as_number() == 20);
  CHECK(j.at("thresholds")[3].at("deg").as_number() == 90);
  CHECK(j.at("thresholds")[1].at("f1").as_number() == 1.0);
}

TEST_CASE("metrics: hand-computed cases, in millimetres") {
  geomhair::strand_metrics_options o;
  o.mm_per_unit = 1;
  // Ground truth: one strand along +x, points at x = 0..10 (10 oriented points).
  const strand_set gt = geomhair::make_strand_set({line({0, 0, 0}, 11, 1)});
  // Prediction: 4 oriented points 2.5 mm above the first half of it (x = 0..4 -> 5 points),
  // so within 3 and 4 mm but not 2 mm.
  const strand_set pred = geomhair::make_strand_set({line({0, 2.5, 0}, 5, 1)});
  auto m = geomhair::evaluate_strands(pred, gt, o);
  // Precision: every predicted point has a gt point 2.5 mm away with the same direction.
  CHECK(m.thresholds[0].precision == 0.0);
  CHECK(m.thresholds[1].precision == 1.0);
  CHECK(m.thresholds[2].precision == 1.0);
  // Recall at 3 mm: gt points x = 0..5 are within 3 mm of some predicted point (0..3);
  // x = 4 is sqrt(1 + 6.25) = 2.69 from x = 3: matched; x = 5: sqrt(4 + 6.25) = 3.2: not.
  CHECK(m.thresholds[1].recall == doctest::Approx(5.0 / 10.0));
  // At 4 mm: x = 5 (3.2) and x = 6 (sqrt(9 + 6.25) = 3.9) match too.
  CHECK(m.thresholds[2].recall == doctest::Approx(7.0 / 10.0));
  CHECK(m.thresholds[2].f1 == doctest::Approx(2 * 0.7 / 1.7));
  CHECK(m.thresholds[2].strand_consistency == doctest::Approx(0.7));
  // Reversed prediction: directions opposite. Directed: nothing matches; bidirectional: as before.
  strand_set reversed = pred;
  reversed.points = pred.points.colwise().reverse().eval();
  m = geomhair::evaluate_strands(reversed, gt, o);
  for (const auto& t : m.thresholds) CHECK(t.precision == 0.0);
  o.bidirectional = true;
  m = geomhair::evaluate_strands(reversed, gt, o);
  CHECK(m.thresholds[1].precision == 1.0);
  CHECK(m.to_json().at("bidirectional").as_bool());
  // Angles: a prediction at 35 degrees to the gt, on top of it, matches at 40 and 90 only.
  o.bidirectional = false;
  const strand_set tilted =
      geomhair::make_strand_set({line({0, 0, 0}, 2, 0.5, {1, std::tan(35 * 3.14159265358979 / 180), 0})});
  m = geomhair::evaluate_strands(tilted, gt, o);
  CHECK(m.thresholds[0].precision == 0.0);
  CHECK(m.thresholds[1].precision == 0.0);
  CHECK(m.thresholds[2].precision == 1.0);
  CHECK(m.thresholds[3].precision == 1.0);
}

TEST_CASE("metrics: strand consistency counts the single best-matching predicted strand") {
  geomhair::strand_metrics_options o;
  o.mm_per_unit = 1;
  o.thresholds = {{1.5, 45}};
  // One gt strand of 10 oriented points covered half by predicted strand A, half by B.
  const strand_set gt = geomhair::make_strand_set({line({0, 0, 0}, 11, 1)});
  const strand_set pred = geomhair::make_strand_set({line({0, 0.1, 0}, 6, 1), line({5.2, 0.1, 0}, 6, 1)});
  const auto m = geomhair::evaluate_strands(pred, gt, o);
  CHECK(m.thresholds[0].recall == 1.0);
  // A's oriented points are x = 0..4 (its last point starts no segment): it covers gt x = 0..5;
  // B's are x = 5.2..9.2: it covers x = 4..9. The best single strand covers 6 of 10.
  CHECK(m.thresholds[0].strand_consistency == doctest::Approx(0.6));
  o.strand_consistency = false;
  const auto n = geomhair::evaluate_strands(pred, gt, o);
  CHECK(n.thresholds[0].recall == 1.0);
  CHECK(!n.to_json().at("thresholds")[0].contains("strand_consistency"));
}

TEST_CASE("metrics: invariant to strand order, and partial overlap is symmetric in its roles") {
  const strand_set a = random_strands(2, 150, 20);
  const strand_set b = random_strands(3, 120, 25);
  std::vector<std::size_t> order(a.num_strands());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = order.size() - 1 - i;
  geomhair::rng r(7);
  r.shuffle(order.begin(), order.end());
  const strand_set a2 = geomhair::select_strands(a, order);
  const auto m1 = geomhair::evaluate_strands(a, b), m2 = geomhair::evaluate_strands(a2, b);
  const auto m3 = geomhair::evaluate_strands(b, a);
  for (std::size_t k = 0; k < 4; ++k) {
    CHECK(m1.thresholds[k].precision == m2.thresholds[k].precision);
    CHECK(m1.thresholds[k].recall == m2.thresholds[k].recall);
    CHECK(m1.thresholds[k].strand_consistency == doctest::Approx(m2.thresholds[k].strand_consistency));
    CHECK(m1.thresholds[k].precision == m3.thresholds[k].recall);
    CHECK(m1.thresholds[k].recall == m3.thresholds[k].precision);
    CHECK(m1.thresholds[k].precision > 0.0);
    CHECK(m1.thresholds[k].precision < 1.0);
  }
  // The results do not depend on the number of threads.
  geomhair::set_thread_count(1);
  const auto m4 = geomhair::evaluate_strands(a, b);
  geomhair::set_thread_count(0);
  for (std::size_t k = 0; k < 4; ++k) {
    CHECK(m4.thresholds[k].recall == m1.thresholds[k].recall);
    CHECK(m4.thresholds[k].strand_consistency == m1.thresholds[k].strand_consistency);
  }
}

TEST_CASE("metrics: matches the brute-force definition on random sets") {
  const strand_set a = random_strands(4, 60, 15), b = random_strands(5, 60, 15);
  geomhair::strand_metrics_options o;
  o.bidirectional = true;
  const auto m = geomhair::evaluate_strands(a, b, o);
  auto brute = [&](const strand_set& p, const strand_set& q, double r, double deg) {
    std::size_t hit = 0, total = 0;
    auto pts = [](const strand_set& s, std::vector<Eigen::Vector3d>& x, std::vector<Eigen::Vector3d>& d) {
      Eigen::Index row = 0;
      for (int c : s.counts) {
        for (int i = 0; i + 1 < c; ++i) {
          x.push_back(s.points.row(row + i).transpose());
          d.push_back((s.points.row(row + i + 1) - s.points.row(row + i)).normalized().transpose());
        }
        row += c;
      }
    };
    std::vector<Eigen::Vector3d> px, pd, qx, qd;
    pts(p, px, pd);
    pts(q, qx, qd);
    for (std::size_t i = 0; i < px.size(); ++i) {
      ++total;
      for (std::size_t j = 0; j < qx.size(); ++j)
        if ((px[i] - qx[j]).norm() < r && std::abs(pd[i].dot(qd[j])) >= std::cos(deg * 3.14159265358979323846 / 180)) {
          ++hit;
          break;
        }
    }
    return double(hit) / double(total);
  };
  const auto thresholds = geomhair::default_metric_thresholds();
  for (std::size_t k = 0; k < 4; ++k) {
    CHECK(m.thresholds[k].precision ==
          doctest::Approx(brute(a, b, thresholds[k].mm / 1000, thresholds[k].degrees)).epsilon(1e-9));
    CHECK(m.thresholds[k].recall ==
          doctest::Approx(brute(b, a, thresholds[k].mm / 1000, thresholds[k].degrees)).epsilon(1e-9));
  }
}

TEST_CASE("metrics: empty sets and bad options") {
  const strand_set a = random_strands(6, 5, 5);
  const strand_set empty;
  const auto m = geomhair::evaluate_strands(empty, a);
  CHECK(m.thresholds[0].precision == 0.0);
  CHECK(m.thresholds[0].recall == 0.0);
  CHECK(m.thresholds[0].f1 == 0.0);
  geomhair::strand_metrics_options o;
  o.thresholds = {{0, 10}};
  CHECK_THROWS_AS(geomhair::evaluate_strands(a, a, o), geomhair::error);
  o.thresholds = {{1, 200}};
  CHECK_THROWS_AS(geomhair::evaluate_strands(a, a, o), geomhair::error);
  o = {};
  o.mm_per_unit = 0;
  CHECK_THROWS_AS(geomhair::evaluate_strands(a, a, o), geomhair::error);
}

TEST_CASE("metrics: stray figures count far points, strands reaching far, and far roots") {
  geomhair::strand_metrics_options o;
  o.mm_per_unit = 1;
  o.strand_consistency = false;
  // Truth: two strands along +x, roots at the origin and at (0, 50, 0).
  const strand_set gt = geomhair::make_strand_set({line({0, 0, 0}, 21, 1), line({0, 50, 0}, 21, 1)});
  // Prediction:
  //  a) on the first true strand (not stray);
  //  b) root 5.5 mm above the first true root, then a spike up to 30.5 mm above it (stray strand,
  //     its points beyond 10 mm are far; its root within 15 mm of a true root);
  //  c) 20 mm beside the second true strand, parallel to it (all 11 points far, root far).
  const strand_set pred = geomhair::make_strand_set(
      {line({0, 0, 0}, 11, 1), line({0, 5.5, 0}, 26, 1, Eigen::Vector3d::UnitY()), line({0, 50, 20}, 11, 1)});
  const auto m = geomhair::evaluate_strands(pred, gt, o);
  // b's points at y = 5.5..30.5: far when y > 10 (10.5..30.5: 21 points); c: 11 far points.
  const double far = (21.0 + 11.0) / (11 + 26 + 11);
  CHECK(m.far_points == doctest::Approx(far));
  CHECK(m.stray_strands == doctest::Approx(2.0 / 3.0));
  CHECK(m.stray_roots == doctest::Approx(1.0 / 3.0));
  const auto j = m.to_json();
  CHECK(j.at("far_points_10mm").as_number() == doctest::Approx(far));
  CHECK(j.at("stray_strands_10mm").as_number() == doctest::Approx(2.0 / 3.0));
  CHECK(j.at("stray_roots_15mm").as_number() == doctest::Approx(1.0 / 3.0));
  // The thresholds follow the units: the same sets in metres give the same figures.
  strand_set pm = pred, gm = gt;
  pm.points *= 0.001;
  gm.points *= 0.001;
  o.mm_per_unit = 1000;
  const auto mm = geomhair::evaluate_strands(pm, gm, o);
  CHECK(mm.far_points == doctest::Approx(far));
  CHECK(mm.stray_strands == doctest::Approx(2.0 / 3.0));
  CHECK(mm.stray_roots == doctest::Approx(1.0 / 3.0));
  // A set against itself has no strays.
  const auto self = geomhair::evaluate_strands(gt, gt, o);
  CHECK(self.far_points == 0);
  CHECK(self.stray_strands == 0);
  CHECK(self.stray_roots == 0);
  // Wider thresholds forgive: at 22 mm only b's points farther than 22 mm from both true strands
  // (22 < y < 28: 22.5..27.5, 6 points) are far, and c's root (20 mm from a true root) is near.
  o.far_mm = 22;
  o.root_mm = 22;
  o.mm_per_unit = 1;
  const auto wide = geomhair::evaluate_strands(pred, gt, o);
  CHECK(wide.far_points == doctest::Approx(6.0 / 48.0));
  CHECK(wide.stray_strands == doctest::Approx(1.0 / 3.0));
  CHECK(wide.stray_roots == 0);
  o.far_mm = 0;
  CHECK_THROWS(geomhair::evaluate_strands(pred, gt, o));
}
