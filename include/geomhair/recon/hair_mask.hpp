#pragma once
/// \file hair_mask.hpp
/// Hair against skin in a scan, from its geometry alone: a per-face label (1 hair, 0 face,
/// ears, neck, shoulders) for scans of a whole head.
///
/// Hair is grooved: wisps leave ridges and grooves a few millimetres apart, so the faces'
/// normals turn fast across the flow. Skin is smooth at that scale (the nose, lips and ears
/// bend it, but over centimetres, not millimetres). The measure is the normal's roughness: how
/// far each face's normal is from the normal smoothed over `fine_radius` (a fraction of the
/// diagonal), averaged over `coarse_radius` (both by diffusion over the face adjacency, so the
/// cost is linear in the faces). Faces are hair where the averaged roughness exceeds a fixed
/// level (its log above -5.5: the normals turn by more than about 5 degrees from their
/// smoothed direction; skin scanned at a millimetre or two stays under 3, grooved hair is at
/// 10 to 15), so that a scan of hair alone stays all hair; then the labelling is regularised: a few rounds of
/// area-weighted majority over the face adjacency, and islands of either label smaller than `min_island` of the surface
/// are merged into their surroundings (a smooth hair lock inside the hair stays hair; a rough ear on the skin stays
/// skin); hair components much smaller than the largest are skin (eyes, lips, the cut rim of a bust), and a scan that
/// comes out less than `min_skin_share` skin is all hair (a scan of hair alone has smooth locks, not a face).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/json.hpp"
#include "../core/parallel.hpp"

