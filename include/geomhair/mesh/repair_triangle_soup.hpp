#pragma once
/// \file repair_triangle_soup.hpp
/// Repairs vertex and face arrays that may come from a messy scan into a valid, possibly open,
/// oriented 2-manifold triangle mesh (CGAL's `repair_polygon_soup` is the model), in this order:
///  1. polygons are triangulated (ear clipping in the polygon's plane);
///  2. optionally, vertices closer than `weld_tolerance` are merged;
///  3. degenerate faces (a repeated corner) and, by default, faces of zero area are dropped;
///  4. duplicate faces (the same three vertices in any order) are dropped, the first one kept;
///  5. an edge used by more than two faces, or by two faces running along it the same way, keeps
///     at most one consistently oriented pair of faces glued and is cut open for the others;
///  6. a vertex whose faces form several fans (a "bow tie") is split into one vertex per fan;
///  7. vertices used by no face are dropped.
/// The result holds clean arrays, the summary of every change and maps back to the input; a
/// `HalfedgeMesh` is built from it (and its constructors from raw arrays repair first).
///
/// Every edge matching step sorts with buckets keyed by vertex index (linear time), never with a
/// tree or hash map.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/json.hpp"
#include "../core/parallel.hpp"
#include "../core/progress.hpp"
#include "detail/huge_pages.hpp"
#include "polygons.hpp"

namespace geomhair {

/// Options of the repair. The defaults suit real scans: nothing is welded (welding changes
/// topology, so it is asked for explicitly), everything else is repaired.
struct mesh_repair_options {
  /// Merge vertices within `weld_tolerance` (absolute distance; 0 merges exact duplicates).
  bool weld_vertices = false;
  double weld_tolerance = 0.0;
  /// Drop faces whose area is <= `min_face_area` (0: exactly zero area, e.g. collinear corners).
  bool drop_zero_area_faces = true;
  double min_face_area = 0.0;
};

/// What the repair changed. Zero everywhere means the input was a clean oriented manifold
/// triangle mesh without unused vertices.
struct mesh_repair_summary {
  std::size_t input_vertices = 0;
  std::size_t input_faces = 0;               ///< input faces (polygons count once)
  std::size_t polygons_triangulated = 0;     ///< input faces with more than 3 corners
  std::size_t small_polygons_dropped = 0;    ///< input faces with fewer than 3 corners
  std::size_t vertices_welded = 0;           ///< vertices merged into an earlier one
  std::size_t degenerate_faces = 0;          ///< triangles with a repeated vertex, dropped
  std::size_t zero_area_faces = 0;           ///< triangles of (near) zero area, dropped
  std::size_t duplicate_faces = 0;           ///< repeated triangles, dropped
  std::size_t non_manifold_edges = 0;        ///< edges with more than two faces, cut open
  std::size_t orientation_conflicts = 0;     ///< edges whose two faces disagree in orientation, cut open
  std::size_t non_manifold_vertices = 0;     ///< vertices with several face fans, split
  std::size_t vertices_added_by_splits = 0;  ///< new vertices made by those splits
  std::size_t unreferenced_vertices = 0;     ///< vertices used by no face, dropped

  /// The number of changes of any kind.
  std::size_t total() const {
    return polygons_triangulated + small_polygons_dropped + vertices_welded + degenerate_faces + zero_area_faces +
           duplicate_faces + non_manifold_edges + orientation_conflicts + non_manifold_vertices + unreferenced_vertices;
  }
  bool clean() const { return total() == 0; }

