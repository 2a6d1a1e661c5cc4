#include <geomhair/core/random.hpp>
#include <geomhair/image/morphology.hpp>
#include <geomhair/image/path_orientation.hpp>
#include <geomhair/image/skeleton_graph.hpp>
#include <geomhair/image/skeleton_json.hpp>
#include <geomhair/image/skeletonize.hpp>

#include <map>

#include "image_test_support.hpp"

using geomhair::branch_type;
using geomhair::byte_image;

namespace {

// An image from rows of '0'/'1' characters.
byte_image picture(const std::vector<std::string>& rows) {
  byte_image img(int(rows[0].size()), int(rows.size()), 1, 0);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) img(x, y) = rows[std::size_t(y)][std::size_t(x)] == '1';
  return img;
}

byte_image transpose(const byte_image& in) {
  byte_image out(in.height, in.width, 1, 0);
  for (int y = 0; y < in.height; ++y)
    for (int x = 0; x < in.width; ++x) out(y, x) = in(x, y);
  return out;
}

std::vector<double> sorted_lengths(const geomhair::skeleton_graph& g) {
  std::vector<double> v;
  for (const auto& b : g.branches) v.push_back(b.length);
  std::sort(v.begin(), v.end());
  return v;
}

std::map<int, int> type_counts(const geomhair::skeleton_graph& g) {
  std::map<int, int> counts;
  for (const auto& b : g.branches) ++counts[int(b.type)];
  return counts;
}

const double r2 = std::sqrt(2.0);

}  // namespace

// The cases below are skan's own test data (skan/_testdata.py) and expectations (test_csr.py).

TEST_CASE("skeleton graph: tiny cycle and tiny line") {
  const auto cycle = geomhair::build_skeleton_graph(picture({"010", "101", "010"}));
  REQUIRE(cycle.branches.size() == 1);
  CHECK(cycle.nodes.empty());
  CHECK(cycle.branches[0].type == branch_type::cycle);
  CHECK(cycle.branches[0].length == doctest::Approx(4 * r2));
  CHECK(cycle.branches[0].pixels.size() == 5);
  CHECK(cycle.branches[0].pixels.front() == cycle.branches[0].pixels.back());
  const auto line = geomhair::build_skeleton_graph(picture({"01110"}));
  REQUIRE(line.branches.size() == 1);
  CHECK(line.branches[0].type == branch_type::tip_tip);
  CHECK(line.branches[0].length == doctest::Approx(2));
  CHECK(line.nodes.size() == 2);
}

TEST_CASE("skeleton graph: junction clusters keep a spanning tree and collapse to one node") {
  const auto g = geomhair::build_skeleton_graph(picture({"0001000", "0001000", "0001000", "1111111"}));
  CHECK(g.branches.size() == 3);
  for (const auto& b : g.branches) {
    CHECK(b.type == branch_type::tip_junction);
    CHECK(b.length == doctest::Approx(3));  // every step of length 1: the diagonals inside the cluster are gone
  }
  int junctions = 0;
  for (const auto& n : g.nodes) junctions += n.kind == geomhair::node_kind::junction;
  CHECK(junctions == 1);
  // skan's skeleton4: a junction next to a corner; three branches.
  const auto g4 = geomhair::build_skeleton_graph(picture({"10000", "01111", "01000", "01000"}));
  CHECK(g4.branches.size() == 3);
  CHECK(sorted_lengths(g4) == std::vector<double>{r2, 2.0, 3.0});
}