namespace geomhair {

/// Settings of `segment_hair_faces` (radii as fractions of the bounding box diagonal).
struct hair_mask_params {
  bool enabled = true;
  bool with_scalp = true;        ///< reconstruct: also with a scalp mesh (after dropping the faces on it)
  double fine_radius = 0.005;    ///< the normal smoothed over this radius is the reference
  double coarse_radius = 0.015;  ///< roughness averaged over this radius
  double flat_level = 0;         ///< experimental: >0 averages the share of faces rougher than this (1-cos)
  double threshold = -5.5;       ///< log-roughness level; 0: Otsu's between the two modes
  int majority_rounds = 4;       ///< rounds of majority smoothing over the face adjacency
  double min_island = 0.01;      ///< share of the area under which a connected island flips
  /// Hair components smaller than this share of the largest are skin (rough faces: eyes,
  /// lips, the cut rim of a bust; a hairstyle is one piece over the scalp).
  double min_hair_component = 0.15;
  /// Skin components smaller than this share of the whole surface are hair (smooth locks).
  double min_skin_component = 0.02;
  /// When less than this share of the surface comes out skin, the scan is taken for hair
  /// alone (its smoothest locks are not skin) and every face is hair.
  double min_skin_share = 0.13;
  /// When less than this share comes out hair, the mesh has no grooved hair to tell from skin
  /// (a smooth sculpt or test shape): every face is hair, with a warning from reconstruct.
  double min_hair_share = 0.1;
  /// A mesh whose median edge is longer than this share of its bounding box diagonal is too
  /// coarse for the roughness scales above (its grooves are below the resolution: an 8 mm voxel
  /// scan of short hair loses a third of its faces to "skin" and then its scalp region): every
  /// face is hair, with a warning from reconstruct.
  double max_median_edge = 0.01;
};

/// What `segment_hair_faces` found.
struct hair_mask_report {
  double threshold = 0;        ///< the log-roughness level used
  double hair_area_share = 0;  ///< share of the surface labelled hair
  std::size_t hair_faces = 0, faces = 0, islands_flipped = 0, small_hair_components = 0, small_skin_components = 0;
  bool no_skin = false;     ///< too little skin: every face is hair (min_skin_share)
  bool no_hair = false;     ///< too little hair (a smooth mesh): every face is hair (min_hair_share)
  double median_edge = 0;   ///< median edge length / bounding box diagonal
  bool too_coarse = false;  ///< median_edge > max_median_edge: every face is hair
  json to_json() const {
    json j = json::object();
    j["threshold"] = threshold;
    j["hair_area_share"] = hair_area_share;
    j["hair_faces"] = hair_faces;
    j["faces"] = faces;
    j["islands_flipped"] = islands_flipped;
    j["small_hair_components"] = small_hair_components;
    j["small_skin_components"] = small_skin_components;
    j["no_skin"] = no_skin;
    j["no_hair"] = no_hair;
    j["median_edge"] = median_edge;
    j["too_coarse"] = too_coarse;
    return j;
  }
};

namespace detail {

// The up-to-3 faces sharing an edge with each face (-1: none; non-manifold edges join the
// first two faces seen).
inline std::vector<int> face_adjacency(const Eigen::MatrixXi& F) {
  const std::size_t nf = std::size_t(F.rows());
  std::vector<std::pair<std::uint64_t, int>> edges;
  edges.reserve(3 * nf);
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      std::uint32_t a = std::uint32_t(F(Eigen::Index(f), k)), b = std::uint32_t(F(Eigen::Index(f), (k + 1) % 3));
      if (a > b) std::swap(a, b);
      edges.emplace_back((std::uint64_t(a) << 32) | b, int(3 * f + std::size_t(k)));
    }
  std::sort(edges.begin(), edges.end());
  std::vector<int> adj(3 * nf, -1);
  for (std::size_t i = 0; i + 1 < edges.size();) {
    std::size_t e = i + 1;
    while (e < edges.size() && edges[e].first == edges[i].first) ++e;
    if (e - i >= 2) {
      const int x = edges[i].second, y = edges[i + 1].second;
      adj[std::size_t(x)] = y / 3;
      adj[std::size_t(y)] = x / 3;
    }
    i = e;
  }
  return adj;
}

// `iterations` rounds of area-weighted averaging of the rows of X over each face and its
// neighbours (a diffusion reaching about sqrt(iterations) faces).
inline void diffuse(Eigen::MatrixXd& X, const std::vector<int>& adj, const std::vector<double>& area, int iterations) {
  Eigen::MatrixXd Y(X.rows(), X.cols());
  for (int it = 0; it < iterations; ++it) {
    parallel_for(
        0, std::size_t(X.rows()),
        [&](std::size_t f) {
          const auto r = Eigen::Index(f);
          Eigen::RowVectorXd s = area[f] * X.row(r);
          double w = area[f];
          for (int k = 0; k < 3; ++k) {
            const int g = adj[3 * f + std::size_t(k)];
            if (g < 0) continue;
            s += area[std::size_t(g)] * X.row(g);
            w += area[std::size_t(g)];
          }
          Y.row(r) = w > 0 ? Eigen::RowVectorXd(s / w) : Eigen::RowVectorXd(X.row(r));
        },
        4096);
    X.swap(Y);
  }
}

// Otsu's threshold of the area-weighted values (256 bins between their 1st and 99th percentile).
inline double otsu(const std::vector<double>& x, const std::vector<double>& w) {
  std::vector<std::size_t> order(x.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  const double lo = x[order[order.size() / 100]], hi = x[order[order.size() - 1 - order.size() / 100]];
  if (!(hi > lo)) return lo;
  constexpr int bins = 256;
  std::vector<double> hist(bins, 0.0);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const int b = std::clamp(int((x[i] - lo) / (hi - lo) * bins), 0, bins - 1);
    hist[std::size_t(b)] += w[i];
  }
  double total = 0, sum = 0;
  for (int b = 0; b < bins; ++b) total += hist[std::size_t(b)], sum += b * hist[std::size_t(b)];
  double w0 = 0, s0 = 0, best = -1;
  int cut = bins / 2;
  for (int b = 0; b < bins - 1; ++b) {
    w0 += hist[std::size_t(b)];
    s0 += b * hist[std::size_t(b)];
    const double w1 = total - w0;
    if (w0 <= 0 || w1 <= 0) continue;
    const double m0 = s0 / w0, m1 = (sum - s0) / w1;
    const double between = w0 * w1 * (m0 - m1) * (m0 - m1);
    if (between > best) best = between, cut = b;
  }
  return lo + (hi - lo) * (cut + 1) / bins;
}

}  // namespace detail

