// Hair cards: cards told from a scan and a sculpt, the UV flow of a known strip (dP/dv from the
// 2x2 UV Jacobian, signed root to tip) and the agreement figures of strands laid on cards.

#include "geomhair_test.hpp"

#include <cmath>
#include <filesystem>

#include <geomhair/mesh/obj.hpp>
#include <geomhair/mesh/primitives.hpp>
#include <geomhair/recon/hair_cards.hpp>
#include <geomhair/recon/synthetic_scan.hpp>

namespace {

// A card: a strip of `segments` quads from `root` along `along` (its length), `width` wide
// along `across`; v runs 0 at the root to 1 at the tip, or the other way (`root_at_high_v`).
void add_card(geomhair::mesh_arrays& m, const Eigen::Vector3d& root, const Eigen::Vector3d& along,
              const Eigen::Vector3d& across, int segments, bool root_at_high_v) {
  const auto base = m.V.rows();
  m.V.conservativeResize(base + 2 * (segments + 1), 3);
  m.UV.conservativeResize(base + 2 * (segments + 1), 2);
  for (int i = 0; i <= segments; ++i) {
    const double t = double(i) / segments;
    // A slight bend, so that the flow is not one direction.
    const Eigen::Vector3d c = root + t * along + 0.1 * t * t * along.norm() * across.normalized();
    const double v = root_at_high_v ? 1 - t : t;
    for (int k = 0; k < 2; ++k) {
      const auto r = base + 2 * i + k;
      m.V.row(r) = (c + (k - 0.5) * across).transpose();
      m.UV.row(r) << k, v;
    }
  }
  const auto fbase = m.F.rows();
  m.F.conservativeResize(fbase + 2 * segments, 3);
  for (int i = 0; i < segments; ++i) {
    const int a = int(base) + 2 * i, b = a + 1, c = a + 2, d = a + 3;
    m.F.row(fbase + 2 * i) << a, b, d;
    m.F.row(fbase + 2 * i + 1) << a, d, c;
  }
}

// Cards hanging down round a head of radius 0.1 at the origin (y up), 30 cm long, 1 cm wide;
// every third card has its root at high v.
geomhair::mesh_arrays hanging_cards(int cards = 24) {
  geomhair::mesh_arrays m;
  m.V.resize(0, 3);
  m.UV.resize(0, 2);
  m.F.resize(0, 3);
  for (int k = 0; k < cards; ++k) {
    const double phi = 2 * geomhair_test::pi * k / cards;
    const Eigen::Vector3d out(std::cos(phi), 0, std::sin(phi)), side(-std::sin(phi), 0, std::cos(phi));
    add_card(m, 0.1 * out + Eigen::Vector3d(0, 0.05, 0), Eigen::Vector3d(0, -0.3, 0) + 0.05 * out, 0.01 * side, 12,
             k % 3 == 0);
  }
  return m;
}

// Strands along each card at u = 0.2, 0.5, 0.8 (root first, or tip first), points every 2 mm.
geomhair::strand_set strands_on(const geomhair::card_flow& flow, bool reversed) {
  geomhair::strand_set s;
  std::vector<Eigen::Vector3d> pts;
  for (std::size_t card = 0; card < flow.cards; ++card) {
    // The card's two long sides: vertices 2i and 2i+1 of its rows (see add_card).
    const int first = int(card) * 26, rows = 13;
    for (double u : {0.2, 0.5, 0.8}) {
      std::vector<Eigen::Vector3d> line;
      for (int i = 0; i + 1 < rows; ++i) {
        const Eigen::Vector3d a0 = flow.V.row(first + 2 * i).transpose(),
                              a1 = flow.V.row(first + 2 * i + 1).transpose();
        const Eigen::Vector3d b0 = flow.V.row(first + 2 * i + 2).transpose(),
                              b1 = flow.V.row(first + 2 * i + 3).transpose();
        const Eigen::Vector3d a = (1 - u) * a0 + u * a1, b = (1 - u) * b0 + u * b1;
        const int n = std::max(1, int(std::ceil((b - a).norm() / 0.002)));
        for (int j = 0; j < n; ++j) line.push_back(a + (b - a) * (double(j) / n));
      }
      // Root first: the card's root end is the one at the top (its first row).
      if (reversed) std::reverse(line.begin(), line.end());
      pts.insert(pts.end(), line.begin(), line.end());
      s.counts.push_back(int(line.size()));
    }
  }
  s.points.resize(Eigen::Index(pts.size()), 3);
  for (std::size_t i = 0; i < pts.size(); ++i) s.points.row(Eigen::Index(i)) = pts[i].transpose();
  return s;
}

}  // namespace

