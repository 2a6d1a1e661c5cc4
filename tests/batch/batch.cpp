// `geomhair batch` and `geomhair batch-summary` (issue 20) on tiny synthetic scans: shards cover a
// set exactly once, a rerun skips finished scans, interrupted scans resume from their checkpoint
// (a --stop-after and a real SIGKILL of the batch), a broken scan gives a failed row without
// stopping the others, bad manifest lines name file:line, and GNU parallel runs the shards.

#include "geomhair_test.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <geomhair/core/json.hpp>
#include <geomhair/render/png.hpp>

namespace {

namespace fs = std::filesystem;

const std::string cli = GEOMHAIR_CLI;

// Tiny reconstruct settings (about a second a scan in Release); previews are kept for the
// contact sheet.
// (Fewer iterations under the sanitizers, where a reconstruction is several times slower.)
#if defined(GEOMHAIR_SANITIZED)
const std::string tiny_iterations = " --iterations 8 --milestones 6";
constexpr int stop_iteration = 4;
#else
const std::string tiny_iterations = " --iterations 24 --milestones 16";
constexpr int stop_iteration = 12;
#endif
const std::string tiny_settings =
    tiny_iterations +
    " --strands-per-iter 96 --latent-sizes 4,8,16 --resolution 24"
    " --min-strands 600 --views 2 --view-size 96 --sample-pool 3000 --checkpoint-every 4 --threads 1";
const std::string batch_tiny = tiny_settings + " --quiet";

// n tiny synthetic scans (and their ground truths, <name>.hair beside them when `truth`) in `folder`.
void make_scans(const std::string& folder, int n, bool truth = true, int first_seed = 1) {
  fs::create_directories(folder);
  const char* styles[] = {"straight", "wavy", "curly"};
  for (int i = 0; i < n; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "scan%02d", first_seed + i);
    const std::string base = folder + "/" + name;
    const std::string gt = truth ? base + ".hair" : base + "_gt.hair";
    std::string out;
    const int rc = geomhair_test::run(cli + " synth --style " + styles[i % 3] + " --seed " +
                                          std::to_string(first_seed + i) + " --strands 300 --length short -o " + gt +
                                          " --scan " + base + ".ply --voxel 0.008 --quiet",
                                      &out);
    INFO(out);
    REQUIRE(rc == 0);
    if (!truth) fs::remove(gt);
  }
}

// How many times `step` ("reconstruct", "eval") was started for the scan in `folder` (batch.log).
int attempts(const std::string& folder, const std::string& step) {
  std::istringstream in(geomhair_test::read_text(folder + "/batch.log"));
  std::string line;
  int n = 0;
  while (std::getline(in, line))
    if (line.rfind("== ", 0) == 0 && line.find(" " + step + " on ") != std::string::npos) ++n;
  return n;
}

geomhair::json status_of(const std::string& folder) {
  return geomhair::json::parse(geomhair_test::read_text(folder + "/batch_status.json"));
}

// summary.csv as rows of fields (no quoted commas in these tests' values except warnings).
std::vector<std::vector<std::string>> csv_rows(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(geomhair_test::read_text(path));
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::string field;
    bool quoted = false;
    for (char c : line) {
      if (c == '"') quoted = !quoted;
      else if (c == ',' && !quoted) f.push_back(field), field.clear();
      else field += c;
    }
    f.push_back(field);
    rows.push_back(f);
  }
  return rows;
}

std::map<std::string, std::string> status_by_scan(const std::string& summary_csv) {
  std::map<std::string, std::string> m;
  const auto rows = csv_rows(summary_csv);
  for (std::size_t i = 1; i < rows.size(); ++i) m[rows[i][0]] = rows[i][1];
  return m;
}

}  // namespace

