// bench_reconstruct: synthetic hairstyles (straight, wavy, curly; fixed seeds) → scan-like mesh →
// reconstruction → evaluation against the ground truth: F1 at the four thresholds of the
// literature and wall time, for the default settings and the ablations without the orientation
// loss, without the 3D (crest-line) guides and without the 2D (multi-view) guides.
//
// The peer of the last line is the research code's latent parametrisation (a U-Net over a
// positional encoding of the UV grid, trained by the same optimiser) at the same iterations on
// the straight style; ratio = its wall time / ours.
//
//   bench_reconstruct [--quick] [--styles a,b] [--configs a,b] [--iterations N] [--threads T]
//                     [--keep DIR]

#include <cstdio>
#include <ctime>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <geomhair/core/parallel.hpp>
#include <geomhair/core/stopwatch.hpp>
#include <geomhair/recon/guides_2d.hpp>
#include <geomhair/recon/reconstruct_run.hpp>
#include <geomhair/recon/synthetic_scan.hpp>
#include <geomhair/strands/strand_metrics.hpp>

namespace {

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  return out;
}

struct run_result {
  std::string style, config;
  double f1[4] = {0, 0, 0, 0};
  double precision3 = 0, recall3 = 0;
  double seconds = 0, cpu = 0;
  std::size_t strands = 0;
};

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::vector<std::string> styles = {"straight", "wavy", "curly"};
  std::vector<std::string> configs = {"default", "no-orientation", "no-3d", "no-2d"};
  long long iterations = -1;
  std::string keep;
  bool peer = true;
  std::vector<std::string> sets;  // key=value overrides of the settings (experiments)
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--quick") quick = true;
    else if (a == "--styles") styles = split(value());
    else if (a == "--configs") configs = split(value());
    else if (a == "--iterations") iterations = std::stoll(value());
    else if (a == "--threads") geomhair::set_thread_count(std::stoi(value()));
    else if (a == "--keep") keep = value();
    else if (a == "--no-peer") peer = false;
    else if (a == "--set") sets.push_back(value());
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (quick) {
    styles = {"straight"};
    configs = {"default", "no-orientation"};
  }
  namespace fs = std::filesystem;
  const std::string root = keep.empty() ? (fs::temp_directory_path() / "geomhair_bench_reconstruct").string() : keep;
  std::vector<run_result> results;
  double ours_straight = 0;
  // The peer: the same reconstruction with the research code's U-Net latent map, against the
  // pyramid without initialisation (the U-Net has none), on the first style.
  std::vector<std::pair<std::string, std::string>> jobs;
  for (const std::string& style : styles)
    for (const std::string& config : configs) jobs.emplace_back(style, config);
  if (peer) {
    jobs.emplace_back(styles.front(), "pyramid-no-init");
    jobs.emplace_back(styles.front(), "unet-no-init");
  }
  double ours_peer = 0, peer_seconds = 0;
  for (const std::string& style : styles) {
    geomhair::synthetic_scan_params sp;
    sp.hair.style = geomhair::hairstyle_from_name(style);
    sp.hair.seed = 11;
    sp.hair.strands = quick ? 3000 : 20000;
    if (quick) sp.scan.voxel = 0.004;
    geomhair::stopwatch synth_clock;
    const geomhair::synthetic_scan syn = geomhair::make_synthetic_scan(sp);
    std::printf("%s: %zu strands, scan %lld faces (%.1f s)\n", style.c_str(), syn.ground_truth.num_strands(),
                (long long)syn.scan.F.rows(), synth_clock.seconds());
    std::fflush(stdout);
    for (const auto& job : jobs) {
      if (job.first != style) continue;
      const std::string& config = job.second;
      geomhair::reconstruct_run_options o;
      o.output_dir = root + "/" + style + "-" + config;
      o.previews = !keep.empty();
      geomhair::strand_optimizer_params& q = o.params.optimizer;
      if (iterations >= 0) {
        q.iterations = iterations;
        q.milestones = {iterations * 6 / 10, iterations * 8 / 10};
      }
      geomhair::guides_2d_params g;
      if (quick) {
        q.iterations = 40;
        q.milestones = {30};
        q.strands_per_iteration = 128;
        q.latent_sizes = {4, 8, 16};
        o.params.resolution = 32;
        o.params.min_output_strands = 1000;
        o.params.sample_pool = 5000;
        g.views = 4;
        g.size = 192;
      }
      for (const std::string& kv : sets) {
        const auto eq = kv.find('=');
        const std::string k = kv.substr(0, eq), v = eq == std::string::npos ? "" : kv.substr(eq + 1);
        auto num = [&]() { return std::stod(v); };
        if (k == "lr") q.learning_rate = num();
        else if (k == "iterations") q.iterations = (long long)num(), q.milestones = {q.iterations * 6 / 10, q.iterations * 8 / 10};
        else if (k == "milestones") { q.milestones.clear(); for (auto& m : split(v)) q.milestones.push_back(std::stoll(m)); }
        else if (k == "strands") q.strands_per_iteration = int(num());
        else if (k == "latents") { q.latent_sizes.clear(); for (auto& m : split(v)) q.latent_sizes.push_back(std::stoi(m)); }
        else if (k == "w_orient") q.orientation_weight = num();
        else if (k == "w_volume") q.volume_weight = num();
        else if (k == "w_chamfer") q.chamfer_weight = num();
        else if (k == "alpha") q.alpha = num();
        else if (k == "max_distance") q.orientation_max_distance = num();
        else if (k == "chamfer_samples") q.chamfer_samples = std::size_t(num());
        else if (k == "init") o.params.initialize_from_guides = num() != 0;
        else if (k == "views") g.views = int(num());
        else if (k == "view_size") g.size = int(num());
        else if (k == "resolution") o.params.resolution = int(num());
        else if (k == "min_strands") o.params.min_output_strands = std::size_t(num());
        else if (k == "step") o.params.initial.step = num();
        else if (k == "guide_radius") o.params.initial.guide_radius = num();
        else {
          std::fprintf(stderr, "unknown setting %s\n", k.c_str());
          return 2;
        }
      }
      if (config == "no-orientation") q.orientation_weight = 0;
      if (config == "pyramid-no-init") o.params.initialize_from_guides = false;
      if (config == "unet-no-init") o.params.initialize_from_guides = false, o.params.latent_model = "unet";
      if (config == "no-3d") o.params.use_3d = false;
      if (config == "no-2d") o.params.use_2d = false;
      if (o.params.use_2d) o.guides_2d = geomhair::multiview_guides(g);
      geomhair::stopwatch clock;
      const std::clock_t cpu0 = std::clock();
      const geomhair::reconstruct_run_result r = geomhair::run_reconstruction(syn.scan, nullptr, o);
      run_result row;
      row.style = style;
      row.config = config;
      row.seconds = clock.seconds();
      row.cpu = double(std::clock() - cpu0) / CLOCKS_PER_SEC;
      row.strands = r.strands.num_strands();
      geomhair::strand_metrics_options mo;
      mo.strand_consistency = false;
      const geomhair::strand_metrics m = geomhair::evaluate_strands(r.strands, syn.ground_truth, mo);
      for (int k = 0; k < 4; ++k) row.f1[k] = m.thresholds[std::size_t(k)].f1;
      row.precision3 = m.thresholds[1].precision;
      row.recall3 = m.thresholds[1].recall;
      if (style == "straight" && config == "default") ours_straight = row.seconds;
      if (config == "pyramid-no-init") ours_peer = row.seconds;
      if (config == "unet-no-init") peer_seconds = row.seconds;
      results.push_back(row);
      std::printf("  %-15s F1 %.3f %.3f %.3f %.3f  P/R(3mm) %.3f/%.3f  %zu strands  %.1f s (cpu %.1f s)\n", config.c_str(),
                  row.f1[0], row.f1[1], row.f1[2], row.f1[3], row.precision3, row.recall3, row.strands, row.seconds, row.cpu);
      {
        const geomhair::json& st = r.report.at("stages");
        std::printf("    stages:");
        for (const auto& kv : st.as_object()) std::printf(" %s %.1f", kv.first.c_str(), kv.second.as_number());
        std::printf("\n    optimise parts:");
        for (const auto& kv : r.report.at("optimise_parts").as_object()) std::printf(" %s %.1f", kv.first.c_str(), kv.second.as_number());
        const geomhair::json& c = r.report.at("counts");
        std::printf("\n    hair texels %.0f, guides 3D %.0f / 2D %.0f, traced %.0f (mean length %.3f)\n", c.at("hair_texels").as_number(),
                    c.at("guides_3d").as_number(), c.at("guides_2d").as_number(), c.at("initial_strands_traced").as_number(),
                    c.at("initial_mean_length").as_number());
      }
      std::fflush(stdout);
      if (keep.empty()) fs::remove_all(o.output_dir);
    }
  }
  std::printf("\n| style | settings | F1 2mm/20° | F1 3mm/30° | F1 4mm/40° | F1 4mm/90° | seconds |\n|---|---|---|---|---|---|---|\n");
  for (const auto& r : results)
    std::printf("| %s | %s | %.3f | %.3f | %.3f | %.3f | %.1f |\n", r.style.c_str(), r.config.c_str(), r.f1[0], r.f1[1], r.f1[2],
                r.f1[3], r.seconds);
  if (ours_straight > 0) std::printf("\nstraight, default settings: %.1f s\n", ours_straight);
  if (peer && ours_peer > 0)
    std::printf("bench_reconstruct: ours=%.3f peer=%.3f ratio=%.3f\n", ours_peer, peer_seconds, peer_seconds / ours_peer);
  else
    std::printf("bench_reconstruct: ours=%.3f peer=nan ratio=nan\n", ours_straight);
  return 0;
}