TEST_CASE("hair cards: dP/dv of a triangle from its UV Jacobian") {
  // P = M (u, v) + o: dP/dv is M's second column, whatever triangle of the plane is taken.
  Eigen::Matrix<double, 3, 2> M;
  M << 0.3, -0.2, 0.1, 0.9, -0.5, 0.4;
  const Eigen::Vector3d o(1, 2, 3);
  const Eigen::Vector2d ta(0.1, 0.2), tb(0.7, 0.25), tc(0.3, 0.9);
  Eigen::Vector3d d;
  REQUIRE(geomhair::uv_v_derivative(M * ta + o, M * tb + o, M * tc + o, ta, tb, tc, d));
  CHECK((d - M.col(1)).norm() < 1e-12);
  // A texture triangle of no area has no derivative.
  CHECK_FALSE(geomhair::uv_v_derivative(M * ta, M * tb, M * tc, ta, tb, ta + 2 * (tb - ta), d));
}

TEST_CASE("hair cards: the UV flow of known strips runs root to tip, whichever end of v the root is") {
  const geomhair::mesh_arrays m = hanging_cards();
  const geomhair::card_flow flow =
      geomhair::make_card_flow(m.V, m.F, m.UV, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY());
  REQUIRE(flow.cards == 24);
  CHECK(flow.root_at_high_v_count == 8);
  CHECK(flow.decided_count == 24);
  for (std::size_t c = 0; c < flow.cards; ++c) CHECK(bool(flow.root_at_high_v[c]) == (c % 3 == 0));
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    REQUIRE(flow.valid[std::size_t(f)]);
    const Eigen::Vector3d d = flow.directions.row(f).transpose();
    CHECK(d.norm() == doctest::Approx(1));
    CHECK(d.y() < -0.9);  // down, root to tip
    // Along the strip's long edges: the face's edge from row i to row i+1.
    const int a = std::min({m.F(f, 0), m.F(f, 1), m.F(f, 2)});
    const Eigen::Vector3d edge = (m.V.row(a - a % 2 + 2) - m.V.row(a - a % 2)).transpose().normalized();
    CHECK(std::abs(d.dot(edge)) > 0.999);
  }
  // Guides: points on the cards with their face's direction.
  const geomhair::oriented_points g = geomhair::card_flow_guides(flow, 2000, 3);
  CHECK(g.size() == 2000);
  g.validate("card guides");
  CHECK(g.directions.col(1).maxCoeff() < -0.9);
  // Ends at the same distance from the head: the majority's convention (root at low v).
  geomhair::mesh_arrays flat;
  flat.V.resize(0, 3), flat.UV.resize(0, 2), flat.F.resize(0, 3);
  add_card(flat, Eigen::Vector3d(0, 0.12, 0), Eigen::Vector3d(0, 0.3, 0), Eigen::Vector3d(0.01, 0, 0), 6,
           false);  // decided
  add_card(flat, Eigen::Vector3d(0, 0.12, 0.1), Eigen::Vector3d(0, 0.3, 0), Eigen::Vector3d(0.01, 0, 0), 6, false);
  add_card(flat, Eigen::Vector3d(-0.1, 0, 0.2), Eigen::Vector3d(0.2, 0, 0), Eigen::Vector3d(0, 0, 0.01), 6,
           false);  // level
  const geomhair::card_flow f2 =
      geomhair::make_card_flow(flat.V, flat.F, flat.UV, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY());
  REQUIRE(f2.cards == 3);
  CHECK(f2.decided[0]);
  CHECK_FALSE(f2.decided[2]);
  CHECK_FALSE(f2.root_at_high_v[2]);
  CHECK(f2.directions(f2.F.rows() - 1, 0) > 0.95);  // the level card runs +x from its low-v end
}

TEST_CASE("hair cards: cards, a scan and a sculpt are told apart") {
  const geomhair::mesh_arrays cards = hanging_cards();
  const geomhair::hair_mesh_classification c = geomhair::classify_hair_mesh(cards);
  INFO(c.reason);
  CHECK(c.mode == geomhair::hair_mesh_mode::cards);
  CHECK(c.components == 24);
  CHECK(c.strip_area_share == doctest::Approx(1));
  // The same strips without UVs are no cards.
  geomhair::mesh_arrays bare = cards;
  bare.UV.resize(0, 2);
  CHECK(geomhair::classify_hair_mesh(bare).mode == geomhair::hair_mesh_mode::scan);
  // A closed solid: a sculpt.
  const geomhair::triangle_mesh sphere = geomhair::icosphere(3, 0.1);
  const geomhair::hair_mesh_classification s = geomhair::classify_hair_mesh(sphere.V, sphere.F, Eigen::MatrixXd());
  INFO(s.reason);
  CHECK(s.mode == geomhair::hair_mesh_mode::sculpt);
  CHECK(s.solid_depth > 0.5);
  // A synthetic scan (the hair layer alone, as the scan path expects): a scan.
  geomhair::synthetic_scan_params p;
  p.hair.strands = 300;
  p.hair.seed = 2;
  p.scan.voxel = 0.008;
  const geomhair::synthetic_scan scan = geomhair::make_synthetic_scan(p);
  const geomhair::hair_mesh_classification k = geomhair::classify_hair_mesh(scan.scan);
  INFO(k.reason);
  CHECK(k.mode == geomhair::hair_mesh_mode::scan);
  // A hair layer with the head scanned too is one closed solid, as a sculpt is.
}