  /// The counts as a JSON object (keys are the member names).
  json to_json() const {
    json j = json::object();
    j["input_vertices"] = input_vertices;
    j["input_faces"] = input_faces;
    j["polygons_triangulated"] = polygons_triangulated;
    j["small_polygons_dropped"] = small_polygons_dropped;
    j["vertices_welded"] = vertices_welded;
    j["degenerate_faces"] = degenerate_faces;
    j["zero_area_faces"] = zero_area_faces;
    j["duplicate_faces"] = duplicate_faces;
    j["non_manifold_edges"] = non_manifold_edges;
    j["orientation_conflicts"] = orientation_conflicts;
    j["non_manifold_vertices"] = non_manifold_vertices;
    j["vertices_added_by_splits"] = vertices_added_by_splits;
    j["unreferenced_vertices"] = unreferenced_vertices;
    return j;
  }
};

/// The options name of `HalfedgeMesh`'s constructors.
using halfedge_mesh_options = mesh_repair_options;

namespace detail {
/// The interior half-edge connectivity of repaired triangles: halfedge 3f+k runs from corner k to
/// corner k+1 of F.row(f); `to_vertex` its target, `opposite` its twin or -1 on a border.
struct triangle_halfedges {
  std::vector<int> to_vertex;
  std::vector<int> opposite;
};
}  // namespace detail

/// Clean triangle arrays and what the repair did to get them.
struct repaired_mesh {
  Eigen::MatrixXd V;               ///< #V by 3 positions
  Eigen::MatrixXi F;               ///< #F by 3 triangles, counter-clockwise
  std::vector<int> vertex_origin;  ///< #V: the input vertex each vertex came from (split copies share it)
  std::vector<int> face_origin;    ///< #F: the input face (polygon) each triangle came from
  mesh_repair_summary repairs;     ///< every change
  /// The connectivity the repair found, which `HalfedgeMesh` reuses when it still matches F
  /// (when it does not, e.g. after F was edited, the mesh matches the edges again).
  detail::triangle_halfedges halfedges;
};

namespace detail {

inline std::size_t nxt(std::size_t h) { return h % 3 == 2 ? h - 2 : h + 1; }
inline std::size_t prv(std::size_t h) { return h % 3 == 0 ? h + 2 : h - 1; }

inline void check_positions(const Eigen::MatrixXd& V) {
  if (V.cols() != 3 && V.rows() > 0)
    throw error("vertex positions need 3 columns, got " + std::to_string(V.cols()), "mesh repair");
  if (V.rows() >= std::numeric_limits<int>::max() / 2) throw error("too many vertices", "mesh repair");
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    if (!std::isfinite(V(i, 0)) || !std::isfinite(V(i, 1)) || !std::isfinite(V(i, 2)))
      throw error("vertex " + std::to_string(i) + " has a non-finite coordinate", "mesh repair");
}

// Maps every vertex to a representative: the lowest-index earlier representative within
// `tolerance` (exact equality when tolerance is 0). Returns the number of merged vertices.
inline std::size_t weld(const Eigen::MatrixXd& V, double tolerance, std::vector<int>& representative) {
  const std::size_t n = static_cast<std::size_t>(V.rows());
  representative.resize(n);
  for (std::size_t i = 0; i < n; ++i) representative[i] = static_cast<int>(i);
  if (n == 0) return 0;
  const double cell = tolerance > 0 ? tolerance : 1.0;
  struct keyed {
    std::int64_t x, y, z;
    int vertex;
  };
  auto key_of = [&](std::size_t i) {
    if (tolerance > 0)
      return keyed{static_cast<std::int64_t>(std::floor(V(Eigen::Index(i), 0) / cell)),
                   static_cast<std::int64_t>(std::floor(V(Eigen::Index(i), 1) / cell)),
                   static_cast<std::int64_t>(std::floor(V(Eigen::Index(i), 2) / cell)), static_cast<int>(i)};
    return keyed{0, 0, 0, static_cast<int>(i)};
  };
  auto less_cell = [](const keyed& a, const keyed& b) {
    if (a.x != b.x) return a.x < b.x;
    if (a.y != b.y) return a.y < b.y;
    return a.z < b.z;
  };
  std::size_t merged = 0;
  if (!(tolerance > 0)) {
    // Exact duplicates: sort by position, each run maps to its lowest index.
    std::vector<int> order(n);
    for (std::size_t i = 0; i < n; ++i) order[i] = static_cast<int>(i);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      for (int c = 0; c < 3; ++c)
        if (V(a, c) != V(b, c)) return V(a, c) < V(b, c);
      return a < b;
    });
    for (std::size_t i = 1; i < n; ++i) {
      const int a = order[i - 1], b = order[i];
      if (V(a, 0) == V(b, 0) && V(a, 1) == V(b, 1) && V(a, 2) == V(b, 2)) {
        representative[static_cast<std::size_t>(b)] = representative[static_cast<std::size_t>(a)];
        ++merged;
      }
    }
    return merged;
  }
  if (!std::isfinite(1.0 / cell) || V.cwiseAbs().maxCoeff() / cell > 1e15)
    throw error("weld tolerance " + std::to_string(tolerance) + " is too small for these coordinates", "mesh repair");
  std::vector<keyed> cells(n);
  for (std::size_t i = 0; i < n; ++i) cells[i] = key_of(i);
  std::sort(cells.begin(), cells.end(), [&](const keyed& a, const keyed& b) {
    if (less_cell(a, b)) return true;
    if (less_cell(b, a)) return false;
    return a.vertex < b.vertex;
  });
  const double t2 = tolerance * tolerance;
  for (std::size_t i = 0; i < n; ++i) {
    const keyed k = key_of(i);
    int best = static_cast<int>(i);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const keyed probe{k.x + dx, k.y + dy, k.z + dz, -1};
          auto it = std::lower_bound(cells.begin(), cells.end(), probe, less_cell);
          for (; it != cells.end() && !less_cell(probe, *it); ++it) {
            const int j = it->vertex;
            if (j >= best) break;  // sorted by index within a cell
            if (representative[static_cast<std::size_t>(j)] != j) continue;
            if ((V.row(j) - V.row(Eigen::Index(i))).squaredNorm() <= t2) best = j;
          }
        }
    if (best != static_cast<int>(i)) {
      representative[i] = best;
      ++merged;
    }
  }
  return merged;
}

