// Every finding of the fuzzer (.ci/fuzz) stays fixed: tests/fuzz/regressions/<target>_<what>.<ext>
// goes through the same reader as in the fuzzer and must be refused with a geomhair::error (or
// read), never crash, allocate without bound or throw anything else.

#include <filesystem>
#include <string>

#include <geomhair/core/file_io.hpp>

#include "../fuzz/fuzz_targets.hpp"
#include "geomhair_test.hpp"

TEST_CASE("fuzz regressions: every recorded finding is refused with a geomhair::error") {
  const std::filesystem::path dir = std::filesystem::path(geomhair_test::source_dir()) / "tests/fuzz/regressions";
  REQUIRE(std::filesystem::is_directory(dir));
  int checked = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    // The target is the file name up to the first '_' (ply_strands and obj_strands have one more).
    std::string target_name = name.substr(0, name.find('_'));
    if (name.rfind("ply_strands_", 0) == 0 || name.rfind("obj_strands_", 0) == 0) target_name = name.substr(0, 11);
    geomhair_fuzz::target t = geomhair_fuzz::target::obj;
    REQUIRE_MESSAGE(geomhair_fuzz::choose(target_name.c_str(), t), name);
    const std::string bytes = geomhair::read_file(entry.path().string());
    INFO(name);
    try {
      geomhair_fuzz::run(t, bytes);
    } catch (const geomhair::error& e) {
      CHECK(std::string(e.what()).find("fuzz-input") == 0);
    }
    ++checked;
  }
  CHECK(checked >= 1);
}
