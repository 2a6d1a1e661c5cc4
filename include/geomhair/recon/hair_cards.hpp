#pragma once
/// \file hair_cards.hpp
/// Artists' hair meshes. Game hair is made of *hair cards*: many thin open strips whose
/// texture's v axis runs along the hair, root to tip. A *sculpt* is one closed surface (a
/// statue, a stylised or generated head); a *scan* is the open shell a scanner sees, segmented
/// to the hair. This header tells the three apart (`classify_hair_mesh`), takes the strand
/// directions of cards from their UVs (`card_flow`: per face the 3D direction of increasing
/// v, signed root to tip per card) and measures how well strands follow cards (`card_agreement`).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "../mesh/aabb_tree.hpp"
#include "../mesh/connected_components.hpp"
#include "../mesh/mesh_arrays.hpp"
#include "../mesh/sample_surface.hpp"
#include "../strands/strand_set.hpp"

#include "../core/error.hpp"
#include "../core/json.hpp"
#include "../core/oriented_points.hpp"
#include "../core/parallel.hpp"
#include "point_index.hpp"
#include "scalp_map.hpp"

namespace geomhair {

/// What kind of hair mesh a reconstruction is given.
enum class hair_mesh_mode { scan, cards, sculpt };

inline const char* hair_mesh_mode_name(hair_mesh_mode m) {
  return m == hair_mesh_mode::cards ? "cards" : m == hair_mesh_mode::sculpt ? "sculpt" : "scan";
}

/// Parses "scan", "cards" or "sculpt"; throws otherwise.
inline hair_mesh_mode parse_hair_mesh_mode(const std::string& name) {
  if (name == "scan") return hair_mesh_mode::scan;
  if (name == "cards") return hair_mesh_mode::cards;
  if (name == "sculpt") return hair_mesh_mode::sculpt;
  throw error("unknown mode '" + name + "' (scan, cards, sculpt)", "hair mesh mode");
}

/// Thresholds of `classify_hair_mesh` (defaults: the MakeHuman cards, synthetic scans and the
/// Demosthenes bust are told apart with wide margins; see tests/recon/hair_cards.cpp).
struct hair_mesh_classify_params {
  std::size_t min_card_components = 8;  ///< cards come in many pieces
  double min_open_area_share = 0.5;     ///< cards: at least this share of the area lies in open components
  double max_largest_share = 0.5;       ///< cards: no piece holds more than this share of the area
  /// ... or, whatever the largest piece (a cap under the cards), at least this many thin strips.
  std::size_t min_strips = 8;
  /// A textured open shell whose v runs up or down nearly everywhere (a hair cap painted with
  /// strands) is taken as cards too: |area-weighted mean of sign(dP/dv . up)| at least this.
  double min_v_coherence = 0.8;
  /// A component is a strip when it is open and its width, 2·area / boundary length (exact for
  /// a long rectangle), is at most this share of its bounding-box diagonal (reported only).
  double max_strip_width_ratio = 0.3;
  /// Sculpt: one surface (its largest component at least this share of the area) round a solid
  /// (a head under the hair), not a hair layer (a scan's, closed by the marching cubes that made
  /// it, or the open cap a scanner sees): the median depth along the inward normal to the
  /// surface's other side (a ray that leaves the mesh: 0) is at least `min_solid_depth` x diagonal.
  double min_sculpt_largest_share = 0.8;
  /// Sculpt: the largest component's boundary is at most this long relative to the square
  /// root of its area (a bust's cut base: 0.7; a hair cap's rim round the face: 2 or more).
  double max_sculpt_boundary_ratio = 1.2;
  double min_solid_depth = 0.15;
  std::size_t depth_samples = 400;
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();
};

/// The kind of a hair mesh and the figures it was judged on.
struct hair_mesh_classification {
  hair_mesh_mode mode = hair_mesh_mode::scan;
  std::string reason;
  std::size_t components = 0;  ///< connected through shared vertices (faces only)
  std::size_t strip_components = 0;
  double strip_area_share = 0;        ///< of the total area
  double open_area_share = 0;         ///< in components with a boundary
  double largest_share = 0;           ///< the largest component's share of the area
  double boundary_ratio = 0;          ///< boundary length / sqrt(area)
  double largest_boundary_ratio = 0;  ///< the same of the largest component
  double v_coherence = 0;             ///< see hair_mesh_classify_params::min_v_coherence (0 without UVs)
  double solid_depth = -1;            ///< median inward depth / diagonal (-1: not measured)
  bool has_uv = false;

