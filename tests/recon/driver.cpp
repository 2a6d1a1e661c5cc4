// The driver: `geomhair demo` on a tiny configuration, and `geomhair reconstruct --resume`
// after a stop and after a real kill giving the bytes of an uninterrupted run.

#include "geomhair_test.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include <geomhair/core/json.hpp>
#include <geomhair/nn/safetensors.hpp>

namespace {

// Tiny settings: a few seconds per run in Release.
const char* tiny =
    " --iterations 24 --milestones 16 --strands-per-iter 96 --latent-sizes 4,8,16 --resolution 24"
    " --min-strands 600 --views 2 --checkpoint-every 4 --no-previews --quiet --threads 2";

std::string bytes(const std::string& path) { return geomhair_test::read_text(path); }

}  // namespace

namespace {

// A smooth closed sphere of radius r, rings × segments (OBJ text): a scan without any hair-like feature.
void write_sphere_obj(const std::string& path, double r, int rings, int segments) {
  std::string s;
  const double pi = 3.14159265358979323846;
  char line[128];
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double t = pi * i / rings, p = 2 * pi * j / segments;
      std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", r * std::sin(t) * std::cos(p),
                    r * std::cos(t) + 1.6 * r / 0.12, r * std::sin(t) * std::sin(p));
      s += line;
    }
  const int top = (rings - 1) * segments + 1, bottom = top + 1;
  std::snprintf(line, sizeof line, "v 0 %.9g 0\nv 0 %.9g 0\n", r + 1.6 * r / 0.12, -r + 1.6 * r / 0.12);
  s += line;
  auto id = [&](int i, int j) { return (i - 1) * segments + (j % segments) + 1; };
  for (int j = 0; j < segments; ++j) {
    std::snprintf(line, sizeof line, "f %d %d %d\n", top, id(1, j + 1), id(1, j));
    s += line;
    std::snprintf(line, sizeof line, "f %d %d %d\n", bottom, id(rings - 1, j), id(rings - 1, j + 1));
    s += line;
  }
  for (int i = 1; i + 1 < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      std::snprintf(line, sizeof line, "f %d %d %d\nf %d %d %d\n", id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i, j),
                    id(i + 1, j + 1), id(i + 1, j));
      s += line;
    }
  geomhair_test::write_text(path, s);
}

