// bench_reconstruct: synthetic hairstyles (straight, wavy, curly; fixed seeds) → scan-like mesh →
// reconstruction → evaluation against the ground truth: F1 at the four thresholds of the
// literature and wall time, for the default settings and the ablations without the orientation
// loss, without the 3D (crest-line) guides and without the 2D (multi-view) guides.
//
// Every run is one `geomhair demo` (synthesis, `reconstruct`'s pipeline, evaluation) of the
// driver built next to this benchmark, so that the pipeline is compiled once, in the driver;
// what is timed is the reconstruction (report.json's seconds_total, the same span as
// `geomhair reconstruct`), and the figures come from the run's report.json and eval.json.
// Full runs use reconstruct's default settings (`demo --reconstruct-defaults`) on a scan at the
// scan-mesh default grid (about 1.1 mm); --quick is the demo's tiny configuration.
//
// The "peer" of the last line is not the research code (which needs CUDA and 3.5 GB of downloads):
// it is geomhair's own implementation of the research code's latent parametrisation (a U-Net over
// a positional encoding of the UV grid, on geomhair's nn engine, trained by the same optimiser), at
// matched sizes (the same scan, hair map, strands, iterations and threads) on the first style;
// ratio = its wall time / ours (the latent pyramid, both without initialisation).
//
//   bench_reconstruct [--quick] [--styles a,b] [--configs a,b] [--iterations N] [--threads T]
//                     [--keep DIR] [--no-peer] [--args "more demo/reconstruct options"]
//   (environment: GEOMHAIR_BENCH_CLI=path runs that driver instead of the one built here)

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <sys/resource.h>

#include <geomhair/core/json.hpp>
#include <geomhair/core/stopwatch.hpp>

#include "geomhair_test.hpp"

#ifndef GEOMHAIR_CLI
#error "GEOMHAIR_CLI (the path of the geomhair driver) must be defined (tests/recon/CMakeLists.txt)"
#endif