TEST_CASE("batch: two shards cover a folder exactly once, a rerun skips it, batch-summary rebuilds the same summary") {
  const geomhair_test::temp_dir dir("batch_shards");
  make_scans(dir / "scans", 4);
  std::string out;
  // Shard 0 one scan at a time, shard 1 both of its scans at once.
  REQUIRE_MESSAGE(
      geomhair_test::run(cli + " batch " + (dir / "scans") + " -o " + (dir / "out") + " --shard 0/2" + batch_tiny,
                         &out) == 0,
      out);
  {
    // Between the shards: shard 1's scans are pending.
    const auto s = status_by_scan(dir / "out/summary.csv");
    CHECK(s.at("scan01") == "done");
    CHECK(s.at("scan02") == "pending");
    CHECK(s.at("scan03") == "done");
    CHECK(s.at("scan04") == "pending");
  }
  REQUIRE_MESSAGE(
      geomhair_test::run(
          cli + " batch " + (dir / "scans") + " -o " + (dir / "out") + " --shard 1/2 --jobs 2" + batch_tiny, &out) == 0,
      out);
  const auto rows = csv_rows(dir / "out/summary.csv");
  REQUIRE(rows.size() == 5);
  const std::vector<std::string> header{"scan",           "status",       "strands",      "seconds",
                                        "peak_memory_mb", "warnings",     "f1_2mm_20deg", "f1_3mm_30deg",
                                        "f1_4mm_40deg",   "f1_4mm_90deg", "error"};
  CHECK(rows[0] == header);
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const auto& r = rows[i];
    CAPTURE(r[0]);
    REQUIRE(r.size() == header.size());
    CHECK(r[0] == "scan0" + std::to_string(i));
    CHECK(r[1] == "done");
    CHECK(std::stod(r[2]) >= 100);  // strands
    CHECK(std::stod(r[3]) > 0);     // seconds
    CHECK(std::stod(r[4]) > 10);    // peak memory of the child, MB
    CHECK(std::stod(r[9]) > 0.05);  // F1 at (4 mm, 90 deg) against the synthetic truth
    CHECK(std::stod(r[9]) <= 1);
    CHECK(r[10].empty());
    const std::string folder = dir / ("out/" + r[0]);
    CHECK(attempts(folder, "reconstruct") == 1);
    CHECK(attempts(folder, "eval") == 1);
    for (const char* f :
         {"strands.hair", "strands.usda", "strands.ply", "report.json", "previews/front.png", "eval.json"})
      CHECK(fs::exists(folder + "/" + f));
  }
  const geomhair::json summary = geomhair::json::parse(geomhair_test::read_text(dir / "out/summary.json"));
  CHECK(summary.at("totals").at("scans").as_number() == 4);
  CHECK(summary.at("totals").at("status").at("done").as_number() == 4);
  CHECK(summary.at("scans")[2].at("f1").at("f1_3mm_30deg").as_number() > 0);
  CHECK(summary.at("scans")[2].at("peak_memory_mb").as_number() > 10);
  // The contact sheet: 4 tiles of 160 px (+ bar and label) in 3 columns, the status bars green.
  const geomhair::byte_image sheet = geomhair::read_image(dir / "out/contact_sheet.png");
  CHECK(sheet.width == 6 + 3 * (160 + 6));
  CHECK(sheet.height == 6 + 2 * (160 + 5 + 12 + 6));
  for (int tile = 0; tile < 4; ++tile) {
    const int x = 6 + (tile % 3) * 166 + 80, y = 6 + (tile / 3) * 183 + 162;
    CHECK(int(sheet(x, y, 1)) > int(sheet(x, y, 0)) + 60);  // green
  }
  // The preview is on the tile (not the empty tile colour everywhere).
  int lit = 0;
  for (int y = 6; y < 166; ++y)
    for (int x = 6; x < 166; ++x) lit += sheet(x, y, 0) != 48;
  CHECK(lit > 500);

  // A rerun of both shards redoes nothing.
  REQUIRE(geomhair_test::run(cli + " batch " + (dir / "scans") + " -o " + (dir / "out") + " --shard 0/2" + batch_tiny,
                             &out) == 0);
  REQUIRE(geomhair_test::run(
              cli + " batch " + (dir / "scans") + " -o " + (dir / "out") + " --shard 1/2" + tiny_settings, &out) == 0);
  CHECK_MESSAGE(out.find("skipped") != std::string::npos, out);
  for (int i = 1; i <= 4; ++i) CHECK(attempts(dir / ("out/scan0" + std::to_string(i)), "reconstruct") == 1);
  // Other settings redo a scan (and drop its old checkpoint).
  REQUIRE(geomhair_test::run(
              cli + " batch " + (dir / "scans") + " -o " + (dir / "out") + " --shard 0/4" + batch_tiny + " --seed 2",
              &out) == 0);
  CHECK(attempts(dir / "out/scan01", "reconstruct") == 2);
  CHECK(status_of(dir / "out/scan01").at("settings").as_string().find("--seed 2") != std::string::npos);
  // A changed ground truth only re-evaluates (the reconstruction's seconds are kept).
  const double seconds_before = status_of(dir / "out/scan04").at("seconds").as_number();
  REQUIRE(geomhair_test::run(cli + " synth --style wavy --seed 99 --strands 300 --length short -o " +
                             (dir / "scans/scan04.hair") + " --quiet") == 0);
  REQUIRE(geomhair_test::run(
              cli + " batch " + (dir / "scans") + " -o " + (dir / "out") + " --shard 1/2" + tiny_settings, &out) == 0);
  CHECK_MESSAGE(out.find("scan04: done") != std::string::npos, out);
  CHECK_MESSAGE(out.find("(evaluated only)") != std::string::npos, out);
  CHECK(attempts(dir / "out/scan04", "reconstruct") == 1);
  CHECK(attempts(dir / "out/scan04", "eval") == 2);
  CHECK(attempts(dir / "out/scan02", "eval") == 1);
  CHECK(status_of(dir / "out/scan04").at("seconds").as_number() > seconds_before);
  // batch-summary rebuilds the same files from the scans' records.
  const std::string csv = geomhair_test::read_text(dir / "out/summary.csv");
  const std::string json = geomhair_test::read_text(dir / "out/summary.json");
  fs::remove(dir / "out/summary.csv");
  fs::remove(dir / "out/summary.json");
  fs::remove(dir / "out/contact_sheet.png");
  REQUIRE(geomhair_test::run(cli + " batch-summary " + (dir / "out") + " --quiet", &out) == 0);
  CHECK(geomhair_test::read_text(dir / "out/summary.csv") == csv);
  CHECK(geomhair_test::read_text(dir / "out/summary.json") == json);
  CHECK(fs::exists(dir / "out/contact_sheet.png"));
}

