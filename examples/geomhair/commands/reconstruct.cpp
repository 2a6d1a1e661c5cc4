// geomhair reconstruct: a colourless hair scan in, strands out (see recon/reconstruct_run.hpp
// for the files it writes). This file is also the pipeline of `geomhair demo` (recon_options.hpp):
// the whole reconstruction is compiled here only, since it takes most of the driver's compile time.

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include <geomhair/mesh/bounding_box.hpp>
#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/recon/guides_2d.hpp>
#include <geomhair/recon/reconstruct_run.hpp>
#include <geomhair/strands/strand_io.hpp>
#include <geomhair/strands/strand_preview.hpp>

#include "cli.hpp"
#include "recon_options.hpp"

namespace {

Eigen::Vector3d pipeline_axis(const std::string& name, const std::string& option) {
  if (name == "x") return Eigen::Vector3d::UnitX();
  if (name == "y") return Eigen::Vector3d::UnitY();
  if (name == "z") return Eigen::Vector3d::UnitZ();
  if (name == "-x") return -Eigen::Vector3d::UnitX();
  if (name == "-y") return -Eigen::Vector3d::UnitY();
  if (name == "-z") return -Eigen::Vector3d::UnitZ();
  throw geomhair_cli::usage_error("option " + option + " must be one of x, y, z, -x, -y, -z, got '" + name + "'");
}

template <class T>
std::vector<T> pipeline_list(const geomhair_cli::arguments& args, const std::string& name, const std::vector<T>& fallback) {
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


geomhair::guide_extractor pipeline_guides(int views, int size, const geomhair::head_axes& axes) {
  geomhair::guides_2d_params g;
  g.views = views;
  g.size = size;
  g.axes = axes;
  return geomhair::multiview_guides(g);
}

geomhair::reconstruct_run_options pipeline_run_options(const geomhair_cli::arguments& args) {
  geomhair::reconstruct_run_options o;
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
  g.axes = p.axes;
  if (p.use_2d) o.guides_2d = geomhair::multiview_guides(g);
  o.resume = args.has("--resume");
  o.checkpoint_every = args.integer("--checkpoint-every", o.checkpoint_every, 0);
  o.stop_after = args.integer("--stop-after", -1, 0);
  o.previews = !args.has("--no-previews");
  o.codec_path = args.get("--codec");
  p.latent_model = args.choice("--latent-model", {"pyramid", "unet"}, "pyramid");
  o.settings["views_2d"] = g.views;
  o.settings["view_size_2d"] = g.size;
  o.settings["threads"] = geomhair::thread_count();
  return o;
}

void pipeline_print_summary(const geomhair::reconstruct_run_result& r, const geomhair::reconstruct_run_options& o) {
  const geomhair::json& c = r.report.at("counts");
  std::printf("%zu strands of %zu points in %.1f s (hair texels %.0f, guides 3D %.0f, 2D %.0f)\n", r.strands.num_strands(),
              r.strands.num_strands() ? r.strands.num_points() / r.strands.num_strands() : std::size_t(0),
              r.report.at("seconds_total").as_number(), c.at("hair_texels").as_number(), c.at("guides_3d").as_number(),
              c.at("guides_2d").as_number());
  for (const auto& w : r.report.at("warnings").as_array()) std::printf("warning: %s\n", w.as_string().c_str());
  std::printf("strands:  %s/strands.hair, strands.usda, strands.ply\n", o.output_dir.c_str());
  if (o.previews) std::printf("pictures: %s/previews/front.png, side.png, back.png\n", o.output_dir.c_str());
  std::printf("report:   %s/report.json\n", o.output_dir.c_str());
}


int run_reconstruct(geomhair_cli::arguments& args) {
  args.value_option("--output", "OUTDIR", "output folder", "-o");
  args.value_option("--scalp", "MESH", "scalp or head mesh with per-vertex UVs (default: a head proxy fitted under the hair)");
  args.value_option("--scale", "S",
                    "multiply the scan's and the scalp's coordinates by S on input (the reconstruction assumes metres; "
                    "e.g. 0.001 for millimetres); the outputs are in the scaled units");
  recon_cli::declare_options(args);
  if (!args.parse(1, 1)) return 0;
  const std::string scan_path = args.positional(0);
  geomhair::reconstruct_run_options o = pipeline_run_options(args);
  o.output_dir = args.require("--output");
  const double scale = args.number("--scale", 1.0, 1e-12, 1e12);
  geomhair::mesh_arrays scan = geomhair::read_mesh(scan_path);
  geomhair::mesh_arrays scalp;
  if (args.has("--scalp")) scalp = geomhair::read_mesh(args.get("--scalp"));
  if (scale != 1) {
    scan.V *= scale;
    scalp.V *= scale;
  }
  // Said up front too (the report has it as well): a run in the wrong units is wasted minutes.
  if (const std::string w = scan.V.rows() ? geomhair::scan_size_warning(geomhair::bounding_box(scan.V).diagonal()) : std::string();
      !w.empty())
    std::fprintf(stderr, "warning: %s\n", w.c_str());
  o.settings["scan"] = scan_path;
  o.settings["scalp_mesh"] = args.has("--scalp") ? args.get("--scalp") : std::string();
  o.settings["scale"] = scale;
  const geomhair::reconstruct_run_result r = geomhair::run_reconstruction(scan, args.has("--scalp") ? &scalp : nullptr, o, args.progress().callback());
  if (r.stopped) {
    std::printf("stopped after iteration %lld as asked; continue with --resume\n", o.stop_after);
    return 0;
  }
  pipeline_print_summary(r, o);
  return 0;
}

geomhair_cli::registrar reg_reconstruct{
    {"reconstruct",
     "SCAN -o OUTDIR [--scalp MESH] [--iterations N] [--strands-per-iter K] [--seed S] [--threads T] [--alpha A] [--no-3d] "
     "[--no-2d] [--resume] [--scale S]",
     "reconstruct strands from a colourless hair scan (in metres; see --scale)", run_reconstruct}};

}  // namespace

namespace recon_cli {

void declare_options(geomhair_cli::arguments& args) {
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
  args.value_option("--min-strands", "N", "at least this many output strands (default 50000)");
  args.value_option("--resolution", "R", "hair map side (default 256)");
  args.value_option("--up", "AXIS", "up axis of the scan: x, y, z, -x, -y, -z (default y)");
  args.value_option("--front", "AXIS", "the face's side (default z)");
  args.value_option("--views", "N", "views of the 2D guides (default 24)");
  args.value_option("--view-size", "PX", "side of the 2D guides' renders in pixels (default 512)");
  args.value_option("--sample-pool", "N", "scan surface samples of the coverage loss (default 60000)");
  args.flag_option("--no-init", "start from the mean strand instead of strands traced along the guides");
  args.value_option("--codec", "FILE", "a PCA codec file (default: the embedded codec v0)");
  args.value_option("--latent-model", "NAME", "pyramid (free latents, default) or unet (the research code's; slow, no --resume)");
  args.flag_option("--no-previews", "skip the preview pictures");
  args.value_option("--stop-after", "N", "testing: stop after iteration N as if killed (checkpoint kept, no outputs)");
}

run_outcome run_demo_reconstruction(const geomhair_cli::arguments& args, const geomhair::mesh_arrays& scan,
                                    const geomhair::mesh_arrays* scalp, const std::string& out, bool quick,
                                    const geomhair::json& settings, const geomhair::progress_callback& progress) {
  geomhair::reconstruct_run_options o = pipeline_run_options(args);
  o.output_dir = out;
  // The demo's own defaults (any flag given wins): smaller than reconstruct's so that the whole
  // demo takes a few minutes on 2 cores; --quick is a tiny configuration for tests.
  if (!args.has("--reconstruct-defaults")) {
    geomhair::strand_optimizer_params& q = o.params.optimizer;
    const long long N = quick ? 30 : 400;
    if (!args.has("--iterations")) q.iterations = N;
    if (!args.has("--milestones")) q.milestones = {q.iterations * 6 / 10, q.iterations * 8 / 10};
    if (!args.has("--strands-per-iter")) q.strands_per_iteration = quick ? 128 : 256;
    if (!args.has("--latent-sizes")) q.latent_sizes = quick ? std::vector<int>{4, 8, 16} : std::vector<int>{8, 16, 32, 64};
    if (!args.has("--resolution")) o.params.resolution = quick ? 32 : 128;
    if (!args.has("--min-strands")) o.params.min_output_strands = quick ? 1000 : 20000;
    if (!args.has("--sample-pool")) o.params.sample_pool = quick ? 5000 : 30000;
    o.preview_size = quick ? 128 : 512;
    if (!args.has("--views") && o.params.use_2d) {
      const int views = quick ? 4 : 8;
      const int size = args.has("--view-size") ? int(o.settings.at("view_size_2d").as_number()) : quick ? 192 : 384;
      o.guides_2d = pipeline_guides(views, size, o.params.axes);
      o.settings["views_2d"] = views;
      o.settings["view_size_2d"] = size;
    }
  }
  for (const auto& kv : settings.as_object()) o.settings[kv.first] = kv.second;
  geomhair::reconstruct_run_result r = geomhair::run_reconstruction(scan, scalp, o, progress);
  run_outcome outcome;
  outcome.stopped = r.stopped;
  if (r.stopped) return outcome;
  pipeline_print_summary(r, o);
  outcome.strands = std::move(r.strands);
  return outcome;
}

void write_strands(const std::string& path, const geomhair::strand_set& strands) { geomhair::write_strands(path, strands); }

void write_preview(const std::string& path, const geomhair::strand_set& strands, const geomhair::mesh_arrays& head, int size) {
  geomhair::strand_preview_options po;
  po.size = size;
  geomhair::write_strand_preview(path, strands, head.V, head.F, po);
}

}  // namespace recon_cli
