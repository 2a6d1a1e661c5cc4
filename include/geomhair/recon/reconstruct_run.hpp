#pragma once
/// \file reconstruct_run.hpp
/// A whole reconstruction run into an output folder, as `geomhair reconstruct` does it:
/// prepare (reconstruct.hpp), optimise with a checkpoint every `checkpoint_every` iterations
/// (`resume` continues from it), decode, prune stray strands (stray_pruning.hpp; the counts go
/// to the report's "stray_pruning"), and write, each file atomically:
///   strands.hair, strands.usda, strands.ply      the strands (scan units and axes)
///   orientations_3d.ply, orientations_2d.ply     the guides (positions, directions in nx ny nz)
///   hair_mask.ply                                the repaired scan, per-face 'hair' label (1 hair,
///                                                0 head or skin the losses do not see; hair_mask.hpp)
///   previews/{front,side,back}.png               pictures of the strands on the scalp
///   previews/hair_region.png                     the scalp map with the hair region (hair_region.hpp)
///   checkpoint.safetensors                       the optimiser's state
///   report.json                                  settings, per-stage seconds, loss curves, counts,
///                                                warnings (written last: a run is complete when
///                                                it exists)

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "../mesh/mesh_arrays.hpp"
#include "../mesh/oriented_points_ply.hpp"
#include "../render/png.hpp"
#include "../strands/strand_io.hpp"
#include "../strands/strand_preview.hpp"

#include "../core/error.hpp"
#include "../core/json.hpp"
#include "../core/progress.hpp"
#include "../core/stopwatch.hpp"
#include "checkpoint.hpp"
#include "codec_io.hpp"
#include "hair_mask_io.hpp"
#include "hair_prior.hpp"
#include "pca_codec_io.hpp"
#include "reconstruct.hpp"
#include "stray_pruning.hpp"

