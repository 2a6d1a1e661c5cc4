#pragma once
/// \file skeleton_graph.hpp
/// Graphs of one-pixel-wide skeletons, with the semantics of the `skan` library
/// (jni/skan, `skan.csr.Skeleton` and `summarize`), and the longest paths through them.
///
/// - Pixels are 8-connected, steps are 1 (axis) or sqrt(2) (diagonal) long.
/// - Where junction pixels (3 or more neighbours) touch each other, only a minimum spanning tree
///   of the edges among them is kept (as skan does), which turns spurious little triangles back
///   into paths; the degrees are recomputed after.
/// - Each remaining cluster of touching junction pixels is collapsed into one junction node;
///   every pixel with one neighbour is a tip node; a pixel without neighbours is an isolated node.
/// - Branches are the pixel paths between nodes (both end pixels included); a component without
///   any node is an isolated cycle, kept as one closed branch. Branch types follow skan's
///   numbering: 0 tip-tip, 1 tip-junction, 2 junction-junction, 3 cycle (closed on itself).
///
/// Pixel p is stored as its index y * width + x.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <numeric>
#include <queue>
#include <utility>
#include <vector>

#include "../core/error.hpp"
#include "../core/union_find.hpp"
#include "../render/image.hpp"
#include "skeletonize.hpp"

namespace geomhair {

/// Branch types, numbered as skan numbers them.
enum class branch_type : int { tip_tip = 0, tip_junction = 1, junction_junction = 2, cycle = 3 };

/// What a node is.
enum class node_kind : int { tip = 0, junction = 1, isolated = 2 };

struct skeleton_node {
  node_kind kind = node_kind::tip;
  std::vector<std::uint32_t> pixels;  ///< its pixels (several for a collapsed junction cluster), ascending
  double x = 0, y = 0;                ///< centroid, in pixel coordinates (pixel (x, y)'s centre is (x + 0.5, y + 0.5))
  int component = -1;
};

struct skeleton_branch {
  int source = -1, target = -1;  ///< node ids; both -1 for an isolated cycle
  branch_type type = branch_type::tip_tip;
  double length = 0;                  ///< sum of the steps (1 or sqrt 2)
  std::vector<std::uint32_t> pixels;  ///< from source to target, both end pixels included (a cycle repeats its first)
  int component = -1;
};

/// The graph of a skeleton image (see the file comment).
struct skeleton_graph {
  int width = 0, height = 0;
  std::vector<skeleton_node> nodes;
  std::vector<skeleton_branch> branches;
  int component_count = 0;
  /// The pixel graph: skeleton pixels ascending, the 8-neighbour bit mask of each (bit k is the
  /// neighbour in direction k of `direction_offsets`, after the junction spanning trees), and
  /// for each pixel its node (-1: none) and component.
  std::vector<std::uint32_t> pixels;
  std::vector<std::uint8_t> neighbours;
  std::vector<std::int32_t> node_of_pixel;
  std::vector<std::int32_t> component_of_pixel;

  /// Position of `pixel` in `pixels`, or -1.
  std::int64_t pixel_id(std::uint32_t pixel) const {
    const auto it = std::lower_bound(pixels.begin(), pixels.end(), pixel);
    return it != pixels.end() && *it == pixel ? std::int64_t(it - pixels.begin()) : -1;
  }
};

/// The 8 directions (dx, dy): NW, N, NE, E, SE, S, SW, W; direction k + 4 (mod 8) is opposite.
inline const int (&direction_offsets())[8][2] {
  static const int offsets[8][2] = {{-1, -1}, {0, -1}, {1, -1}, {1, 0}, {1, 1}, {0, 1}, {-1, 1}, {-1, 0}};
  return offsets;
}

/// Sum of the steps along a pixel path (1 for axis steps, sqrt 2 for diagonal ones).
inline double pixel_path_length(const std::vector<std::uint32_t>& path, int width) {
  double length = 0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    const int dx = int(path[i] % std::uint32_t(width)) - int(path[i - 1] % std::uint32_t(width));
    const int dy = int(path[i] / std::uint32_t(width)) - int(path[i - 1] / std::uint32_t(width));
    length += (dx != 0 && dy != 0) ? std::sqrt(2.0) : 1.0;
  }
  return length;
}

