// geomhair reconstruct: a colourless hair scan in, strands out (see recon/reconstruct_run.hpp
// for the files it writes). This file is also the pipeline of `geomhair demo` (recon_options.hpp):
// the whole reconstruction is compiled here only, since it takes most of the driver's compile time.

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <geomhair/mesh/bounding_box.hpp>
#include <geomhair/mesh/obj.hpp>
#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/recon/reconstruct_run.hpp>
#include <geomhair/strands/strand_io.hpp>
#include <geomhair/strands/strand_preview.hpp>

#include "cli.hpp"
#include "recon_options.hpp"
#include "recon_run_options.hpp"

namespace {

void pipeline_print_summary(const geomhair::reconstruct_run_result& r, const geomhair::reconstruct_run_options& o) {
  const geomhair::json& c = r.report.at("counts");
  std::printf("%zu strands of %zu points in %.1f s (hair texels %.0f, guides 3D %.0f, 2D %.0f)\n",
              r.strands.num_strands(),
              r.strands.num_strands() ? r.strands.num_points() / r.strands.num_strands() : std::size_t(0),
              r.report.at("seconds_total").as_number(), c.at("hair_texels").as_number(), c.at("guides_3d").as_number(),
              c.at("guides_2d").as_number());
  if (r.report.contains("mode")) {
    const geomhair::json& m = r.report.at("mode");
    std::printf("mode %s (%s): %s\n", m.at("mode").as_string().c_str(), m.at("chosen_by").as_string().c_str(),
                m.at("reason").as_string().c_str());
  }
  for (const auto& w : r.report.at("warnings").as_array()) std::printf("warning: %s\n", w.as_string().c_str());
  std::printf("strands:  %s/strands.hair, strands.usda, strands.ply\n", o.output_dir.c_str());
  if (o.previews) std::printf("pictures: %s/previews/front.png, side.png, back.png\n", o.output_dir.c_str());
  std::printf("report:   %s/report.json\n", o.output_dir.c_str());
}

int run_reconstruct(geomhair_cli::arguments& args) {
  args.value_option("--output", "OUTDIR", "output folder", "-o");
  args.value_option("--scalp", "MESH",
                    "scalp or head mesh with per-vertex UVs (default: a head proxy fitted under the hair)");
  args.value_option("--scale", "S",
                    "multiply the scan's and the scalp's coordinates by S on input (the reconstruction assumes metres; "
                    "e.g. 0.001 for millimetres); the outputs are in the scaled units");
  recon_cli::declare_options(args);
  if (!args.parse(1, 1)) return 0;
  const std::string scan_path = args.positional(0);
  geomhair::reconstruct_run_options o = recon_cli::pipeline_run_options(args);
  args.require("--output");
  const double scale = args.number("--scale", 1.0, 1e-12, 1e12);
  o.output_dir = args.output_folder("--output");
  geomhair::mesh_arrays scan = geomhair::read_mesh(scan_path);
  // Cards need every corner's own UV: an OBJ whose vertices carry several is read again with
  // its seams split (for the card detection and the UV flow only; the losses see the welded mesh).
  geomhair::mesh_arrays textured;
  if (scan.has_uv() && scan.attribute_conflicts > 0 && geomhair::detail::lower_extension(scan_path) == "obj") {
    geomhair::obj_read_options ro;
    ro.split_attribute_seams = true;
    textured = geomhair::read_obj(scan_path, ro);
    o.uv_mesh = &textured;
  }
  geomhair::mesh_arrays scalp;
  if (args.has("--scalp")) scalp = geomhair::read_mesh(args.get("--scalp"));
  if (scale != 1) {
    scan.V *= scale;
    scalp.V *= scale;
    textured.V *= scale;
  }
  // Said up front too (the report has it as well): a run in the wrong units is wasted minutes.
  if (const std::string w =
          scan.V.rows() ? geomhair::scan_size_warning(geomhair::bounding_box(scan.V).diagonal()) : std::string();
      !w.empty())
    std::fprintf(stderr, "warning: %s\n", w.c_str());
  o.settings["scan"] = scan_path;
  o.settings["scalp_mesh"] = args.has("--scalp") ? args.get("--scalp") : std::string();
  o.settings["scale"] = scale;
  const geomhair::reconstruct_run_result r = geomhair_cli::about_file(scan_path, [&] {
    return geomhair::run_reconstruction(scan, args.has("--scalp") ? &scalp : nullptr, o, args.progress().callback());
  });
  if (r.stopped) {
    std::printf("stopped after iteration %lld as asked; continue with --resume\n", o.stop_after);
    return 0;
  }
  pipeline_print_summary(r, o);
  return 0;
}

geomhair_cli::registrar reg_reconstruct{{"reconstruct",
                                         "SCAN -o OUTDIR [--scalp MESH] [--iterations N] [--strands-per-iter K] "
                                         "[--seed S] [--threads T] [--alpha A] [--no-3d] "
                                         "[--no-2d] [--resume] [--scale S] [--mode scan|cards|sculpt]",
                                         "reconstruct strands from a colourless hair scan (in metres; see --scale)",
                                         run_reconstruct}};

}  // namespace

namespace recon_cli {

void declare_options(geomhair_cli::arguments& args) { declare_reconstruct_options(args); }

bool check_options(const geomhair_cli::arguments& args) {
  (void)pipeline_run_options(args);
  return true;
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
    if (!args.has("--latent-sizes"))
      q.latent_sizes = quick ? std::vector<int>{4, 8, 16} : std::vector<int>{8, 16, 32, 64};
    if (!args.has("--resolution")) o.params.resolution = quick ? 32 : 128;
    if (!args.has("--min-strands")) o.params.min_output_strands = quick ? 1000 : 20000;
    if (!args.has("--sample-pool")) o.params.sample_pool = quick ? 5000 : 30000;
    o.preview_size = quick ? 128 : 512;
    if (!args.has("--views") && o.params.use_2d) {
      const int views = quick ? 4 : 8;
      const int size = args.has("--view-size") ? int(o.settings.at("view_size_2d").as_number()) : quick ? 192 : 384;
      o.guides_2d = pipeline_guides(views, size, o.params.axes, pipeline_detector(args));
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

void write_strands(const std::string& path, const geomhair::strand_set& strands) {
  geomhair::write_strands(path, strands);
}

void write_preview(const std::string& path, const geomhair::strand_set& strands, const geomhair::mesh_arrays& head,
                   int size) {
  geomhair::strand_preview_options po;
  po.size = size;
  geomhair::write_strand_preview(path, strands, head.V, head.F, po);
}

}  // namespace recon_cli