  json to_json() const {
    json j = json::object();
    j["mode"] = hair_mesh_mode_name(mode);
    j["reason"] = reason;
    j["components"] = components;
    j["strip_components"] = strip_components;
    j["strip_area_share"] = strip_area_share;
    j["open_area_share"] = open_area_share;
    j["largest_share"] = largest_share;
    j["boundary_ratio"] = boundary_ratio;
    j["largest_boundary_ratio"] = largest_boundary_ratio;
    j["v_coherence"] = v_coherence;
    j["solid_depth"] = solid_depth;
    j["has_uv"] = has_uv;
    return j;
  }
};

namespace detail {

constexpr double degrees_per_radian = 57.29577951308232;

// Per face the lengths of its edges that no other face shares (boundary edges).
inline std::vector<double> boundary_length_per_face(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  std::vector<std::pair<std::pair<int, int>, int>> edges;  // (sorted edge, face)
  edges.reserve(std::size_t(F.rows()) * 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      int a = F(f, k), b = F(f, (k + 1) % 3);
      if (a > b) std::swap(a, b);
      edges.push_back({{a, b}, int(f)});
    }
  std::sort(edges.begin(), edges.end());
  std::vector<double> out(std::size_t(F.rows()), 0.0);
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j].first == edges[i].first) ++j;
    if (j - i == 1) {
      const auto& e = edges[i].first;
      out[std::size_t(edges[i].second)] += (V.row(e.first) - V.row(e.second)).norm();
    }
    i = j;
  }
  return out;
}

inline double triangle_area(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, Eigen::Index f) {
  const Eigen::Vector3d a = V.row(F(f, 0)).transpose(), b = V.row(F(f, 1)).transpose(), c = V.row(F(f, 2)).transpose();
  return 0.5 * (b - a).cross(c - a).norm();
}

// The median depth of a closed surface along its inward normals (to the first surface met,
// sphere tracing the unsigned distance), over `count` samples, relative to the diagonal.
inline double median_inward_depth(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, std::size_t count) {
  const double D = (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm();
  if (!(D > 0)) return 0;
  // Inward: against the normals when the signed volume is positive (outward orientation).
  double volume = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)).transpose(), b = V.row(F(f, 1)).transpose(),
                          c = V.row(F(f, 2)).transpose();
    volume += a.dot(b.cross(c));
  }
  const double inward = volume >= 0 ? -1 : 1;
  const aabb_tree tree(V, F);
  const surface_samples s = sample_surface(V, F, count, 0x6465707468ULL);
  std::vector<double> depth(std::size_t(s.positions.rows()), 0.0);
  const double eps = 1e-4 * D, start = 2e-3 * D;
  parallel_for(
      0, depth.size(),
      [&](std::size_t i) {
        const Eigen::Vector3d o = s.positions.row(Eigen::Index(i)).transpose();
        const Eigen::Vector3d d = inward * s.normals.row(Eigen::Index(i)).transpose();
        double t = start;
        for (int step = 0; step < 400 && t <= D; ++step) {
          const double r = tree.unsigned_distance(o + t * d);
          if (r < eps) {
            depth[i] = t / D;
            return;
          }
          t += r;
        }
      },
      16);
  std::nth_element(depth.begin(), depth.begin() + std::ptrdiff_t(depth.size() / 2), depth.end());
  return depth.empty() ? 0 : depth[depth.size() / 2];
}

}  // namespace detail

/// Components of a triangle mesh and, per face, its component (faces that share a vertex are
/// connected). Returns the number of components.
inline std::size_t face_components_by_vertex(const Eigen::MatrixXi& F, std::size_t vertex_count,
                                             std::vector<int>& face_component) {
  std::vector<int> vc;
  vertex_components(F, vertex_count, vc);
  // Renumber the components that have faces 0, 1, ... in the order of their first face.
  std::vector<int> renumber(vertex_count, -1);
  int n = 0;
  face_component.assign(std::size_t(F.rows()), -1);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    int& r = renumber[std::size_t(vc[std::size_t(F(f, 0))])];
    if (r < 0) r = n++;
    face_component[std::size_t(f)] = r;
  }
  return std::size_t(n);
}