/// Per-face roughness of the normals (see the file comment): 1 - n·n_fine averaged over the
/// coarse radius, as its logarithm.
inline std::vector<double> face_log_roughness(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                              const hair_mask_params& p, std::vector<double>* areas = nullptr,
                                              std::vector<int>* adjacency = nullptr) {
  using namespace detail;
  const Eigen::Index nf = F.rows();
  Eigen::MatrixXd N(nf, 3);
  std::vector<double> area(static_cast<std::size_t>(nf));
  double edge_sum = 0;
  for (Eigen::Index f = 0; f < nf; ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)).transpose(), b = V.row(F(f, 1)).transpose(),
                          c = V.row(F(f, 2)).transpose();
    const Eigen::Vector3d n = (b - a).cross(c - a);
    area[std::size_t(f)] = 0.5 * n.norm();
    N.row(f) = n.norm() > 0 ? Eigen::RowVector3d(n.normalized().transpose()) : Eigen::RowVector3d::Zero();
    edge_sum += (b - a).norm() + (c - b).norm() + (a - c).norm();
  }
  const double edge = nf > 0 ? edge_sum / (3.0 * double(nf)) : 0;
  const double diagonal = (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm();
  // A diffusion of k rounds spreads over about sqrt(k) faces of about `edge` / 1.5 across.
  auto rounds = [&](double radius) {
    const double faces = radius * diagonal / std::max(edge / 1.5, 1e-300);
    return std::clamp(int(std::lround(faces * faces)), 1, 4000);
  };
  const std::vector<int> adj = face_adjacency(F);
  Eigen::MatrixXd S = N;
  diffuse(S, adj, area, rounds(p.fine_radius));
  Eigen::MatrixXd R(nf, 1);
  for (Eigen::Index f = 0; f < nf; ++f) {
    const double len = S.row(f).norm();
    R(f, 0) = len > 0 ? std::max(0.0, 1 - N.row(f).dot(S.row(f)) / len) : 0;
    if (p.flat_level > 0) R(f, 0) = R(f, 0) > p.flat_level ? 1.0 : 0.0;
  }
  diffuse(R, adj, area, rounds(p.coarse_radius));
  std::vector<double> out(static_cast<std::size_t>(nf));
  for (Eigen::Index f = 0; f < nf; ++f) out[std::size_t(f)] = std::log(R(f, 0) + 1e-6);
  if (areas) *areas = std::move(area);
  if (adjacency) *adjacency = adj;
  return out;
}