TEST_CASE("skeleton graph: branch counts, types and lengths of skan's skeleton1 and skeleton2") {
  const std::vector<std::string> s1 = {"0111110", "1000001", "0110110", "1001000", "1000111"};
  const auto g = geomhair::build_skeleton_graph(picture(s1));
  REQUIRE(g.branches.size() == 4);
  const auto counts = type_counts(g);
  CHECK(counts.at(1) == 2);
  CHECK(counts.at(2) == 2);
  const double d0 = 1 + r2;
  std::vector<double> jj;
  for (const auto& b : g.branches)
    if (b.type == branch_type::junction_junction) jj.push_back(b.length);
  std::sort(jj.begin(), jj.end());
  CHECK(jj[0] == doctest::Approx(d0));
  CHECK(jj[1] == doctest::Approx(5 * d0));
  const auto lengths = sorted_lengths(g);
  CHECK(lengths[0] == doctest::Approx(d0));
  CHECK(lengths[1] == doctest::Approx(d0));
  CHECK(lengths[2] == doctest::Approx(2 + r2));
  CHECK(lengths[3] == doctest::Approx(5 * d0));
  // skeleton2: skeleton1 padded right, stacked over its mirror image.
  std::vector<std::string> s2;
  for (const auto& r : s1) s2.push_back(r + "0000000");
  for (const auto& r : s1) s2.push_back(std::string("0000000") + std::string(r.rbegin(), r.rend()));
  const auto g2 = geomhair::build_skeleton_graph(picture(s2));
  CHECK(g2.component_count == 2);
  const auto counts2 = type_counts(g2);
  CHECK(counts2.at(1) == 4);
  CHECK(counts2.at(2) == 4);
  CHECK(counts2.count(0) == 0);
}

TEST_CASE("skeleton graph: isolated pixels are nodes without branches, transposition invariance") {
  const auto g = geomhair::build_skeleton_graph(picture({"1101010101011"}));
  CHECK(g.branches.size() == 2);
  int isolated = 0;
  for (const auto& n : g.nodes) isolated += n.kind == geomhair::node_kind::isolated;
  CHECK(isolated == 4);
  // skan's test_transpose_image.
  byte_image img(10, 10, 1, 0);
  for (int c = 0; c <= 2; ++c) img(c, 4) = 1;
  for (int c = 2; c <= 5; ++c) img(c, 3) = 1;
  for (int r = 1; r <= 8; ++r) img(2, r) = 1;
  for (int c = 0; c <= 8; ++c) img(c, 1) = 1;
  const auto a = geomhair::build_skeleton_graph(img), b = geomhair::build_skeleton_graph(transpose(img));
  CHECK(a.branches.size() == b.branches.size());
  const auto la = sorted_lengths(a), lb = sorted_lengths(b);
  REQUIRE(la.size() == lb.size());
  for (std::size_t i = 0; i < la.size(); ++i) CHECK(la[i] == doctest::Approx(lb[i]));
}

TEST_CASE("skeleton graph: spur pruning keeps the line, removes the short side branches") {
  // A long line with two short spurs and one long side branch.
  byte_image img(40, 20, 1, 0);
  for (int x = 2; x < 38; ++x) img(x, 10) = 1;
  for (int k = 1; k <= 2; ++k) img(10, 10 - k) = 1;  // spur of length 2
  for (int k = 1; k <= 3; ++k) img(20, 10 + k) = 1;  // spur of length 3
  for (int k = 1; k <= 8; ++k) img(30, 10 - k) = 1;  // branch of length 8
  const byte_image pruned = geomhair::prune_spurs(img, 5);
  CHECK(pruned(10, 9) == 0);
  CHECK(pruned(20, 12) == 0);
  CHECK(pruned(30, 5) == 1);
  for (int x = 2; x < 38; ++x) CHECK(pruned(x, 10) == 1);
  const auto g = geomhair::build_skeleton_graph(pruned);
  CHECK(g.branches.size() == 3);
  // A junction never loses both of its longest branches: a short cross stays a line (thinned
  // again after the pruning, so its corner goes).
  byte_image cross(9, 9, 1, 0);
  for (int k = 2; k <= 6; ++k) cross(k, 4) = cross(4, k) = 1;
  const auto kept = geomhair::build_skeleton_graph(geomhair::prune_spurs(cross, 5));
  REQUIRE(kept.branches.size() == 1);
  CHECK(kept.branches[0].type == branch_type::tip_tip);
  CHECK(kept.branches[0].length >= 2 + r2);
}