/// dP/dv of a triangle (positions a, b, c with texture coordinates ta, tb, tc); false when the
/// texture triangle is degenerate.
inline bool uv_v_derivative(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                            const Eigen::Vector2d& ta, const Eigen::Vector2d& tb, const Eigen::Vector2d& tc,
                            Eigen::Vector3d& dPdv) {
  // [e1 e2] = [Pu Pv] [d1 d2]: solve the 2x2 Jacobian for Pv.
  const Eigen::Vector3d e1 = b - a, e2 = c - a;
  const Eigen::Vector2d d1 = tb - ta, d2 = tc - ta;
  const double det = d1.x() * d2.y() - d2.x() * d1.y();
  const double scale = d1.squaredNorm() * d2.squaredNorm();
  if (!(std::abs(det) > 1e-12 * std::sqrt(scale)) || !(scale > 0)) return false;
  dPdv = (d1.x() * e2 - d2.x() * e1) / det;
  return dPdv.allFinite() && dPdv.squaredNorm() > 0;
}

/// Tells cards, a scan and a sculpt apart (see hair_mesh_classify_params).
/// \param V   #V by 3 positions
/// \param F   #F by 3 triangles
/// \param UV  #V by 2 texture coordinates, or empty (no UVs: never cards)
inline hair_mesh_classification classify_hair_mesh(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                                   const Eigen::MatrixXd& UV, const hair_mesh_classify_params& p = {}) {
  hair_mesh_classification c;
  c.has_uv = UV.rows() == V.rows() && UV.rows() > 0 && UV.cols() == 2;
  if (F.rows() == 0) {
    c.reason = "no faces";
    return c;
  }
  std::vector<int> comp;
  c.components = face_components_by_vertex(F, std::size_t(V.rows()), comp);
  const std::vector<double> border = detail::boundary_length_per_face(V, F);
  std::vector<double> area(c.components, 0.0), length(c.components, 0.0);
  std::vector<Eigen::Vector3d> lo(c.components, Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity())),
      hi(c.components, Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity()));
  double total_area = 0, total_border = 0, up_area = 0, down_area = 0;
  const Eigen::Vector3d up = p.up.normalized();
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const std::size_t k = std::size_t(comp[std::size_t(f)]);
    const double a = detail::triangle_area(V, F, f);
    area[k] += a;
    length[k] += border[std::size_t(f)];
    total_area += a;
    total_border += border[std::size_t(f)];
    for (int j = 0; j < 3; ++j) {
      lo[k] = lo[k].cwiseMin(V.row(F(f, j)).transpose());
      hi[k] = hi[k].cwiseMax(V.row(F(f, j)).transpose());
    }
    Eigen::Vector3d d;
    if (c.has_uv &&
        uv_v_derivative(V.row(F(f, 0)).transpose(), V.row(F(f, 1)).transpose(), V.row(F(f, 2)).transpose(),
                        UV.row(F(f, 0)).transpose(), UV.row(F(f, 1)).transpose(), UV.row(F(f, 2)).transpose(), d))
      (d.dot(up) >= 0 ? up_area : down_area) += a;
  }
  double strip_area = 0, open_area = 0, largest = 0;
  for (std::size_t k = 0; k < c.components; ++k) {
    if (area[k] > largest) largest = area[k], c.largest_boundary_ratio = length[k] / std::sqrt(area[k]);
    if (!(length[k] > 0)) continue;
    open_area += area[k];
    const double width = 2 * area[k] / length[k], extent = (hi[k] - lo[k]).norm();
    if (extent > 0 && width <= p.max_strip_width_ratio * extent) ++c.strip_components, strip_area += area[k];
  }
  const double A = total_area > 0 ? total_area : 1;
  c.strip_area_share = strip_area / A;
  c.open_area_share = open_area / A;
  c.largest_share = largest / A;
  c.boundary_ratio = total_border / std::sqrt(A);
  c.v_coherence = c.has_uv ? std::abs(up_area - down_area) / A : 0;
  char buf[400];
  if (c.has_uv && c.components >= p.min_card_components && c.open_area_share >= p.min_open_area_share &&
      (c.largest_share <= p.max_largest_share || c.strip_components >= p.min_strips)) {
    c.mode = hair_mesh_mode::cards;
    std::snprintf(
        buf, sizeof buf,
        "%zu components with UVs, the largest %.0f%% of the area, %.0f%% of it open (%zu thin strips): hair cards",
        c.components, 100 * c.largest_share, 100 * c.open_area_share, c.strip_components);
  } else if (c.has_uv && c.open_area_share >= p.min_open_area_share && c.v_coherence >= p.min_v_coherence) {
    c.mode = hair_mesh_mode::cards;
    std::snprintf(
        buf, sizeof buf,
        "an open surface with UVs whose v runs along the up axis nearly everywhere (coherence %.2f): a textured hair "
        "shell, taken as cards",
        c.v_coherence);
  } else if (c.largest_share >= p.min_sculpt_largest_share && c.largest_boundary_ratio <= p.max_sculpt_boundary_ratio &&
             (c.solid_depth = detail::median_inward_depth(V, F, p.depth_samples)) >= p.min_solid_depth) {
    c.mode = hair_mesh_mode::sculpt;
    std::snprintf(
        buf, sizeof buf,
        "one surface (%.0f%% of the area, boundary %.3g x sqrt(area)) round a solid (median inward depth %.2f x "
        "diagonal): a sculpt",
        100 * c.largest_share, c.largest_boundary_ratio, c.solid_depth);
  } else {
    c.mode = hair_mesh_mode::scan;
    std::snprintf(
        buf, sizeof buf,
        "%zu components, the largest %.0f%% of the area (boundary %.3g x sqrt(area)), median inward depth %.2f x "
        "diagonal, %s: a hair layer, a scan",
        c.components, 100 * c.largest_share, c.largest_boundary_ratio, c.solid_depth,
        c.has_uv ? "UVs not along the hair" : "no UVs");
  }
  c.reason = buf;
  return c;
}

