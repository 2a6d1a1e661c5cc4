#pragma once
/// \file reconstruct.hpp
/// The reconstruction of strands from a scan, as stages:
///   1. mesh:      the scan repaired into a manifold triangle mesh (HalfedgeMesh);
///   2. segment:   with a scalp mesh, the scan's faces lying on it (the head) are dropped;
///                 and a scan (not cards or a sculpt) is segmented into hair and skin from
///                 its geometry (hair_mask.hpp) and the skin dropped too: what remains
///                 is the hair every loss, the guides and the hair region see (`hair_mask`
///                 keeps the label of every face of the repaired scan);
///   3. distance:  the exact unsigned distance to the hair (AABB tree) and a pool of surface
///                 samples for the coverage loss;
///   4. scalp:     the hair map on the user's scalp or on a head proxy fitted under the hair,
///                 and the hair region (scalp_map.hpp);
///   5. guides:    3D orientation guides from crest lines and 2D ones from multi-view renders
///                 (any `guide_extractor`: see guides_2d.hpp);
///   6. optimise:  the latent map (strand_optimizer.hpp), started from strands traced along
///                 the guides (initial_strands.hpp);
///   7. decode:    every texel of the hair region, at a resolution giving at least
///                 `min_output_strands` strands.
/// `reconstruction_session` holds what the stages made; the driver adds checkpoints, outputs
/// and the report.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "../crest/crest_lines.hpp"
#include "../crest/crest_orientations.hpp"
#include "../mesh/aabb_tree.hpp"
#include "../mesh/bounding_box.hpp"
#include "../mesh/halfedge_mesh.hpp"
#include "../mesh/mesh_arrays.hpp"
#include "../mesh/sample_surface.hpp"
#include "../strands/strand_set.hpp"

#include "../core/error.hpp"
#include "../core/json.hpp"
#include "../core/oriented_points.hpp"
#include "../core/progress.hpp"
#include "../core/stopwatch.hpp"
#include "cluster_decimate.hpp"
#include "grid_distance_field.hpp"
#include "hair_cards.hpp"
#include "hair_mask.hpp"
#include "hair_region.hpp"
#include "initial_strands.hpp"
#include "latent_prior.hpp"
#include "mesh_distance_field.hpp"
#include "orientation_loss.hpp"
#include "scalp_map.hpp"
#include "strand_codec.hpp"
#include "strand_optimizer.hpp"
#include "unet_latent_map.hpp"