namespace detail {

inline int popcount8(std::uint8_t v) {
  int n = 0;
  for (; v; v &= std::uint8_t(v - 1)) ++n;
  return n;
}

}  // namespace detail

/// Builds the graph of a skeleton image (single channel, non-zero = skeleton). The image is
/// expected to be thin (e.g. from skeletonize), but any binary image gives a valid graph.
inline skeleton_graph build_skeleton_graph(const byte_image& skeleton) {
  if (skeleton.channels != 1) throw error("needs a single-channel image", "build_skeleton_graph");
  skeleton_graph g;
  const int W = skeleton.width, H = skeleton.height;
  g.width = W;
  g.height = H;
  if (skeleton.pixel_count() > std::size_t(UINT32_MAX)) throw error("image too large", "build_skeleton_graph");
  for (std::size_t i = 0; i < skeleton.data.size(); ++i)
    if (skeleton.data[i]) g.pixels.push_back(std::uint32_t(i));
  const std::size_t n = g.pixels.size();
  // Pixel ids by row (the pixels are sorted, so each row is a sorted run): a lookup is a binary
  // search within one row, and no image-sized table is allocated and cleared per graph (a dense
  // 2048^2 skeleton has 125k pixels in 4M).
  std::vector<std::uint32_t> row_start(std::size_t(H) + 1, 0);
  for (std::uint32_t p : g.pixels) ++row_start[p / std::uint32_t(W) + 1];
  for (std::size_t y = 0; y < std::size_t(H); ++y) row_start[y + 1] += row_start[y];
  auto id_at = [&](int x, int y) -> std::int32_t {
    if (x < 0 || y < 0 || x >= W || y >= H) return -1;
    const auto first = g.pixels.begin() + std::ptrdiff_t(row_start[std::size_t(y)]);
    const auto last = g.pixels.begin() + std::ptrdiff_t(row_start[std::size_t(y) + 1]);
    const std::uint32_t target = std::uint32_t(y) * std::uint32_t(W) + std::uint32_t(x);
    const auto it = std::lower_bound(first, last, target);
    return it != last && *it == target ? std::int32_t(it - g.pixels.begin()) : -1;
  };
  auto id_of_pixel = [&](std::uint32_t p) { return id_at(int(p % std::uint32_t(W)), int(p / std::uint32_t(W))); };
  const auto& dirs = direction_offsets();
  std::vector<std::int32_t> neighbour_ids(8 * n, -1);
  g.neighbours.assign(n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    const int x = int(g.pixels[k] % std::uint32_t(W)), y = int(g.pixels[k] / std::uint32_t(W));
    for (int d = 0; d < 8; ++d) {
      const std::int32_t j = id_at(x + dirs[d][0], y + dirs[d][1]);
      neighbour_ids[8 * k + std::size_t(d)] = j;
      if (j >= 0) g.neighbours[k] |= std::uint8_t(1u << d);
    }
  }
  auto neighbour_id = [&](std::size_t k, int d) -> std::int32_t { return neighbour_ids[8 * k + std::size_t(d)]; };

  // skan's _mst_junctions: among edges joining two junction pixels keep a minimum spanning tree.
  {
    struct edge {
      double w;
      std::uint32_t a, b;
      int d;
    };
    std::vector<edge> edges;
    for (std::size_t k = 0; k < n; ++k) {
      if (detail::popcount8(g.neighbours[k]) < 3) continue;
      for (int d = 0; d < 8; ++d) {
        const std::int32_t j = (g.neighbours[k] >> d) & 1 ? neighbour_id(k, d) : -1;
        if (j <= std::int32_t(k) || detail::popcount8(g.neighbours[std::size_t(j)]) < 3) continue;
        edges.push_back({(d % 2 == 0) ? std::sqrt(2.0) : 1.0, std::uint32_t(k), std::uint32_t(j), d});
      }
    }
    std::sort(edges.begin(), edges.end(), [](const edge& p, const edge& q) {
      if (p.w != q.w) return p.w < q.w;
      if (p.a != q.a) return p.a < q.a;
      return p.b < q.b;
    });
    union_find<std::uint32_t> sets(n);
    for (const edge& e : edges)
      if (!sets.unite(e.a, e.b)) {
        g.neighbours[e.a] &= std::uint8_t(~(1u << e.d));
        g.neighbours[e.b] &= std::uint8_t(~(1u << ((e.d + 4) % 8)));
      }
  }

  // Components of the pixel graph.
  {
    union_find<std::uint32_t> sets(n);
    for (std::size_t k = 0; k < n; ++k)
      for (int d = 0; d < 4; ++d)  // each edge once: from its end that sees it in directions 0..3
        if ((g.neighbours[k] >> (d + 4)) & 1) sets.unite(std::uint32_t(k), std::uint32_t(neighbour_id(k, d + 4)));
    g.component_of_pixel.assign(n, -1);
    std::vector<std::int32_t> label(n, -1);
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint32_t r = sets.find(std::uint32_t(k));
      if (label[r] < 0) label[r] = g.component_count++;
      g.component_of_pixel[k] = label[r];
    }
  }

  // Nodes, in the order of their first pixel.
  g.node_of_pixel.assign(n, -1);
  std::vector<std::uint32_t> stack;
  for (std::size_t k = 0; k < n; ++k) {
    if (g.node_of_pixel[k] >= 0) continue;
    const int degree = detail::popcount8(g.neighbours[k]);
    if (degree == 2) continue;
    skeleton_node node;
    node.component = g.component_of_pixel[k];
    const std::int32_t id = std::int32_t(g.nodes.size());
    node.kind = degree == 0 ? node_kind::isolated : degree == 1 ? node_kind::tip : node_kind::junction;
    g.node_of_pixel[k] = id;
    stack.assign(1, std::uint32_t(k));
    while (!stack.empty()) {
      const std::uint32_t p = stack.back();
      stack.pop_back();
      node.pixels.push_back(g.pixels[p]);
      if (node.kind != node_kind::junction) continue;
      for (int d = 0; d < 8; ++d) {
        if (!((g.neighbours[p] >> d) & 1)) continue;
        const std::int32_t q = neighbour_id(p, d);
        if (g.node_of_pixel[std::size_t(q)] >= 0 || detail::popcount8(g.neighbours[std::size_t(q)]) < 3) continue;
        g.node_of_pixel[std::size_t(q)] = id;
        stack.push_back(std::uint32_t(q));
      }
    }
    std::sort(node.pixels.begin(), node.pixels.end());
    for (std::uint32_t p : node.pixels) {
      node.x += double(p % std::uint32_t(W));
      node.y += double(p / std::uint32_t(W));
    }
    node.x /= double(node.pixels.size());
    node.y /= double(node.pixels.size());
    g.nodes.push_back(std::move(node));
  }

  // Branches: walk from every node along each unvisited edge leaving it, then around the
  // isolated cycles that remain.
  std::vector<std::uint8_t> visited(n, 0);
  auto mark = [&](std::size_t k, int d, std::size_t j) {
    visited[k] |= std::uint8_t(1u << d);
    visited[j] |= std::uint8_t(1u << ((d + 4) % 8));
  };
  auto walk = [&](std::size_t start, int d, bool closed) {
    skeleton_branch b;
    b.component = g.component_of_pixel[start];
    b.pixels.push_back(g.pixels[start]);
    std::size_t cur = start;
    while (true) {
      const std::size_t next = std::size_t(neighbour_id(cur, d));
      mark(cur, d, next);
      b.length += (d % 2 == 0) ? std::sqrt(2.0) : 1.0;
      b.pixels.push_back(g.pixels[next]);
      if (g.node_of_pixel[next] >= 0 || (closed && next == start)) break;
      // A path pixel (degree 2): leave by its other, unvisited edge.
      int out = -1;
      for (int e = 0; e < 8; ++e)
        if (((g.neighbours[next] >> e) & 1) && !((visited[next] >> e) & 1)) {
          out = e;
          break;
        }
      if (out < 0) break;  // cannot happen on a well-formed graph; stop rather than loop
      cur = next;
      d = out;
    }
    return b;
  };
  for (std::size_t node = 0; node < g.nodes.size(); ++node)
    for (std::uint32_t pixel : g.nodes[node].pixels) {
      const std::size_t k = std::size_t(id_of_pixel(pixel));
      for (int d = 0; d < 8; ++d) {
        if (!((g.neighbours[k] >> d) & 1) || ((visited[k] >> d) & 1)) continue;
        const std::size_t j = std::size_t(neighbour_id(k, d));
        if (g.node_of_pixel[j] == std::int32_t(node)) continue;  // inside a junction cluster
        skeleton_branch b = walk(k, d, false);
        b.source = std::int32_t(node);
        b.target = g.node_of_pixel[std::size_t(id_of_pixel(b.pixels.back()))];
        g.branches.push_back(std::move(b));
      }
    }
  for (std::size_t k = 0; k < n; ++k) {
    if (g.node_of_pixel[k] >= 0) continue;
    for (int d = 0; d < 8; ++d)
      if (((g.neighbours[k] >> d) & 1) && !((visited[k] >> d) & 1)) {
        skeleton_branch b = walk(k, d, true);
        b.source = b.target = -1;
        g.branches.push_back(std::move(b));
        break;
      }
  }
  for (auto& b : g.branches) {
    if (b.source == b.target) {
      b.type = branch_type::cycle;
      continue;
    }
    const bool tip_s = g.nodes[std::size_t(b.source)].kind == node_kind::tip;
    const bool tip_t = g.nodes[std::size_t(b.target)].kind == node_kind::tip;
    b.type = tip_s && tip_t     ? branch_type::tip_tip
             : (tip_s || tip_t) ? branch_type::tip_junction
                                : branch_type::junction_junction;
  }
  return g;
}