inline hair_mesh_classification classify_hair_mesh(const mesh_arrays& m, const hair_mesh_classify_params& p = {}) {
  return classify_hair_mesh(m.V, m.F, m.has_uv() ? m.UV : Eigen::MatrixXd(), p);
}

/// Settings of `card_flow`.
struct card_flow_params {
  /// A card's root is the end (lowest or highest v) nearer the head centre when the two ends'
  /// distances to it differ by more than this share of the card's length; otherwise the card
  /// takes the convention most decided cards share (or, with none, the higher end along up).
  double decided_share = 0.15;
  double end_share = 0.1;  ///< the ends: vertices within this share of the card's v range of its min or max
};

/// The UV flow of cards: per face the unit 3D direction of increasing texture v, dP/dv (the
/// tangent of the texture's u = const lines, along which the painted hair runs), signed root
/// to tip per card.
struct card_flow {
  Eigen::MatrixXd V;                 ///< #V by 3 the card mesh
  Eigen::MatrixXi F;                 ///< #F by 3
  Eigen::MatrixXd directions;        ///< #F by 3 unit root-to-tip directions (zero where the UVs are degenerate)
  std::vector<char> valid;           ///< #F: the face has a direction
  std::vector<int> card;             ///< #F: its card (component)
  std::vector<char> root_at_high_v;  ///< per card: v decreases from root to tip
  std::vector<char> decided;         ///< per card: the head centre told its root end
  std::vector<Eigen::Vector3d> root_end, tip_end;  ///< per card: mean positions of its ends
  std::size_t cards = 0;
  std::size_t root_at_high_v_count = 0;  ///< cards whose root is their high-v end
  std::size_t decided_count = 0;

  json to_json() const {
    json j = json::object();
    j["cards"] = cards;
    std::size_t faces = 0;
    for (char v : valid) faces += v ? 1 : 0;
    j["faces_with_flow"] = faces;
    j["faces"] = std::size_t(F.rows());
    j["cards_root_at_high_v"] = root_at_high_v_count;
    j["cards_decided_by_head_distance"] = decided_count;
    return j;
  }
};