namespace geomhair {

/// Orientation guides extracted from a mesh (V #V by 3, F #F by 3).
using guide_extractor = std::function<oriented_points(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                                      const progress_callback& progress)>;

/// 3D guides: the crest lines of the mesh and their directions (crest area).
inline oriented_points crest_line_guides(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                         const crest_params& params = {}, const progress_callback& progress = {}) {
  const HalfedgeMesh mesh(V, F);
  if (mesh.empty()) return oriented_points{};
  const crest_lines_result lines = crest_lines(mesh, params, progress);
  return crest_orientations(lines.lines);
}

/// The codec, the losses' distances and the evaluation work in metres: a scan whose hair
/// bounding box diagonal (`diagonal`, scan units) is far from a head's (about 0.3–0.5 m) is
/// probably in other units. Returns a warning suggesting a scale, or "" when the size is plausible.
inline std::string scan_size_warning(double diagonal) {
  if (diagonal <= 5 && diagonal >= 0.05) return std::string();
  // The power of ten that brings the diagonal nearest to 0.4 m.
  const double s = std::pow(10.0, std::round(std::log10(0.4 / diagonal)));
  char buf[320];
  std::snprintf(
      buf, sizeof buf,
      "the scan's bounding box diagonal is %g units, far from a head's (about 0.4 m): the reconstruction assumes "
      "metres; rescale the input (geomhair reconstruct --scale %g)",
      diagonal, s);
  return buf;
}

/// Crest lines at a coarser feature scale (sculpts carve locks, not strands): wider fits, more
/// smoothing of the extremality, longer lines only.
inline crest_params sculpt_crest_params(crest_params p, double scale) {
  p.curvature.min_rings = std::max(p.curvature.min_rings, int(std::lround(p.curvature.min_rings * scale)));
  p.curvature.max_rings = std::max(p.curvature.max_rings, int(std::lround(p.curvature.max_rings * scale)));
  p.curvature.min_points = std::size_t(double(p.curvature.min_points) * scale * scale);
  p.smoothing_iterations = std::max(p.smoothing_iterations, int(std::lround(2 * scale)));
  p.filter.min_length *= scale;
  return p;
}

/// Settings of the reconstruction (defaults: see the README's measurements).
struct reconstruct_params {
  strand_optimizer_params optimizer;
  int resolution = 256;                    ///< hair map side
  std::size_t min_output_strands = 50000;  ///< the output map is refined until it has this many hair texels
  bool use_3d = true;                      ///< crest-line guides
  bool use_2d = true;                      ///< multi-view guides
  bool initialize_from_guides = true;      ///< start from strands traced along the guides
  head_axes axes;                          ///< up and front of the scan (for the head proxy and the drape)
  head_fit_params head_fit;
  hair_region_params region;
  hair_region_refinement_params region_refinement;  ///< drop texels whose ray enters the hair from air
  std::size_t sample_pool = 60000;                  ///< scan samples for the coverage loss
  /// A warning says the scan has few hair-like features when less than this share of its
  /// surface lies within guide_coverage_radius × diagonal of an orientation guide.
  double min_guide_coverage = 0.2;
  double guide_coverage_radius = 0.02;
  double head_distance = 0.002;  ///< × diagonal: scan faces this close to the scalp mesh are head
  hair_mask_params hair_mask;    ///< hair against skin on scans (hair_mask.hpp; with a scalp: with_scalp)
  /// The orientation extractors see the hair decimated to about this many faces when it has
  /// more (vertex clustering); the distance field always uses every face.
  std::size_t max_guide_faces = 400000;
  /// The volume loss reads the scan's distance from a lazily filled grid of exact distances
  /// (grid_distance_field.hpp) with this spacing × diagonal; 0 asks the exact field every time.
  double volume_grid_step = 1.0 / 300.0;
  /// Nearest-guide lookups through the k-d tree every time instead of the grid of candidate
  /// lists (nearest_point_grid.hpp; the same answers, slower): for comparisons.
  bool exact_orientation = false;
  crest_params crest;
  initial_strand_params initial;
  /// "pyramid" (free latents, the default) or "unet" (the research code's U-Net over a
  /// positional encoding; no checkpoints, no initialisation from guides).
  std::string latent_model = "pyramid";
  unet_latent_map_params unet;
  /// What the scan is (hair_cards.hpp). cards: the 3D guides are the cards' UV flow (`cards`
  /// must hold the card mesh with UVs), the initial strands follow its root-to-tip sign;
  /// sculpt: as a scan, with crest lines at `sculpt_crest_scale` times the scan's feature scale.
  hair_mesh_mode mode = hair_mesh_mode::scan;
  std::shared_ptr<const mesh_arrays> cards;  ///< mode cards: V, F, UV (seams split)
  std::size_t card_guide_points = 40000;     ///< UV-flow guide points spread over the cards
  double sculpt_crest_scale = 2;
  double sculpt_lock_radius = 0.015;  ///< × diagonal: sculpt roots need a crest line this near above them
};

/// A named, timed stage.
struct stage_time {
  std::string name;
  double seconds = 0;
};

/// What the stages made (see the file comment). Not copyable: fields refer to each other.
struct reconstruction_session {
  reconstruct_params params;
  // The scan and the hair the losses see.
  Eigen::MatrixXd scan_V;  ///< the repaired scan
  Eigen::MatrixXi scan_F;
  std::vector<std::uint8_t> hair_mask;  ///< #scan_F: 1 hair (kept), 0 head or skin (dropped)
  Eigen::MatrixXd hair_V;
  Eigen::MatrixXi hair_F;
  double diagonal = 0;
  std::unique_ptr<mesh_distance_field> distance;
  std::unique_ptr<grid_distance_field> volume_distance;  ///< null: the volume loss asks `distance`
  point_rows samples;
  // Guides.
  oriented_points guides_3d, guides_2d;
  std::unique_ptr<orientation_field> field_3d, field_2d;
  // Scalp.
  scalp_source scalp;
  bool scalp_from_mesh = false;
  head_fit_result head_fit;
  hair_map map;
  hair_region region;
  hair_region_refinement region_refinement;
  Eigen::Vector3d region_centre = Eigen::Vector3d::Zero();  ///< centroid of the scalp texels
  strand_roots roots;
  std::vector<std::size_t> root_texels;  ///< #roots: the texel each root sits in
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  // Strand model and optimiser.
  std::unique_ptr<strand_codec> codec;
  std::unique_ptr<latent_prior> prior;
  std::unique_ptr<latent_map_model> latent_model;  ///< null: the optimiser's own pyramid
  std::unique_ptr<strand_optimizer> optimizer;
  initial_strand_report initial;
  card_flow cards;  ///< mode cards: the UV flow
  // Bookkeeping.
  std::vector<stage_time> stages;
  std::vector<std::string> warnings;
  json counts = json::object();

