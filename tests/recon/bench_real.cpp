// bench_real: real strand sets (../shared/data/real/, ../shared/data/hairutil/) → scan-like mesh
// (`geomhair scan-mesh`, with the set's head where it has one) → `geomhair reconstruct` →
// `geomhair eval` against the strands the scan was made of, both resampled to 100 points:
// F1 / precision / recall at (3 mm, 30°) and the stray figures of issue 12 (points and strands
// > 10 mm from the truth, roots > 15 mm from true roots), the IoU of the run's hair_mask.ply with
// the scan's true hair faces (`scan-mesh --hair-faces`, `geomhair hair-mask`), plus the stray
// pruning's counts.
//
// Every step is the driver built next to this benchmark. Runs:
//   sintel-scalp   Sintel's 11,400 strands joined with her head (2 mm grid: 702k faces), reconstructed on her head
//                  mesh (`--scalp sintel.obj`)
//   sintel-proxy   the same scan without --scalp (the fitted head proxy)
//   bangs-scalp    hairutil's Bangs (100 guides densified ×100, millimetres), on Bangs_head.ply
//   ratboy-proxy   TressFX Ratboy's mohawk (centimetres), no head (only with --runs)
// --quick (CTest): bangs-scalp only, at tiny settings (a minute). Without ../shared it reports
// itself skipped.
//
//   bench_real [--quick] [--runs a,b] [--keep DIR] [--args "more reconstruct options"]
//              [--recon "reconstruct settings replacing the default ones"]
//   (environment: GEOMHAIR_BENCH_CLI=path runs that driver instead of the one built here)

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <geomhair/core/json.hpp>
#include <geomhair/core/stopwatch.hpp>

#include "geomhair_test.hpp"

#ifndef GEOMHAIR_CLI
#error "GEOMHAIR_CLI (the path of the geomhair driver) must be defined (tests/recon/CMakeLists.txt)"
#endif