TEST_CASE("batch: interrupted scans resume from their checkpoints, a killed batch finishes the rest without redoing") {
  const geomhair_test::temp_dir dir("batch_resume");
  make_scans(dir / "scans", 3, false);
  std::string out;
  // Every scan stopped after iteration 12 (as if killed there): interrupted, checkpoints kept.
  REQUIRE_MESSAGE(geomhair_test::run(cli + " batch " + (dir / "scans") + " -o " + (dir / "out") + batch_tiny +
                                         " --stop-after " + std::to_string(stop_iteration),
                                     &out) == 0,
                  out);
  for (const auto& [name, status] : status_by_scan(dir / "out/summary.csv")) {
    CAPTURE(name);
    CHECK(status == "interrupted");
    CHECK(fs::exists(dir / ("out/" + name + "/checkpoint.safetensors")));
    CHECK_FALSE(fs::exists(dir / ("out/" + name + "/strands.hair")));
  }
  // The rerun continues each from iteration 12.
  REQUIRE_MESSAGE(
      geomhair_test::run(cli + " batch " + (dir / "scans") + " -o " + (dir / "out") + batch_tiny, &out) == 0, out);
  for (const auto& [name, status] : status_by_scan(dir / "out/summary.csv")) {
    CAPTURE(name);
    CHECK(status == "done");
    const geomhair::json report =
        geomhair::json::parse(geomhair_test::read_text(dir / ("out/" + name + "/report.json")));
    CHECK(report.at("resumed_from_iteration").as_number() == stop_iteration);
  }

#ifndef GEOMHAIR_SANITIZED
  // A real kill: the batch is SIGKILLed once its first scan is done (its child dies with it).
  // (Not under the sanitizers: process handling, not memory, and slow there.)
  const std::string killed = dir / "killed";
  const std::string command =
      cli + " batch " + (dir / "scans") + " -o " + killed + batch_tiny + " > /dev/null 2>&1 & echo $!";
  std::string pid_text;
  REQUIRE(geomhair_test::run(command, &pid_text) == 0);
  const std::string pid = pid_text.substr(0, pid_text.find_first_of("\r\n"));
  bool first_done = false;
  for (int i = 0; i < 2400 && !first_done; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::error_code ec;
    if (fs::exists(killed + "/scan01/batch_status.json", ec)) {
      try {
        first_done = status_of(killed + "/scan01").at("status").as_string() == "done";
      } catch (...) {}
    }
  }
  REQUIRE(first_done);
  geomhair_test::run("kill -KILL " + pid);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  // No reconstruction is left running in the killed batch's folder.
  CHECK(geomhair_test::run("pgrep -f '[r]econstruct " + (dir / "scans/") + "' > /dev/null") != 0);
  REQUIRE(geomhair_test::run(cli + " batch-summary " + killed + " --quiet", &out) == 0);
  {
    const auto s = status_by_scan(killed + "/summary.csv");
    CHECK(s.at("scan01") == "done");
    // The scan being worked on reads interrupted (its lock was released by the kill), the rest pending.
    CHECK((s.at("scan02") == "interrupted" || s.at("scan02") == "pending" || s.at("scan02") == "done"));
    CHECK(s.at("scan03") != "running");
  }
  REQUIRE_MESSAGE(geomhair_test::run(cli + " batch " + (dir / "scans") + " -o " + killed + batch_tiny, &out) == 0, out);
  for (const auto& [name, status] : status_by_scan(killed + "/summary.csv")) {
    CAPTURE(name);
    CHECK(status == "done");
  }
  CHECK(attempts(killed + "/scan01", "reconstruct") == 1);
#endif
}