TEST_CASE("hair cards: agreement of strands laid along the cards, and across them") {
  const geomhair::mesh_arrays m = hanging_cards();
  const geomhair::card_flow flow =
      geomhair::make_card_flow(m.V, m.F, m.UV, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY());
  geomhair::card_agreement_params p;
  p.area_samples = 4000;
  const geomhair::card_agreement along = geomhair::measure_card_agreement(strands_on(flow, false), flow, p);
  CHECK(along.median_angle_degrees < 1);
  CHECK(along.median_directed_angle_degrees < 1);
  CHECK(along.points_on_cards == doctest::Approx(1));
  CHECK(along.coverage > 0.95);
  const geomhair::card_agreement back = geomhair::measure_card_agreement(strands_on(flow, true), flow, p);
  CHECK(back.median_angle_degrees < 1);
  CHECK(back.median_directed_angle_degrees > 179);
  // One strand across a card: 90 degrees; most of the card area is uncovered.
  geomhair::strand_set across;
  const Eigen::Vector3d a = 0.5 * (m.V.row(12) + m.V.row(14)).transpose(),
                        b = 0.5 * (m.V.row(13) + m.V.row(15)).transpose();
  across.points.resize(11, 3);
  for (int i = 0; i <= 10; ++i) across.points.row(i) = (a + (b - a) * (i / 10.0)).transpose();
  across.counts = {11};
  const geomhair::card_agreement x = geomhair::measure_card_agreement(across, flow, p);
  CHECK(x.median_angle_degrees > 80);  // the card bends a little across its width
  CHECK(x.coverage < 0.05);
}

TEST_CASE("hair cards: the MakeHuman meshes are cards, the Demosthenes bust is a sculpt") {
  const std::string mh = geomhair_test::shared_data("real/makehuman/short04.obj");
  const std::string bust = geomhair_test::shared_data("real/demosthenes/demosthenes-low-res.obj");
  if (!std::filesystem::exists(mh) || !std::filesystem::exists(bust)) GEOMHAIR_SKIP("no ../shared/data/real");
  geomhair::obj_read_options ro;
  ro.split_attribute_seams = true;
  const geomhair::hair_mesh_classification c = geomhair::classify_hair_mesh(geomhair::read_obj(mh, ro));
  INFO(c.reason);
  CHECK(c.mode == geomhair::hair_mesh_mode::cards);
  const geomhair::hair_mesh_classification s = geomhair::classify_hair_mesh(geomhair::read_obj(bust));
  INFO(s.reason);
  CHECK(s.mode == geomhair::hair_mesh_mode::sculpt);
}

TEST_CASE("hair cards: a proxy too large for the cards is scaled through their root ends, not past the cards") {
  // Cards rooted on a sphere of radius 0.1 (hanging_cards: roots at 0.1 out, 0.05 up), a proxy
  // of radius 0.15 round the origin: shrunk to about the roots' radius.
  const geomhair::mesh_arrays m = hanging_cards();
  const geomhair::card_flow flow =
      geomhair::make_card_flow(m.V, m.F, m.UV, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY());
  geomhair::head_fit_result fit;
  fit.proxy.center = Eigen::Vector3d::Zero();
  fit.proxy.radii = Eigen::Vector3d::Constant(0.15);
  const double f = geomhair::scale_proxy_to_card_roots(fit, flow, Eigen::Matrix3d::Identity());
  const double root_radius = flow.root_end[0].norm();
  CHECK(f == doctest::Approx(root_radius / 0.15).epsilon(0.02));
  CHECK(fit.proxy.radii.x() == doctest::Approx(root_radius).epsilon(0.02));
  // Too small: grown at most x1.15.
  fit.proxy.radii = Eigen::Vector3d::Constant(0.05);
  CHECK(geomhair::scale_proxy_to_card_roots(fit, flow, Eigen::Matrix3d::Identity()) == doctest::Approx(1.15));
}