/// The UV flow of a card mesh (see card_flow).
/// \param V, F, UV   the cards (#V by 3, #F by 3, #V by 2; seams split so that each corner's UV is its own)
/// \param head_centre  a point inside the head (the root ends are nearer it)
/// \param up         the up axis (ties: the higher end is the root)
inline card_flow make_card_flow(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixXd& UV,
                                const Eigen::Vector3d& head_centre, const Eigen::Vector3d& up,
                                const card_flow_params& p = {}) {
  if (UV.rows() != V.rows() || UV.cols() != 2)
    throw error("the cards have no per-vertex texture coordinates", "card_flow");
  card_flow out;
  out.V = V;
  out.F = F;
  out.cards = face_components_by_vertex(F, std::size_t(V.rows()), out.card);
  const std::size_t C = out.cards, nF = std::size_t(F.rows());
  out.directions = Eigen::MatrixXd::Zero(F.rows(), 3);
  out.valid.assign(nF, 0);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    Eigen::Vector3d d;
    if (uv_v_derivative(V.row(F(f, 0)).transpose(), V.row(F(f, 1)).transpose(), V.row(F(f, 2)).transpose(),
                        UV.row(F(f, 0)).transpose(), UV.row(F(f, 1)).transpose(), UV.row(F(f, 2)).transpose(), d)) {
      out.directions.row(f) = d.normalized().transpose();
      out.valid[std::size_t(f)] = 1;
    }
  }
  // The ends of each card: its vertices near its lowest and highest v.
  std::vector<double> vmin(C, std::numeric_limits<double>::infinity()),
      vmax(C, -std::numeric_limits<double>::infinity());
  std::vector<int> vertex_card(std::size_t(V.rows()), -1);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) vertex_card[std::size_t(F(f, k))] = out.card[std::size_t(f)];
  for (Eigen::Index v = 0; v < V.rows(); ++v) {
    const int c = vertex_card[std::size_t(v)];
    if (c < 0) continue;
    vmin[std::size_t(c)] = std::min(vmin[std::size_t(c)], UV(v, 1));
    vmax[std::size_t(c)] = std::max(vmax[std::size_t(c)], UV(v, 1));
  }
  std::vector<Eigen::Vector3d> low(C, Eigen::Vector3d::Zero()), high(C, Eigen::Vector3d::Zero());
  std::vector<double> nlow(C, 0), nhigh(C, 0);
  std::vector<Eigen::Vector3d> lo(C, Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity())),
      hi(C, Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity()));
  for (Eigen::Index v = 0; v < V.rows(); ++v) {
    const int c = vertex_card[std::size_t(v)];
    if (c < 0) continue;
    const std::size_t k = std::size_t(c);
    const double range = vmax[k] - vmin[k], t = UV(v, 1);
    const Eigen::Vector3d x = V.row(v).transpose();
    lo[k] = lo[k].cwiseMin(x);
    hi[k] = hi[k].cwiseMax(x);
    if (t <= vmin[k] + p.end_share * range) low[k] += x, nlow[k] += 1;
    if (t >= vmax[k] - p.end_share * range) high[k] += x, nhigh[k] += 1;
  }
  out.root_at_high_v.assign(C, 0);
  out.decided.assign(C, 0);
  out.root_end.assign(C, Eigen::Vector3d::Zero());
  out.tip_end.assign(C, Eigen::Vector3d::Zero());
  std::size_t vote_high = 0, vote_low = 0;
  for (std::size_t k = 0; k < C; ++k) {
    if (nlow[k] > 0) low[k] /= nlow[k];
    if (nhigh[k] > 0) high[k] /= nhigh[k];
    const double length = std::max((high[k] - low[k]).norm(), 1e-12 * ((hi[k] - lo[k]).norm() + 1));
    const double dl = (low[k] - head_centre).norm(), dh = (high[k] - head_centre).norm();
    if (std::abs(dl - dh) > p.decided_share * length) {
      out.decided[k] = 1;
      out.root_at_high_v[k] = dh < dl ? 1 : 0;
      (dh < dl ? vote_high : vote_low) += 1;
    }
  }
  for (std::size_t k = 0; k < C; ++k) {
    if (!out.decided[k]) {
      if (vote_high + vote_low > 0) out.root_at_high_v[k] = vote_high >= vote_low ? 1 : 0;
      else out.root_at_high_v[k] = high[k].dot(up) >= low[k].dot(up) ? 1 : 0;
    }
    out.root_end[k] = out.root_at_high_v[k] ? high[k] : low[k];
    out.tip_end[k] = out.root_at_high_v[k] ? low[k] : high[k];
    out.root_at_high_v_count += out.root_at_high_v[k] ? 1 : 0;
    out.decided_count += out.decided[k] ? 1 : 0;
  }
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    if (out.root_at_high_v[std::size_t(out.card[std::size_t(f)])]) out.directions.row(f) *= -1;
  return out;
}

