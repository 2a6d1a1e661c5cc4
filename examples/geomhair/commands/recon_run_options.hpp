#pragma once
// The options of `geomhair reconstruct` (and `demo`) and the run settings they give: shared by
// the driver's reconstruct.cpp and the Python module (python/geomhair_module.cpp), so that
// geomhair.reconstruct(..., **options) takes exactly the CLI's options with the CLI's checks.
// Heavy (the whole pipeline): include it only where the reconstruction is compiled.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include <geomhair/core/parallel.hpp>
#include <geomhair/recon/guides_2d.hpp>
#include <geomhair/recon/reconstruct_run.hpp>

#include "../cli.hpp"
#include "codec_choice.hpp"
#include "detector_choice.hpp"

namespace recon_cli {

/// Declares the reconstruction options on `args` (reconstruct, demo and the Python module).
inline void declare_reconstruct_options(geomhair_cli::arguments& args) {
  args.value_option(
      "--mode", "scan|cards|sculpt",
      "what the mesh is (default: detected; hair cards are many thin open strips with UVs, a sculpt one closed "
      "surface: only when asked)");
  args.value_option("--iterations", "N", "optimisation iterations (default 1500)");
  args.value_option("--strands-per-iter", "K", "strands drawn per iteration (default 512)");
  args.value_option("--seed", "S", "seed of every random choice (default 1)");
  args.value_option("--alpha", "A", "weight of the 3D guides against the 2D ones, in [0, 1] (default 0.5)");
  args.flag_option("--no-3d", "no crest-line guides");
  args.flag_option("--no-2d", "no multi-view guides");
  args.flag_option("--resume", "continue from OUTDIR/checkpoint.safetensors");
  args.value_option("--lr", "X", "Adam's learning rate (default 0.001)");
  args.value_option("--milestones", "A,B,...", "MultiStepLR milestones, halving the rate (default: 60% and 80% of N)");
  args.value_option("--orientation-weight", "W", "weight of the orientation loss (default 0.05)");
  args.value_option("--volume-weight", "W", "weight of the volume loss (default 1)");
  args.value_option("--chamfer-weight", "W", "weight of the coverage loss (default 1)");
  args.value_option("--latent-sizes", "A,B,...", "latent pyramid grid sizes, coarse to fine (default 8,16,32,64,128)");
  args.value_option("--checkpoint-every", "N", "iterations between checkpoints (default 100)");
  args.value_option("--min-strands", "N", "decode at least this many strands, before stray pruning (default 50000)");
  args.value_option("--resolution", "R", "hair map side (default 256)");
  args.value_option("--up", "AXIS", "up axis of the scan: x, y, z, -x, -y, -z (default y)");
  args.value_option("--front", "AXIS", "the face's side (default z)");
  args.value_option("--views", "N", "views of the 2D guides (default 24)");
  args.value_option("--view-size", "PX", "side of the 2D guides' renders in pixels (default 512)");
  args.value_option("--detector", "ridge|gabor|teed", "line detector of the 2D guides (default ridge)");
  args.value_option("--teed", "FILE", "TEED weights for --detector teed (default: the built-in ones)");
  args.value_option("--sample-pool", "N", "scan surface samples of the coverage loss (default 60000)");
  args.value_option("--volume-grid", "STEP",
                    "volume loss distances from a lazily filled grid of this spacing x diagonal "
                    "(default 1/300 = 0.00333; error at most 1.73 x spacing); 0: exact distances every time");
  args.flag_option("--exact-volume", "exact distances for the volume loss (the same as --volume-grid 0)");
  args.flag_option("--exact-orientation",
                   "nearest guides from the k-d tree every time instead of its cached grid (same answers, slower)");
  args.flag_option("--no-init", "start from the mean strand instead of strands traced along the guides");
  args.value_option("--codec", "FILE|pca-v0|learned|default",
                    "strand codec: a codec file (PCA or learned), pca-v0, learned (built in) or default");
  args.value_option("--prior", "FILE|builtin|none",
                    "hair prior over latent maps (prior-train; needs its codec, e.g. --codec learned): "
                    "a prior file, builtin (models/hair_prior.safetensors) or none (default)");
  args.value_option("--prior-weight", "W", "weight of the prior loss (default 0.003, the paper's)");
  args.value_option("--attributes", "K=V,...",
                    "condition of the prior: length, waviness, curliness, bangs, ponytail, bun, "
                    "parting, volume (unset: 0; parting 1 side, 0 centre, -1 none); default: unconditional");
  args.value_option("--latent-model", "NAME",
                    "pyramid (free latents, default) or unet (the research code's; slow, no --resume)");
  args.flag_option("--no-previews", "skip the preview pictures");
  args.flag_option("--no-region-refinement",
                   "keep scalp texels whose ray meets the hair from outside it (skin that sees hair)");
  args.flag_option("--no-hair-mask",
                   "without --scalp, keep every scan face (no hair/skin segmentation: the scan is all hair)");
  args.flag_option("--no-hair-mask-with-scalp",
                   "with --scalp, drop only the faces on the scalp mesh, not those the hair mask calls skin");
  args.value_option("--skin-roughness", "L",
                    "log normal roughness under which a scan face is skin (default -5.5; hair_mask.hpp)");
  args.flag_option("--no-prune", "keep decoded strands that leave the scan's hair volume (no stray pruning)");
  args.value_option("--stray-tolerance", "X",
                    "x diagonal: strand points farther from the scan are strays (default 0.01)");
  args.value_option("--stop-after", "N", "testing: stop after iteration N as if killed (checkpoint kept, no outputs)");
}

inline Eigen::Vector3d pipeline_axis(const std::string& name, const std::string& option) {
  if (name == "x") return Eigen::Vector3d::UnitX();
  if (name == "y") return Eigen::Vector3d::UnitY();
  if (name == "z") return Eigen::Vector3d::UnitZ();
  if (name == "-x") return -Eigen::Vector3d::UnitX();
  if (name == "-y") return -Eigen::Vector3d::UnitY();
  if (name == "-z") return -Eigen::Vector3d::UnitZ();
  throw geomhair_cli::usage_error("option " + option + " must be one of x, y, z, -x, -y, -z, got '" + name + "'");
}

template <class T>
inline std::vector<T> pipeline_list(const geomhair_cli::arguments& args, const std::string& name,
                                    const std::vector<T>& fallback) {
  if (!args.has(name)) return fallback;
  std::vector<T> out;
  std::stringstream ss(args.get(name));
  std::string item;
  while (std::getline(ss, item, ',')) {
    double v = 0;
    if (!geomhair::text_cursor::parse_number(item, v) || v < 0)
      throw geomhair_cli::usage_error("option " + name + " needs a comma-separated list of non-negative numbers");
    out.push_back(T(v));
  }
  if (out.empty()) throw geomhair_cli::usage_error("option " + name + " needs at least one value");
  return out;
}

/// "k=v,..." → the attribute vector (recon/prior_data.hpp's names; unset entries 0).
inline std::vector<float> parse_hair_attributes(const std::string& text) {
  std::vector<float> a(geomhair::hair_attribute_count, 0.0f);
  const std::vector<std::string>& names = geomhair::hair_attribute_names();
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const std::size_t eq = item.find('=');
    const std::string key = item.substr(0, eq);
    double v = 0;
    if (eq == std::string::npos || !geomhair::text_cursor::parse_number(item.substr(eq + 1), v))
      throw geomhair_cli::usage_error("--attributes: '" + item + "' is not KEY=NUMBER");
    const auto it = std::find(names.begin(), names.end(), key);
    if (it == names.end())
      throw geomhair_cli::usage_error("--attributes: unknown attribute '" + key +
                                      "' (known: length, waviness, curliness, bangs, ponytail, bun, parting, volume)");
    a[std::size_t(it - names.begin())] = float(v);
  }
  return a;
}