// Small runs are insertion-sorted (they have a handful of items on real meshes), large ones
// (a vertex of huge valence) use std::sort, so no input is quadratic.
template <class T, class Less>
void sort_run(T* first, T* last, Less less) {
  if (last - first > 32) {
    std::sort(first, last, less);
    return;
  }
  for (T* i = first + 1; i < last; ++i) {
    T x = *i;
    T* j = i;
    for (; j > first && less(x, *(j - 1)); --j) *j = *(j - 1);
    *j = x;
  }
}

// Buckets items by a key in [0, nv) with a counting sort, stable in item order: afterwards
// bucket v holds items[start(v) .. offsets[v]) with start(v) = v ? offsets[v-1] : 0.
template <class Item, class Key, class Make>
void bucket(std::size_t nv, std::size_t count, Key key, Make make, std::vector<int>& offsets,
            std::vector<Item>& items) {
  offsets.assign(nv + 1, 0);
  for (std::size_t i = 0; i < count; ++i) ++offsets[static_cast<std::size_t>(key(i)) + 1];
  for (std::size_t v = 0; v < nv; ++v) offsets[v + 1] += offsets[v];
  items.resize(count);
  for (std::size_t i = 0; i < count; ++i)
    items[static_cast<std::size_t>(offsets[static_cast<std::size_t>(key(i))]++)] = make(i);
}

