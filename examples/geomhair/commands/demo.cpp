// geomhair demo: the main job on a built-in example. Synthesises a hairstyle and the scan a
// scanner would give of it, reconstructs strands from the scan alone, evaluates them against the
// synthetic ground truth and prints where the pictures are.

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <geomhair/core/stopwatch.hpp>
#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/recon/reconstruct_run.hpp>
#include <geomhair/recon/synthetic_scan.hpp>
#include <geomhair/strands/strand_io.hpp>
#include <geomhair/strands/strand_metrics.hpp>
#include <geomhair/strands/strand_preview.hpp>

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
  recon_cli::declare_options(args);
  if (!args.parse(0, 0)) return 0;
  namespace fs = std::filesystem;
  geomhair::stopwatch clock;
  const std::string out = args.require("--output");
  const bool quick = args.has("--quick");
  fs::create_directories(fs::path(out) / "input");
  fs::create_directories(fs::path(out) / "previews");

  geomhair::synthetic_scan_params sp;
  sp.hair.style = geomhair::hairstyle_from_name(args.get("--style", "wavy"));
  sp.hair.length = geomhair::hair_length_from_name(args.get("--length", "medium"));
  sp.hair.seed = std::uint64_t(args.integer("--hair-seed", 7, 0));
  sp.hair.strands = int(args.integer("--hair-strands", quick ? 3000 : 10000, 100, 1000000));
  sp.scan.voxel = quick ? 0.004 : 0.003;  // metres: a 1 mm grid (the scan default) gives ~1M faces
  auto& bar = args.progress();
  const geomhair::synthetic_scan syn = geomhair::make_synthetic_scan(sp, bar.callback());
  const std::string in = out + "/input/";
  geomhair::write_mesh(in + "scan.ply", syn.scan);
  geomhair::write_mesh(in + "head.ply", syn.head_mesh);
  geomhair::write_mesh(in + "scalp.ply", syn.scalp_mesh);
  geomhair::write_strands(in + "ground_truth.hair", syn.ground_truth);
  std::printf("synthetic %s hair: %zu strands; scan %lld vertices, %lld faces (%.1f s)\n", geomhair::hairstyle_name(sp.hair.style),
              syn.ground_truth.num_strands(), (long long)syn.scan.V.rows(), (long long)syn.scan.F.rows(), clock.seconds());

  geomhair::reconstruct_run_options o = recon_cli::run_options(args);
  o.output_dir = out;
  // The demo's own defaults (any flag given wins): smaller than reconstruct's so that the whole
  // demo takes a few minutes on 2 cores; --quick is a tiny configuration for tests.
  {
    geomhair::strand_optimizer_params& q = o.params.optimizer;
    const long long N = quick ? 30 : 400;
    if (!args.has("--iterations")) q.iterations = N;
    if (!args.has("--milestones")) q.milestones = {q.iterations * 6 / 10, q.iterations * 8 / 10};
    if (!args.has("--strands-per-iter")) q.strands_per_iteration = quick ? 128 : 256;
    if (!args.has("--latent-sizes")) q.latent_sizes = quick ? std::vector<int>{4, 8, 16} : std::vector<int>{8, 16, 32, 64};
    if (!args.has("--resolution")) o.params.resolution = quick ? 32 : 128;
    if (!args.has("--min-strands")) o.params.min_output_strands = quick ? 1000 : 20000;
    o.params.sample_pool = quick ? 5000 : 30000;
    o.preview_size = quick ? 128 : 512;
    if (!args.has("--views") && o.params.use_2d) {
      geomhair::guides_2d_params g;
      g.views = quick ? 4 : 8;
      g.size = quick ? 192 : 384;
      g.axes = o.params.axes;
      o.guides_2d = geomhair::multiview_guides(g);
      o.settings["views_2d"] = g.views;
    }
  }
  o.settings["demo_style"] = geomhair::hairstyle_name(sp.hair.style);
  o.settings["demo_hair_seed"] = sp.hair.seed;
  const geomhair::reconstruct_run_result r =
      geomhair::run_reconstruction(syn.scan, args.has("--with-scalp") ? &syn.scalp_mesh : nullptr, o, bar.callback());
  if (r.stopped) return 0;

  geomhair::strand_metrics_options mo;
  mo.consistency_strands = quick ? 200 : 2000;
  const geomhair::strand_metrics m = geomhair::evaluate_strands(r.strands, syn.ground_truth, mo);
  geomhair::write_file_atomically(out + "/eval.json", m.to_json().dump(2) + "\n");
  geomhair::strand_preview_options po;
  po.size = quick ? 128 : 512;
  geomhair::write_strand_preview(out + "/previews/ground_truth.png", syn.ground_truth, syn.head_mesh.V, syn.head_mesh.F, po);

  recon_cli::print_summary(r, o);
  std::printf("\nagainst the synthetic ground truth (%zu predicted, %zu true points):\n", m.predicted_points, m.ground_truth_points);
  std::printf("  threshold      precision  recall   F1\n");
  for (const auto& t : m.thresholds)
    std::printf("  %g mm, %3g deg  %.3f      %.3f    %.3f\n", t.threshold.mm, t.threshold.degrees, t.precision, t.recall, t.f1);
  std::printf("\npictures: %s/previews/front.png, side.png, back.png (reconstruction), ground_truth.png (truth)\n", out.c_str());
  std::printf("inputs:   %s/input/scan.ply (the scan), ground_truth.hair; eval: %s/eval.json; %.1f s in all\n", out.c_str(),
              out.c_str(), clock.seconds());
  return 0;
}

geomhair_cli::registrar reg{{"demo", "-o OUTDIR [--style NAME] [--quick] [reconstruct options]",
                             "synthesise a scan, reconstruct its strands, evaluate them and show the pictures (smaller defaults than reconstruct:"
                             " 400 iterations of 256 strands, a 128² map, 20000 output strands, 8 views)", run_demo}};

}  // namespace