/// The 2D guides' line detector of --detector and --teed.
inline geomhair::edge_detector pipeline_detector(const geomhair_cli::arguments& args) {
  return geomhair_cli::make_detector_choice(
      args.choice("--detector", {"ridge", "gabor", "teed"}, geomhair_cli::default_detector_name()),
      args.get("--teed", ""));
}

inline geomhair::guide_extractor pipeline_guides(int views, int size, const geomhair::head_axes& axes,
                                                 geomhair::edge_detector detector = {}) {
  geomhair::guides_2d_params g;
  g.views = views;
  g.size = size;
  g.axes = axes;
  return geomhair::multiview_guides(g, std::move(detector));
}

inline geomhair::reconstruct_run_options pipeline_run_options(const geomhair_cli::arguments& args) {
  geomhair::reconstruct_run_options o;
  o.mode = args.choice("--mode", {"scan", "cards", "sculpt"}, "auto");
  geomhair::reconstruct_params& p = o.params;
  geomhair::strand_optimizer_params& q = p.optimizer;
  q.iterations = args.integer("--iterations", q.iterations, 0, 10000000);
  q.strands_per_iteration = int(args.integer("--strands-per-iter", q.strands_per_iteration, 1, 1000000));
  q.seed = std::uint64_t(args.integer("--seed", 1, 0));
  q.alpha = args.number("--alpha", q.alpha, 0, 1);
  q.learning_rate = args.number("--lr", q.learning_rate, 1e-9, 10);
  q.orientation_weight = args.number("--orientation-weight", q.orientation_weight, 0, 1e6);
  q.volume_weight = args.number("--volume-weight", q.volume_weight, 0, 1e6);
  q.chamfer_weight = args.number("--chamfer-weight", q.chamfer_weight, 0, 1e6);
  q.latent_sizes = pipeline_list<int>(args, "--latent-sizes", q.latent_sizes);
  for (int s : q.latent_sizes)
    if (s < 1 || s > 4096) throw geomhair_cli::usage_error("latent sizes must be in [1, 4096]");
  q.milestones = pipeline_list<long long>(args, "--milestones", {q.iterations * 6 / 10, q.iterations * 8 / 10});
  p.use_3d = !args.has("--no-3d");
  p.use_2d = !args.has("--no-2d");
  p.initialize_from_guides = !args.has("--no-init");
  p.min_output_strands = std::size_t(args.integer("--min-strands", (long long)p.min_output_strands, 1, 100000000));
  p.resolution = int(args.integer("--resolution", p.resolution, 8, 4096));
  p.axes.up = pipeline_axis(args.get("--up", "y"), "--up");
  p.axes.front = pipeline_axis(args.get("--front", "z"), "--front");
  if (std::abs(p.axes.up.dot(p.axes.front)) > 0.5) throw geomhair_cli::usage_error("--up and --front must differ");
  geomhair::guides_2d_params g;
  g.views = int(args.integer("--views", g.views, 1, 1000));
  g.size = int(args.integer("--view-size", g.size, 16, 8192));
  p.sample_pool = std::size_t(args.integer("--sample-pool", (long long)p.sample_pool, 1, 100000000));
  p.volume_grid_step = args.number("--volume-grid", p.volume_grid_step, 0.0, 0.1);
  if (args.has("--exact-volume")) p.volume_grid_step = 0;
  p.exact_orientation = args.has("--exact-orientation");
  g.axes = p.axes;
  if (p.use_2d) o.guides_2d = geomhair::multiview_guides(g, pipeline_detector(args));
  o.resume = args.has("--resume");
  o.checkpoint_every = args.integer("--checkpoint-every", o.checkpoint_every, 0);
  o.stop_after = args.integer("--stop-after", -1, 0);
  o.previews = !args.has("--no-previews");
  {
    const geomhair_cli::codec_choice c = geomhair_cli::resolve_codec_choice(args.get("--codec", "default"));
    o.codec_path = c.path;
    o.codec_bytes = c.bytes;
    o.codec_source = c.source;
  }
  {
    const std::string prior = args.get("--prior", "none");
    if (prior == "builtin") {
      const auto m = geomhair_cli::embedded_model("hair_prior");
      if (!m)
        throw geomhair_cli::usage_error(
            "--prior builtin: this build has no built-in prior (models/hair_prior.safetensors)");
      o.prior_bytes = std::string(*m);
      o.prior_source = "builtin hair_prior.safetensors";
    } else if (prior != "none") {
      o.prior_path = prior;
    }
    q.prior_weight = args.number("--prior-weight", q.prior_weight, 0, 1e6);
    if (args.has("--attributes")) o.prior_usage.attributes = parse_hair_attributes(args.get("--attributes"));
  }
  o.pruning.enabled = !args.has("--no-prune");
  p.hair_mask.enabled = !args.has("--no-hair-mask");
  p.hair_mask.with_scalp = !args.has("--no-hair-mask-with-scalp");
  p.hair_mask.threshold = args.number("--skin-roughness", p.hair_mask.threshold, -30, -0.01);
  p.region_refinement.enabled = !args.has("--no-region-refinement");
  o.pruning.tolerance = args.number("--stray-tolerance", o.pruning.tolerance, 1e-9, 10);
  p.latent_model = args.choice("--latent-model", {"pyramid", "unet"}, "pyramid");
  o.settings["views_2d"] = g.views;
  o.settings["view_size_2d"] = g.size;
  o.settings["threads"] = geomhair::thread_count();
  return o;
}

}  // namespace recon_cli
