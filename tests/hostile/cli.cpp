// The real driver on crafted files and bad arguments (issue 18): every class is refused with
// exit 1 (2 for arguments), one line naming the file or the option, within 1 s and 1 GiB of
// address space (ulimit -v), leaving no file behind.

#include <chrono>
#include <filesystem>
#include <set>
#include <string>

#include <geomhair/strands/strand_io.hpp>

#include "geomhair_test.hpp"
#include "hostile_test_support.hpp"

namespace fs = std::filesystem;

namespace {

std::set<std::string> files_under(const std::string& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) out.insert(e.path().string());
  return out;
}

struct outcome {
  int code = -1;
  std::string output;
  double seconds = 0;
};

// Runs `geomhair <args>` in `dir` under a 1 GiB address-space limit (not under the sanitizers,
// whose shadow memory needs terabytes of address space).
outcome run_cli(const std::string& dir, const std::string& args, const std::string& env = {}) {
  std::string command = "cd '" + dir + "' && ";
#ifndef GEOMHAIR_SANITIZED
  command += "ulimit -v 1048576 && ";
#endif
  command += env + (env.empty() ? "" : " ") + "OMP_WAIT_POLICY=PASSIVE " + std::string(GEOMHAIR_CLI) + " " + args +
             " --threads 1";
  outcome o;
  const auto start = std::chrono::steady_clock::now();
  o.code = geomhair_test::run(command, &o.output);
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return o;
}

std::size_t line_count(const std::string& s) {
  std::size_t n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

// The contract of a refusal: the exit code, one line naming `names`, fast, nothing written.
void expect_refused(const geomhair_test::temp_dir& dir, const std::string& args, int code, const std::string& names,
                    const std::string& env = {}) {
  const std::set<std::string> before = files_under(dir.str());
  const outcome o = run_cli(dir.str(), args, env);
  INFO("geomhair " << args << "\n" << o.output);
  CHECK(o.code == code);
  CHECK(line_count(o.output) == 1);
  CHECK(o.output.find(names) != std::string::npos);
  CHECK(o.output.find("out of memory") == std::string::npos);
#ifndef GEOMHAIR_SANITIZED
  CHECK(o.seconds < 1.0);
#endif
  CHECK(files_under(dir.str()) == before);
}

geomhair::strand_set small_set() {
  geomhair::strand_set s;
  s.points.resize(6, 3);
  s.points << 0, 0, 0, 0, 0.01, 0, 0, 0.02, 0, 0.01, 0, 0, 0.01, 0.01, 0, 0.01, 0.02, 0;
  s.counts = {3, 3};
  return s;
}

}  // namespace

TEST_CASE("cli hostile: crafted files are refused with exit 1, one line naming the file, fast, in 1 GiB") {
  const geomhair_test::temp_dir dir("hostile_cli_files");
  // Deep nesting (the stack overflow of 20,000 nested prims).
  std::string usda = "#usda 1.0\n";
  for (int i = 0; i < 20000; ++i) usda += "def \"p\" {\n";
  for (int i = 0; i < 20000; ++i) usda += "}\n";
  geomhair_test::write_text(dir / "deep.usda", usda);
  expect_refused(dir, "info deep.usda", 1, "deep.usda:");
  expect_refused(dir, "convert deep.usda out.hair", 1, "deep.usda:");
  // The decompression bomb (a small PNG of 16384^2).
  geomhair_test::write_text(dir / "bomb.png", hostile_test::png_claiming(16384, 16384, std::string(4096, '\0')));
  expect_refused(dir, "skeleton bomb.png -o paths.json", 1, "bomb.png: image of 16384x16384 pixels exceeds the limit");
  // A directory given as a file.
  fs::create_directories(dir / "folder.hair");
  fs::create_directories(dir / "folder.ply");
  expect_refused(dir, "info folder.hair", 1, "folder.hair: is a directory");
  expect_refused(dir, "mesh-info folder.ply", 1, "folder.ply: is a directory");
  expect_refused(dir, "scan-mesh folder.hair -o scan.ply", 1, "folder.hair: is a directory");
  // The OBJ index that wrapped around.
  geomhair_test::write_text(dir / "wrap.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -9223372036854775808\n");
  expect_refused(dir, "mesh-info wrap.obj", 1, "wrap.obj:4");
  // Limits lowered by their variables.
  geomhair::write_strands(dir / "s.hair", small_set());
  expect_refused(dir, "info s.hair", 1, "s.hair: file size", "GEOMHAIR_MAX_FILE_BYTES=64");
  expect_refused(dir, "info s.hair", 1, "GEOMHAIR_MAX_STRAND_POINTS", "GEOMHAIR_MAX_STRAND_POINTS=5");
  // eval against an empty ground truth.
  geomhair::strand_set empty;
  empty.points.resize(0, 3);
  geomhair::write_strands(dir / "empty.ply", empty);
  expect_refused(dir, "eval s.hair empty.ply --json e.json", 1, "empty.ply: the ground truth holds no strands");
}