/// Labels the faces of (V, F) hair (1) or not (0) from their geometry (see the file comment).
inline std::vector<std::uint8_t> segment_hair_faces(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                                    const hair_mask_params& p = {},
                                                    hair_mask_report* report = nullptr) {
  using namespace detail;
  if (!(p.fine_radius > 0) || !(p.coarse_radius > 0) || p.majority_rounds < 0 || !(p.min_island >= 0))
    throw error("invalid hair mask settings", "segment_hair_faces");
  const std::size_t nf = std::size_t(F.rows());
  hair_mask_report rep;
  rep.faces = nf;
  std::vector<std::uint8_t> hair(nf, 1);
  if (nf == 0) {
    if (report) *report = rep;
    return hair;
  }
  {
    // Too coarse to tell (see max_median_edge): all hair.
    std::vector<double> edges;
    edges.reserve(3 * nf);
    for (std::size_t f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k)
        edges.push_back((V.row(F(Eigen::Index(f), k)) - V.row(F(Eigen::Index(f), (k + 1) % 3))).norm());
    std::nth_element(edges.begin(), edges.begin() + std::ptrdiff_t(edges.size() / 2), edges.end());
    const double diagonal = (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm();
    rep.median_edge = diagonal > 0 ? edges[edges.size() / 2] / diagonal : 0;
    if (rep.median_edge > p.max_median_edge) {
      rep.too_coarse = true;
      rep.hair_faces = nf;
      rep.hair_area_share = 1;
      if (report) *report = rep;
      return hair;
    }
  }
  std::vector<double> area;
  std::vector<int> adj;
  const std::vector<double> x = face_log_roughness(V, F, p, &area, &adj);
  const double level = p.threshold != 0 ? p.threshold : otsu(x, area);
  rep.threshold = level;
  for (std::size_t f = 0; f < nf; ++f) hair[f] = x[f] > level ? 1 : 0;
  // Majority over each face and its neighbours (area-weighted; ties keep the label).
  for (int it = 0; it < p.majority_rounds; ++it) {
    std::vector<std::uint8_t> next(hair);
    for (std::size_t f = 0; f < nf; ++f) {
      double yes = hair[f] ? area[f] : 0, no = hair[f] ? 0 : area[f];
      for (int k = 0; k < 3; ++k) {
        const int g = adj[3 * f + std::size_t(k)];
        if (g < 0) continue;
        (hair[std::size_t(g)] ? yes : no) += area[std::size_t(g)];
      }
      if (yes != no) next[f] = yes > no ? 1 : 0;
    }
    hair.swap(next);
  }
  // Islands: connected runs of one label smaller than min_island of the area flip, smallest
  // first, until none is left (flipping merges an island into its surroundings).
  const double total = std::accumulate(area.begin(), area.end(), 0.0);
  for (int pass = 0; pass < 4; ++pass) {
    std::vector<int> comp(nf, -1);
    std::vector<double> comp_area;
    std::vector<std::size_t> stack;
    for (std::size_t s = 0; s < nf; ++s) {
      if (comp[s] >= 0) continue;
      const int c = int(comp_area.size());
      comp_area.push_back(0);
      comp[s] = c;
      stack.push_back(s);
      while (!stack.empty()) {
        const std::size_t f = stack.back();
        stack.pop_back();
        comp_area.back() += area[f];
        for (int k = 0; k < 3; ++k) {
          const int g = adj[3 * f + std::size_t(k)];
          if (g < 0 || comp[std::size_t(g)] >= 0 || hair[std::size_t(g)] != hair[f]) continue;
          comp[std::size_t(g)] = c;
          stack.push_back(std::size_t(g));
        }
      }
    }
    // Flip the small islands of one label per pass (hair first, then skin), so that two
    // touching small islands do not swap.
    const std::uint8_t label = pass % 2 == 0 ? 1 : 0;
    std::size_t flipped = 0;
    std::vector<char> counted(comp_area.size(), 0);
    for (std::size_t f = 0; f < nf; ++f)
      if (hair[f] == label && comp_area[std::size_t(comp[f])] < p.min_island * total) {
        hair[f] = label ? 0 : 1;
        if (!counted[std::size_t(comp[f])]) counted[std::size_t(comp[f])] = 1, ++flipped;
      }
    rep.islands_flipped += flipped;
  }
  // Skin is one large piece (face, neck, shoulders): skin components under min_skin_component
  // of the area are smooth hair; then hair components much smaller than the largest are skin.
  for (int pass = 0; pass < 2; ++pass) {
    const std::uint8_t label = pass == 0 ? 0 : 1;
    const double limit = pass == 0 ? p.min_skin_component * total : -1;
    if (pass == 1 && !(p.min_hair_component > 0)) break;
    if (pass == 0 && !(p.min_skin_component > 0)) continue;
    std::vector<int> comp(nf, -1);
    std::vector<double> comp_area;
    std::vector<std::size_t> stack;
    for (std::size_t s0 = 0; s0 < nf; ++s0) {
      if (comp[s0] >= 0 || hair[s0] != label) continue;
      const int c = int(comp_area.size());
      comp_area.push_back(0);
      comp[s0] = c;
      stack.push_back(s0);
      while (!stack.empty()) {
        const std::size_t f = stack.back();
        stack.pop_back();
        comp_area.back() += area[f];
        for (int k = 0; k < 3; ++k) {
          const int g = adj[3 * f + std::size_t(k)];
          if (g < 0 || comp[std::size_t(g)] >= 0 || hair[std::size_t(g)] != label) continue;
          comp[std::size_t(g)] = c;
          stack.push_back(std::size_t(g));
        }
      }
    }
    const double largest = comp_area.empty() ? 0 : *std::max_element(comp_area.begin(), comp_area.end());
    const double cut = pass == 0 ? limit : p.min_hair_component * largest;
    for (std::size_t c = 0; c < comp_area.size(); ++c)
      (pass == 0 ? rep.small_skin_components : rep.small_hair_components) += comp_area[c] < cut;
    for (std::size_t f = 0; f < nf; ++f)
      if (hair[f] == label && comp_area[std::size_t(comp[f])] < cut) hair[f] = label ? 0 : 1;
  }
  double hair_area = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    rep.hair_faces += hair[f];
    hair_area += hair[f] ? area[f] : 0;
  }
  rep.hair_area_share = total > 0 ? hair_area / total : 0;
  // Too little skin (hair alone), or too little hair (a smooth mesh with no grooved hair at
  // all: nothing to tell hair from): every face is hair.
  rep.no_hair = rep.hair_area_share < p.min_hair_share;
  if (1 - rep.hair_area_share < p.min_skin_share || rep.no_hair) {
    std::fill(hair.begin(), hair.end(), std::uint8_t(1));
    rep.hair_faces = nf;
    rep.hair_area_share = 1;
    rep.no_skin = !rep.no_hair;
  }
  if (report) *report = rep;
  return hair;
}

}  // namespace geomhair