namespace geomhair {

struct reconstruct_run_options {
  reconstruct_params params;
  guide_extractor guides_2d;  ///< empty: no 2D guides
  std::string output_dir;
  bool resume = false;               ///< continue from output_dir/checkpoint.safetensors when it matches
  long long checkpoint_every = 100;  ///< iterations between checkpoints (<= 0: only at the end)
  long long stop_after = -1;         ///< testing: stop after this iteration as if killed (no outputs)
  bool previews = true;
  int preview_size = 512;
  std::string codec_path;          ///< a codec file (PCA or learned); empty: codec_bytes
  std::string codec_bytes;         ///< a codec file's bytes (used when codec_path is empty)
  std::string codec_source;        ///< names codec_bytes in errors
  std::string prior_path;          ///< a hair prior file (hair_prior.hpp); empty: prior_bytes or none
  std::string prior_bytes;         ///< a hair prior file's bytes (used when prior_path is empty)
  std::string prior_source;        ///< names prior_bytes in errors and in the report
  hair_prior_usage prior_usage;    ///< schedule and condition of the prior
  stray_pruning_params pruning;    ///< applied to the decoded strands (enabled: false keeps them all)
  json settings = json::object();  ///< extra settings recorded in the report
  /// "auto" (classify_hair_mesh decides), "scan", "cards" or "sculpt" (hair_cards.hpp).
  std::string mode = "auto";
  /// The scan with every corner's own UV (OBJ seams split), for the card detection and the UV
  /// flow; null: the scan itself.
  const mesh_arrays* uv_mesh = nullptr;
};

struct reconstruct_run_result {
  strand_set strands;
  json report;
  bool stopped = false;  ///< stop_after was reached
  std::size_t resumed_from = 0;
};

namespace detail {

inline json params_json(const reconstruct_params& p) {
  json j = json::object();
  const strand_optimizer_params& o = p.optimizer;
  j["iterations"] = o.iterations;
  j["strands_per_iteration"] = o.strands_per_iteration;
  j["learning_rate"] = o.learning_rate;
  json ms = json::array();
  for (long long m : o.milestones) ms.push_back(m);
  j["milestones"] = ms;
  j["gamma"] = o.gamma;
  json ls = json::array();
  for (int s : o.latent_sizes) ls.push_back(s);
  j["latent_sizes"] = ls;
  j["volume_weight"] = o.volume_weight;
  j["chamfer_weight"] = o.chamfer_weight;
  j["orientation_weight"] = o.orientation_weight;
  j["prior_weight"] = o.prior_weight;
  j["alpha"] = o.alpha;
  j["orientation_max_distance"] = o.orientation_max_distance;
  j["chamfer_samples"] = o.chamfer_samples;
  j["seed"] = o.seed;
  j["resolution"] = p.resolution;
  j["min_output_strands"] = p.min_output_strands;
  j["use_3d"] = p.use_3d;
  j["use_2d"] = p.use_2d;
  j["initialize_from_guides"] = p.initialize_from_guides;
  j["sample_pool"] = p.sample_pool;
  j["volume_grid_step"] = p.volume_grid_step;
  j["exact_orientation"] = p.exact_orientation;
  j["region_refinement"] = p.region_refinement.enabled;
  json up = json::array(), front = json::array();
  for (int k = 0; k < 3; ++k) up.push_back(p.axes.up[k]), front.push_back(p.axes.front[k]);
  j["up"] = up;
  j["front"] = front;
  return j;
}

inline json curves_json(const std::vector<iteration_losses>& h) {
  json c = json::object();
  json it = json::array(), lr = json::array(), total = json::array(), vol = json::array(), ch = json::array(),
       ori = json::array(), o3 = json::array(), o2 = json::array(), pr = json::array(), sup = json::array();
  const std::size_t stride = std::max<std::size_t>(1, h.size() / 500);
  for (std::size_t i = 0; i < h.size(); ++i) {
    if (i % stride != 0 && i + 1 != h.size()) continue;
    const iteration_losses& r = h[i];
    it.push_back(r.iteration);
    lr.push_back(r.learning_rate);
    total.push_back(r.total);
    vol.push_back(r.volume);
    ch.push_back(r.chamfer);
    ori.push_back(r.orientation);
    o3.push_back(r.orientation_3d);
    o2.push_back(r.orientation_2d);
    pr.push_back(r.prior);
    sup.push_back(r.supervised_share);
  }
  c["iteration"] = it;
  c["learning_rate"] = lr;
  c["total"] = total;
  c["volume"] = vol;
  c["chamfer"] = ch;
  c["orientation"] = ori;
  c["orientation_3d"] = o3;
  c["orientation_2d"] = o2;
  c["prior"] = pr;
  c["supervised_share"] = sup;
  return c;
}

// The head shown under the previews: the scalp mesh, or the proxy's mesh in world axes.
inline void preview_head(const reconstruction_session& s, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  if (s.scalp.type == scalp_source::kind::mesh) {
    V = s.scalp.V;
    F = s.scalp.F;
    return;
  }
  s.scalp.proxy.mesh(V, F, s.scalp.proxy.radii.minCoeff() / 30);
  V = V * s.scalp.rotation.transpose();
}

}  // namespace detail

/// Runs a reconstruction (see the file comment).
inline reconstruct_run_result run_reconstruction(const mesh_arrays& scan, const mesh_arrays* scalp,
                                                 const reconstruct_run_options& o,
                                                 const progress_callback& progress = {}) {
  namespace fs = std::filesystem;
  if (o.output_dir.empty()) throw error("no output folder", "run_reconstruction");
  stopwatch total;
  std::error_code ec;
  fs::create_directories(fs::path(o.output_dir) / "previews", ec);
  if (ec) throw error("cannot create " + o.output_dir + "/previews: " + ec.message(), "run_reconstruction");
  const std::string dir = o.output_dir + "/";

  std::unique_ptr<strand_codec> codec;
  if (!o.codec_path.empty()) codec = read_strand_codec(o.codec_path);
  else if (!o.codec_bytes.empty())
    codec = parse_strand_codec(o.codec_bytes, o.codec_source.empty() ? "codec" : o.codec_source);
  else
    throw error(
        "no strand codec given (a codec file or its bytes; the codec v0 is pca_codec_v0_bytes() of pca_codec_v0.hpp)",
        "run_reconstruction");
  const std::string codec_name = codec->name();

  // The mode: what the scan is (hair_cards.hpp), unless the caller says.
  reconstruct_params params = o.params;
  const mesh_arrays& textured = o.uv_mesh ? *o.uv_mesh : scan;
  const hair_mesh_classification kind = classify_hair_mesh(textured);
  json mode_j = kind.to_json();
  if (o.mode == "auto") {
    params.mode = kind.mode;
    mode_j["chosen_by"] = "auto";
    // Detection picks cards or a scan. A closed head-and-hair surface is also what a real head
    // scan is (face and all), so it stays a scan unless the caller asks for a sculpt: the sculpt
    // path is preliminary, and with a scalp mesh given the scalp segments the head away anyway.
    if (params.mode == hair_mesh_mode::sculpt) {
      params.mode = hair_mesh_mode::scan;
      mode_j["reason"] = kind.reason + (scalp ? "; with a scalp mesh given: a scan of hair on that head"
                                              : "; reconstructed as a scan (--mode sculpt for carved hair)");
    }
  } else {
    params.mode = parse_hair_mesh_mode(o.mode);
    mode_j["chosen_by"] = "--mode";
    mode_j["detected"] = hair_mesh_mode_name(kind.mode);
  }
  mode_j["mode"] = hair_mesh_mode_name(params.mode);
  if (params.mode == hair_mesh_mode::cards) {
    if (!textured.has_uv())
      throw error("--mode cards needs a mesh with texture coordinates (its v axis runs along the hair)", "reconstruct");
    params.cards = std::make_shared<const mesh_arrays>(textured);
  }
  // Renders of cards say nothing their texture's v axis does not: the UV flow is the guide.
  const guide_extractor no_guides;
  const guide_extractor& extract_2d = params.mode == hair_mesh_mode::cards ? no_guides : o.guides_2d;
  if (params.mode == hair_mesh_mode::cards) params.use_2d = false;

  std::unique_ptr<latent_prior> prior;
  std::string prior_label = "none";
  if (!o.prior_path.empty() || !o.prior_bytes.empty()) {
    const std::string source =
        !o.prior_path.empty() ? o.prior_path : (o.prior_source.empty() ? "prior" : o.prior_source);
    auto hp = std::make_shared<hair_prior>(!o.prior_path.empty() ? read_hair_prior(o.prior_path)
                                                                 : parse_hair_prior(o.prior_bytes, source));
    check_prior_codec(*hp, *codec, source);
    auto dp = std::make_unique<diffusion_latent_prior>(hp, o.prior_usage, params.optimizer.iterations);
    dp->set_name(source);
    prior_label = source;
    prior = std::move(dp);
  }

  reconstruction_session s;
  prepare_reconstruction(s, scan.V, scan.F, scalp, std::move(codec), extract_2d, params, progress, std::move(prior));
  stopwatch clock;
  write_oriented_points_ply(dir + "orientations_3d.ply", s.guides_3d);
  write_oriented_points_ply(dir + "orientations_2d.ply", s.guides_2d);

  strand_optimizer& opt = *s.optimizer;
  strand_optimizer_inputs in;
  in.codec = s.codec.get();
  in.scan_samples = &s.samples;
  in.field_3d = s.field_3d.get();
  in.field_2d = s.field_2d.get();
  in.roots = &s.roots;
  in.map_resolution = o.params.resolution;
  in.length_scale = s.diagonal;
  const std::string fingerprint = optimizer_fingerprint(in, o.params.optimizer);
  const std::string checkpoint = dir + "checkpoint.safetensors";
  reconstruct_run_result result;
  const bool checkpoints = !s.latent_model;  // only the pyramid's state is open
  if (o.resume && !checkpoints) throw error("runs with the U-Net latent model cannot be resumed", "run_reconstruction");
  if (o.resume && fs::exists(checkpoint)) {
    load_checkpoint(checkpoint, opt, fingerprint);
    result.resumed_from = std::size_t(opt.iteration());
  }
  const double seconds_before = clock.lap();
  (void)seconds_before;

  // Optimise.
  const long long N = o.params.optimizer.iterations;
  char detail[160];
  progress_throttle tick(progress, "optimise", std::uint64_t(N), 200);
  while (!opt.done()) {
    const iteration_losses l = opt.step();
    std::snprintf(detail, sizeof detail, "loss %.4g (vol %.3g cov %.3g ori %.3g%s)", l.total, l.volume, l.chamfer,
                  l.orientation, l.prior != 0 ? (" prior " + std::to_string(l.prior)).c_str() : "");
    tick(std::uint64_t(opt.iteration()), detail);
    const bool due = o.checkpoint_every > 0 && opt.iteration() % o.checkpoint_every == 0;
    if (checkpoints && (due || opt.done() || opt.iteration() == o.stop_after))
      save_checkpoint(checkpoint, opt, fingerprint);
    if (opt.iteration() == o.stop_after) {
      result.stopped = true;
      return result;
    }
  }
  if (N == 0 && checkpoints) save_checkpoint(checkpoint, opt, fingerprint);
  s.stages.push_back(stage_time{"optimise", clock.lap()});

  // Decode and write.
  result.strands = decode_hair(s, progress);
  s.stages.push_back(stage_time{"decode", clock.lap()});
  stray_pruning_report pruned;
  if (o.pruning.enabled) {
    report_progress(progress, "prune strays", 0, 1);
    hair_volume volume;
    volume.tree = &s.distance->tree();
    volume.V = &s.hair_V;
    volume.F = &s.hair_F;
    volume.orientation = outward_orientation(s.hair_V, s.hair_F, s.region_centre);
    volume.judge_roots = s.scalp.type == scalp_source::kind::mesh;
    std::unique_ptr<aabb_tree> head_tree;
    if (s.scalp.type == scalp_source::kind::mesh) {
      // Behind the closest face of the head mesh (oriented outward by scalp_source), away from
      // its border (an open scalp's edge says nothing about inside).
      head_tree = std::make_unique<aabb_tree>(s.scalp.V, s.scalp.F);
      volume.head_depth = [&s, &head_tree](const Eigen::Vector3d& p) {
        const closest_point_result c = head_tree->closest_point(p);
        if (c.face < 0 || c.barycentric.minCoeff() <= 1e-9) return 0.0;
        const Eigen::Vector3d a = s.scalp.V.row(s.scalp.F(c.face, 0)).transpose(),
                              b = s.scalp.V.row(s.scalp.F(c.face, 1)).transpose(),
                              d = s.scalp.V.row(s.scalp.F(c.face, 2)).transpose();
        return (b - a).cross(d - a).dot(p - c.point) < 0 ? c.distance() : 0.0;
      };
    } else {
      volume.head_depth = [&s](const Eigen::Vector3d& p) {
        return s.scalp.proxy.solid_field(s.scalp.rotation.transpose() * p);
      };
    }
    // Cards: no inside test, a card's two sides are both outside (the head's inside still counts).
    if (params.mode == hair_mesh_mode::cards) volume.tree = nullptr;
    result.strands = prune_stray_strands(result.strands, *s.distance, s.diagonal, o.pruning, &pruned, &volume);
    report_progress(progress, "prune strays", 1, 1);
    s.stages.push_back(stage_time{"prune", clock.lap()});
    if (result.strands.empty())
      throw error("every decoded strand left the scan's hair volume: nothing to write", "reconstruct");
  }
  write_strands(dir + "strands.hair", result.strands);
  write_strands(dir + "strands.usda", result.strands);
  write_strands(dir + "strands.ply", result.strands);
  // The hair mask: the repaired scan with a per-face label (1 hair, 0 head or skin dropped).
  if (s.scan_F.rows() > 0) write_hair_mask_ply(dir + "hair_mask.ply", s.scan_V, s.scan_F, s.hair_mask);
  s.stages.push_back(stage_time{"write", clock.lap()});
  std::vector<std::string> previews;
  if (o.previews) {
    // Pictures in the canonical frame (y up, z front), which the preview cameras expect.
    const Eigen::Matrix3d R = o.params.axes.rotation();
    strand_set view = result.strands;
    view.points = view.points * R;
    Eigen::MatrixXd HV;
    Eigen::MatrixXi HF;
    detail::preview_head(s, HV, HF);
    HV = HV * R;
    for (const char* name : {"front", "side", "back"}) {
      strand_preview_options po;
      po.views = {name};
      po.size = o.preview_size;
      po.up_axis = 'y';
      const std::string path = dir + "previews/" + name + ".png";
      write_strand_preview(path, view, HV, HF, po);
      previews.push_back(path);
    }
    // The scalp map with the hair region (hair_region.hpp).
    const std::string region_path = dir + "previews/hair_region.png";
    const int scale = std::clamp(o.preview_size / std::max(1, s.map.width), 1, 64);
    write_png(region_path, hair_region_picture(s.map, s.region, &s.region_refinement.dropped, scale));
    previews.push_back(region_path);
    s.stages.push_back(stage_time{"previews", clock.lap()});
  }

  // Report.
  json report = json::object();
  json settings = detail::params_json(params);
  for (const auto& kv : o.settings.as_object()) settings[kv.first] = kv.second;
  settings["codec"] = codec_name;
  settings["prune_strays"] = o.pruning.enabled;
  settings["stray_tolerance"] = o.pruning.tolerance;
  settings["latent_model"] = o.params.latent_model;
  settings["prior"] = prior_label;
  if (auto* dp = dynamic_cast<const diffusion_latent_prior*>(s.prior.get())) {
    settings["prior_warmup_iterations"] = dp->schedule().warmup_iterations;
    json attrs = json::array();
    for (float a : o.prior_usage.attributes) attrs.push_back(double(a));
    settings["prior_attributes"] = attrs;
  }
  report["settings"] = settings;
  json stages = json::object();
  for (const auto& st : s.stages) stages[st.name] = st.seconds;
  report["stages"] = stages;
  {
    const optimizer_timing& t = opt.timing();
    json parts = json::object();
    parts["decode"] = t.decode;
    parts["volume"] = t.volume;
    parts["chamfer"] = t.chamfer;
    parts["orientation"] = t.orientation;
    parts["backward"] = t.backward;
    parts["prior"] = t.prior;
    parts["adam"] = t.adam;
    report["optimise_parts"] = parts;
  }
  report["seconds_total"] = total.seconds();
  report["resumed_from_iteration"] = result.resumed_from;
  json counts = s.counts;
  counts["output_strands"] = result.strands.num_strands();
  counts["output_points"] = result.strands.num_points();
  counts["initial_strands_traced"] = s.initial.traced;
  counts["initial_mean_length"] = s.initial.mean_length;
  counts["initial_encode_rms"] = s.initial.encode_rms;
  counts["diagonal"] = s.diagonal;
  if (s.volume_distance) {
    counts["volume_grid_step"] = s.volume_distance->step();
    counts["volume_grid_corners_computed"] = s.volume_distance->corners_computed();
  }
  for (const auto& [name, field] :
       {std::pair{"orientation_grid_3d", s.field_3d.get()}, std::pair{"orientation_grid_2d", s.field_2d.get()}})
    if (const nearest_point_grid* g = field ? field->grid() : nullptr) {
      json gj = json::object();
      gj["cell"] = g->cell_size();
      gj["cells"] = g->cells();
      gj["lists_made"] = g->lists_made();
      gj["mean_candidates"] = g->lists_made() ? double(g->candidates_kept()) / double(g->lists_made()) : 0.0;
      counts[name] = gj;
    }
  report["counts"] = counts;
  json scalp_j = json::object();
  scalp_j["source"] = s.scalp_from_mesh ? "scalp mesh" : "head proxy";
  if (!s.scalp_from_mesh) {
    json c = json::array(), r = json::array();
    for (int k = 0; k < 3; ++k) c.push_back(s.head_fit.proxy.center[k]), r.push_back(s.head_fit.proxy.radii[k]);
    scalp_j["proxy_center"] = c;
    scalp_j["proxy_radii"] = r;
    scalp_j["closed_shell"] = s.head_fit.closed_shell;
    scalp_j["closed_share"] = s.head_fit.closed_share;
  }
  report["scalp"] = scalp_j;
  if (params.mode == hair_mesh_mode::cards) mode_j["card_flow"] = s.cards.to_json();
  report["mode"] = mode_j;
  {
    json pj = o.pruning.enabled ? pruned.to_json() : json::object();
    pj["enabled"] = o.pruning.enabled;
    report["stray_pruning"] = pj;
  }
  report["loss_curves"] = detail::curves_json(opt.history());
  json w = json::array();
  for (const auto& x : s.warnings) w.push_back(x);
  report["warnings"] = w;
  json outputs = json::array();
  for (const char* f : {"strands.hair", "strands.usda", "strands.ply", "orientations_3d.ply", "orientations_2d.ply"})
    outputs.push_back(dir + f);
  if (checkpoints) outputs.push_back(checkpoint);
  for (const auto& p : previews) outputs.push_back(p);
  report["outputs"] = outputs;
  write_file_atomically(dir + "report.json", report.dump(2) + "\n");
  result.report = std::move(report);
  return result;
}

}  // namespace geomhair
