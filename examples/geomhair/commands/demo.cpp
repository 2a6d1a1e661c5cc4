// geomhair demo: the main job on a built-in example. Synthesises a hairstyle and the scan a
// scanner would give of it, reconstructs strands from the scan alone, evaluates them against the
// synthetic ground truth and prints where the pictures are. The reconstruction itself runs
// through recon_cli::run (recon_pipeline.cpp), so that the pipeline is compiled once.

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <geomhair/core/file_io.hpp>
#include <geomhair/core/stopwatch.hpp>
#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/recon/synthetic_scan.hpp>
#include <geomhair/strands/strand_metrics.hpp>

#include "cli.hpp"
#include "recon_options.hpp"

namespace {

int run_demo(geomhair_cli::arguments& args) {
  args.value_option("--output", "OUTDIR", "output folder", "-o");
  args.value_option("--style", "NAME", "straight, wavy, curly, ponytail, bun or bangs (default wavy)");
  args.value_option("--length", "L", "short, medium or long (default medium)");
  args.value_option("--hair-seed", "N", "seed of the synthetic hairstyle (default 7)");
  args.value_option("--hair-strands", "N", "strands of the synthetic hairstyle (default 10000)");
  args.flag_option("--with-scalp", "give the reconstruction the scalp mesh (UVs) instead of letting it fit a head");
  args.flag_option("--quick", "a tiny configuration (seconds; for tests)");
  args.value_option(
      "--voxel", "M",
      "scan grid spacing in metres (default 0.003, 0.004 with --quick; 0: the scan-mesh default, about 1.1 mm)");
  args.flag_option("--reconstruct-defaults",
                   "reconstruct's default settings instead of the demo's smaller ones (bench_reconstruct)");
  recon_cli::declare_options(args);
  if (!args.parse(0, 0)) return 0;
  namespace fs = std::filesystem;
  geomhair::stopwatch clock;
  args.require("--output");
  const bool quick = args.has("--quick");
  // Every argument is checked before the output folder is made.
  geomhair::synthetic_scan_params sp;
  sp.hair.style =
      geomhair_cli::option_value("--style", [&] { return geomhair::hairstyle_from_name(args.get("--style", "wavy")); });
  sp.hair.length = geomhair::hair_length_from_name(args.choice("--length", {"short", "medium", "long"}, "medium"));
  sp.hair.seed = std::uint64_t(args.integer("--hair-seed", 7, 0));
  sp.hair.strands = int(args.integer("--hair-strands", quick ? 3000 : 10000, 100, 1000000));
  // metres: a 1 mm grid (the scan default) gives ~1M faces
  sp.scan.voxel = args.number("--voxel", quick ? 0.004 : 0.003, 0, 1);
  (void)recon_cli::check_options(args);
  const std::string out = args.output_folder("--output");
  fs::create_directories(fs::path(out) / "input");
  fs::create_directories(fs::path(out) / "previews");
  auto& bar = args.progress();
  const geomhair::synthetic_scan syn = geomhair::make_synthetic_scan(sp, bar.callback());
  const std::string in = out + "/input/";
  geomhair::write_mesh(in + "scan.ply", syn.scan);
  geomhair::write_mesh(in + "head.ply", syn.head_mesh);
  geomhair::write_mesh(in + "scalp.ply", syn.scalp_mesh);
  recon_cli::write_strands(in + "ground_truth.hair", syn.ground_truth);
  std::printf("synthetic %s hair: %zu strands; scan %lld vertices, %lld faces (%.1f s)\n",
              geomhair::hairstyle_name(sp.hair.style), syn.ground_truth.num_strands(), (long long)syn.scan.V.rows(),
              (long long)syn.scan.F.rows(), clock.seconds());

  geomhair::json settings = geomhair::json::object();
  settings["demo_style"] = geomhair::hairstyle_name(sp.hair.style);
  settings["demo_hair_seed"] = sp.hair.seed;
  const recon_cli::run_outcome r = recon_cli::run_demo_reconstruction(
      args, syn.scan, args.has("--with-scalp") ? &syn.scalp_mesh : nullptr, out, quick, settings, bar.callback());
  if (r.stopped) return 0;

  geomhair::strand_metrics_options mo;
  mo.consistency_strands = quick ? 200 : 2000;
  const geomhair::strand_metrics m = geomhair::evaluate_strands(r.strands, syn.ground_truth, mo);
  geomhair::write_file_atomically(out + "/eval.json", m.to_json().dump(2) + "\n");
  recon_cli::write_preview(out + "/previews/ground_truth.png", syn.ground_truth, syn.head_mesh, quick ? 128 : 512);

  std::printf("\nagainst the synthetic ground truth (%zu predicted, %zu true points):\n", m.predicted_points,
              m.ground_truth_points);
  std::printf("  threshold      precision  recall   F1\n");
  for (const auto& t : m.thresholds)
    std::printf("  %g mm, %3g deg  %.3f      %.3f    %.3f\n", t.threshold.mm, t.threshold.degrees, t.precision,
                t.recall, t.f1);
  std::printf("\npictures: %s/previews/front.png, side.png, back.png (reconstruction), ground_truth.png (truth)\n",
              out.c_str());
  std::printf("inputs:   %s/input/scan.ply (the scan), ground_truth.hair; eval: %s/eval.json; %.1f s in all\n",
              out.c_str(), out.c_str(), clock.seconds());
  return 0;
}

geomhair_cli::registrar reg_demo{{"demo", "-o OUTDIR [--style NAME] [--quick] [reconstruct options]",
                                  "synthesise a scan, reconstruct its strands, evaluate them and show the pictures "
                                  "(smaller defaults than reconstruct:"
                                  " 400 iterations of 256 strands, a 128² map, 20000 output strands, 8 views)",
                                  run_demo}};

}  // namespace
