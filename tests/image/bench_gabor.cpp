// Gabor benchmark: geomhair's Gabor bank (detect_gabor) against NeuralHaircut's own Python code
// for it (tests/image/gabor_peer.py: skimage gabor_kernel, difference_of_gaussians,
// scipy.ndimage.convolve with wrap-around) on the same head-light render of the grooved test
// cylinder; reports how often both pick the same of the 180 filters, and the times.
//
//   bench_gabor [--quick]      (256 x 256; --quick: 64 x 64)

#include <geomhair/core/parallel.hpp>
#include <geomhair/core/stopwatch.hpp>
#include <geomhair/image/gabor.hpp>
#include <geomhair/render/shading.hpp>
#include <geomhair/render/view_rig.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>

#include "grooved_mesh.hpp"
#include "image_test_support.hpp"

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const int size = quick ? 64 : 256;
  image_test::grooved_cylinder shape;
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  shape.build(V, F);
  Eigen::Vector3d lo, hi;
  geomhair::bounding_box(V, lo, hi);
  geomhair::view_rig_params rig;
  rig.views = 1;
  rig.elevations_degrees = {10};
  rig.width = rig.height = size;
  rig.up = Eigen::Vector3d(0, 0, 1);
  rig.front = Eigen::Vector3d(1, 0, 0);
  const auto cam = geomhair::view_rig(lo, hi, rig)[0];
  const auto render = geomhair::render_headlight(V, F, image_test::simple_vertex_normals(V, F), cam);

  // The ratio compares equal threads: the peer (scipy.ndimage convolutions) runs on one thread, so
  // does geomhair for the ratio; geomhair on all threads is printed beside it.
  const int threads = geomhair::thread_count();
  double ours = 1e30, ours_all = 1e30;
  geomhair::edge_response response;
  geomhair::set_thread_count(1);
  for (int r = 0; r < 2; ++r) {
    geomhair::stopwatch watch;
    response = geomhair::detect_gabor(render);
    ours = std::min(ours, watch.seconds());
  }
  geomhair::set_thread_count(threads);
  for (int r = 0; r < 2; ++r) {
    geomhair::stopwatch watch;
    response = geomhair::detect_gabor(render);
    ours_all = std::min(ours_all, watch.seconds());
  }
  std::printf("render %dx%d; geomhair detect_gabor: %.4f s (1 thread), %.4f s (%d threads)\n", size, size, ours,
              ours_all, threads);
  if (!geomhair_test::python_has("numpy scipy skimage")) {
    std::printf("GEOMHAIR_SKIPPED: the peer needs python3 with numpy, scipy and scikit-image\n");
    return 0;
  }
  geomhair_test::temp_dir dir("bench_gabor");
  std::string bytes = "GHFL";
  auto u32 = [&](std::uint32_t v) {
    for (int i = 0; i < 4; ++i) bytes.push_back(char((v >> (8 * i)) & 0xff));
  };
  u32(std::uint32_t(size));
  u32(std::uint32_t(size));
  bytes.append(reinterpret_cast<const char*>(render.data.data()), render.data.size() * sizeof(float));
  geomhair::write_file_atomically(dir / "in.bin", bytes);
  std::string output, command = "'";
  command.append(geomhair_test::python()).append("' '").append(geomhair_test::source_dir());
  command.append("/tests/image/gabor_peer.py' '")
      .append(dir / "in.bin")
      .append("' '")
      .append(dir / "out.bin")
      .append("'");
  if (geomhair_test::run(command, &output) != 0) {
    std::printf("peer failed: %s\n", output.c_str());
    return 1;
  }
  double peer = 0;
  if (std::sscanf(output.c_str() + output.find("seconds"), "seconds %lf", &peer) != 1) return 1;
  const std::string result = geomhair::read_file(dir / "out.bin");
  if (result.size() != 12 + std::size_t(size) * size) return 1;
  // Our angle is pi/2 - theta_i folded into [0, pi); back to the filter index.
  const double pi = 3.14159265358979323846;
  std::size_t same = 0, within_one = 0;
  for (std::size_t i = 0; i < render.pixel_count(); ++i) {
    double theta = 0.5 * pi - double(response.orientation.data[i]);
    if (theta < 0) theta += pi;
    const int ours_index = int(std::lround(theta / pi * 180)) % 180;
    const int theirs = static_cast<unsigned char>(result[12 + i]);
    same += ours_index == theirs;
    const int d = std::abs(ours_index - theirs);
    within_one += std::min(d, 180 - d) <= 1;
  }
  const double n = double(render.pixel_count());
  std::printf(
      "NeuralHaircut's Python Gabor: %.4f s; same filter chosen at %.2f%% of pixels, within one filter at %.2f%%\n",
      peer, 100 * same / n, 100 * within_one / n);
  std::printf("threads: geomhair 1, peer 1 (scipy.ndimage is single-threaded)\n");
  std::printf("gabor_%d: ours=%.6f peer=%.6f ratio=%.3f\n", size, ours, peer, peer / ours);
  return 0;
}
