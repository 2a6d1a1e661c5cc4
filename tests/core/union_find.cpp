// union_find: components against a breadth-first search on random graphs; roots are the lowest
// member whatever the order of the joins; labels in order of each set's lowest member.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <queue>
#include <utility>
#include <vector>

#include <geomhair/core/math.hpp>
#include <geomhair/core/random.hpp>
#include <geomhair/core/union_find.hpp>

#include "geomhair_test.hpp"

namespace {
// Components by breadth-first search, numbered in order of their lowest vertex.
std::vector<int> bfs_labels(std::size_t n, const std::vector<std::pair<int, int>>& edges) {
  std::vector<std::vector<int>> adj(n);
  for (const auto& [a, b] : edges) {
    adj[std::size_t(a)].push_back(b);
    adj[std::size_t(b)].push_back(a);
  }
  std::vector<int> label(n, -1);
  int next = 0;
  for (std::size_t s = 0; s < n; ++s) {
    if (label[s] >= 0) continue;
    std::queue<int> q;
    q.push(int(s));
    label[s] = next;
    while (!q.empty()) {
      const int v = q.front();
      q.pop();
      for (int u : adj[std::size_t(v)])
        if (label[std::size_t(u)] < 0) label[std::size_t(u)] = next, q.push(u);
    }
    ++next;
  }
  return label;
}
}  // namespace

TEST_CASE("union_find: components equal a breadth-first search, roots are the lowest members") {
  geomhair::rng g(11);
  for (int trial = 0; trial < 20; ++trial) {
    const std::size_t n = 1 + std::size_t(g.uniform() * 300);
    std::vector<std::pair<int, int>> edges;
    const int m = int(g.uniform() * double(n));
    for (int e = 0; e < m; ++e) edges.emplace_back(int(g.uniform() * double(n)), int(g.uniform() * double(n)));
    const std::vector<int> truth = bfs_labels(n, edges);

    geomhair::union_find<> a(n);
    geomhair::union_find<std::uint32_t> b(n);
    geomhair::union_find<int> c(n);
    int merges = 0;
    for (const auto& [x, y] : edges) {
      const bool joined = a.unite(std::size_t(x), std::size_t(y));
      merges += joined;
      CHECK(b.unite(std::uint32_t(x), std::uint32_t(y)) == joined);
    }
    for (auto it = edges.rbegin(); it != edges.rend(); ++it) c.unite(it->second, it->first);  // other order
    std::vector<int> la, lb, lc;
    const std::size_t count = a.labels(la);
    CHECK(b.labels(lb) == count);
    CHECK(c.labels(lc) == count);
    CHECK(la == truth);
    CHECK(lb == truth);
    CHECK(lc == truth);
    CHECK(count == n - std::size_t(merges));
    // The root is the lowest member of the set.
    std::vector<std::size_t> lowest(count, n);
    for (std::size_t i = 0; i < n; ++i) lowest[std::size_t(truth[i])] = std::min(lowest[std::size_t(truth[i])], i);
    for (std::size_t i = 0; i < n; ++i) {
      CHECK(a.find(i) == lowest[std::size_t(truth[i])]);
      CHECK(std::size_t(c.find(int(i))) == lowest[std::size_t(truth[i])]);
    }
  }
}

TEST_CASE("math: pi, random unit vectors, perpendiculars") {
  CHECK(geomhair::pi == doctest::Approx(4.0 * std::atan(1.0)).epsilon(1e-16));
  geomhair::rng g(3);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i = 0; i < 4000; ++i) {
    const Eigen::Vector3d v = geomhair::random_unit_vector(g);
    CHECK(v.norm() == doctest::Approx(1.0).epsilon(1e-12));
    mean += v / 4000.0;
    const Eigen::Vector3d p = geomhair::any_perpendicular(v);
    CHECK(p.norm() == doctest::Approx(1.0).epsilon(1e-12));
    CHECK(std::abs(p.dot(v)) < 1e-12);
  }
  CHECK(mean.norm() < 0.06);  // uniform on the sphere: the mean is near 0 (3 sigma ~ 0.027 per axis)
}