  reconstruction_session() = default;
  reconstruction_session(const reconstruction_session&) = delete;
  reconstruction_session& operator=(const reconstruction_session&) = delete;
};

namespace detail {

inline void keep_faces(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const std::vector<char>& keep,
                       Eigen::MatrixXd& outV, Eigen::MatrixXi& outF) {
  std::vector<int> remap(std::size_t(V.rows()), -1);
  Eigen::Index nf = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) nf += keep[std::size_t(f)] ? 1 : 0;
  outF.resize(nf, 3);
  int nv = 0;
  Eigen::Index r = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    if (!keep[std::size_t(f)]) continue;
    for (int k = 0; k < 3; ++k) {
      int& m = remap[std::size_t(F(f, k))];
      if (m < 0) m = nv++;
      outF(r, k) = m;
    }
    ++r;
  }
  outV.resize(nv, 3);
  for (Eigen::Index v = 0; v < V.rows(); ++v)
    if (remap[std::size_t(v)] >= 0) outV.row(remap[std::size_t(v)]) = V.row(v);
}

// The share of the surface samples P (every k-th, about 2000) with a guide of either field
// within `radius`.
inline double guide_coverage(const point_rows& P, const orientation_field& a, const orientation_field& b,
                             double radius) {
  if (P.rows() == 0) return 0;
  const Eigen::Index step = std::max<Eigen::Index>(1, P.rows() / 2000);
  std::size_t near = 0, total = 0;
  for (Eigen::Index i = 0; i < P.rows(); i += step, ++total) {
    const Eigen::Vector3d p = P.row(i).transpose();
    double d2 = 0;
    bool hit = false;
    if (!a.empty()) a.nearest(p, &d2), hit = d2 <= radius * radius;
    if (!hit && !b.empty()) b.nearest(p, &d2), hit = d2 <= radius * radius;
    near += hit ? 1 : 0;
  }
  return double(near) / double(total);
}

}  // namespace detail