TEST_CASE("batch: a broken scan gives a failed row and the others succeed, bad manifest lines name file:line") {
  const geomhair_test::temp_dir dir("batch_manifest");
  make_scans(dir / "scans", 2, false);
  geomhair_test::write_text(dir / "scans/broken.ply", "ply\nformat ascii 1.0\nelement vertex 3\nend_header\n0 0\n");
  geomhair_test::write_text(dir / "manifest.csv",
                            "# a manifest\n"
                            "name,scan,scale,options\n"
                            "first,scans/scan01.ply,,\n"
                            "broken,scans/broken.ply,,\n"
                            "missing,scans/nothing_here.ply,,\n"
                            "second,scans/scan02.ply,1,\"--seed 3 --latent-sizes 4,8\"\n");
  std::string out;
  CHECK(geomhair_test::run(cli + " batch " + (dir / "manifest.csv") + " -o " + (dir / "out") + batch_tiny, &out) == 1);
  CHECK_MESSAGE(out.find("2 of 4 scans failed") != std::string::npos, out);
  const auto rows = csv_rows(dir / "out/summary.csv");
  REQUIRE(rows.size() == 5);
  std::map<std::string, std::vector<std::string>> by;
  for (std::size_t i = 1; i < rows.size(); ++i) by[rows[i][0]] = rows[i];
  CHECK(by.at("first")[1] == "done");
  CHECK(by.at("second")[1] == "done");
  CHECK(by.at("broken")[1] == "failed");
  CHECK_MESSAGE(by.at("broken").back().find("broken.ply") != std::string::npos, by.at("broken").back());
  CHECK(by.at("missing")[1] == "failed");
  CHECK_MESSAGE(by.at("missing").back().find("nothing_here.ply") != std::string::npos, by.at("missing").back());
  CHECK(status_of(dir / "out/second").at("settings").as_string().find("--latent-sizes 4,8") != std::string::npos);
  // The contact sheet marks the failed scans red.
  const geomhair::byte_image sheet = geomhair::read_image(dir / "out/contact_sheet.png");
  CHECK(int(sheet(6 + 166 + 80, 6 + 162, 0)) > 150);  // broken: second tile

  // Bad lines: the whole batch is refused before any work, naming the line.
  const std::vector<std::pair<std::string, std::string>> bad{
      {"scan,scalp\nscans/scan01.ply,,extra\n", "bad.csv:2: 3 fields"},
      {"scan,options\nscans/scan01.ply,--bogus 3\n", "bad.csv:2: options: unknown option --bogus"},
      {"scans/scan01.ply,,-2\n", "bad.csv:1: scale must be a positive number"},
      {"scan,colour\n", "bad.csv:1: unknown column 'colour'"},
      {"scans/scan01.ply\n\"scans/scan02.ply\n", "bad.csv:2: unterminated quote"},
      {"scans/scan01.ply\nscans/scan01.ply\n", "bad.csv:2: scan name 'scan01' is already on line 1"},
      {"scan,options\nscans/scan01.ply,--resume\n", "bad.csv:2: options: --resume cannot be set per scan"}};
  for (const auto& [text, message] : bad) {
    CAPTURE(text);
    geomhair_test::write_text(dir / "bad.csv", text);
    CHECK(geomhair_test::run(cli + " batch " + (dir / "bad.csv") + " -o " + (dir / "bad_out"), &out) == 1);
    CHECK_MESSAGE(out.find(message) != std::string::npos, out);
    CHECK_FALSE(fs::exists(dir / "bad_out"));
  }
  CHECK(geomhair_test::run(cli + " batch " + (dir / "scans/scan01.ply") + " -o " + (dir / "bad_out"), &out) == 1);
  CHECK_MESSAGE(out.find("scan01.ply: a scan, not a folder of scans or a CSV manifest") != std::string::npos, out);
  CHECK(geomhair_test::run(cli + " batch " + (dir / "scans") + " -o " + (dir / "x") + " --shard 2/2", &out) == 2);
  CHECK_MESSAGE(out.find("--shard") != std::string::npos, out);
}

