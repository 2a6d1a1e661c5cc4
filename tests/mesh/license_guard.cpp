// CGAL is GPL and OpenMesh a separate dependency: only the adapter headers in mesh/adapters/ may
// include them, and no library header may include an adapter, so that <geomhair/geomhair.hpp>
// and the single header stay MIT and free of both (the adapters are opted into by the user).

#include <filesystem>
#include <sstream>

#include "geomhair_test.hpp"

namespace {

// The target of an `#include` line ("CGAL/Surface_mesh.h"), or "" for any other line.
// (Hand-parsed: std::regex trips GCC's -Wmaybe-uninitialized in the sanitizer build.)
std::string included(const std::string& line) {
  std::size_t i = line.find_first_not_of(" \t");
  if (i == std::string::npos || line[i] != '#') return "";
  i = line.find_first_not_of(" \t", i + 1);
  if (i == std::string::npos || line.compare(i, 7, "include") != 0) return "";
  i = line.find_first_not_of(" \t", i + 7);
  if (i == std::string::npos || (line[i] != '<' && line[i] != '"')) return "";
  const std::size_t end = line.find(line[i] == '<' ? '>' : '"', i + 1);
  return end == std::string::npos ? "" : line.substr(i + 1, end - i - 1);
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

}  // namespace

TEST_CASE("adapters: only mesh/adapters/ include CGAL or OpenMesh, and no library header includes an adapter") {
  namespace fs = std::filesystem;
  std::size_t headers = 0, adapters = 0;
  for (const std::string root : {"include", "single_include"}) {
    const fs::path dir = fs::path(geomhair_test::source_dir()) / root;
    if (!fs::is_directory(dir)) continue;
    for (const auto& entry : fs::recursive_directory_iterator(dir)) {
      if (!entry.is_regular_file() || entry.path().extension() != ".hpp") continue;
      const std::string path = entry.path().generic_string();
      const bool is_adapter = path.find("/geomhair/mesh/adapters/") != std::string::npos && root == "include";
      ++headers;
      adapters += is_adapter ? 1 : 0;
      std::istringstream text(geomhair_test::read_text(path));
      std::string line;
      int number = 0;
      while (std::getline(text, line)) {
        ++number;
        const std::string target = included(line);
        if (target.empty()) continue;
        if (!is_adapter && (target.rfind("CGAL/", 0) == 0 || target.rfind("OpenMesh/", 0) == 0))
          FAIL_CHECK(path << ":" << number << " includes " << line);
        if (ends_with(target, "adapters/cgal_surface_mesh.hpp") || ends_with(target, "adapters/openmesh.hpp"))
          FAIL_CHECK(path << ":" << number << " includes an adapter: " << line);
      }
    }
  }
  CHECK(headers > 20);
  CHECK(adapters == 2);
}
