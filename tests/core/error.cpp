#include <geomhair/core/error.hpp>

#include "geomhair_test.hpp"

TEST_CASE("error says what and where") {
  const geomhair::error e("file is truncated", geomhair::error::at_offset("a.ply", 120));
  CHECK(std::string(e.what()) == "a.ply (byte offset 120): file is truncated");
  CHECK(e.message() == "file is truncated");
  CHECK(e.where() == "a.ply (byte offset 120)");
  const geomhair::error plain("no hair found");
  CHECK(std::string(plain.what()) == "no hair found");
  CHECK(geomhair::error::at_line("m.obj", 7) == "m.obj:7");
  const std::runtime_error& base = e;  // derives from std::runtime_error
  CHECK(std::string(base.what()).find("truncated") != std::string::npos);
}
