#include <geomhair/strands/hairstyle.hpp>
#include <geomhair/strands/strand_statistics.hpp>

#include "geomhair_test.hpp"

namespace {
// Points and segment midpoints inside the head (a micrometre of tolerance for roots, which lie
// on the scalp).
std::size_t inside_count(const geomhair::head_proxy& head, const geomhair::strand_set& s) {
  std::size_t n = 0;
  Eigen::Index row = 0;
  for (int c : s.counts) {
    for (int i = 0; i < c; ++i) {
      const Eigen::Vector3d p = s.points.row(row + i).transpose();
      n += head.inside(p, -1e-6);
      if (i + 1 < c) n += head.inside(0.5 * (p + s.points.row(row + i + 1).transpose()), -1e-6);
    }
    row += c;
  }
  return n;
}
}  // namespace

TEST_CASE("hairstyle: every style and length grows outside the head, with the asked counts") {
  const geomhair::head_proxy head;
  const geomhair::ellipsoid_scalp scalp(head);
  for (geomhair::hairstyle style : geomhair::all_hairstyles()) {
    double previous_length = 0;
    for (geomhair::hair_length length :
         {geomhair::hair_length::short_hair, geomhair::hair_length::medium, geomhair::hair_length::long_hair}) {
      geomhair::hairstyle_options o;
      o.style = style;
      o.length = length;
      o.strands = 300;
      o.points_per_strand = 30;
      o.seed = 5;
      const geomhair::strand_set s = geomhair::generate_hairstyle(head, scalp, o);
      INFO(geomhair::hairstyle_name(style) << " " << geomhair::hair_length_name(length));
      CHECK(s.num_strands() == 300);
      int L = 0;
      CHECK(s.is_uniform(&L));
      CHECK(L == 30);
      CHECK(s.root_uv.rows() == 300);
      CHECK_NOTHROW(s.validate());
      CHECK(inside_count(head, s) == 0);
      // Roots are on the scalp, at their UVs.
      const Eigen::Vector3d root = s.points.row(0).transpose();
      CHECK((root - scalp.at(s.root_uv(0, 0), s.root_uv(0, 1)).position).norm() < 1e-12);
      const double mean_length = geomhair::summarize_strands(s).length.mean;
      CHECK(mean_length > previous_length);
      previous_length = mean_length;
    }
  }
}

TEST_CASE("hairstyle: seeded and deterministic, whatever the thread count") {
  const geomhair::head_proxy head;
  const geomhair::ellipsoid_scalp scalp(head);
  geomhair::hairstyle_options o;
  o.style = geomhair::hairstyle::curly;
  o.strands = 200;
  o.points_per_strand = 20;
  o.seed = 11;
  const geomhair::strand_set a = geomhair::generate_hairstyle(head, scalp, o);
  geomhair::set_thread_count(1);
  const geomhair::strand_set b = geomhair::generate_hairstyle(head, scalp, o);
  geomhair::set_thread_count(0);
  CHECK(a.points == b.points);
  CHECK(a.root_uv == b.root_uv);
  o.seed = 12;
  const geomhair::strand_set c = geomhair::generate_hairstyle(head, scalp, o);
  CHECK(a.points != c.points);
}