TEST_CASE("longest paths: the exact diameter of skeleton trees, greedy cover, cycles") {
  geomhair::rng random(9);
  for (int trial = 0; trial < 6; ++trial) {
    // The skeleton of a hole-free blob is a tree.
    byte_image blob(64, 64, 1, 0);
    const int k = 4 + trial;
    std::vector<std::pair<double, double>> centres;
    for (int i = 0; i < k; ++i) centres.push_back({random.uniform(12, 52), random.uniform(12, 52)});
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x)
        for (const auto& [cx, cy] : centres)
          if (std::hypot(x - cx, y - cy) < 7) blob(x, y) = 1;
    const byte_image skel = geomhair::skeletonize(geomhair::fill_holes(blob));
    const auto g = geomhair::build_skeleton_graph(skel);
    // Brute force: Floyd-Warshall over the node graph.
    const std::size_t n = g.nodes.size();
    std::vector<double> d(n * n, 1e300);
    for (std::size_t i = 0; i < n; ++i) d[i * n + i] = 0;
    for (const auto& b : g.branches)
      if (b.source >= 0 && b.source != b.target) {
        const std::size_t s = std::size_t(b.source), t = std::size_t(b.target);
        d[s * n + t] = d[t * n + s] = std::min(d[s * n + t], b.length);
      }
    for (std::size_t m = 0; m < n; ++m)
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j < n; ++j) d[i * n + j] = std::min(d[i * n + j], d[i * n + m] + d[m * n + j]);
    std::map<int, double> diameter;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j)
        if (d[i * n + j] < 1e299) {
          double& v = diameter[g.nodes[i].component];
          v = std::max(v, d[i * n + j]);
        }
    geomhair::longest_path_params one;
    one.greedy = false;
    one.min_length = 0;
    const auto paths = geomhair::extract_longest_paths(g, one);
    for (const auto& p : paths) {
      if (p.closed) continue;
      // The pixel path also crosses the junction clusters it passes, so it may be a little longer.
      CHECK(p.length >= diameter[p.component] - 1e-9);
      CHECK(p.length <= diameter[p.component] + 4);
      for (std::size_t i = 1; i < p.pixels.size(); ++i) {
        const int dx = int(p.pixels[i] % 64) - int(p.pixels[i - 1] % 64),
                  dy = int(p.pixels[i] / 64) - int(p.pixels[i - 1] / 64);
        CHECK((std::abs(dx) <= 1 && std::abs(dy) <= 1 && (dx || dy)));
      }
    }
  }
  // skeleton1: the longest shortest path avoids the long loop; the greedy cover takes the loop next.
  const auto g = geomhair::build_skeleton_graph(picture({"0111110", "1000001", "0110110", "1001000", "1000111"}));
  geomhair::longest_path_params all;
  all.min_length = 0;
  const auto paths = geomhair::extract_longest_paths(g, all);
  REQUIRE(paths.size() == 2);
  CHECK(paths[0].length == doctest::Approx(2 * (1 + r2) + 2 + r2));
  CHECK(paths[1].length == doctest::Approx(5 * (1 + r2)));
  // A ring is one closed path.
  byte_image ring(30, 30, 1, 0);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 30; ++x) ring(x, y) = std::abs(std::hypot(x - 14.5, y - 14.5) - 10) < 1.2;
  const auto ring_paths = geomhair::extract_longest_paths(geomhair::build_skeleton_graph(geomhair::skeletonize(ring)));
  REQUIRE(ring_paths.size() == 1);
  CHECK(ring_paths[0].closed);
  CHECK(ring_paths[0].length > 55);
}

