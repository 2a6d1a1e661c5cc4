// 2D orientation benchmark on the grooved test cylinder (grooves along helices of known
// direction): the whole multi-view pipeline (renders, detector, threshold, skeleton, paths,
// lifting, merge) with the default ridge detector against the Gabor bank baseline. Reports the
// lifted points, their median angular error against the true groove direction and the share
// within 10 degrees, per detector; also the research code's lifting (project
// (cos t, sin t, 1) from camera to world onto the tangent plane) on the same 2D paths.
//
//   bench_orient2d [--quick]      (8 views at 384 x 384; --quick: 2 views at 128 x 128)

#include <geomhair/core/stopwatch.hpp>
#include <geomhair/image/gabor.hpp>
#include <geomhair/image/multiview_orientations.hpp>
#include <geomhair/image/ridge_detector.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "grooved_mesh.hpp"

namespace {
const double pi = 3.14159265358979323846;

struct score {
  std::size_t points = 0;
  double median = 0, within10 = 0;
};

score evaluate(const std::vector<Eigen::Vector3d>& P, const std::vector<Eigen::Vector3d>& D,
               const image_test::grooved_cylinder& shape) {
  std::vector<double> e;
  for (std::size_t i = 0; i < P.size(); ++i)
    e.push_back(std::acos(std::min(1.0, std::abs(D[i].normalized().dot(shape.direction(P[i]))))) * 180 / pi);
  std::sort(e.begin(), e.end());
  score s;
  s.points = e.size();
  if (!e.empty()) {
    s.median = e[e.size() / 2];
    s.within10 = double(std::lower_bound(e.begin(), e.end(), 10.0) - e.begin()) / double(e.size());
  }
  return s;
}
}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  image_test::grooved_cylinder shape;
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  shape.build(V, F);
  const Eigen::MatrixXd N = image_test::simple_vertex_normals(V, F);
  geomhair::multiview_params params;
  params.rig.views = quick ? 2 : 8;
  params.rig.elevations_degrees = {-15, 15};
  params.rig.width = params.rig.height = quick ? 128 : 384;
  params.rig.up = Eigen::Vector3d(0, 0, 1);
  params.rig.front = Eigen::Vector3d(1, 0, 0);
  std::printf("grooved cylinder: %lld faces; %d views at %dx%d; %d threads\n", (long long)F.rows(), params.rig.views,
              params.rig.width, params.rig.height, geomhair::thread_count());

  double seconds[2] = {0, 0};
  for (int which = 0; which < 2; ++which) {
    const geomhair::edge_detector detector = which == 0 ? geomhair::ridge_detector() : geomhair::gabor_detector();
    std::vector<Eigen::Vector3d> research_P, research_D;
    double comparison_seconds = 0;  // the research lifting below is not part of the pipeline's time
    geomhair::stopwatch watch;
    const auto points = geomhair::multiview_orientations(
        V, F, N, detector, params, {}, [&](std::size_t, const geomhair::multiview_view& view) {
          // The research code's lifting of the same 2D angles, for comparison.
          geomhair::stopwatch comparison;
          geomhair::headlight_renderer r;
          r.render(V, F, N, view.cam);
          for (int y = 0; y < view.cam.height; ++y)
            for (int x = 0; x < view.cam.width; ++x) {
              const std::size_t i = r.buffers.index(x, y);
              const float theta = view.paths.angle.data[i];
              if (!std::isfinite(theta) || r.buffers.face[i] < 0) continue;
              const Eigen::Vector3d n(r.normals.at_index(i, 0), r.normals.at_index(i, 1), r.normals.at_index(i, 2));
              const Eigen::Vector3d w =
                  view.cam.rotation.transpose() * Eigen::Vector3d(std::cos(theta), std::sin(theta), 1);
              const Eigen::Vector3d t = w - w.dot(n) * n;
              if (t.norm() < 1e-6) continue;
              research_P.push_back(geomhair::surface_point(V, F, r.buffers, x, y));
              research_D.push_back(t);
            }
          comparison_seconds += comparison.seconds();
        });
    seconds[which] = (watch.seconds() - comparison_seconds) / params.rig.views;
    std::vector<Eigen::Vector3d> P, D;
    for (Eigen::Index i = 0; i < Eigen::Index(points.size()); ++i) {
      P.push_back(points.positions.row(i).transpose());
      D.push_back(points.directions.row(i).transpose());
    }
    const score s = evaluate(P, D, shape), r = evaluate(research_P, research_D, shape);
    std::printf(
        "%s: %.3f s per view; %zu merged points, median angular error %.2f deg, %.1f%% within 10 deg; "
        "research lifting of the same paths (unmerged, %zu pixels): median %.2f deg, %.1f%% within 10 deg\n",
        which == 0 ? "ridge (default)" : "gabor (baseline)", seconds[which], s.points, s.median, 100 * s.within10,
        r.points, r.median, 100 * r.within10);
  }
  std::printf("orient2d_grooved_%s: ours=%.6f peer=%.6f ratio=%.3f\n", quick ? "quick" : "8x384", seconds[0],
              seconds[1], seconds[1] / seconds[0]);
  return 0;
}