// Drops faces with the same three vertices as an earlier face; true when any was dropped.
inline bool drop_duplicate_faces(std::size_t nv, std::vector<int>& to_vertex, std::vector<int>& origin,
                                 mesh_repair_summary& repairs) {
  const std::size_t nf = origin.size();
  if (nf < 2) return false;
  struct sorted_face {
    int b, c, face;  // the two larger vertices; the smallest is the bucket
  };
  auto sorted = [&](std::size_t f, int& x, int& y, int& z) {
    x = to_vertex[3 * f];
    y = to_vertex[3 * f + 1];
    z = to_vertex[3 * f + 2];
    if (x > y) std::swap(x, y);
    if (y > z) std::swap(y, z);
    if (x > y) std::swap(x, y);
  };
  std::vector<int> offsets;
  std::vector<sorted_face> items;
  bucket(
      nv, nf,
      [&](std::size_t f) {
        int x, y, z;
        sorted(f, x, y, z);
        return x;
      },
      [&](std::size_t f) {
        int x, y, z;
        sorted(f, x, y, z);
        return sorted_face{y, z, static_cast<int>(f)};
      },
      offsets, items);
  std::vector<unsigned char> drop(nf, 0);
  std::size_t dropped = 0;
  for (std::size_t v = 0; v < nv; ++v) {
    const int lo = v ? offsets[v - 1] : 0, hi = offsets[v];
    if (hi - lo < 2) continue;
    sorted_face* run = items.data() + lo;
    sort_run(run, run + (hi - lo), [](const sorted_face& p, const sorted_face& q) {
      if (p.b != q.b) return p.b < q.b;
      if (p.c != q.c) return p.c < q.c;
      return p.face < q.face;
    });
    for (int i = 1; i < hi - lo; ++i)
      if (run[i].b == run[i - 1].b && run[i].c == run[i - 1].c) {
        drop[static_cast<std::size_t>(run[i].face)] = 1;
        ++dropped;
      }
  }
  if (dropped == 0) return false;
  repairs.duplicate_faces += dropped;
  std::size_t out = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    if (drop[f]) continue;
    for (int k = 0; k < 3; ++k) to_vertex[3 * out + std::size_t(k)] = to_vertex[3 * f + std::size_t(k)];
    origin[out++] = origin[f];
  }
  to_vertex.resize(3 * out);
  origin.resize(out);
  return true;
}

struct edge_entry {
  int other;  // the larger endpoint
  int h;
};

// Pairs every halfedge with its opposite (-1: border). Halfedges are bucketed by their smaller
// endpoint (a counting sort), each bucket sorted by the larger endpoint, and in a group of
// halfedges on one edge forward and backward ones are paired in index order; the rest stay
// unmatched. Returns true when some edge is irregular (more than two halfedges, or two running
// the same way); with `count`, such edges are added to the repair summary.
// With `repairs`, irregular edges are counted there.
inline bool match_edges(std::size_t nv, const std::vector<int>& to_vertex, std::vector<int>& opposite,
                        mesh_repair_summary* repairs) {
  const std::size_t nh = to_vertex.size();
  assign_huge(opposite, nh, -1);
  std::vector<int> order_storage, offsets;
  resize_huge(order_storage, nh);
  int* order = order_storage.data();
  assign_huge(offsets, nv + 1, 0);
  auto key = [&](std::size_t h) { return std::size_t(std::min(to_vertex[prv(h)], to_vertex[h])); };
  for (std::size_t h = 0; h < nh; ++h) ++offsets[key(h) + 1];
  for (std::size_t v = 0; v < nv; ++v) offsets[v + 1] += offsets[v];
  for (std::size_t h = 0; h < nh; ++h) order[offsets[key(h)]++] = static_cast<int>(h);
  // Now bucket v is order[(v ? offsets[v-1] : 0) .. offsets[v]).
  struct tally {
    std::size_t non_manifold = 0, conflicts = 0;
  };
  const tally total = parallel_reduce(
      std::size_t(0), nv, std::size_t(16384), tally{},
      [&](std::size_t v_lo, std::size_t v_hi) {
        tally t;
        std::vector<edge_entry> run;
        std::vector<int> forward, backward;
        for (std::size_t v = v_lo; v < v_hi; ++v) {
          const std::size_t lo = v ? std::size_t(offsets[v - 1]) : 0, hi = std::size_t(offsets[v]);
          if (hi - lo < 2) continue;
          run.clear();
          for (std::size_t i = lo; i < hi; ++i) {
            const std::size_t h = std::size_t(order[i]);
            run.push_back({std::max(to_vertex[prv(h)], to_vertex[h]), static_cast<int>(h)});
          }
          sort_run(run.data(), run.data() + run.size(), [](const edge_entry& p, const edge_entry& q) {
            return p.other != q.other ? p.other < q.other : p.h < q.h;
          });
          for (std::size_t i = 0; i < run.size();) {
            std::size_t j = i + 1;
            while (j < run.size() && run[j].other == run[i].other) ++j;
            if (j - i == 2) {
              const std::size_t a = std::size_t(run[i].h), c = std::size_t(run[i + 1].h);
              if (to_vertex[a] != to_vertex[c]) {  // opposite directions
                opposite[a] = static_cast<int>(c);
                opposite[c] = static_cast<int>(a);
              } else {
                ++t.conflicts;
              }
            } else if (j - i > 2) {
              ++t.non_manifold;
              forward.clear();
              backward.clear();
              for (std::size_t k = i; k < j; ++k)
                (to_vertex[std::size_t(run[k].h)] == run[k].other ? forward : backward).push_back(run[k].h);
              for (std::size_t k = 0; k < std::min(forward.size(), backward.size()); ++k) {
                opposite[std::size_t(forward[k])] = backward[k];
                opposite[std::size_t(backward[k])] = forward[k];
              }
            }
            i = j;
          }
        }
        return t;
      },
      [](tally a, const tally& b) {
        a.non_manifold += b.non_manifold;
        a.conflicts += b.conflicts;
        return a;
      });
  if (repairs) {
    repairs->non_manifold_edges += total.non_manifold;
    repairs->orientation_conflicts += total.conflicts;
  }
  return total.non_manifold + total.conflicts > 0;
}

