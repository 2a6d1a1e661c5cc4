// The generated single header must compile alone (no include/ on the path) and work.
#include <geomhair/geomhair.hpp>

#include <cstdio>

int main() {
  geomhair::rng random(7);
  const double x = random.uniform();
  if (!(x >= 0.0 && x < 1.0)) return 1;
  std::printf("geomhair %s single header OK\n", geomhair::version_string);
  return 0;
}
