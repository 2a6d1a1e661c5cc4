// Stray pruning: decoded strands that leave the scan's hair volume are cut before they leave
// it, strands nowhere near the scan are dropped, and the counts say which is which.

#include "geomhair_test.hpp"
#include "recon_test_support.hpp"

#include <geomhair/recon/mesh_distance_field.hpp>
#include <geomhair/recon/stray_pruning.hpp>
#include <geomhair/strands/strand_set.hpp>

namespace {

// Points along a radial line (direction d from the centre) from radius r0 to r1, n points.
Eigen::MatrixXd radial(const Eigen::Vector3d& d, double r0, double r1, int n) {
  Eigen::MatrixXd p(n, 3);
  for (int i = 0; i < n; ++i) p.row(i) = (d.normalized() * (r0 + (r1 - r0) * i / (n - 1))).transpose();
  return p;
}

// Points on the sphere of radius r along a meridian arc from the pole, n points, then `extra`.
Eigen::MatrixXd arc(double r, int n, double phi = 0) {
  Eigen::MatrixXd p(n, 3);
  for (int i = 0; i < n; ++i) {
    const double t = 0.05 * i;
    p.row(i) << r * std::sin(t) * std::cos(phi), r * std::cos(t), r * std::sin(t) * std::sin(phi);
  }
  return p;
}

Eigen::MatrixXd concat(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  Eigen::MatrixXd c(a.rows() + b.rows(), 3);
  c << a, b;
  return c;
}

}  // namespace

TEST_CASE("stray pruning: kept, cut at a spike, rooted under the hair, and dropped strands") {
  // The "scan": a sphere of radius 0.1; length scale 1, tolerance 0.01.
  const recon_test::sphere_field scan({0, 0, 0}, 0.1);
  // a) on the surface: kept whole.
  const Eigen::MatrixXd a = arc(0.1, 16);
  // b) on the surface for 12 points, then a spike straight out (a border texel's strand): cut
  //    before the spike's first point beyond the tolerance.
  const Eigen::MatrixXd b_surface = arc(0.1, 12, 1.0);
  const Eigen::Vector3d b_tip = b_surface.row(11).transpose();
  const Eigen::MatrixXd b = concat(b_surface, radial(b_tip, 0.1 + 0.02, 0.2, 4));
  // c) rooted 3 cm under the hair's surface, rising to it, then along it: kept whole (a root
  //    under thick hair is not a stray).
  const Eigen::MatrixXd c =
      concat(radial(Eigen::Vector3d(0, 1, 0.2), 0.07, 0.095, 4), arc(0.1, 12, 2.0).bottomRows(11));
  // d) an unsupervised texel's strand, wholly 5 cm outside: dropped.
  const Eigen::MatrixXd d = radial(Eigen::Vector3d(1, 0, 0), 0.15, 0.3, 16);
  // e) touches the surface at one point and leaves: dropped (too short).
  const Eigen::MatrixXd e = radial(Eigen::Vector3d(0, 0, 1), 0.1, 0.4, 16);
  geomhair::strand_set in = geomhair::make_strand_set({a, b, c, d, e});
  in.root_uv.resize(5, 2);
  for (int s = 0; s < 5; ++s) in.root_uv.row(s) << 0.1 * s, 0.5;
  geomhair::stray_pruning_report r;
  const geomhair::strand_set out = geomhair::prune_stray_strands(in, scan, 1.0, {}, &r);
  REQUIRE(out.num_strands() == 3);
  CHECK(out.counts == std::vector<int>{16, 12, 15});
  CHECK(out.points.topRows(16) == a);
  CHECK(out.points.middleRows(16, 12) == b_surface);
  CHECK(out.points.bottomRows(15) == c);
  CHECK(out.root_uv(1, 0) == doctest::Approx(0.1));
  CHECK(out.root_uv(2, 0) == doctest::Approx(0.2));
  CHECK(r.strands_in == 5);
  CHECK(r.strands_out == 3);
  CHECK(r.cut == 1);
  CHECK(r.never_near == 1);
  CHECK(r.dropped_short == 1);
  CHECK(r.points_out == 43);
  const auto j = r.to_json();
  CHECK(j.at("dropped_never_near_scan").as_number() == 1);
  CHECK(j.at("cut").as_number() == 1);
  // Every point after a strand first reaches the scan stays within the tolerance.
  const auto off = out.offsets();
  for (std::size_t s = 0; s < out.num_strands(); ++s) {
    bool reached = false;
    for (std::size_t i = off[s]; i < off[s + 1]; ++i) {
      const double dist = scan.distance(out.points.row(Eigen::Index(i)).transpose(), nullptr);
      if (dist <= 0.01) reached = true;
      if (reached) CHECK(dist <= 0.01);
    }
  }
  // A looser tolerance keeps more: at 0.065 b keeps 2 spike points, e its first 4 points, and d
  // reaches within it at its first 2 points only (too short: dropped).
  geomhair::stray_pruning_params loose;
  loose.tolerance = 0.065;
  const geomhair::strand_set out2 = geomhair::prune_stray_strands(in, scan, 1.0, loose, &r);
  CHECK(out2.counts == std::vector<int>{16, 14, 15, 4});
  CHECK(r.cut == 2);
  CHECK(r.never_near == 0);
  CHECK(r.dropped_short == 1);
  loose.tolerance = 0;
  CHECK_THROWS(geomhair::prune_stray_strands(in, scan, 1.0, loose));
}