// The repair of triangles F_in (after triangulation); `face_origin`: the input face of each
// row of F_in, or empty for the identity. `out.repairs` holds the counts so far.
inline void repair_triangles(const Eigen::MatrixXd& V_in, const Eigen::MatrixXi& F_in, std::vector<int> face_origin,
                             const mesh_repair_options& options, const progress_callback& progress,
                             repaired_mesh& out) {
  mesh_repair_summary& repairs = out.repairs;
  check_positions(V_in);
  const std::size_t nv_in = static_cast<std::size_t>(V_in.rows());
  repairs.input_vertices = nv_in;
  const int nv_int = static_cast<int>(nv_in);
  if (F_in.rows() >= std::numeric_limits<int>::max() / 4) throw error("too many faces", "mesh repair");
  report_progress(progress, "mesh repair", 0, 3, "checking faces");

  std::vector<int> weld_map;
  if (options.weld_vertices) {
    if (!(options.weld_tolerance >= 0) || !std::isfinite(options.weld_tolerance))
      throw error("weld tolerance must be finite and >= 0", "mesh repair");
    repairs.vertices_welded = weld(V_in, options.weld_tolerance, weld_map);
  }
  // Halfedge 3f+k runs from corner k to corner k+1 of kept face f and stores its target, so
  // corner k of face f is to_vertex[3f + (k+2) % 3]. Faces that fail a check are skipped.
  const std::size_t nf_in = static_cast<std::size_t>(F_in.rows());
  std::vector<int> to_vertex, kept_origin;
  resize_huge(to_vertex, 3 * nf_in);
  resize_huge(kept_origin, nf_in);
  const double area_limit2 = 4.0 * options.min_face_area * std::max(options.min_face_area, 0.0);
  std::size_t kept = 0;
  const int* col0 = F_in.data();
  const int* col1 = col0 + nf_in;
  const int* col2 = col1 + nf_in;
  for (std::size_t f = 0; f < nf_in; ++f) {
    int c[3] = {col0[f], col1[f], col2[f]};
    for (int k = 0; k < 3; ++k) {
      if (c[k] < 0 || c[k] >= nv_int)
        throw error("face " + std::to_string(face_origin.empty() ? int(f) : face_origin[f]) + " references vertex " +
                        std::to_string(c[k]) + ", but there are " + std::to_string(nv_in) + " vertices",
                    "mesh repair");
      if (options.weld_vertices) c[k] = weld_map[static_cast<std::size_t>(c[k])];
    }
    if (c[0] == c[1] || c[1] == c[2] || c[2] == c[0]) {
      ++repairs.degenerate_faces;
      continue;
    }
    if (options.drop_zero_area_faces) {
      const double ax = V_in(c[0], 0), ay = V_in(c[0], 1), az = V_in(c[0], 2);
      const double ux = V_in(c[1], 0) - ax, uy = V_in(c[1], 1) - ay, uz = V_in(c[1], 2) - az;
      const double wx = V_in(c[2], 0) - ax, wy = V_in(c[2], 1) - ay, wz = V_in(c[2], 2) - az;
      const double nx = uy * wz - uz * wy, ny = uz * wx - ux * wz, nz = ux * wy - uy * wx;
      if (nx * nx + ny * ny + nz * nz <= area_limit2) {
        ++repairs.zero_area_faces;
        continue;
      }
    }
    to_vertex[3 * kept] = c[1];
    to_vertex[3 * kept + 1] = c[2];
    to_vertex[3 * kept + 2] = c[0];
    kept_origin[kept] = face_origin.empty() ? static_cast<int>(f) : face_origin[f];
    ++kept;
  }
  to_vertex.resize(3 * kept);
  kept_origin.resize(kept);
  face_origin = std::vector<int>();
  report_progress(progress, "mesh repair", 1, 3, "matching edges");

  // Duplicate faces show up in edge matching: the same orientation makes edges with more than
  // two halfedges or with two running the same way; the reverse orientation makes a face whose
  // three edges all pair with one other face. Only then is the full duplicate search needed.
  std::vector<int> opposite;
  const bool irregular = match_edges(nv_in, to_vertex, opposite, nullptr);
  bool reversed_duplicate = false;
  for (std::size_t f = 0; f < kept && !reversed_duplicate; ++f) {
    const int a = opposite[3 * f], b = opposite[3 * f + 1], c = opposite[3 * f + 2];
    reversed_duplicate = a >= 0 && b >= 0 && c >= 0 && a / 3 == b / 3 && b / 3 == c / 3;
  }
  if (irregular || reversed_duplicate) {
    // Rare: drop duplicates, then match again, this time counting the irregular edges.
    drop_duplicate_faces(nv_in, to_vertex, kept_origin, repairs);
    match_edges(nv_in, to_vertex, opposite, &repairs);
  }
  report_progress(progress, "mesh repair", 2, 3, "splitting vertices");
  const std::size_t nf = kept_origin.size();
  const std::size_t nh = 3 * nf;

  // Fans around each vertex: walk incoming halfedges h -> opposite(next(h)) (and back with
  // prev(opposite(h))). The first fan met (lowest halfedge index) keeps the vertex; every
  // further fan of the same vertex gets a copy.
  std::vector<int> copy_origin;  // origin of each copy, in order
  std::vector<unsigned char> has_fan(nv_in, 0);
  std::vector<unsigned char> visited_storage;
  assign_huge(visited_storage, nh, (unsigned char)0);
  unsigned char* visited = visited_storage.data();
  std::vector<std::size_t> fan;
  for (std::size_t h0 = 0; h0 < nh; ++h0) {
    if (visited[h0]) continue;
    const int v = to_vertex[h0];
    fan.clear();
    std::size_t h = h0;
    bool closed = false;
    while (true) {  // forward: h -> opposite(next(h))
      visited[h] = 1;
      fan.push_back(h);
      const int o = opposite[nxt(h)];
      if (o < 0) break;
      h = static_cast<std::size_t>(o);
      if (h == h0) {
        closed = true;
        break;
      }
    }
    if (!closed) {
      h = h0;
      while (opposite[h] >= 0) {  // backward: h -> prev(opposite(h))
        h = prv(static_cast<std::size_t>(opposite[h]));
        visited[h] = 1;
        fan.push_back(h);
      }
    }
    const std::size_t vi = static_cast<std::size_t>(v);
    if (vi < nv_in) {
      if (!has_fan[vi]) {
        has_fan[vi] = 1;
        continue;
      }
      if (has_fan[vi] == 1) {
        has_fan[vi] = 2;
        ++repairs.non_manifold_vertices;
      }
    }
    ++repairs.vertices_added_by_splits;
    if (nv_in + copy_origin.size() >= static_cast<std::size_t>(std::numeric_limits<int>::max() / 2))
      throw error("too many vertices after splitting", "mesh repair");
    const int copy = static_cast<int>(nv_in + copy_origin.size());
    copy_origin.push_back(v);
    for (std::size_t g : fan) to_vertex[g] = copy;
  }

  // Drop vertices no face uses, renumbering in order of the original index (copies last).
  std::size_t referenced = copy_origin.size();
  for (std::size_t v = 0; v < nv_in; ++v) referenced += has_fan[v] != 0;
  // Welded-away vertices are counted as welded, not as unreferenced.
  repairs.unreferenced_vertices = nv_in + copy_origin.size() - referenced - repairs.vertices_welded;
  const std::size_t nv = referenced;
  if (copy_origin.empty() && referenced == nv_in) {  // nothing dropped or split: the input order stays
    resize_huge(out.V, V_in.rows(), 3);
    out.V = V_in;
    resize_huge(out.vertex_origin, nv);
    for (std::size_t v = 0; v < nv; ++v) out.vertex_origin[v] = static_cast<int>(v);
  } else {
    std::vector<int> renumber(nv_in + copy_origin.size(), -1);
    int next_index = 0;
    for (std::size_t v = 0; v < nv_in; ++v)
      if (has_fan[v]) renumber[v] = next_index++;
    for (std::size_t c = 0; c < copy_origin.size(); ++c) renumber[nv_in + c] = next_index++;
    resize_huge(out.V, Eigen::Index(nv), 3);
    assign_huge(out.vertex_origin, nv, -1);
    for (std::size_t v = 0; v < renumber.size(); ++v) {
      const int r = renumber[v];
      if (r < 0) continue;
      const int origin = v < nv_in ? static_cast<int>(v) : copy_origin[v - nv_in];
      out.vertex_origin[static_cast<std::size_t>(r)] = origin;
      out.V.row(r) = V_in.row(origin);
    }
    for (auto& t : to_vertex) t = renumber[static_cast<std::size_t>(t)];
  }
  visited_storage = std::vector<unsigned char>();
  has_fan = std::vector<unsigned char>();
  resize_huge(out.F, Eigen::Index(nf), 3);
  int* out0 = out.F.data();
  int* out1 = out0 + nf;
  int* out2 = out1 + nf;
  for (std::size_t f = 0; f < nf; ++f) {
    out0[f] = to_vertex[3 * f + 2];
    out1[f] = to_vertex[3 * f];
    out2[f] = to_vertex[3 * f + 1];
  }
  out.face_origin = std::move(kept_origin);
  out.halfedges.to_vertex = std::move(to_vertex);
  out.halfedges.opposite = std::move(opposite);
  report_progress(progress, "mesh repair", 3, 3, "done");
}

}  // namespace detail

