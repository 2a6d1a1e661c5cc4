// Render benchmark: head-light render (rasterize + normals + shading) of a ~1M-face mesh at
// 1024 x 1024, per view, against a textbook serial rasterizer (floating-point barycentric
// test over each face's bounding box, z-buffer compare) run on the same mesh and views.
// Target: under 0.3 s per view. Reports wall and CPU time per view; the ratio line compares the
// CPU time (work done, not the wait for a core on a shared machine).
//
//   bench_render [--quick] [--threads N]      (--quick: ~100K faces at 256 x 256)

#include <geomhair/core/stopwatch.hpp>
#include <geomhair/render/rasterize.hpp>
#include <geomhair/render/shading.hpp>
#include <geomhair/render/view_rig.hpp>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <limits>
#include <vector>

#include "render_test_meshes.hpp"

namespace {

// The textbook approach, for comparison: per face, floating-point edge functions over the
// face's pixel bounding box, depth interpolated with the screen weights, compare-and-store.
std::size_t textbook_raster(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const geomhair::camera& cam,
                            std::vector<float>& depth, std::vector<int>& face) {
  const int W = cam.width, H = cam.height;
  depth.assign(std::size_t(W) * H, std::numeric_limits<float>::infinity());
  face.assign(std::size_t(W) * H, -1);
  std::vector<Eigen::Vector3d> p(std::size_t(V.rows()));
  for (Eigen::Index i = 0; i < V.rows(); ++i) p[std::size_t(i)] = cam.project(V.row(i).transpose());
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d &a = p[std::size_t(F(f, 0))], &b = p[std::size_t(F(f, 1))], &c = p[std::size_t(F(f, 2))];
    if (a.z() <= 0 || b.z() <= 0 || c.z() <= 0) continue;
    const double area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    if (area == 0) continue;
    const int x0 = std::max(0, int(std::floor(std::min({a.x(), b.x(), c.x()})))),
              x1 = std::min(W - 1, int(std::ceil(std::max({a.x(), b.x(), c.x()})))),
              y0 = std::max(0, int(std::floor(std::min({a.y(), b.y(), c.y()})))),
              y1 = std::min(H - 1, int(std::ceil(std::max({a.y(), b.y(), c.y()}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double w0 = ((b.x() - px) * (c.y() - py) - (b.y() - py) * (c.x() - px)) / area;
        const double w1 = ((c.x() - px) * (a.y() - py) - (c.y() - py) * (a.x() - px)) / area;
        const double w2 = 1 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const float z = float(w0 * a.z() + w1 * b.z() + w2 * c.z());
        const std::size_t i = std::size_t(y) * W + x;
        if (z < depth[i]) {
          depth[i] = z;
          face[i] = int(f);
        }
      }
  }
  std::size_t covered = 0;
  for (int f : face) covered += f >= 0;
  return covered;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0) quick = true;
    if (std::strcmp(argv[i], "--threads") == 0 && i + 1 < argc) geomhair::set_thread_count(std::atoi(argv[++i]));
  }
  const int rings = quick ? 224 : 708, segments = quick ? 224 : 708, size = quick ? 256 : 1024, views = quick ? 2 : 6;
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  render_test::uv_sphere({0, 0, 0}, 1, rings, segments, V, F);
  // Bumps so the picture is not a plain sphere (and faces vary in size on screen).
  for (Eigen::Index i = 0; i < V.rows(); ++i) V.row(i) *= 1 + 0.05 * std::sin(40 * V(i, 0)) * std::sin(30 * V(i, 1));
  const Eigen::MatrixXd N = render_test::sphere_normals(V, Eigen::Vector3d::Zero());
  Eigen::Vector3d lo, hi;
  geomhair::bounding_box(V, lo, hi);
  geomhair::view_rig_params rig;
  rig.views = views;
  rig.width = rig.height = size;
  const auto cams = geomhair::view_rig(lo, hi, rig);
  std::printf("mesh: %lld vertices, %lld faces; %d views at %dx%d; %d threads\n", (long long)V.rows(),
              (long long)F.rows(), views, size, size, geomhair::thread_count());

  // One renderer for all views, as a multi-view pipeline uses it: only the first view
  // allocates its buffers (on this machine page faults cost about 10 ms per MB), so the first
  // view is reported apart and the figure is the mean over the other views.
  geomhair::headlight_renderer renderer;
  // CPU time (all threads) is measured too: on a shared machine wall time mostly measures the
  // wait for a core, CPU time measures the work.
  double ours_total = 0, peer_total = 0, first = 0, ours_cpu = 0, peer_cpu = 0;
  for (std::size_t k = 0; k < cams.size(); ++k) {
    const std::clock_t cpu_start = std::clock();
    geomhair::stopwatch watch;
    const auto& img = renderer.render(V, F, N, cams[k]);
    const geomhair::raster_buffers& buf = renderer.buffers;
    const double ours = watch.seconds();
    const std::clock_t cpu_middle = std::clock();
    geomhair::stopwatch peer_watch;
    std::vector<float> depth;
    std::vector<int> face;
    const std::size_t peer_covered = textbook_raster(V, F, cams[k], depth, face);
    const double peer = peer_watch.seconds();
    const std::clock_t cpu_end = std::clock();
    if (k == 0) {
      first = ours;
    } else {
      ours_total += ours;
      peer_total += peer;
      ours_cpu += double(cpu_middle - cpu_start) / CLOCKS_PER_SEC;
      peer_cpu += double(cpu_end - cpu_middle) / CLOCKS_PER_SEC;
    }
    std::printf(
        "view %zu: head-light render %.4f s (%zu pixels covered, mean %.3f); textbook raster %.4f s (%zu)\n", k, ours,
        buf.covered_count(),
        [&] {
          double s = 0;
          for (float v : img.data) s += v;
          return s / double(img.data.size());
        }(),
        peer, peer_covered);
  }
  const double later = double(cams.size() - 1);
  const double ours = ours_total / later, peer = peer_total / later;
  ours_cpu /= later;
  peer_cpu /= later;
  std::printf(
      "first view (allocating buffers) %.4f s; per later view: ours %.4f s wall (target < 0.3 s at 1M faces, "
      "1024^2), textbook %.4f s wall; wall-time ratio %.3f\n",
      first, ours, peer, peer / ours);
  std::printf("CPU per later view: ours %.4f s over %d threads, textbook %.4f s (serial)\n", ours_cpu,
              geomhair::thread_count(), peer_cpu);
  std::printf("render_headlight_%s_cpu: ours=%.6f peer=%.6f ratio=%.3f\n", quick ? "quick" : "1M_1024", ours_cpu,
              peer_cpu, peer_cpu / ours_cpu);
  return 0;
}