TEST_CASE("stray pruning: a strand deep inside a solid hair volume is no stray but outside it is") {
  // A closed cube [-0.1, 0.1]³ with outward faces, as the scan.
  Eigen::MatrixXd V(8, 3);
  for (int k = 0; k < 8; ++k) V.row(k) << ((k & 1) ? 0.1 : -0.1), ((k & 2) ? 0.1 : -0.1), ((k & 4) ? 0.1 : -0.1);
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  Eigen::MatrixXi F(12, 3);
  for (int q = 0; q < 6; ++q) {
    F.row(2 * q) << quads[q][0], quads[q][1], quads[q][2];
    F.row(2 * q + 1) << quads[q][0], quads[q][2], quads[q][3];
  }
  CHECK(geomhair::outward_orientation(V, F, Eigen::Vector3d::Zero()) == 1.0);
  const geomhair::mesh_distance_field scan(V, F);
  geomhair::hair_volume volume;
  volume.tree = &scan.tree();
  volume.V = &V;
  volume.F = &F;
  volume.orientation = 1;
  CHECK(volume.inside(Eigen::Vector3d(0, 0.05, 0)));
  CHECK_FALSE(volume.inside(Eigen::Vector3d(0, 0.15, 0)));
  // A strand rooted on the top face, diving 5 cm into the volume and out through the bottom
  // face, then 5 cm beyond it.
  const Eigen::MatrixXd s = radial(Eigen::Vector3d(0, -1, 0), -0.1, 0.15, 26);
  const geomhair::strand_set in = geomhair::make_strand_set({s});
  geomhair::stray_pruning_report r;
  geomhair::stray_pruning_params p;
  p.tolerance = 0.015;
  // Points at y = 0.1 - 0.01 i, i = 0..25. Unsigned distance alone cuts the dive 2 cm deep,
  // leaving 2 points: too short, dropped.
  const geomhair::strand_set no_volume = geomhair::prune_stray_strands(in, scan, 1.0, p, &r);
  CHECK(no_volume.num_strands() == 0);
  CHECK(r.dropped_short == 1);
  // With the volume, the inside stays and the part beyond the bottom face (> 1.5 cm out) goes:
  // from i = 22 (y = -0.12).
  const geomhair::strand_set with_volume = geomhair::prune_stray_strands(in, scan, 1.0, p, &r, &volume);
  REQUIRE(with_volume.num_strands() == 1);
  CHECK(with_volume.counts[0] == 22);
  CHECK(r.cut == 1);
  // A head inside the hair (the ball of radius 0.05 at the centre): strands must not enter it.
  // The strand enters at y = 0.05; 2 cm deep (i = 7, y = 0.03) it is cut.
  volume.head_depth = [](const Eigen::Vector3d& p) { return 0.05 - p.norm(); };
  const geomhair::strand_set with_head = geomhair::prune_stray_strands(in, scan, 1.0, p, &r, &volume);
  REQUIRE(with_head.num_strands() == 1);
  CHECK(with_head.counts[0] == 7);
}

TEST_CASE("stray pruning: with an inside test, a strand rooted outside the hair (skin in the open) is dropped") {
  Eigen::MatrixXd V(8, 3);
  for (int k = 0; k < 8; ++k) V.row(k) << ((k & 1) ? 0.1 : -0.1), ((k & 2) ? 0.1 : -0.1), ((k & 4) ? 0.1 : -0.1);
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  Eigen::MatrixXi F(12, 3);
  for (int q = 0; q < 6; ++q) {
    F.row(2 * q) << quads[q][0], quads[q][1], quads[q][2];
    F.row(2 * q + 1) << quads[q][0], quads[q][2], quads[q][3];
  }
  const geomhair::mesh_distance_field scan(V, F);
  geomhair::hair_volume volume;
  volume.tree = &scan.tree();
  volume.V = &V;
  volume.F = &F;
  // Rooted 5 cm in front of the hair (on a face), shooting through air into the hair: without
  // the inside test its off-scan start is taken for a root under hair and kept.
  const Eigen::MatrixXd s = radial(Eigen::Vector3d(0, 0, -1), -0.15, 0.0, 16);
  const geomhair::strand_set in = geomhair::make_strand_set({s});
  geomhair::stray_pruning_report r;
  CHECK(geomhair::prune_stray_strands(in, scan, 1.0, {}, &r).num_strands() == 1);
  CHECK(geomhair::prune_stray_strands(in, scan, 1.0, {}, &r, &volume).num_strands() == 0);
  CHECK(r.dropped_short == 1);
}