/// Removes spurs: tip-junction branches shorter than `min_length` pixels (their pixels except
/// the junction's), repeatedly, until none is left. A junction never loses its two longest
/// branches in one round, so pruning does not cut through a line. After each round the image is
/// thinned again (as skan's prune_paths does), since removing a branch can leave a corner
/// pixel. Returns the pruned skeleton.
inline byte_image prune_spurs(const byte_image& skeleton, double min_length, int max_rounds = 100) {
  if (skeleton.channels != 1) throw error("needs a single-channel image", "prune_spurs");
  byte_image out(skeleton.width, skeleton.height, 1, 0);
  for (std::size_t i = 0; i < out.data.size(); ++i) out.data[i] = skeleton.data[i] != 0;
  if (!(min_length > 0)) return out;
  for (int round = 0; round < max_rounds; ++round) {
    const skeleton_graph g = build_skeleton_graph(out);
    // Per junction: its branches; prune the short tip branches, keeping the two longest.
    std::vector<std::vector<std::size_t>> at(g.nodes.size());
    for (std::size_t b = 0; b < g.branches.size(); ++b) {
      const auto& br = g.branches[b];
      if (br.source < 0) continue;
      at[std::size_t(br.source)].push_back(b);
      if (br.target != br.source) at[std::size_t(br.target)].push_back(b);
    }
    bool changed = false;
    for (std::size_t j = 0; j < g.nodes.size(); ++j) {
      if (g.nodes[j].kind != node_kind::junction || at[j].size() < 3) continue;
      std::vector<std::size_t> list = at[j];
      std::sort(list.begin(), list.end(), [&](std::size_t a, std::size_t b) {
        return g.branches[a].length != g.branches[b].length ? g.branches[a].length > g.branches[b].length : a < b;
      });
      for (std::size_t r = 2; r < list.size(); ++r) {
        const skeleton_branch& br = g.branches[list[r]];
        if (br.type != branch_type::tip_junction || !(br.length < min_length)) continue;
        for (std::uint32_t p : br.pixels) {
          const std::int64_t id = g.pixel_id(p);
          const std::int32_t node = g.node_of_pixel[std::size_t(id)];
          if (node >= 0 && g.nodes[std::size_t(node)].kind == node_kind::junction) continue;
          out.data[p] = 0;
        }
        changed = true;
      }
    }
    if (!changed) break;
    out = skeletonize(out);
  }
  return out;
}

