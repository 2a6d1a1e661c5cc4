// bench_aabb: closest-point queries on a 1M-face mesh with geomhair::aabb_tree and with CGAL's
// AABB_tree (AABB_face_graph_triangle_primitive over a Surface_mesh) in the same run.
//
//   bench_aabb [--quick] [--repeat N]
//
// Mesh: torus of 1024 x 512 quads split in two (1,048,576 triangles); queries: 1M points near the
// surface (area-weighted samples moved by a normal offset of sigma 0.02, the tube radius being
// 0.35), as the volume loss asks for them. --quick: 64 x 32 and 20k queries. Both libraries run
// the queries on one thread for the ratio; geomhair on all threads is printed too. Query order:
// geomhair visits queries in Morton order internally; so that CGAL gets the same spatial coherence,
// both sides are given the queries already sorted in Morton order (CGAL on the unsorted queries
// is printed too). Last line:
//   bench_aabb: ours=<s> peer=<s> ratio=<peer/ours>   (one-thread query time)

#include <geomhair/core/parallel.hpp>
#include <geomhair/core/random.hpp>
#include <geomhair/core/stopwatch.hpp>
#include <geomhair/mesh/aabb_tree.hpp>
#include <geomhair/mesh/adapters/cgal_surface_mesh.hpp>
#include <geomhair/mesh/primitives.hpp>
#include <geomhair/mesh/sample_surface.hpp>

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <functional>
#include <utility>
#include <vector>

namespace {

using kernel = CGAL::Simple_cartesian<double>;
using primitive = CGAL::AABB_face_graph_triangle_primitive<geomhair::cgal_surface_mesh>;
using cgal_tree = CGAL::AABB_tree<CGAL::AABB_traits<kernel, primitive>>;

double best_of(int repeat, const std::function<void()>& work, const char* what) {
  double best = 1e300;
  for (int r = 0; r < repeat; ++r) {
    geomhair::stopwatch clock;
    work();
    best = std::min(best, clock.seconds());
  }
  std::printf("  %-48s %.4f s\n", what, best);
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  int repeat = 2;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0) {
      quick = true;
    } else if (std::strcmp(argv[i], "--repeat") == 0 && i + 1 < argc) {
      repeat = std::max(1, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr, "usage: bench_aabb [--quick] [--repeat N]\n");
      return 2;
    }
  }
  const int major = quick ? 64 : 1024, minor = quick ? 32 : 512;
  const std::size_t count = quick ? 20000 : 1000000;
  const geomhair::triangle_mesh torus = geomhair::torus(1.0, 0.35, major, minor);
  const geomhair::surface_samples samples = geomhair::sample_surface(torus.V, torus.F, count, 7);
  Eigen::MatrixXd Q = samples.positions, unsorted_queries;
  geomhair::rng random(8);
  for (Eigen::Index i = 0; i < Q.rows(); ++i) Q.row(i) += 0.02 * random.normal() * samples.normals.row(i);
  {
    // Morton order of the queries (10 bits per axis over their bounding box), given to both sides.
    const Eigen::RowVector3d lo = Q.colwise().minCoeff(), extent = Q.colwise().maxCoeff() - lo;
    std::vector<std::pair<std::uint64_t, Eigen::Index>> order(std::size_t(Q.rows()));
    for (Eigen::Index i = 0; i < Q.rows(); ++i) {
      std::uint64_t code = 0;
      for (int k = 0; k < 3; ++k) {
        const double x = extent[k] > 0 ? (Q(i, k) - lo[k]) / extent[k] * 1023.0 : 0.0;
        const std::uint64_t cell = std::uint64_t(std::clamp(x, 0.0, 1023.0));
        for (int b = 0; b < 10; ++b) code |= ((cell >> b) & 1u) << (3 * b + k);
      }
      order[std::size_t(i)] = {code, i};
    }
    std::sort(order.begin(), order.end());
    Eigen::MatrixXd sorted(Q.rows(), 3);
    for (std::size_t i = 0; i < order.size(); ++i) sorted.row(Eigen::Index(i)) = Q.row(order[i].second);
    unsorted_queries = Q;
    Q = sorted;
  }
  const int threads = geomhair::thread_count();
  std::printf("mesh: torus %d x %d, %lld faces; %zu queries near the surface; %d threads available\n", major, minor,
              (long long)torus.F.rows(), count, threads);

  geomhair::aabb_tree ours;
  const double build_ours = best_of(
      repeat, [&] { ours = geomhair::aabb_tree(torus.V, torus.F); }, "geomhair aabb_tree build");
  const geomhair::cgal_surface_mesh sm = geomhair::surface_mesh_from_arrays(torus.V, torus.F);
  std::unique_ptr<cgal_tree> peer_tree;
  const double build_peer = best_of(
      repeat,
      [&] {
        peer_tree = std::make_unique<cgal_tree>(faces(sm).first, faces(sm).second, sm);
        peer_tree->build();
        peer_tree->accelerate_distance_queries();
      },
      "CGAL AABB_tree build + accelerate_distance_queries");

  Eigen::VectorXd D_ours, D_peer(Q.rows());
  geomhair::set_thread_count(1);
  const double query_ours = best_of(
      repeat, [&] { ours.unsigned_distances(Q, D_ours); }, "geomhair unsigned_distances, 1 thread");
  geomhair::set_thread_count(threads);
  const double query_ours_mt = best_of(
      repeat, [&] { ours.unsigned_distances(Q, D_ours); }, "geomhair unsigned_distances, all threads");
  const double query_peer = best_of(
      repeat,
      [&] {
        for (Eigen::Index i = 0; i < Q.rows(); ++i)
          D_peer[i] = std::sqrt(peer_tree->squared_distance(kernel::Point_3(Q(i, 0), Q(i, 1), Q(i, 2))));
      },
      "CGAL squared_distance, 1 thread");
  Eigen::VectorXd D_unsorted(unsorted_queries.rows());
  const double query_peer_unsorted = best_of(
      repeat,
      [&] {
        for (Eigen::Index i = 0; i < unsorted_queries.rows(); ++i)
          D_unsorted[i] = std::sqrt(peer_tree->squared_distance(
              kernel::Point_3(unsorted_queries(i, 0), unsorted_queries(i, 1), unsorted_queries(i, 2))));
      },
      "CGAL squared_distance, 1 thread, unsorted queries");
  std::printf("both sides: queries in Morton order, 1 thread for the ratio (CGAL on unsorted queries: %.4f s)\n",
              query_peer_unsorted);
  const double disagreement = (D_ours - D_peer).cwiseAbs().maxCoeff();
  std::printf(
      "build: geomhair %.4f s, CGAL %.4f s; queries: geomhair %.4f s (1 thread), %.4f s (%d threads), CGAL %.4f s\n",
      build_ours, build_peer, query_ours, query_ours_mt, threads, query_peer);
  std::printf("%.3f us per query (geomhair, 1 thread); largest distance difference to CGAL %.3g\n",
              1e6 * query_ours / double(count), disagreement);
  if (!(disagreement < 1e-9)) {
    std::printf("bench_aabb: distances disagree with CGAL\n");
    return 1;
  }
  std::printf("bench_aabb: ours=%.4f peer=%.4f ratio=%.3f\n", query_ours, query_peer, query_peer / query_ours);
  return 0;
}