namespace {

struct run_result {
  std::string style, config;
  double f1[4] = {0, 0, 0, 0};
  double precision3 = 0, recall3 = 0;
  double seconds = 0, demo_seconds = 0, demo_cpu = 0;
  double strands = 0;
  double far_points = 0, stray_strands = 0, stray_roots = 0;  // eval.json's stray figures (issue 12)
};

// The demo options of an ablation.
std::string config_flags(const std::string& config) {
  if (config == "default") return "";
  if (config == "no-orientation") return " --orientation-weight 0";
  if (config == "no-3d") return " --no-3d";
  if (config == "no-2d") return " --no-2d";
  if (config == "pyramid-no-init") return " --no-init";
  if (config == "unet-no-init") return " --no-init --latent-model unet";
  std::fprintf(stderr, "unknown configuration %s\n", config.c_str());
  std::exit(2);
}

// CPU seconds (user + system) of the finished child processes so far.
double children_cpu() {
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::vector<std::string> styles = {"straight", "wavy", "curly"};
  std::vector<std::string> configs = {"default", "no-orientation", "no-3d", "no-2d"};
  long long iterations = -1;
  std::string keep, threads, extra;
  bool peer = true, styles_given = false, configs_given = false;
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
    else if (a == "--styles") styles = geomhair_test::split_list(value()), styles_given = true;
    else if (a == "--configs") configs = geomhair_test::split_list(value()), configs_given = true;
    else if (a == "--iterations") iterations = std::stoll(value());
    else if (a == "--threads") threads = value();
    else if (a == "--keep") keep = value();
    else if (a == "--no-peer") peer = false;
    else if (a == "--args") extra += " " + value();
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (quick && !styles_given) styles = {"straight"};
  if (quick && !configs_given) configs = {"default", "no-orientation"};
  for (const std::string& c : configs) config_flags(c);  // reject unknown ones before any run
  namespace fs = std::filesystem;
  const std::string root = keep.empty() ? (fs::temp_directory_path() / "geomhair_bench_reconstruct").string() : keep;
  std::string common = " --quiet --hair-seed 11";
  if (quick) {
    common += " --quick --hair-strands 3000";
    if (iterations < 0) common += " --iterations 40 --milestones 30";
  } else {
    common += " --reconstruct-defaults --voxel 0 --hair-strands 20000";
  }
  if (iterations >= 0)
    common += " --iterations " + std::to_string(iterations) + " --milestones " + std::to_string(iterations * 6 / 10) +
              "," + std::to_string(iterations * 8 / 10);
  if (!threads.empty()) common += " --threads " + threads;
  if (keep.empty()) common += " --no-previews";
  common += extra;
  // GEOMHAIR_BENCH_CLI: another driver (e.g. a copy, so that rebuilding during a long run does
  // not change what is measured).
  const std::string cli = std::getenv("GEOMHAIR_BENCH_CLI") ? std::getenv("GEOMHAIR_BENCH_CLI") : GEOMHAIR_CLI;
  std::printf("each run: %s demo -o DIR --style STYLE%s [ablation]\n", cli.c_str(), common.c_str());

  std::vector<std::pair<std::string, std::string>> jobs;
  for (const std::string& style : styles)
    for (const std::string& config : configs) jobs.emplace_back(style, config);
  // The peer: the same reconstruction with the research code's U-Net latent map, against the
  // pyramid without initialisation (the U-Net has none), on the first style.
  if (peer) {
    jobs.emplace_back(styles.front(), "pyramid-no-init");
    jobs.emplace_back(styles.front(), "unet-no-init");
  }
  std::vector<run_result> results;
  double ours_default = 0, ours_peer = 0, peer_seconds = 0;
  for (const auto& job : jobs) {
    const std::string &style = job.first, &config = job.second;
    const std::string dir = root + "/" + style + "-" + config;
    fs::remove_all(dir);
    const std::string cmd = cli + " demo -o " + dir + " --style " + style + common + config_flags(config);
    geomhair::stopwatch clock;
    const double cpu0 = children_cpu();
    std::string out;
    const int rc = geomhair_test::run(cmd, &out);
    if (rc != 0) {
      std::fprintf(stderr, "failed (%d): %s\n%s\n", rc, cmd.c_str(), out.c_str());
      return 1;
    }
    const geomhair::json report = geomhair::json::parse_file(dir + "/report.json");
    const geomhair::json eval = geomhair::json::parse_file(dir + "/eval.json");
    run_result row;
    row.style = style;
    row.config = config;
    row.demo_seconds = clock.seconds();
    row.demo_cpu = children_cpu() - cpu0;
    row.seconds = report.at("seconds_total").as_number();
    const geomhair::json& c = report.at("counts");
    row.strands = c.at("output_strands").as_number();
    const geomhair::json& th = eval.at("thresholds");
    for (std::size_t k = 0; k < 4; ++k) row.f1[k] = th[k].at("f1").as_number();
    row.precision3 = th[1].at("precision").as_number();
    row.recall3 = th[1].at("recall").as_number();
    if (eval.find("far_points_10mm")) {
      row.far_points = eval.at("far_points_10mm").as_number();
      row.stray_strands = eval.at("stray_strands_10mm").as_number();
      row.stray_roots = eval.at("stray_roots_15mm").as_number();
    }
    if (style == styles.front() && config == "default") ours_default = row.seconds;
    if (config == "pyramid-no-init") ours_peer = row.seconds;
    if (config == "unet-no-init") peer_seconds = row.seconds;
    results.push_back(row);
    std::printf(
        "%-8s %-15s F1 %.3f %.3f %.3f %.3f  P/R(3mm) %.3f/%.3f  %.0f strands  %.1f s (whole demo %.1f s, cpu %.1f s)\n",
        style.c_str(), config.c_str(), row.f1[0], row.f1[1], row.f1[2], row.f1[3], row.precision3, row.recall3,
        row.strands, row.seconds, row.demo_seconds, row.demo_cpu);
    std::printf("    far points (10 mm) %.4f, stray strands (10 mm) %.4f, stray roots (15 mm) %.4f\n", row.far_points,
                row.stray_strands, row.stray_roots);
    std::printf("    stages:");
    for (const auto& kv : report.at("stages").as_object())
      std::printf(" %s %.1f", kv.first.c_str(), kv.second.as_number());
    std::printf("\n    optimise parts:");
    for (const auto& kv : report.at("optimise_parts").as_object())
      std::printf(" %s %.1f", kv.first.c_str(), kv.second.as_number());
    std::printf("\n    scan faces %.0f, hair texels %.0f, guides 3D %.0f / 2D %.0f, traced %.0f (mean length %.3f)\n",
                c.at("scan_faces").as_number(), c.at("hair_texels").as_number(), c.at("guides_3d").as_number(),
                c.at("guides_2d").as_number(), c.at("initial_strands_traced").as_number(),
                c.at("initial_mean_length").as_number());
    std::fflush(stdout);
    if (keep.empty()) fs::remove_all(dir);
  }
  std::printf(
      "\n| style | settings | F1 2mm/20° | F1 3mm/30° | F1 4mm/40° | F1 4mm/90° | seconds "
      "|\n|---|---|---|---|---|---|---|\n");
  for (const auto& r : results)
    std::printf("| %s | %s | %.3f | %.3f | %.3f | %.3f | %.1f |\n", r.style.c_str(), r.config.c_str(), r.f1[0], r.f1[1],
                r.f1[2], r.f1[3], r.seconds);
  if (ours_default > 0) std::printf("\n%s, default settings: %.1f s\n", styles.front().c_str(), ours_default);
  if (peer && ours_peer > 0)
    std::printf(
        "peer: geomhair's own U-Net latent map (the research code's parametrisation, not the research code), "
        "same scan, strands, iterations and threads as ours (the latent pyramid)\n");
  if (peer && ours_peer > 0)
    std::printf("bench_reconstruct: ours=%.3f peer=%.3f ratio=%.3f\n", ours_peer, peer_seconds,
                peer_seconds / ours_peer);
  else std::printf("bench_reconstruct: ours=%.3f peer=nan ratio=nan\n", ours_default);
  return 0;
}
