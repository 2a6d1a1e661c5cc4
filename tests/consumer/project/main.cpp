// An outside project that uses an installed geomhair through find_package.
#include <geomhair/geomhair.hpp>

#include <cstdio>

int main() {
  geomhair::json report;
  report["version"] = geomhair::version_string;
  std::printf("%s", report.dump().c_str());
  return 0;
}
