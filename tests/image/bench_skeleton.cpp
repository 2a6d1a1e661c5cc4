// Skeletonization benchmark: geomhair::skeletonize against scikit-image's skeletonize (the peer,
// run by tests/image/skeleton_peer.py on the same pixels) on a 2048 x 2048 edge image: curvy
// bands 1 to 5 pixels thick, crossing each other, plus speckle, as a thresholded edge detector
// gives. Both outputs must agree to the bit. Times are the best of 5 runs each, in wall time and
// in CPU time (both are single-threaded); the ratio line uses CPU time, which preemption on a
// shared, oversubscribed machine does not inflate (the wall ratio is printed too).
//
//   bench_skeleton [--quick]        (--quick: 256 x 256)

#include <geomhair/core/random.hpp>
#include <geomhair/core/stopwatch.hpp>
#include <geomhair/image/skeletonize.hpp>
#include <geomhair/render/png.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>

#include "image_test_support.hpp"

namespace {

geomhair::byte_image edge_image(int size, std::uint64_t seed) {
  geomhair::rng random(seed);
  geomhair::byte_image img(size, size, 1, 0);
  const int bands = size / 12;
  for (int b = 0; b < bands; ++b) {
    // A band y = y0 + a sin(x / p + phase), rotated by angle, thickness t.
    const double angle = random.uniform(0, 3.14159265358979), y0 = random.uniform(-0.2, 1.2) * size;
    const double a = random.uniform(2, 30), p = random.uniform(15, 80), phase = random.uniform(0, 6.28);
    const double t = random.uniform(0.6, 2.6);
    const double c = std::cos(angle), s = std::sin(angle);
    const int length = int(random.uniform(0.2, 1.0) * size * 1.5);
    const double x_start = random.uniform(-0.3, 0.8) * size;
    for (int k = 0; k < 4 * length; ++k) {
      const double x = x_start + 0.25 * k, y = y0 + a * std::sin(x / p + phase);
      const double u = c * (x - size / 2.0) - s * (y - size / 2.0) + size / 2.0;
      const double v = s * (x - size / 2.0) + c * (y - size / 2.0) + size / 2.0;
      for (int dy = -3; dy <= 3; ++dy)
        for (int dx = -3; dx <= 3; ++dx) {
          const int px = int(std::floor(u)) + dx, py = int(std::floor(v)) + dy;
          if (!img.contains(px, py)) continue;
          const double ex = px + 0.5 - u, ey = py + 0.5 - v;
          if (ex * ex + ey * ey <= t * t) img(px, py) = 1;
        }
    }
  }
  for (std::size_t i = 0; i < img.data.size(); ++i)
    if (random.uniform() < 0.002) img.data[i] = 1;
  return img;
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const int size = quick ? 256 : 2048;
  const geomhair::byte_image img = edge_image(size, 7);
  std::size_t on = 0;
  for (auto v : img.data) on += v;
  std::printf("edge image %dx%d, %zu foreground pixels (%.1f%%)\n", size, size, on, 100.0 * on / img.data.size());

  double ours = 1e30, ours_cpu = 1e30;
  geomhair::byte_image skel;
  for (int r = 0; r < 5; ++r) {
    const std::clock_t cpu_start = std::clock();
    geomhair::stopwatch watch;
    skel = geomhair::skeletonize(img);
    ours = std::min(ours, watch.seconds());
    ours_cpu = std::min(ours_cpu, double(std::clock() - cpu_start) / CLOCKS_PER_SEC);
  }
  std::size_t skel_on = 0;
  for (auto v : skel.data) skel_on += v;
  std::printf("geomhair::skeletonize: %.4f s wall, %.4f s CPU, %zu skeleton pixels\n", ours, ours_cpu, skel_on);

  if (!geomhair_test::python_has("numpy scipy skimage")) {
    std::printf("GEOMHAIR_SKIPPED: the peer needs python3 with numpy, scipy and scikit-image\n");
    return 0;
  }
  geomhair_test::temp_dir dir("bench_skeleton");
  geomhair::write_file_atomically(dir / "in.bin", image_test::ghsk_bytes({{"edges", img}}));
  std::string output;
  if (image_test::run_skeleton_peer("run '" + dir / "in.bin" + "' '" + dir / "out.bin" + "' 5", &output) != 0) {
    std::printf("peer failed: %s\n", output.c_str());
    return 1;
  }
  double peer = 0, peer_cpu = 0;
  const std::size_t at = output.find("seconds");
  if (at == std::string::npos || std::sscanf(output.c_str() + at, "seconds %lf cpu %lf", &peer, &peer_cpu) != 2) {
    std::printf("cannot read the peer's time: %s\n", output.c_str());
    return 1;
  }
  const auto theirs = image_test::read_ghsk(dir / "out.bin", 1);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < skel.data.size(); ++i) differ += skel.data[i] != theirs[0].images[0].data[i];
  std::printf("scikit-image skeletonize: %.4f s wall, %.4f s CPU; pixels that differ: %zu\n", peer, peer_cpu, differ);
  if (differ != 0) return 1;
  std::printf("wall-time ratio: %.3f\n", peer / ours);
#ifdef GEOMHAIR_CLI
  {
    // The whole command (PNG read, skeleton, graph, cleaned paths with angles, JSON written) against
    // scikit-image's skeletonize call alone.
    geomhair::byte_image png = img;
    for (auto& v : png.data) v = v ? 255 : 0;
    geomhair::write_png(dir / "in.png", png);
    for (const char* mode : {"", " --compact"}) {
      double best = 1e30;
      for (int r = 0; r < (quick ? 1 : 3); ++r) {
        geomhair::stopwatch watch;
        const std::string cmd = std::string(GEOMHAIR_CLI) + " skeleton '" + dir / "in.png" + "' -o '" +
                                dir / "paths.json" + "' --quiet --threads 1" + mode;
        if (geomhair_test::run(cmd) != 0) {
          std::printf("geomhair skeleton failed: %s\n", cmd.c_str());
          return 1;
        }
        best = std::min(best, watch.seconds());
      }
      std::printf(
          "geomhair skeleton%s (whole command, 1 thread): %.4f s, %.1f MB of JSON; scikit-image's skeletonize call "
          "alone: %.4f s\n",
          mode, best, double(std::filesystem::file_size(dir / "paths.json")) / 1e6, peer);
    }
  }
#endif
  std::printf("skeletonize_%d_cpu: ours=%.6f peer=%.6f ratio=%.3f\n", size, ours_cpu, peer_cpu, peer_cpu / ours_cpu);
  return 0;
}
