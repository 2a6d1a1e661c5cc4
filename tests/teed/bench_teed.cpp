// bench_teed: the teed detector's TEED inference over the 2D guides' views (default 24 views of 512²,
// one view at a time as multiview_orientations calls it), geomhair against PyTorch 1.13 on the same
// weights (models/teed.safetensors) and thread count, and the ratio line.
//
// usage: bench_teed [--quick] [--threads T] [--views N] [--size PX]
#include <geomhair/core/file_io.hpp>
#include <geomhair/core/parallel.hpp>
#include <geomhair/core/stopwatch.hpp>
#include <geomhair/image/teed_detector.hpp>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "geomhair_test.hpp"

int main(int argc, char** argv) {
  bool quick = false;
  int threads = 2, views = 24, size = 512;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") quick = true;
    else if (a == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (a == "--views" && i + 1 < argc) views = std::atoi(argv[++i]);
    else if (a == "--size" && i + 1 < argc) size = std::atoi(argv[++i]);
  }
  if (quick) {
    views = 2;
    size = 64;
  }
  geomhair::set_thread_count(threads);
  const std::string weights = geomhair_test::source_dir() + "/models/teed.safetensors";
  const auto model = geomhair::load_teed_model(geomhair::read_file(weights), weights);
  geomhair::rng r(3);
  std::vector<geomhair::float_image> images(std::size_t(views), geomhair::float_image(size, size, 1, 0.0f));
  for (auto& im : images)
    for (auto& v : im.data) v = float(r.uniform());
  (void)geomhair::teed_edge_maps(*model, {&images[0]});  // warm-up
  geomhair::stopwatch clock;
  for (const auto& im : images) (void)geomhair::teed_edge_maps(*model, {&im});
  const double ours = clock.seconds();
  std::printf("geomhair: TEED on %d views of %d², one at a time, %d threads: %.2f s\n", views, size, threads, ours);
  if (!geomhair_test::python_has("torch numpy")) {
    std::printf("GEOMHAIR_SKIPPED: %s cannot import torch (Debian python3-torch)\n", geomhair_test::python().c_str());
    return 0;
  }
  std::string out;
  const std::string cmd = "'" + geomhair_test::python() + "' '" + geomhair_test::source_dir() +
                          "/tests/teed/bench_teed_peer.py' '" + weights + "' " + std::to_string(views) + " " +
                          std::to_string(size) + " " + std::to_string(threads);
  if (geomhair_test::run(cmd, &out) != 0) {
    std::printf("peer failed:\n%s", out.c_str());
    return 1;
  }
  const double peer = std::atof(out.c_str());
  std::printf("pytorch: %.2f s\nratio (pytorch / geomhair): %.2fx\n", peer, peer / ours);
  return 0;
}