/// Orientation guides from the UV flow: `count` points spread over the cards by area, each with
/// its face's root-to-tip direction (line id: the card).
inline oriented_points card_flow_guides(const card_flow& flow, std::size_t count, std::uint64_t seed = 1) {
  oriented_points g;
  const surface_samples s = sample_surface(flow.V, flow.F, count, seed);
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < s.positions.rows(); ++i)
    if (flow.valid[std::size_t(s.faces[i])]) keep.push_back(i);
  const auto n = Eigen::Index(keep.size());
  g.positions.resize(n, 3);
  g.directions.resize(n, 3);
  g.weights = Eigen::VectorXd::Ones(n);
  g.line_ids.resize(std::size_t(n));
  for (Eigen::Index r = 0; r < n; ++r) {
    const Eigen::Index i = keep[std::size_t(r)];
    g.positions.row(r) = s.positions.row(i);
    g.directions.row(r) = flow.directions.row(s.faces[i]);
    g.line_ids[std::size_t(r)] = flow.card[std::size_t(s.faces[i])];
  }
  return g;
}

/// The cards' root ends lie on the scalp: scales a fitted head proxy about its centre so that
/// the `quantile` of the root ends' ellipsoidal radius |(p - c) / r| is 1 (a proxy fitted to
/// cards sees their overlapping layers as a closed shell and comes out too large; one under a
/// cap hugging the head, as an open scan's, too small). A low quantile: cards rooted away from
/// the scalp (a ponytail's, at its tie) must not blow it up; and the proxy stays under the
/// cards: at most `inside_share` of the card vertices may end up inside it. The factor is kept
/// within [min_factor, max_factor]; returns it.
inline double scale_proxy_to_card_roots(head_fit_result& fit, const card_flow& flow, const Eigen::Matrix3d& R,
                                        double quantile = 0.25, double inside_share = 0.05, double min_factor = 0.6,
                                        double max_factor = 1.15) {
  std::vector<double> radius;
  for (std::size_t k = 0; k < flow.cards; ++k) {
    const Eigen::Vector3d p = R.transpose() * flow.root_end[k];
    radius.push_back((p - fit.proxy.center).cwiseQuotient(fit.proxy.radii).norm());
  }
  if (radius.empty()) return 1;
  auto quantile_of = [](std::vector<double>& x, double q) {
    const std::size_t k = std::min(x.size() - 1, std::size_t(std::clamp(q, 0.0, 1.0) * double(x.size())));
    std::nth_element(x.begin(), x.begin() + std::ptrdiff_t(k), x.end());
    return x[k];
  };
  std::vector<double> vertex_radius;
  for (Eigen::Index v = 0; v < flow.V.rows(); ++v)
    vertex_radius.push_back(
        (R.transpose() * flow.V.row(v).transpose() - fit.proxy.center).cwiseQuotient(fit.proxy.radii).norm());
  double f = quantile_of(radius, quantile);
  if (!vertex_radius.empty()) f = std::min(f, quantile_of(vertex_radius, inside_share));
  f = std::clamp(f, min_factor, max_factor);
  head_proxy& h = fit.proxy;
  const Eigen::Vector3d c = h.center;
  h.radii *= f;
  // The neck as fit_head_proxy places it.
  h.neck_top = c + Eigen::Vector3d(0, -0.5 * h.radii.y(), -0.2 * h.radii.z());
  h.neck_bottom = c + Eigen::Vector3d(0, -2.5 * h.radii.y(), -0.3 * h.radii.z());
  h.neck_radius = 0.68 * h.radii.x();
  return f;
}

/// Settings of `card_agreement` (distances in the cards' units: metres by default).
struct card_agreement_params {
  double coverage_radius = 0.003;  ///< card area within this of a strand point is covered
  double on_card_radius = 0.005;   ///< strand points within this of a card are on it
  std::size_t area_samples = 20000;
  std::uint64_t seed = 1;
};

/// How well strands follow cards.
struct card_agreement {
  double median_angle_degrees = 0;           ///< undirected: between strand segments and the flow of the nearest face
  double median_directed_angle_degrees = 0;  ///< the same, with the flow's root-to-tip sign
  double mean_angle_degrees = 0;             ///< undirected
  double coverage = 0;                       ///< share of card area within coverage_radius of a strand point
  double points_on_cards = 0;                ///< share of strand points within on_card_radius of a card
  std::size_t segments = 0, points = 0;

