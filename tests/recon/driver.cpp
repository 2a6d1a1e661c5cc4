// The driver: `geomhair demo` on a tiny configuration, and `geomhair reconstruct --resume`
// after a stop and after a real kill giving the bytes of an uninterrupted run.

#include "geomhair_test.hpp"

#include <filesystem>

#include <geomhair/core/json.hpp>

namespace {

// Tiny settings: a few seconds per run in Release.
const char* tiny = " --iterations 24 --milestones 16 --strands-per-iter 96 --latent-sizes 4,8,16 --resolution 24"
                   " --min-strands 600 --views 2 --checkpoint-every 4 --no-previews --quiet --threads 2";

std::string bytes(const std::string& path) { return geomhair_test::read_text(path); }

}  // namespace

TEST_CASE("driver: demo --quick writes strands, pictures, report and evaluation") {
  const geomhair_test::temp_dir dir("recon_demo");
  std::string out;
  const int rc = geomhair_test::run(std::string(GEOMHAIR_CLI) + " demo --quick --quiet -o " + dir.str(), &out);
  INFO(out);
  REQUIRE(rc == 0);
  for (const char* f : {"strands.hair", "strands.usda", "strands.ply", "orientations_3d.ply", "orientations_2d.ply",
                        "previews/front.png", "previews/side.png", "previews/back.png", "previews/ground_truth.png",
                        "report.json", "eval.json", "input/scan.ply", "input/ground_truth.hair"})
    CHECK(std::filesystem::exists(dir / f));
  CHECK(out.find("previews/front.png") != std::string::npos);
  const geomhair::json report = geomhair::json::parse(bytes(dir / "report.json"));
  for (const char* key : {"settings", "stages", "loss_curves", "counts", "warnings", "outputs"}) CHECK(report.find(key) != nullptr);
  CHECK(report.at("counts").at("output_strands").as_number() >= 1000);
  CHECK(report.at("loss_curves").at("total").size() == 30);
  const geomhair::json eval = geomhair::json::parse(bytes(dir / "eval.json"));
  REQUIRE(eval.at("thresholds").size() == 4);
  // Even 30 iterations on a tiny map put most strand points within 4 mm of the truth.
  CHECK(eval.at("thresholds")[3].at("precision").as_number() > 0.3);
}

TEST_CASE("driver: reconstruct --resume after a stop or a kill gives the uninterrupted bytes") {
  const geomhair_test::temp_dir dir("recon_resume");
  const std::string cli = GEOMHAIR_CLI;
  // A scan to reconstruct: the demo's input.
  REQUIRE(geomhair_test::run(cli + " demo --quick --quiet --no-previews --iterations 1 -o " + (dir / "demo")) == 0);
  const std::string scan = dir / "demo/input/scan.ply";
  std::string out;
  REQUIRE(geomhair_test::run(cli + " reconstruct " + scan + " -o " + (dir / "full") + tiny, &out) == 0);
  const std::string full = bytes(dir / "full/strands.hair");
  REQUIRE(!full.empty());
  // Stopped after iteration 10 (between checkpoints at 8 and 12: the last one is written on stop).
  REQUIRE(geomhair_test::run(cli + " reconstruct " + scan + " -o " + (dir / "stop") + tiny + " --stop-after 10", &out) == 0);
  CHECK_FALSE(std::filesystem::exists(dir / "stop/strands.hair"));
  REQUIRE(geomhair_test::run(cli + " reconstruct " + scan + " -o " + (dir / "stop") + tiny + " --resume", &out) == 0);
  CHECK(bytes(dir / "stop/strands.hair") == full);
  const geomhair::json report = geomhair::json::parse(bytes(dir / "stop/report.json"));
  CHECK(report.at("resumed_from_iteration").as_number() == 10);
  // Killed at an arbitrary moment (SIGKILL after a second: before, during or after the
  // optimisation), then resumed.
  geomhair_test::run("timeout -s KILL 1 " + cli + " reconstruct " + scan + " -o " + (dir / "kill") + tiny + " > /dev/null 2>&1");
  REQUIRE(geomhair_test::run(cli + " reconstruct " + scan + " -o " + (dir / "kill") + tiny + " --resume", &out) == 0);
  CHECK(bytes(dir / "kill/strands.hair") == full);
  // Other settings refuse the checkpoint.
  CHECK(geomhair_test::run(cli + " reconstruct " + scan + " -o " + (dir / "kill") + tiny + " --resume --lr 0.5 > /dev/null 2>&1") != 0);
}

TEST_CASE("driver: bad input gives a clear error") {
  const geomhair_test::temp_dir dir("recon_bad");
  geomhair_test::write_text(dir / "broken.ply", "ply\nformat ascii 1.0\nelement vertex 3\n");
  std::string out;
  CHECK(geomhair_test::run(std::string(GEOMHAIR_CLI) + " reconstruct " + (dir / "broken.ply") + " -o " + (dir / "out") + " 2>&1",
                           &out) == 1);
  CHECK(out.find("broken.ply") != std::string::npos);
  CHECK(geomhair_test::run(std::string(GEOMHAIR_CLI) + " reconstruct -o " + (dir / "out") + " 2>&1", &out) == 2);
}