/// Stages 1–6 (see the file comment) up to a ready optimiser.
/// \param scan_V, scan_F  the scan (#V by 3, #F by 3 triangles; any mess the mesh layer repairs)
/// \param scalp           optional scalp or head mesh with per-vertex UVs (nullptr: head proxy)
/// \param codec           the strand codec (owned by the session from here on)
/// \param guides_2d       extractor of the 2D guides (empty: none)
inline void prepare_reconstruction(reconstruction_session& s, const Eigen::MatrixXd& scan_V,
                                   const Eigen::MatrixXi& scan_F, const mesh_arrays* scalp,
                                   std::unique_ptr<strand_codec> codec, const guide_extractor& guides_2d,
                                   const reconstruct_params& params, const progress_callback& progress = {},
                                   std::unique_ptr<latent_prior> prior = nullptr) {
  if (!codec) throw error("no strand codec", "prepare_reconstruction");
  s.params = params;
  s.codec = std::move(codec);
  s.prior = std::move(prior);
  stopwatch clock;
  auto stage = [&](const char* name) { s.stages.push_back(stage_time{name, clock.lap()}); };

  // 1. mesh
  report_progress(progress, "mesh", 0, 1);
  const HalfedgeMesh mesh(scan_V, scan_F);
  if (mesh.empty()) throw error("the scan has no usable triangles", "reconstruct");
  s.counts["scan_vertices"] = std::size_t(scan_V.rows());
  s.counts["scan_faces"] = std::size_t(scan_F.rows());
  s.counts["mesh_repairs"] = mesh.repairs().to_json();
  Eigen::MatrixXd V = mesh.V();
  Eigen::MatrixXi F = mesh.F();
  report_progress(progress, "mesh", 1, 1);
  stage("mesh");

  // 2. segment
  std::vector<char> keep(std::size_t(F.rows()), 1);
  if (scalp) {
    if (!scalp->has_uv()) throw error("the scalp mesh has no per-vertex texture coordinates", "reconstruct --scalp");
    const double d0 = bounding_box(V).diagonal();
    const aabb_tree head(scalp->V, scalp->F);
    const double tol2 = std::pow(params.head_distance * d0, 2);
    parallel_for(
        0, std::size_t(F.rows()),
        [&](std::size_t f) {
          bool on_head = true;
          for (int k = 0; k < 3 && on_head; ++k)
            on_head = head.closest_point(V.row(F(Eigen::Index(f), k)).transpose(), tol2).face >= 0;
          keep[f] = !on_head;
        },
        1024);
    s.counts["head_faces_removed"] = std::size_t(std::count(keep.begin(), keep.end(), char(0)));
  }
  if (params.hair_mask.enabled && params.mode == hair_mesh_mode::scan && (!scalp || params.hair_mask.with_scalp)) {
    report_progress(progress, "hair mask", 0, 1);
    hair_mask_report mr;
    const std::vector<std::uint8_t> m = segment_hair_faces(V, F, params.hair_mask, &mr);
    std::size_t skin = 0;
    for (std::size_t f = 0; f < m.size(); ++f) {
      skin += keep[f] && !m[f] ? 1 : 0;
      keep[f] = char(keep[f] && m[f]);
    }
    s.counts["skin_faces_removed"] = skin;
    s.counts["hair_mask"] = mr.to_json();
    if (mr.no_hair)
      s.warnings.push_back(
          "the hair mask found almost no grooved, hair-like surface on the scan: every face is taken for hair");
    if (mr.too_coarse)
      s.warnings.push_back("the scan is too coarse to tell hair from skin (median edge " +
                           std::to_string(mr.median_edge) + " of the diagonal): every face is taken for hair");
    report_progress(progress, "hair mask", 1, 1);
  }
  s.hair_mask.assign(keep.begin(), keep.end());
  if (std::find(keep.begin(), keep.end(), 0) != keep.end()) {
    Eigen::MatrixXd hv;
    Eigen::MatrixXi hf;
    detail::keep_faces(V, F, keep, hv, hf);
    if (hf.rows() == 0)
      throw error(scalp ? "every face of the scan lies on the scalp mesh: there is no hair to reconstruct"
                        : "the hair mask found no hair on the scan (--no-hair-mask keeps every face)",
                  "reconstruct");
    s.scan_V = std::move(V);
    s.scan_F = std::move(F);
    V = std::move(hv);
    F = std::move(hf);
  } else {
    s.scan_V = V;
    s.scan_F = F;
  }
  s.hair_V = std::move(V);
  s.hair_F = std::move(F);
  s.counts["hair_faces"] = std::size_t(s.hair_F.rows());
  s.diagonal = bounding_box(s.hair_V).diagonal();
  if (!(s.diagonal > 0)) throw error("the hair has no extent", "reconstruct");
  if (const std::string w = scan_size_warning(s.diagonal); !w.empty()) s.warnings.push_back(w);
  stage("segment");

  // 3. distance and samples
  report_progress(progress, "distance field", 0, 1);
  s.distance = std::make_unique<mesh_distance_field>(s.hair_V, s.hair_F);
  if (params.volume_grid_step > 0) {
    const Eigen::Vector3d pad = Eigen::Vector3d::Constant(0.05 * s.diagonal);
    s.volume_distance = std::make_unique<grid_distance_field>(
        *s.distance, s.hair_V.colwise().minCoeff().transpose() - pad, s.hair_V.colwise().maxCoeff().transpose() + pad,
        params.volume_grid_step * s.diagonal);
  }
  const surface_samples pool =
      sample_surface(s.hair_V, s.hair_F, params.sample_pool, params.optimizer.seed ^ 0x73616d70ULL);
  s.samples = pool.positions;
  s.counts["samples"] = std::size_t(s.samples.rows());
  report_progress(progress, "distance field", 1, 1);
  stage("distance");

  // 4. scalp and hair region
  if (scalp) {
    s.scalp = scalp_source::from_mesh(scalp->V, scalp->F, scalp->UV);
    s.scalp_from_mesh = true;
  } else {
    report_progress(progress, "head proxy", 0, 1);
    s.head_fit = fit_head_proxy(*s.distance, s.samples, params.axes, s.diagonal, params.head_fit);
    if (params.mode == hair_mesh_mode::cards && params.cards && params.cards->has_uv()) {
      // The cards' root ends are on the scalp: the proxy goes through them.
      const Eigen::Matrix3d R = params.axes.rotation();
      const card_flow flow = make_card_flow(params.cards->V, params.cards->F, params.cards->UV,
                                            R * s.head_fit.proxy.center, params.axes.up);
      s.counts["proxy_scaled_to_card_roots"] = scale_proxy_to_card_roots(s.head_fit, flow, R);
    }
    s.scalp = scalp_source::from_proxy(s.head_fit.proxy, params.axes);
    report_progress(progress, "head proxy", 1, 1);
  }
  s.map = make_scalp_hair_map(s.scalp, params.resolution);
  s.region = find_hair_region(s.map, *s.distance, s.diagonal, params.region, progress);
  {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    std::size_t n = 0;
    for (std::size_t t = 0; t < s.map.texels(); ++t)
      if (s.map.valid[t]) centre += s.map.roots.row(Eigen::Index(t)).transpose(), ++n;
    if (n) centre /= double(n);
    s.region_centre = centre;
    // On a user's head mesh, roots only under the hair, not on skin that sees hair across air
    // (hair_region.hpp). The fitted proxy lies under the hair by construction, and where it
    // pokes through the scan's inner surface its rays start in air: it is not refined.
    hair_region_refinement_params rp = params.region_refinement;
    rp.enabled = rp.enabled && scalp != nullptr;
    s.region_refinement = refine_hair_region(s.region, s.map, s.distance->tree(), s.hair_V, s.hair_F, centre, rp);
    json rj = s.region_refinement.to_json();
    rj["enabled"] = rp.enabled;
    s.counts["hair_region_refinement"] = rj;
  }
  s.counts["scalp_texels"] = s.map.valid_count();
  s.counts["hair_texels"] = s.region.count;
  if (s.region.count == 0)
    throw error("no scalp texel lies under the scan: is the scalp (or the up axis) right?", "reconstruct");
  auto make_roots = [&] {
    const std::size_t N = s.region.count;
    s.roots.positions.resize(Eigen::Index(N), 3);
    s.roots.t.resize(Eigen::Index(N), 3);
    s.roots.b.resize(Eigen::Index(N), 3);
    s.roots.n.resize(Eigen::Index(N), 3);
    s.roots.uv.clear();
    s.root_texels.clear();
    Eigen::Vector3d mean_normal = Eigen::Vector3d::Zero();
    Eigen::Index r = 0;
    for (std::size_t t = 0; t < s.map.texels(); ++t) {
      if (!s.region.hair[t]) continue;
      const auto i = Eigen::Index(t);
      s.roots.positions.row(r) = s.map.roots.row(i);
      s.roots.t.row(r) = s.map.tangents.row(i);
      s.roots.b.row(r) = s.map.bitangents.row(i);
      s.roots.n.row(r) = s.map.normals.row(i);
      const Eigen::Vector2d uv = s.map.texel_uv(t);
      s.roots.uv.push_back(uv.x());
      s.roots.uv.push_back(uv.y());
      s.root_texels.push_back(t);
      mean_normal += s.map.normals.row(i).transpose();
      ++r;
    }
    // Up: the axis given for a proxy; on a user's scalp, the mean normal of the hair region
    // (hair covers the top of the head).
    s.up = scalp ? Eigen::Vector3d(mean_normal.normalized()) : Eigen::Vector3d(params.axes.up.normalized());
  };
  make_roots();
  stage("scalp");

  // 5. guides
  Eigen::MatrixXd guide_V;
  Eigen::MatrixXi guide_F;
  const bool decimate = std::size_t(s.hair_F.rows()) > params.max_guide_faces;
  if (decimate) cluster_decimate(s.hair_V, s.hair_F, params.max_guide_faces, guide_V, guide_F);
  const Eigen::MatrixXd& gV = decimate ? guide_V : s.hair_V;
  const Eigen::MatrixXi& gF = decimate ? guide_F : s.hair_F;
  s.counts["guide_faces"] = std::size_t(gF.rows());
  if (params.mode == hair_mesh_mode::cards) {
    if (!params.cards || !params.cards->has_uv())
      throw error("cards mode needs the card mesh with its UVs", "reconstruct");
    report_progress(progress, "card flow", 0, 1);
    // The root end of a card is the end nearer the scalp (the centroid of its texels lies inside the head).
    s.cards = make_card_flow(params.cards->V, params.cards->F, params.cards->UV, s.region_centre, s.up);
    s.guides_3d = card_flow_guides(s.cards, params.card_guide_points, params.optimizer.seed ^ 0x63617264ULL);
    s.counts["card_flow"] = s.cards.to_json();
    if (s.guides_3d.empty())
      s.warnings.push_back("the cards' UVs give no direction on any face: no 3D orientation guides");
    report_progress(progress, "card flow", 1, 1);
  } else if (params.use_3d) {
    crest_params cp = params.crest;
    if (params.mode == hair_mesh_mode::sculpt) cp = sculpt_crest_params(cp, params.sculpt_crest_scale);
    s.guides_3d = crest_line_guides(gV, gF, cp, progress);
    if (s.guides_3d.empty()) s.warnings.push_back("no crest lines were found on the scan: no 3D orientation guides");
  }
  s.counts["guides_3d"] = s.guides_3d.size();
  stage("guides_3d");
  if (params.use_2d && guides_2d) {
    s.guides_2d = guides_2d(gV, gF, progress);
    if (s.guides_2d.empty())
      s.warnings.push_back("no hair-like lines were found in the renders: no 2D orientation guides");
  }
  s.counts["guides_2d"] = s.guides_2d.size();
  // A set left empty (--no-3d, --no-2d) is written as an empty point file: 0 by 3.
  for (oriented_points* g : {&s.guides_3d, &s.guides_2d})
    if (g->empty()) g->positions.resize(0, 3), g->directions.resize(0, 3), g->weights.resize(0), g->line_ids.clear();
  s.field_3d = std::make_unique<orientation_field>();
  s.field_2d = std::make_unique<orientation_field>();
  if (!s.guides_3d.empty()) s.field_3d->assign(s.guides_3d, params.exact_orientation);
  if (!s.guides_2d.empty()) s.field_2d->assign(s.guides_2d, params.exact_orientation);
  if (params.mode == hair_mesh_mode::sculpt && !s.field_3d->empty()) {
    // A sculpt's surface lies all round the proxy, the face and neck too: roots grow only under
    // carved locks, where a crest line passes near the surface point above the texel.
    const double r2 = std::pow(params.sculpt_lock_radius * s.diagonal, 2);
    std::size_t dropped = 0;
    for (std::size_t t = 0; t < s.map.texels(); ++t) {
      if (!s.region.hair[t]) continue;
      const auto i = Eigen::Index(t);
      const Eigen::Vector3d p = (s.map.roots.row(i) + double(s.region.thickness[t]) * s.map.normals.row(i)).transpose();
      double d2 = 0;
      s.field_3d->nearest(p, &d2);
      if (d2 > r2) s.region.hair[t] = 0, --s.region.count, ++dropped;
    }
    s.counts["sculpt_texels_without_locks"] = dropped;
    if (s.region.count == 0) throw error("no scalp texel lies under a crest line of the sculpt", "reconstruct");
    s.counts["hair_texels"] = s.region.count;
    make_roots();
  }
  if ((params.use_3d || params.use_2d) && s.guides_3d.empty() && s.guides_2d.empty()) {
    s.warnings.push_back("the scan has no hair-like features: strands follow the volume and coverage losses only");
  } else if (params.use_3d || params.use_2d) {
    // A few stray guides (a smooth shape's silhouette seen by the line detector) are no hair
    // features either: what counts is how much of the surface has a guide nearby.
    const double share =
        detail::guide_coverage(s.samples, *s.field_3d, *s.field_2d, params.guide_coverage_radius * s.diagonal);
    s.counts["guide_coverage"] = share;
    if (share < params.min_guide_coverage) {
      char buf[256];
      std::snprintf(
          buf, sizeof buf,
          "the scan has few hair-like features: %.0f%% of its surface lies within %.3g of an orientation guide; "
          "strands follow mostly the volume and coverage losses",
          100 * share, params.guide_coverage_radius * s.diagonal);
      s.warnings.push_back(buf);
    }
  }
  stage("guides_2d");

  // 6. optimiser
  strand_optimizer_inputs in;
  in.codec = s.codec.get();
  in.scan_distance = s.volume_distance ? static_cast<const distance_field*>(s.volume_distance.get()) : s.distance.get();
  in.scan_samples = &s.samples;
  in.field_3d = s.field_3d.get();
  in.field_2d = s.field_2d.get();
  in.prior = s.prior.get();
  in.roots = &s.roots;
  in.map_resolution = params.resolution;
  in.hair_mask = &s.region.hair;
  in.length_scale = s.diagonal;
  if (params.latent_model == "unet") {
    s.latent_model = std::make_unique<unet_latent_map>(s.codec->latent_size(), params.unet);
    in.latent_model = s.latent_model.get();
  } else if (params.latent_model != "pyramid") {
    throw error("unknown latent model '" + params.latent_model + "' (pyramid, unet)", "reconstruct");
  }
  s.counts["latent_parameters"] =
      s.latent_model ? s.latent_model->parameters()
                     : pyramid_latent_map(s.codec->latent_size(), params.optimizer.latent_sizes).parameters();
  s.optimizer = std::make_unique<strand_optimizer>(in, params.optimizer);
  if (params.initialize_from_guides && s.latent_model) {
    s.warnings.push_back("the U-Net latent model starts from its initial weights, not from traced strands");
  } else if (params.initialize_from_guides) {
    initial_strand_context ctx{s.distance.get(), s.field_3d.get(), s.field_2d.get(), s.up, s.diagonal};
    initial_strand_params ip = params.initial;
    if (params.mode == hair_mesh_mode::cards) ip.directed_3d = true;
    s.initial = initialize_latents(*s.optimizer, s.roots, *s.codec, ctx, ip, progress);
  }
  stage("initialise");
}