  json to_json() const {
    json j = json::object();
    j["median_angle_degrees"] = median_angle_degrees;
    j["median_directed_angle_degrees"] = median_directed_angle_degrees;
    j["mean_angle_degrees"] = mean_angle_degrees;
    j["coverage"] = coverage;
    j["points_on_cards"] = points_on_cards;
    j["segments"] = segments;
    j["points"] = points;
    return j;
  }
};

/// Measures strands against the cards' UV flow (see card_agreement). Segments whose midpoint
/// lies farther than on_card_radius from the cards have no nearest face to speak of and are
/// left out of the angles (points_on_cards says how many points that is).
inline card_agreement measure_card_agreement(const strand_set& strands, const card_flow& flow,
                                             const card_agreement_params& p = {}) {
  if (strands.empty()) throw error("no strands", "card_agreement");
  card_agreement r;
  const aabb_tree tree(flow.V, flow.F);
  const std::size_t S = strands.num_strands();
  std::vector<std::size_t> offset(S + 1, 0);
  for (std::size_t s = 0; s < S; ++s) offset[s + 1] = offset[s] + std::size_t(strands.counts[s]);
  const std::size_t P = offset[S];
  std::vector<char> on(P, 0);
  std::vector<double> undirected(P, -1), directed(P, -1);  // per segment start point; -1: no segment
  const double on2 = p.on_card_radius * p.on_card_radius;
  parallel_for(
      0, S,
      [&](std::size_t s) {
        for (std::size_t i = offset[s]; i < offset[s + 1]; ++i) {
          const Eigen::Vector3d x = strands.points.row(Eigen::Index(i)).transpose();
          on[i] = tree.closest_point(x, on2).face >= 0 ? 1 : 0;
          if (i + 1 >= offset[s + 1]) continue;
          const Eigen::Vector3d y = strands.points.row(Eigen::Index(i + 1)).transpose();
          const Eigen::Vector3d t = y - x;
          if (!(t.norm() > 0)) continue;
          const closest_point_result c = tree.closest_point(0.5 * (x + y), on2);
          if (c.face < 0 || !flow.valid[std::size_t(c.face)]) continue;
          const double cosine = std::clamp(t.normalized().dot(flow.directions.row(c.face).transpose()), -1.0, 1.0);
          directed[i] = std::acos(cosine) * detail::degrees_per_radian;
          undirected[i] = std::acos(std::abs(cosine)) * detail::degrees_per_radian;
        }
      },
      64);
  std::vector<double> u, d;
  std::size_t on_count = 0;
  for (std::size_t i = 0; i < P; ++i) {
    on_count += on[i] ? 1 : 0;
    if (undirected[i] >= 0) u.push_back(undirected[i]), d.push_back(directed[i]);
  }
  r.points = P;
  r.segments = u.size();
  r.points_on_cards = P ? double(on_count) / double(P) : 0;
  auto median = [](std::vector<double>& x) {
    if (x.empty()) return std::numeric_limits<double>::quiet_NaN();
    std::nth_element(x.begin(), x.begin() + std::ptrdiff_t(x.size() / 2), x.end());
    return x[x.size() / 2];
  };
  double sum = 0;
  for (double a : u) sum += a;
  r.mean_angle_degrees = u.empty() ? std::numeric_limits<double>::quiet_NaN() : sum / double(u.size());
  r.median_angle_degrees = median(u);
  r.median_directed_angle_degrees = median(d);
  // Coverage: card area samples with a strand point nearby.
  point_rows points = strands.points;
  const point_index index(points);
  const surface_samples a = sample_surface(flow.V, flow.F, p.area_samples, p.seed);
  std::vector<char> covered(std::size_t(a.positions.rows()), 0);
  const double c2 = p.coverage_radius * p.coverage_radius;
  parallel_for(
      0, std::size_t(a.positions.rows()),
      [&](std::size_t i) {
        std::size_t j = 0;
        double d2 = 0;
        covered[i] = index.nearest_within(a.positions.row(Eigen::Index(i)).transpose(), c2, j, d2) ? 1 : 0;
      },
      256);
  std::size_t cov = 0;
  for (char c : covered) cov += c ? 1 : 0;
  r.coverage = covered.empty() ? 0 : double(cov) / double(covered.size());
  return r;
}

}  // namespace geomhair