/// A path through a skeleton: pixels in order (consecutive ones are 8-neighbours).
struct skeleton_path {
  std::vector<std::uint32_t> pixels;
  double length = 0;    ///< sum of the steps
  bool closed = false;  ///< a cycle: the last pixel is the first
  int component = -1;
};

/// How extract_longest_paths covers a skeleton with paths.
struct longest_path_params {
  /// Paths shorter than this (in pixels of length) are not kept.
  double min_length = 10;
  /// Keep taking the longest path among the branches not used yet, until the longest is below
  /// min_length (the paper's "longest continuous paths"); false: one path per component.
  bool greedy = true;
  /// Exact longest shortest paths by Dijkstra from every node on components with cycles of at
  /// most this many nodes; larger ones use a double sweep (exact on trees only, a lower bound otherwise).
  int exact_node_limit = 200;
};

namespace detail {

// Shortest pixel path between two pixels of the same junction cluster (inside the cluster).
inline std::vector<std::uint32_t> path_inside_node(const skeleton_graph& g, int node, std::uint32_t from,
                                                   std::uint32_t to) {
  std::vector<std::uint32_t> path;
  if (from == to) return path;
  const auto& pixels = g.nodes[std::size_t(node)].pixels;
  std::vector<std::int32_t> previous(pixels.size(), -1);
  auto local = [&](std::uint32_t p) {
    return std::int32_t(std::lower_bound(pixels.begin(), pixels.end(), p) - pixels.begin());
  };
  const auto& dirs = direction_offsets();
  const int W = g.width;
  std::queue<std::uint32_t> queue;
  const std::int32_t start = local(from), goal = local(to);
  previous[std::size_t(start)] = start;
  queue.push(from);
  while (!queue.empty() && previous[std::size_t(goal)] < 0) {
    const std::uint32_t p = queue.front();
    queue.pop();
    const std::size_t id = std::size_t(g.pixel_id(p));
    const int x = int(p % std::uint32_t(W)), y = int(p / std::uint32_t(W));
    for (int d = 0; d < 8; ++d) {
      if (!((g.neighbours[id] >> d) & 1)) continue;  // a set bit means the neighbour is in the image
      const std::uint32_t q = std::uint32_t(y + dirs[d][1]) * std::uint32_t(W) + std::uint32_t(x + dirs[d][0]);
      const std::int64_t qid = g.pixel_id(q);
      if (qid < 0 || g.node_of_pixel[std::size_t(qid)] != node) continue;
      const std::int32_t l = local(q);
      if (previous[std::size_t(l)] >= 0) continue;
      previous[std::size_t(l)] = local(p);
      queue.push(q);
    }
  }
  if (previous[std::size_t(goal)] < 0) return path;  // not connected inside (cannot happen)
  for (std::int32_t l = goal; l != start; l = previous[std::size_t(l)]) path.push_back(pixels[std::size_t(l)]);
  path.push_back(from);
  std::reverse(path.begin(), path.end());
  // Drop both ends: the caller already has them.
  path.erase(path.begin());
  path.pop_back();
  return path;
}

struct node_step {
  std::size_t branch;
  bool forward;  // traversed from source to target
};

}  // namespace detail