bool has_warning(const geomhair::json& report, const std::string& part) {
  for (const auto& w : report.at("warnings").as_array())
    if (w.as_string().find(part) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_CASE("driver: demo --quick writes strands, pictures, report and evaluation") {
  const geomhair_test::temp_dir dir("recon_demo");
  std::string out;
  const int rc = geomhair_test::run(std::string(GEOMHAIR_CLI) + " demo --quick --quiet -o " + dir.str(), &out);
  INFO(out);
  REQUIRE(rc == 0);
  for (const char* f :
       {"strands.hair", "strands.usda", "strands.ply", "orientations_3d.ply", "orientations_2d.ply",
        "previews/front.png", "previews/side.png", "previews/back.png", "previews/ground_truth.png",
        "previews/hair_region.png", "report.json", "eval.json", "input/scan.ply", "input/ground_truth.hair"})
    CHECK(std::filesystem::exists(dir / f));
  CHECK(out.find("previews/front.png") != std::string::npos);
  const geomhair::json report = geomhair::json::parse(bytes(dir / "report.json"));
  for (const char* key : {"settings", "stages", "loss_curves", "counts", "warnings", "outputs"})
    CHECK(report.find(key) != nullptr);
  CHECK(report.at("counts").at("output_strands").as_number() >= 1000);
  CHECK(report.at("loss_curves").at("total").size() == 30);
  // A hair scan has hair-like features: guides near most of its surface, no warning.
  CHECK(report.at("counts").at("guide_coverage").as_number() > 0.5);
  CHECK_FALSE(has_warning(report, "hair-like features"));
  const geomhair::json eval = geomhair::json::parse(bytes(dir / "eval.json"));
  REQUIRE(eval.at("thresholds").size() == 4);
  // The stray figures (issue 12) and the pruning's counts.
  for (const char* key : {"far_points_10mm", "stray_strands_10mm", "stray_roots_15mm"}) {
    CAPTURE(key);
    CHECK(eval.at(key).as_number() >= 0);
    CHECK(eval.at(key).as_number() <= 1);
  }
  CHECK(report.at("stray_pruning").at("enabled").as_bool());
  CHECK(report.at("stray_pruning").at("strands_out").as_number() ==
        report.at("counts").at("output_strands").as_number());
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
  REQUIRE(geomhair_test::run(cli + " reconstruct " + scan + " -o " + (dir / "stop") + tiny + " --stop-after 10",
                             &out) == 0);
  CHECK_FALSE(std::filesystem::exists(dir / "stop/strands.hair"));
  REQUIRE(geomhair_test::run(cli + " reconstruct " + scan + " -o " + (dir / "stop") + tiny + " --resume", &out) == 0);
  CHECK(bytes(dir / "stop/strands.hair") == full);
  const geomhair::json report = geomhair::json::parse(bytes(dir / "stop/report.json"));
  CHECK(report.at("resumed_from_iteration").as_number() == 10);
  // Killed at an arbitrary moment (SIGKILL after a second: before, during or after the
  // optimisation), then resumed.
  geomhair_test::run("timeout -s KILL 1 " + cli + " reconstruct " + scan + " -o " + (dir / "kill") + tiny +
                     " > /dev/null 2>&1");
  REQUIRE(geomhair_test::run(cli + " reconstruct " + scan + " -o " + (dir / "kill") + tiny + " --resume", &out) == 0);
  CHECK(bytes(dir / "kill/strands.hair") == full);
  // Other settings refuse the checkpoint.
  CHECK(geomhair_test::run(cli + " reconstruct " + scan + " -o " + (dir / "kill") + tiny +
                           " --resume --lr 0.5 > /dev/null 2>&1") != 0);
  // A damaged checkpoint (NaN latent, negative Adam second moment) is refused on load, naming it.
  const std::string checkpoint = dir / "stop/checkpoint.safetensors";
  REQUIRE(std::filesystem::exists(checkpoint));
  const std::string pristine = geomhair::read_file(checkpoint);
  for (const char* damage : {"latents", "adam_v"}) {
    // A fresh copy each time (tensors share their buffers, so copying the map would keep the
    // previous round's damage).
    geomhair::write_file_atomically(checkpoint, pristine);
    const geomhair::nn::safetensors_content saved = geomhair::nn::read_safetensors(checkpoint);
    auto tensors = saved.tensors;
    for (auto& t : tensors)
      if (t.first == damage) t.second.data()[0] = std::string(damage) == "latents" ? std::nanf("") : -1.0f;
    geomhair::nn::write_safetensors(checkpoint, tensors, saved.metadata);
    CHECK(geomhair_test::run(cli + " reconstruct " + scan + " -o " + (dir / "stop") + tiny + " --resume", &out) == 1);
    CHECK_MESSAGE(out.find(checkpoint + ": ") != std::string::npos, out);
    CHECK_MESSAGE(out.find(std::string(damage) == "latents" ? "latent value 0 is not finite"
                                                            : "Adam second moment 0") != std::string::npos,
                  out);
  }
}

TEST_CASE("driver: bad input gives a clear error") {
  const geomhair_test::temp_dir dir("recon_bad");
  geomhair_test::write_text(dir / "broken.ply", "ply\nformat ascii 1.0\nelement vertex 3\n");
  std::string out;
  CHECK(geomhair_test::run(
            std::string(GEOMHAIR_CLI) + " reconstruct " + (dir / "broken.ply") + " -o " + (dir / "out") + " 2>&1",
            &out) == 1);
  CHECK(out.find("broken.ply") != std::string::npos);
  CHECK(geomhair_test::run(std::string(GEOMHAIR_CLI) + " reconstruct -o " + (dir / "out") + " 2>&1", &out) == 2);
}

TEST_CASE("driver: a scan without hair-like features still reconstructs, with a warning") {
  const geomhair_test::temp_dir dir("recon_sphere");
  write_sphere_obj(dir / "sphere.obj", 0.12, 96, 192);  // fine enough that the renders show no facets
  std::string out;
  const int rc = geomhair_test::run(
      std::string(GEOMHAIR_CLI) + " reconstruct " + (dir / "sphere.obj") + " -o " + (dir / "out") + tiny, &out);
  INFO(out);
  REQUIRE(rc == 0);
  CHECK(std::filesystem::exists(dir / "out/strands.hair"));
  const geomhair::json report = geomhair::json::parse(bytes(dir / "out/report.json"));
  // --min-strands counts decoded strands; stray pruning (a sphere is no hair: strands leave
  // it) may drop some, and says how many.
  const geomhair::json& pruning = report.at("stray_pruning");
  CHECK(pruning.at("strands_in").as_number() >= 600);
  CHECK(report.at("counts").at("output_strands").as_number() == pruning.at("strands_out").as_number());
  CHECK(report.at("counts").at("output_strands").as_number() >= 300);
  // (The line detector may see the sphere's silhouette: "no" or "few" hair-like features.)
  CHECK(has_warning(report, "hair-like features"));
  CHECK_FALSE(has_warning(report, "--scale"));
  CHECK(out.find("hair-like features") != std::string::npos);
}

TEST_CASE("driver: reconstruct --scale takes a scan in millimetres, and without it a warning suggests it") {
  const geomhair_test::temp_dir dir("recon_scale");
  const std::string cli = GEOMHAIR_CLI;
  std::string out;
  // Unscaled millimetres: the warning on stderr and in the report (a tiny run: no 2D guides,
  // which would render a 400-unit head at metre resolutions).
  write_sphere_obj(dir / "sphere_mm.obj", 120, 24, 48);
  REQUIRE(geomhair_test::run(
              cli + " reconstruct " + (dir / "sphere_mm.obj") + " -o " + (dir / "mm") + tiny + " --no-2d", &out) == 0);
  CHECK(out.find("--scale 0.001") != std::string::npos);
  CHECK(has_warning(geomhair::json::parse(bytes(dir / "mm/report.json")), "--scale 0.001"));
  // Scaled: no warning, outputs in metres.
  REQUIRE(geomhair_test::run(
              cli + " reconstruct " + (dir / "sphere_mm.obj") + " --scale 0.001 -o " + (dir / "m") + tiny, &out) == 0);
  INFO(out);
  const geomhair::json report = geomhair::json::parse(bytes(dir / "m/report.json"));
  CHECK_FALSE(has_warning(report, "--scale"));
  CHECK(report.at("settings").at("scale").as_number() == 0.001);
  CHECK(report.at("counts").at("diagonal").as_number() == doctest::Approx(0.24 * std::sqrt(3.0)).epsilon(0.1));
}