TEST_CASE("cli hostile: arguments and output paths are checked before anything is written (exit 2)") {
  const geomhair_test::temp_dir dir("hostile_cli_args");
  geomhair::write_strands(dir / "s.hair", small_set());
  // The cases: the strands file used to be written before --voxel or --hair-map failed.
  expect_refused(dir, "synth --style bun --seed 1 --strands 20 -o g.hair --scan s.ply --voxel -1", 2, "--voxel");
  expect_refused(dir, "synth --style bun --seed 1 --strands 20 -o g.hair --hair-map missing/m.npz", 2,
                 "missing/m.npz: the folder missing does not exist");
  expect_refused(dir, "synth --style nope --seed 1 -o g.hair", 2, "--style");
  expect_refused(dir, "synth --style bun --seed 1 -o g.abc", 2, "-o g.abc: cannot write '.abc' files");
  expect_refused(dir, "synth --style bun --seed 1 -o g.ply --scan ./g.ply", 2, "name the same file");
  expect_refused(dir, "synth --style bun --seed 1 --scalp s.hair --front nope -o g.hair", 2, "--front");
  // A picture is PNG, so -o p.jpg is refused rather than written as PNG bytes under a JPEG name.
  expect_refused(dir, "preview s.hair -o p.jpg", 2, "-o p.jpg: cannot write '.jpg' files (expected .png)");
  expect_refused(dir, "preview s.hair -o p.png --front up", 2, "--front");
  expect_refused(dir, "convert s.hair out.abc", 2, "out.abc");
  expect_refused(dir, "convert s.hair nowhere/out.ply", 2, "nowhere/out.ply");
  fs::create_directories(dir / "taken.hair");
  expect_refused(dir, "convert s.hair taken.hair", 2, "taken.hair: is a directory");
  expect_refused(dir, "scan-mesh s.hair -o scan.ply --strands-out x.abc", 2, "x.abc");
  expect_refused(dir, "eval s.hair s.hair --json nowhere/e.json", 2, "nowhere/e.json");
  expect_refused(dir, "info s.hair --json out.txt", 2, "out.txt");
  // Output folders may be new (their parents are created), but not inside a file.
  expect_refused(dir, "reconstruct s.ply -o s.hair/out", 2, "s.hair/out");
  expect_refused(dir, "orient2d s.ply -o o.ply --debug s.hair/deeper", 2, "s.hair/deeper");
  expect_refused(dir, "orient2d s.ply -o o.ply --debug new/deeper", 1, "s.ply");
  expect_refused(dir, "demo --quick -o out --style nope", 2, "--style");
  expect_refused(dir, "demo --quick -o out --iterations -3", 2, "--iterations");
}

TEST_CASE("cli hostile: a stale temporary of a killed run is removed by the next run") {
  const geomhair_test::temp_dir dir("hostile_cli_stale");
  geomhair::write_strands(dir / "s.hair", small_set());
  geomhair_test::write_text(dir / "out.ply.tmp-99999999", "half written by a killed run");
  const outcome o = run_cli(dir.str(), "convert s.hair out.ply --quiet");
  INFO(o.output);
  CHECK(o.code == 0);
  CHECK(fs::exists(dir / "out.ply"));
  CHECK_FALSE(fs::exists(dir / "out.ply.tmp-99999999"));
  // Even a run that then fails on its input removes them (they are checked with the outputs).
  geomhair_test::write_text(dir / "out.ply.tmp-99999999", "half written by a killed run");
  geomhair_test::write_text(dir / "bad.hair", "not a hair file");
  CHECK(run_cli(dir.str(), "convert bad.hair out.ply").code == 1);
  CHECK_FALSE(fs::exists(dir / "out.ply.tmp-99999999"));
}