/// Covers a skeleton graph with long paths: per component, the longest shortest path between
/// two nodes (the exact diameter on trees), then (with `greedy`) again on the branches left,
/// until paths get shorter than min_length. Isolated cycles and loops at a junction become
/// closed paths of their own. Paths come out component by component, longest first.
inline std::vector<skeleton_path> extract_longest_paths(const skeleton_graph& g,
                                                        const longest_path_params& params = {}) {
  std::vector<skeleton_path> result;
  const std::size_t nb = g.branches.size(), nn = g.nodes.size();
  std::vector<char> used(nb, 0);
  // Adjacency of the node graph, without loops.
  std::vector<std::vector<std::pair<std::size_t, std::size_t>>> adjacency(nn);  // (neighbour node, branch)
  for (std::size_t b = 0; b < nb; ++b) {
    const auto& br = g.branches[b];
    if (br.source < 0 || br.source == br.target) continue;
    adjacency[std::size_t(br.source)].push_back({std::size_t(br.target), b});
    adjacency[std::size_t(br.target)].push_back({std::size_t(br.source), b});
  }
  std::vector<std::vector<std::size_t>> nodes_of(std::size_t(g.component_count));
  for (std::size_t v = 0; v < nn; ++v) nodes_of[std::size_t(g.nodes[v].component)].push_back(v);

  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> dist(nn, inf);
  std::vector<std::int64_t> via(nn, -1);  // branch reaching the node on the shortest path tree
  std::vector<std::size_t> touched;
  std::vector<std::size_t> piece_stamp(nn, 0);  // which piece search last reached a node
  std::size_t stamp = 0;
  // Dijkstra over unused branches from `source`; returns the farthest node (ties: lowest id).
  auto dijkstra = [&](std::size_t source) {
    for (std::size_t v : touched) {
      dist[v] = inf;
      via[v] = -1;
    }
    touched.clear();
    using item = std::pair<double, std::size_t>;
    std::priority_queue<item, std::vector<item>, std::greater<item>> queue;
    dist[source] = 0;
    touched.push_back(source);
    queue.push({0.0, source});
    std::size_t farthest = source;
    while (!queue.empty()) {
      const auto [d, v] = queue.top();
      queue.pop();
      if (d > dist[v]) continue;
      if (d > dist[farthest] || (d == dist[farthest] && v < farthest)) farthest = v;
      for (const auto& [w, b] : adjacency[v]) {
        if (used[b]) continue;
        const double nd = d + g.branches[b].length;
        if (nd < dist[w]) {
          if (dist[w] == inf) touched.push_back(w);
          dist[w] = nd;
          via[w] = std::int64_t(b);
          queue.push({nd, w});
        }
      }
    }
    return farthest;
  };
  auto trace = [&](std::size_t source, std::size_t target) {
    std::vector<detail::node_step> steps;
    for (std::size_t v = target; v != source;) {
      const std::size_t b = std::size_t(via[v]);
      const auto& br = g.branches[b];
      const bool forward = std::size_t(br.target) == v;
      steps.push_back({b, forward});
      v = forward ? std::size_t(br.source) : std::size_t(br.target);
    }
    std::reverse(steps.begin(), steps.end());
    return steps;
  };
  auto emit = [&](const std::vector<detail::node_step>& steps, int component) {
    skeleton_path path;
    path.component = component;
    for (const auto& s : steps) {
      const auto& br = g.branches[s.branch];
      std::vector<std::uint32_t> px = br.pixels;
      if (!s.forward) std::reverse(px.begin(), px.end());
      if (!path.pixels.empty()) {
        const int node = s.forward ? br.source : br.target;
        const auto inside = detail::path_inside_node(g, node, path.pixels.back(), px.front());
        path.pixels.insert(path.pixels.end(), inside.begin(), inside.end());
        if (path.pixels.back() == px.front()) px.erase(px.begin());
      }
      path.pixels.insert(path.pixels.end(), px.begin(), px.end());
      used[s.branch] = 1;
    }
    path.length = pixel_path_length(path.pixels, g.width);
    return path;
  };

  // The longest path of the piece (nodes still joined by unused branches) around `start`.
  struct piece_best {
    double length = -1;
    std::vector<detail::node_step> steps;
    std::vector<std::size_t> nodes;
  };
  auto best_in_piece = [&](std::size_t start) {
    piece_best best;
    std::size_t edges = 0;
    std::vector<std::size_t> stack{start};
    piece_stamp[start] = stamp;
    while (!stack.empty()) {
      const std::size_t v = stack.back();
      stack.pop_back();
      best.nodes.push_back(v);
      for (const auto& [w, b] : adjacency[v]) {
        if (used[b]) continue;
        ++edges;
        if (piece_stamp[w] != stamp) {
          piece_stamp[w] = stamp;
          stack.push_back(w);
        }
      }
    }
    edges /= 2;
    if (edges == 0) return best;
    std::sort(best.nodes.begin(), best.nodes.end());
    std::size_t s = best.nodes.front(), t = best.nodes.front();
    if (edges + 1 == best.nodes.size() || best.nodes.size() > std::size_t(params.exact_node_limit)) {
      // A tree: the double sweep is exact.
      s = dijkstra(best.nodes.front());
      t = dijkstra(s);
      best.length = dist[t];
    } else {
      for (std::size_t u : best.nodes) {
        const std::size_t v = dijkstra(u);
        if (dist[v] > best.length) {
          best.length = dist[v];
          s = u;
          t = v;
        }
      }
      dijkstra(s);
    }
    best.steps = trace(s, t);
    return best;
  };

  for (int c = 0; c < g.component_count; ++c) {
    // Pieces by their longest path, longest first (ties: the piece found first).
    std::vector<piece_best> pieces;
    using entry = std::pair<double, std::size_t>;
    auto order = [](const entry& a, const entry& b) {
      return a.first != b.first ? a.first < b.first : a.second > b.second;
    };
    std::priority_queue<entry, std::vector<entry>, decltype(order)> queue(order);
    auto add_pieces = [&](const std::vector<std::size_t>& nodes) {
      ++stamp;
      for (std::size_t v : nodes) {
        if (piece_stamp[v] == stamp) continue;
        piece_best best = best_in_piece(v);
        if (best.length < 0 || best.steps.empty()) continue;
        queue.push({best.length, pieces.size()});
        pieces.push_back(std::move(best));
      }
    };
    add_pieces(nodes_of[std::size_t(c)]);
    while (!queue.empty()) {
      const entry top = queue.top();
      queue.pop();
      if (top.first < params.min_length) break;
      piece_best& piece = pieces[top.second];
      skeleton_path path = emit(piece.steps, c);
      if (path.length >= params.min_length) result.push_back(std::move(path));
      if (!params.greedy) break;
      // The piece lost the path's branches: what is left of it splits into new pieces.
      const std::vector<std::size_t> nodes = std::move(piece.nodes);
      piece = piece_best();
      add_pieces(nodes);
    }
  }
  // Cycles: isolated ones and loops at junctions.
  for (std::size_t b = 0; b < nb; ++b) {
    const auto& br = g.branches[b];
    if (br.type != branch_type::cycle || br.length < params.min_length) continue;
    skeleton_path path;
    path.pixels = br.pixels;
    path.length = br.length;
    path.closed = true;
    path.component = br.component;
    result.push_back(std::move(path));
  }
  return result;
}

}  // namespace geomhair
