// CGAL is GPL and OpenMesh a separate dependency: only the adapter headers in mesh/adapters/ may
// include them, and no library header may include an adapter, so that <geomhair/geomhair.hpp>
// and the single header stay MIT and free of both (the adapters are opted into by the user).

#include <filesystem>
#include <regex>
#include <sstream>

#include "geomhair_test.hpp"

TEST_CASE("adapters: only mesh/adapters/ include CGAL or OpenMesh, and no library header includes an adapter") {
  namespace fs = std::filesystem;
  const std::regex third_party(R"(^\s*#\s*include\s*[<"](CGAL|OpenMesh)/)");
  const std::regex adapter(R"(^\s*#\s*include\s*[<"][^>"]*adapters/(cgal_surface_mesh|openmesh)\.hpp)");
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
        if (!is_adapter && std::regex_search(line, third_party)) FAIL_CHECK(path << ":" << number << " includes " << line);
        if (std::regex_search(line, adapter)) FAIL_CHECK(path << ":" << number << " includes an adapter: " << line);
      }
    }
  }
  CHECK(headers > 20);
  CHECK(adapters == 2);
}