TEST_CASE("hairstyle: styles have their shapes") {
  const geomhair::head_proxy head;
  const geomhair::ellipsoid_scalp scalp(head);
  auto make = [&](geomhair::hairstyle style, double clump = 0.8, double clump_size = 0.01,
                  geomhair::hair_length length = geomhair::hair_length::medium) {
    geomhair::hairstyle_options o;
    o.style = style;
    o.strands = 400;
    o.points_per_strand = 40;
    o.clump_strength = clump;
    o.clump_size = clump_size;
    o.length = length;
    return geomhair::generate_hairstyle(head, scalp, o);
  };
  const auto straight = geomhair::summarize_strands(make(geomhair::hairstyle::straight));
  const auto curly = geomhair::summarize_strands(make(geomhair::hairstyle::curly));
  const auto wavy = geomhair::summarize_strands(make(geomhair::hairstyle::wavy));
  // Curls bend most, waves more than straight hair.
  CHECK(curly.curvature.median > 2 * wavy.curvature.median);
  CHECK(wavy.curvature.median > straight.curvature.median);
  // A long ponytail's tips hang together in its tail, behind and below the head; long straight
  // hair ends all around it.
  auto in_tail = [](const geomhair::strand_set& s) {
    int n = 0;
    for (std::size_t k = 0; k < s.num_strands(); ++k) {
      const Eigen::Vector3d tip = s.points.row(Eigen::Index((k + 1) * 40 - 1)).transpose();
      n += tip.z() < -0.13 && std::abs(tip.x()) < 0.05 && tip.y() < -0.05;
    }
    return double(n) / double(s.num_strands());
  };
  const auto pony = make(geomhair::hairstyle::ponytail, 0.8, 0.01, geomhair::hair_length::long_hair);
  const auto straight_long = make(geomhair::hairstyle::straight, 0.8, 0.01, geomhair::hair_length::long_hair);
  MESSAGE("tips in the tail: ponytail " << in_tail(pony) << ", straight " << in_tail(straight_long));
  CHECK(in_tail(pony) > 0.6);
  CHECK(in_tail(straight_long) < 0.1);
  // Bangs: fringe strands end in front of the forehead, above the brows' line.
  const auto bangs = make(geomhair::hairstyle::bangs);
  int fringe = 0;
  for (std::size_t k = 0; k < bangs.num_strands(); ++k) {
    const Eigen::Vector3d tip = bangs.points.row(Eigen::Index((k + 1) * 40 - 1)).transpose();
    fringe += tip.z() > 0.07 && tip.y() > -0.01 && tip.y() < 0.03;
  }
  CHECK(fringe > 20);
  // Clumping gathers strands into wisps: neighbours' tips come closer together.
  auto neighbour_tips = [](const geomhair::strand_set& s) {
    double sum = 0;
    for (std::size_t k = 0; k < s.num_strands(); ++k) {
      double best = 1e9;
      const Eigen::RowVector3d t = s.points.row(Eigen::Index((k + 1) * 40 - 1));
      for (std::size_t j = 0; j < s.num_strands(); ++j)
        if (j != k) best = std::min(best, (s.points.row(Eigen::Index((j + 1) * 40 - 1)) - t).norm());
      sum += best;
    }
    return sum / double(s.num_strands());
  };
  // Wide wisps (3 cm) so that each holds several of the 400 strands.
  const double clumped = neighbour_tips(make(geomhair::hairstyle::straight, 0.9, 0.03));
  const double loose = neighbour_tips(make(geomhair::hairstyle::straight, 0.0, 0.03));
  MESSAGE("nearest tip distance: clumped " << clumped << ", loose " << loose);
  CHECK(clumped < 0.5 * loose);
}

TEST_CASE("hairstyle: names and bad options") {
  CHECK(geomhair::hairstyle_from_name("bun") == geomhair::hairstyle::bun);
  CHECK_THROWS_AS(geomhair::hairstyle_from_name("mohawk"), geomhair::error);
  CHECK(geomhair::hair_length_from_name("long") == geomhair::hair_length::long_hair);
  CHECK_THROWS_AS(geomhair::hair_length_from_name("huge"), geomhair::error);
  const geomhair::head_proxy head;
  const geomhair::ellipsoid_scalp scalp(head);
  geomhair::hairstyle_options o;
  o.strands = 0;
  CHECK_THROWS_AS(geomhair::generate_hairstyle(head, scalp, o), geomhair::error);
  o.strands = 10;
  o.clump_strength = 2;
  CHECK_THROWS_AS(geomhair::generate_hairstyle(head, scalp, o), geomhair::error);
}