/// Stage 7: decodes every hair texel of a map at a resolution giving at least
/// params.min_output_strands strands (the latent pyramid is continuous over the UV square, so
/// any resolution can be decoded). Root UVs are set.
inline strand_set decode_hair(const reconstruction_session& s, const progress_callback& progress = {}) {
  const int R = s.params.resolution;
  const double have = double(std::max<std::size_t>(1, s.region.count));
  // The smallest side whose hair texels (the region's, looked up at the nearest texel) reach the
  // requested count; one more texel of side per round, as the scalp's valid area varies.
  int side = R;
  if (have < double(s.params.min_output_strands))
    side = std::min(8 * R, int(std::ceil(R * std::sqrt(double(s.params.min_output_strands) / have))));
  hair_map out_map;
  const hair_map* map = &s.map;
  std::vector<std::size_t> texels;
  for (;;) {
    if (side != R) {
      out_map = make_scalp_hair_map(s.scalp, side);
      map = &out_map;
    }
    texels.clear();
    for (std::size_t t = 0; t < map->texels(); ++t) {
      if (!map->valid[t]) continue;
      const std::size_t c = std::min(std::size_t(R) - 1, (t % std::size_t(side)) * std::size_t(R) / std::size_t(side));
      const std::size_t r = std::min(std::size_t(R) - 1, (t / std::size_t(side)) * std::size_t(R) / std::size_t(side));
      if (s.region.hair[r * std::size_t(R) + c]) texels.push_back(t);
    }
    if (texels.size() >= s.params.min_output_strands || side >= 8 * R) break;
    side += std::max(1, side / 64);
  }
  strand_roots roots;
  const auto N = Eigen::Index(texels.size());
  roots.positions.resize(N, 3);
  roots.t.resize(N, 3);
  roots.b.resize(N, 3);
  roots.n.resize(N, 3);
  for (Eigen::Index i = 0; i < N; ++i) {
    const auto t = Eigen::Index(texels[std::size_t(i)]);
    roots.positions.row(i) = map->roots.row(t);
    roots.t.row(i) = map->tangents.row(t);
    roots.b.row(i) = map->bitangents.row(t);
    roots.n.row(i) = map->normals.row(t);
    const Eigen::Vector2d uv = map->texel_uv(std::size_t(t));
    roots.uv.push_back(uv.x());
    roots.uv.push_back(uv.y());
  }
  const int L = s.codec->points_per_strand();
  strand_set out;
  out.points.resize(N * L, 3);
  out.counts.assign(std::size_t(N), L);
  out.root_uv.resize(N, 2);
  const std::size_t batch = 4096;
  for (std::size_t lo = 0; lo < texels.size(); lo += batch) {
    const std::size_t hi = std::min(texels.size(), lo + batch);
    std::vector<std::size_t> which(hi - lo);
    for (std::size_t i = lo; i < hi; ++i) which[i - lo] = i;
    const point_rows P = s.optimizer->decode(roots, which);
    out.points.middleRows(Eigen::Index(lo) * L, Eigen::Index(hi - lo) * L) = P;
    report_progress(progress, "decode", hi, texels.size());
  }
  for (Eigen::Index i = 0; i < N; ++i)
    out.root_uv.row(i) << roots.uv[2 * std::size_t(i)], roots.uv[2 * std::size_t(i) + 1];
  return out;
}

}  // namespace geomhair