/// Repairs triangles (F #F by 3; #F by k > 3 is read as k-gons) over positions V (#V by 3).
/// \throw error on a non-finite position, an index outside [0, #V) or too large an input
inline repaired_mesh repair_triangle_soup(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                          const mesh_repair_options& options = {},
                                          const progress_callback& progress = {});

/// Repairs polygons of any degree (triangulated first).
inline repaired_mesh repair_polygon_soup(const Eigen::MatrixXd& V, const polygon_list& polygons,
                                         const mesh_repair_options& options = {},
                                         const progress_callback& progress = {}) {
  detail::check_positions(V);
  repaired_mesh out;
  out.repairs.input_faces = polygons.size();
  for (std::size_t f = 0; f < polygons.size(); ++f) {
    const int d = polygons.degree(f);
    if (d > 3) ++out.repairs.polygons_triangulated;
    if (d < 3) ++out.repairs.small_polygons_dropped;
  }
  Eigen::MatrixXi F;
  std::vector<int> origin;
  triangulate_polygons(V, polygons, F, origin);
  detail::repair_triangles(V, F, std::move(origin), options, progress, out);
  return out;
}

inline repaired_mesh repair_triangle_soup(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                          const mesh_repair_options& options, const progress_callback& progress) {
  if (F.cols() != 3 && F.rows() > 0) {
    if (F.cols() < 3) throw error("faces need at least 3 columns, got " + std::to_string(F.cols()), "mesh repair");
    return repair_polygon_soup(V, polygon_list::from_matrix(F), options, progress);
  }
  repaired_mesh out;
  out.repairs.input_faces = static_cast<std::size_t>(F.rows());
  detail::repair_triangles(V, F, {}, options, progress, out);  // no origin map: face f is input face f
  return out;
}

}  // namespace geomhair