namespace {

struct data_set {
  std::string name;
  std::string strands;    // relative to ../shared/data
  std::string head;       // relative to ../shared/data, or empty
  std::string scan_args;  // scan-mesh options (units of the strands)
  double scale = 1;       // to metres
  bool scalp = false;     // reconstruct on the head mesh
  std::string recon_args;
};

std::vector<data_set> all_runs() {
  return {
      {"sintel-scalp", "real/sintel/sintel_hair.tfx", "real/sintel/sintel.obj", " --voxel 0.002 --noise 0.0002", 1,
       true, ""},
      {"sintel-proxy", "real/sintel/sintel_hair.tfx", "real/sintel/sintel.obj", " --voxel 0.002 --noise 0.0002", 1,
       false, ""},
      {"bangs-scalp", "hairutil/Bangs_100.hair", "hairutil/Bangs_head.ply", " --densify 100", 0.001, true, ""},
      {"ratboy-proxy", "real/tressfx_ratboy/Ratboy_mohawk.tfx", "", "", 0.01, false, ""},
  };
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::vector<std::string> runs;
  std::string keep, extra, recon;
  bool recon_given = false;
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
    else if (a == "--runs") runs = geomhair_test::split_list(value());
    else if (a == "--keep") keep = value();
    else if (a == "--args") extra += " " + value();
    else if (a == "--recon") recon = " " + value(), recon_given = true;
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (!geomhair_test::has_shared_data()) {
    std::printf("GEOMHAIR_SKIPPED: ../shared/data is absent: %s\n", geomhair_test::shared_dir().c_str());
    return 0;
  }
  if (runs.empty())
    runs = quick ? std::vector<std::string>{"bangs-scalp"}
                 : std::vector<std::string>{"sintel-scalp", "sintel-proxy", "bangs-scalp"};
  if (!recon_given)
    recon = quick ? " --iterations 40 --milestones 30 --strands-per-iter 128 --resolution 48 --latent-sizes 4,8,16"
                    " --min-strands 3000 --views 4 --view-size 256 --sample-pool 20000"
                  : "";  // reconstruct's defaults
  namespace fs = std::filesystem;
  const std::string root = keep.empty() ? (fs::temp_directory_path() / "geomhair_bench_real").string() : keep;
  const std::string cli = std::getenv("GEOMHAIR_BENCH_CLI") ? std::getenv("GEOMHAIR_BENCH_CLI") : GEOMHAIR_CLI;
  const std::vector<data_set> known = all_runs();
  std::printf(
      "| run | F1 3mm/30° | precision | recall | far points 10mm | stray strands 10mm | stray roots 15mm | hair mask "
      "IoU | strands | pruned | seconds |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  for (const std::string& name : runs) {
    const data_set* d = nullptr;
    for (const auto& k : known)
      if (k.name == name) d = &k;
    if (!d) {
      std::fprintf(stderr, "unknown run %s\n", name.c_str());
      return 2;
    }
    const std::string data = geomhair_test::shared_data("");
    if (!fs::exists(data + d->strands)) {
      std::printf("| %s | missing %s |\n", name.c_str(), d->strands.c_str());
      continue;
    }
    const std::string dir = root + "/" + name;
    fs::create_directories(dir);
    auto run = [&](const std::string& cmd) {
      std::string out;
      const int rc = geomhair_test::run(cmd + " 2>&1", &out);
      if (rc != 0) {
        std::fprintf(stderr, "failed (%d): %s\n%s\n", rc, cmd.c_str(), out.c_str());
        std::exit(1);
      }
    };
    // The scan and its truth (cached across runs of the same data set in one folder).
    const std::string scan_key = d->strands + d->head + d->scan_args;
    const std::string scan_dir = root + "/scan-" + std::to_string(std::hash<std::string>{}(scan_key) % 1000000);
    fs::create_directories(scan_dir);
    if (!fs::exists(scan_dir + "/scan.ply") || !fs::exists(scan_dir + "/hair_faces.ply")) {
      const std::string strands = data + d->strands;  // .tfx files are read by the driver itself
      std::string cmd = cli + " scan-mesh " + strands + " -o " + scan_dir + "/scan_units.ply --strands-out " +
                        scan_dir + "/truth_units.hair --hair-faces " + scan_dir + "/hair_faces.ply --quiet" +
                        d->scan_args;
      if (!d->head.empty()) cmd += " --head " + data + d->head;
      run(cmd);
      run(cli + " convert " + scan_dir + "/truth_units.hair " + scan_dir +
          "/truth.hair --points-per-strand 100 --scale " + fmt(d->scale) + " --quiet");
      fs::rename(scan_dir + "/scan_units.ply", scan_dir + "/scan.ply");
    }
    fs::remove_all(dir + "/recon");
    // --mode scan: these scans include the head (a closed head-and-hair surface, which reconstruct
    // would otherwise take for a sculpt when no scalp is given); this benchmark measures the scan path.
    std::string cmd =
        cli + " reconstruct " + scan_dir + "/scan.ply -o " + dir + "/recon --quiet --threads 2 --mode scan";
    if (d->scale != 1) cmd += " --scale " + fmt(d->scale);
    if (d->scalp) cmd += " --scalp " + data + d->head;
    cmd += recon + d->recon_args + extra;
    geomhair::stopwatch clock;
    run(cmd);
    const double seconds = clock.seconds();
    run(cli + " convert " + dir + "/recon/strands.hair " + dir + "/result.hair --points-per-strand 100 --quiet");
    run(cli + " eval " + dir + "/result.hair " + scan_dir + "/truth.hair --json " + dir + "/eval.json --quiet");
    // The hair mask the reconstruction used against the scan's true hair faces.
    run(cli + " hair-mask " + scan_dir + "/scan.ply --mask " + dir + "/recon/hair_mask.ply --truth " + scan_dir +
        "/hair_faces.ply --json " + dir + "/mask.json --quiet");
    const double mask_iou = geomhair::json::parse_file(dir + "/mask.json").at("iou").as_number();
    const geomhair::json e = geomhair::json::parse_file(dir + "/eval.json");
    const geomhair::json r = geomhair::json::parse_file(dir + "/recon/report.json");
    const geomhair::json& t = e.at("thresholds")[1];
    const geomhair::json* p = r.find("stray_pruning");
    double pruned = 0;
    if (p && p->find("strands_in")) pruned = p->at("strands_in").as_number() - p->at("strands_out").as_number();
    std::printf("| %s | %.3f | %.3f | %.3f | %.4f | %.4f | %.4f | %.3f | %.0f | %.0f | %.0f |\n", name.c_str(),
                t.at("f1").as_number(), t.at("precision").as_number(), t.at("recall").as_number(),
                e.at("far_points_10mm").as_number(), e.at("stray_strands_10mm").as_number(),
                e.at("stray_roots_15mm").as_number(), mask_iou, r.at("counts").at("output_strands").as_number(), pruned,
                seconds);
    std::fflush(stdout);
    if (keep.empty()) fs::remove_all(dir);
  }
  if (keep.empty()) fs::remove_all(root);
  return 0;
}
