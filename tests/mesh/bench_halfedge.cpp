// bench_halfedge: builds the half-edge structure of a >= 1M-face mesh with geomhair and with
// OpenMesh (and, printed only, CGAL Surface_mesh) in the same run, and reads a 1M-face binary PLY.
//
//   bench_halfedge [--quick] [--repeat N]
//
// The mesh is a torus of 1024 x 512 quads split in two (1,048,576 triangles); --quick uses
// 64 x 32. Times are the best of N runs (default 3). The last line is
//   bench_halfedge: ours=<s> peer=<s> ratio=<peer/ours>
// for the half-edge build with faces in their natural order.

#include <geomhair/core/parallel.hpp>
#include <geomhair/core/random.hpp>
#include <geomhair/core/stopwatch.hpp>
#include <geomhair/mesh/adapters/cgal_surface_mesh.hpp>
#include <geomhair/mesh/adapters/openmesh.hpp>
#include <geomhair/mesh/halfedge_mesh.hpp>
#include <geomhair/mesh/ply_mesh.hpp>
#include <geomhair/mesh/primitives.hpp>

#include <OpenMesh/Core/IO/MeshIO.hh>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>

#include "geomhair_test.hpp"

namespace {

// Best of `repeat` runs; the first (cold: fresh memory) run is printed too.
double best_of(int repeat, const std::function<void()>& work, const char* what) {
  double best = 1e300, first = 0;
  for (int r = 0; r < repeat; ++r) {
    geomhair::stopwatch clock;
    work();
    const double t = clock.seconds();
    if (r == 0) first = t;
    best = std::min(best, t);
  }
  std::printf("  %-44s best %.4f s, first run %.4f s\n", what, best, first);
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  int repeat = 3;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0) {
      quick = true;
    } else if (std::strcmp(argv[i], "--repeat") == 0 && i + 1 < argc) {
      repeat = std::max(1, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr, "usage: bench_halfedge [--quick] [--repeat N]\n");
      return 2;
    }
  }
  const int major = quick ? 64 : 1024, minor = quick ? 32 : 512;
  const geomhair::triangle_mesh torus = geomhair::torus(1.0, 0.35, major, minor);
  std::printf("mesh: torus %d x %d, %lld vertices, %lld faces, threads %d\n", major, minor, (long long)torus.V.rows(),
              (long long)torus.F.rows(), geomhair::thread_count());

  // Half-edge construction from the same arrays. OpenMesh and CGAL build on one thread, so the ratio
  // runs geomhair on one thread too; geomhair on all threads is printed beside it.
  const int threads = geomhair::thread_count();
  std::size_t check = 0;
  const double ours_all = best_of(
      repeat,
      [&] {
        const geomhair::HalfedgeMesh m(torus.V, torus.F);
        check += m.num_halfedges();
      },
      "geomhair HalfedgeMesh, natural order, all threads");
  geomhair::set_thread_count(1);
  const double ours = best_of(
      repeat,
      [&] {
        const geomhair::HalfedgeMesh m(torus.V, torus.F);
        check += m.num_halfedges();
      },
      "geomhair HalfedgeMesh, natural order");
  const double peer = best_of(
      repeat,
      [&] {
        const auto m = geomhair::openmesh_from_arrays(torus.V, torus.F);
        check += m.n_halfedges();
      },
      "OpenMesh add_face, natural order");
  // CGAL's Surface_mesh for comparison (printed only; the ratio line is against OpenMesh).
  const double cgal = best_of(
      repeat,
      [&] {
        const auto m = geomhair::surface_mesh_from_arrays(torus.V, torus.F);
        check += m.number_of_halfedges();
      },
      "CGAL Surface_mesh add_face, natural order");
  std::printf("half-edge build, natural face order: geomhair %.4f s, OpenMesh %.4f s, CGAL Surface_mesh %.4f s\n", ours,
              peer, cgal);

  // The same faces in random order (cache-hostile, like a badly ordered scan).
  Eigen::MatrixXi shuffled = torus.F;
  {
    std::vector<int> order(std::size_t(torus.F.rows()));
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = int(i);
    geomhair::rng random(1);
    random.shuffle(order.begin(), order.end());
    for (std::size_t i = 0; i < order.size(); ++i) shuffled.row(Eigen::Index(i)) = torus.F.row(order[i]);
  }
  const double ours_shuffled = best_of(
      repeat, [&] { check += geomhair::HalfedgeMesh(torus.V, shuffled).num_halfedges(); },
      "geomhair HalfedgeMesh, shuffled");
  const double peer_shuffled = best_of(
      repeat, [&] { check += geomhair::openmesh_from_arrays(torus.V, shuffled).n_halfedges(); },
      "OpenMesh add_face, shuffled");
  std::printf("half-edge build, shuffled face order: geomhair %.4f s, OpenMesh %.4f s\n", ours_shuffled, peer_shuffled);

  // Binary PLY reading (float x y z, list uchar int faces, as scanners and trimesh write).
  geomhair_test::temp_dir dir("bench_halfedge");
  const std::string path = dir / "torus.ply";
  geomhair::write_ply_mesh(path, torus.V, torus.F);
  std::size_t faces_read = 0;
  const double ply_ours = best_of(
      repeat, [&] { faces_read = std::size_t(geomhair::read_ply_mesh(path).F.rows()); }, "geomhair read_ply_mesh");
  const double ply_build = best_of(
      repeat,
      [&] {
        const auto arrays = geomhair::read_ply_mesh(path);
        check += geomhair::HalfedgeMesh(arrays.V, arrays.F).num_halfedges();
      },
      "geomhair read_ply_mesh + HalfedgeMesh");
  const double ply_om = best_of(
      repeat,
      [&] {
        OpenMesh::TriMesh_ArrayKernelT<> m;
        if (!OpenMesh::IO::read_mesh(m, path)) std::fprintf(stderr, "OpenMesh could not read %s\n", path.c_str());
        check += m.n_faces();
      },
      "OpenMesh IO::read_mesh");
  std::printf("binary PLY read (%zu faces): geomhair read_ply_mesh %.4f s, OpenMesh IO::read_mesh %.4f s%s\n",
              faces_read, ply_ours, ply_om,
              quick ? "" : (ply_ours < 0.5 ? "  [target < 0.5 s: met]" : "  [target < 0.5 s: MISSED]"));
  std::printf("binary PLY read + half-edge build: geomhair %.4f s (OpenMesh's read_mesh builds its half-edges too)\n",
              ply_build);
  std::printf("(checksum %zu)\n", check);
  geomhair::set_thread_count(threads);
  std::printf("threads: geomhair 1 (all %d threads: %.4f s), OpenMesh 1, CGAL 1 (both single-threaded)\n", threads,
              ours_all);
  std::printf("bench_halfedge: ours=%.4f peer=%.4f ratio=%.3f\n", ours, peer, peer / ours);
  return 0;
}