TEST_CASE("path orientations: straight lines at known angles, circles, axial means, small components dropped") {
  const double pi = 3.14159265358979323846;
  for (double degrees : {0.0, 17.0, 30.0, 45.0, 60.0, 90.0, 123.0, 165.0}) {
    byte_image img(80, 80, 1, 0);
    const double a = degrees * pi / 180;
    for (int t = -35; t <= 35; ++t)
      img(int(std::lround(40 + t * std::cos(a))), int(std::lround(40 + t * std::sin(a)))) = 1;
    geomhair::orientation_path_params params;
    params.window = 6;
    const auto result = geomhair::extract_orientation_paths(geomhair::skeletonize(img), params);
    REQUIRE(result.paths.size() == 1);
    std::vector<double> errors;
    for (std::size_t i = 0; i < result.angle.data.size(); ++i) {
      const float v = result.angle.data[i];
      if (!std::isfinite(v)) continue;
      double e = std::abs(double(v) - a);
      e = std::min(e, pi - e);
      errors.push_back(e * 180 / pi);
    }
    std::sort(errors.begin(), errors.end());
    CHECK(errors.size() > 45);
    CHECK_MESSAGE(errors[errors.size() / 2] < 2.0, degrees);
  }
  // A circle: tangent directions.
  byte_image ring(64, 64, 1, 0);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) ring(x, y) = std::abs(std::hypot(x - 31.5, y - 31.5) - 22) < 0.8;
  const auto result = geomhair::extract_orientation_paths(geomhair::skeletonize(ring));
  int good = 0, total = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const float v = result.angle(x, y);
      if (!std::isfinite(v)) continue;
      const double tangent = geomhair::fold_angle(std::atan2(y - 31.5, x - 31.5) + pi / 2);
      double e = std::abs(double(v) - tangent);
      e = std::min(e, pi - e);
      good += e < 12 * pi / 180;
      ++total;
    }
  CHECK(total > 100);
  CHECK(good > 0.95 * total);
  // Angles fold into [0, pi); where paths cross, the mean is axial: an X of lines at 10 and 170
  // degrees has 0 degrees (not 90) at the crossing.
  CHECK(geomhair::fold_angle(-0.01) == doctest::Approx(pi - 0.01));
  byte_image x_shape(90, 90, 1, 0);
  for (int t = -40; t <= 40; ++t) {
    const double a = 10 * pi / 180;
    x_shape(int(std::lround(45 + t * std::cos(a))), int(std::lround(45 + t * std::sin(a)))) = 1;
    x_shape(int(std::lround(45 + t * std::cos(a))), int(std::lround(45 - t * std::sin(a)))) = 1;
  }
  geomhair::orientation_path_params no_prune;
  no_prune.spur_length = 0;
  const auto crossing = geomhair::extract_orientation_paths(x_shape, no_prune);
  CHECK(crossing.paths.size() >= 2);
  const float centre = crossing.angle(45, 45);
  REQUIRE(std::isfinite(centre));
  CHECK(std::min(double(centre), pi - double(centre)) < 5 * pi / 180);
  // Components below 10 pixels are dropped.
  byte_image small(20, 20, 1, 0);
  for (int x = 2; x < 10; ++x) small(x, 5) = 1;
  CHECK(geomhair::extract_orientation_paths(small).paths.empty());
}

TEST_CASE("skeleton JSON: the streamed text equals the tree's dump and --compact keeps every pixel") {
  // A cross with a ring beside it: tips, a junction, a cycle and two components.
  const byte_image img = picture({"0000000000000000", "0001000000000000", "0001000001110000", "0111110001010000",
                                  "0001000001110000", "0001000000000000", "0000000000000000"});
  const geomhair::skeleton_graph g = geomhair::build_skeleton_graph(img);
  geomhair::orientation_path_params params;
  params.min_component_pixels = 1;
  params.spur_length = 0;
  params.paths.min_length = 1;
  const geomhair::orientation_paths paths = geomhair::extract_orientation_paths(img, params);
  REQUIRE(!paths.paths.empty());
  std::string text;
  geomhair::write_skeleton_json(text, g, paths.paths, paths.angles);
  const geomhair::json tree = geomhair::skeleton_to_json(g, paths.paths, paths.angles);
  CHECK(text == tree.dump(2));
  CHECK(tree.at("nodes").size() == g.nodes.size());
  CHECK(tree.at("branches").size() == g.branches.size());

  std::string compact;
  geomhair::write_skeleton_json(compact, g, paths.paths, paths.angles, nullptr, {-1, true});
  CHECK(compact.find('\n') == std::string::npos);
  CHECK(compact.size() * 3 < text.size() * 2);
  const geomhair::json c = geomhair::json::parse(compact);
  for (std::size_t i = 0; i < g.branches.size(); ++i) {
    const geomhair::json& flat = c.at("branches")[i].at("pixels");
    const geomhair::json& pairs = tree.at("branches")[i].at("pixels");
    REQUIRE(flat.size() == 2 * pairs.size());
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      CHECK(flat[2 * k].as_number() == pairs[k][0].as_number());
      CHECK(flat[2 * k + 1].as_number() == pairs[k][1].as_number());
    }
  }
}