TEST_CASE("batch: GNU parallel runs the shards") {
#if defined(GEOMHAIR_SANITIZED)
  GEOMHAIR_SKIP("process handling, covered by the Release build (slow under the sanitizers)");
#endif
  if (geomhair_test::run("parallel --version > /dev/null") != 0)
    GEOMHAIR_SKIP("GNU parallel is not installed (Debian: parallel)");
  const geomhair_test::temp_dir dir("batch_parallel");
  make_scans(dir / "scans", 3, false);
  std::string out;
  const int rc = geomhair_test::run("parallel --will-cite --halt never -j 2 " + cli + " batch " + (dir / "scans") +
                                        " -o " + (dir / "out") + " --shard {}/3" + batch_tiny + " ::: 0 1 2",
                                    &out);
  INFO(out);
  REQUIRE(rc == 0);
  REQUIRE(geomhair_test::run(cli + " batch-summary " + (dir / "out"), &out) == 0);
  CHECK_MESSAGE(out.find("3 scans: 3 done") != std::string::npos, out);
  for (int i = 1; i <= 3; ++i) CHECK(attempts(dir / ("out/scan0" + std::to_string(i)), "reconstruct") == 1);
}

TEST_CASE("batch: a scan whose process crashes gives a failed row naming the signal, and the others finish") {
#if defined(GEOMHAIR_SANITIZED)
  GEOMHAIR_SKIP("process handling, covered by the Release build (slow under the sanitizers)");
#endif
  const geomhair_test::temp_dir dir("batch_crash");
  make_scans(dir / "scans", 2, false);
  // The first scan runs long enough to be caught (400 iterations); its process gets SIGSEGV.
  geomhair_test::write_text(dir / "manifest.csv",
                            "name,scan,options\ncrash,scans/scan01.ply,--iterations 400 --milestones 300\n"
                            "fine,scans/scan02.ply,\n");
  std::string pid_text;
  REQUIRE(geomhair_test::run(cli + " batch " + (dir / "manifest.csv") + " -o " + (dir / "out") + batch_tiny +
                                 " > /dev/null 2>&1 & echo $!",
                             &pid_text) == 0);
  const std::string batch_pid = pid_text.substr(0, pid_text.find_first_of("\r\n"));
  const std::string child = "pgrep -f '[r]econstruct " + (dir / "scans/scan01.ply") + "'";
  std::string child_pid;
  for (int i = 0; i < 2400 && child_pid.empty(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    std::string found;
    if (geomhair_test::run(child, &found) == 0) child_pid = found.substr(0, found.find_first_of("\r\n"));
  }
  REQUIRE(!child_pid.empty());
  CHECK(geomhair_test::run("kill -SEGV " + child_pid) == 0);
  // The batch goes on with the other scan and ends.
  bool ended = false;
  for (int i = 0; i < 2400 && !ended; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    ended = geomhair_test::run("kill -0 " + batch_pid + " 2> /dev/null") != 0;
  }
  REQUIRE(ended);
  const auto rows = csv_rows(dir / "out/summary.csv");
  REQUIRE(rows.size() == 3);
  CHECK(rows[1][0] == "crash");
  CHECK(rows[1][1] == "failed");
  CHECK_MESSAGE(rows[1].back().find("reconstruct was killed by signal 11") != std::string::npos, rows[1].back());
  CHECK(rows[2][0] == "fine");
  CHECK(rows[2][1] == "done");
}
