// bench_crest: geomhair's crest lines against CGAL's Ridges_3 (Monge_via_jet_fitting, d = 3,
// m = 3, and Ridge_approximation with Ridge_order_3, as in CGAL's Ridges_3 example) on the same
// meshes in the same run: a >= 200k-vertex ellipsoid with analytic truth (strength 2 pi a b / c²
// of the crest on the z = 0 ellipse), and the CGAL data meshes of libcgal-demo. Then geomhair's
// scaling table (62k, 250k, 1M vertices).
//
// Both sides get their mesh structure built before the clock starts (HalfedgeMesh, Surface_mesh)
// and time everything from there to the traced lines: geomhair's flat arrays, fits and tracing;
// CGAL's ring gathering, fits, normals for orientation, and ridge approximation. CGAL runs on one
// thread; geomhair is timed on one thread (the ratio) and on all threads.
//
// Usage: bench_crest [--quick]   (--quick: tiny meshes, a few seconds)

#include <CGAL/Monge_via_jet_fitting.h>
#include <CGAL/Ridges.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <geomhair/core/parallel.hpp>
#include <geomhair/core/stopwatch.hpp>
#include <geomhair/crest/crest_lines.hpp>
#include <geomhair/mesh/halfedge_mesh.hpp>
#include <geomhair/mesh/read_mesh.hpp>

#include "../geometry/test_meshes.hpp"

namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Point_3 = Kernel::Point_3;
using Vector_3 = Kernel::Vector_3;
using Surface = CGAL::Surface_mesh<Point_3>;
using vertex_descriptor = boost::graph_traits<Surface>::vertex_descriptor;
using face_descriptor = boost::graph_traits<Surface>::face_descriptor;
using Monge_fitting = CGAL::Monge_via_jet_fitting<Kernel>;
using FT_map = Surface::Property_map<vertex_descriptor, double>;
using Vector_map = Surface::Property_map<vertex_descriptor, Vector_3>;
using Ridge_approximation = CGAL::Ridge_approximation<Surface, FT_map, Vector_map>;
using Ridge_line = CGAL::Ridge_line<Surface>;

double cpu_seconds() { return double(std::clock()) / CLOCKS_PER_SEC; }

struct run_result {
  double seconds = 0;                   // wall
  double cpu = 0;                       // process CPU time
  double strongest = 0;                 // strength of the strongest line
  double max_abs_z = 0;                 // its largest distance from the z = 0 plane
  std::size_t lines = 0;                // lines reported
  std::vector<Eigen::Vector3d> points;  // the strongest line
};

Surface to_surface(const geomhair_test::VF& m) {
  Surface s;
  std::vector<Surface::Vertex_index> v;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) v.push_back(s.add_vertex(Point_3(m.V(i, 0), m.V(i, 1), m.V(i, 2))));
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    if (s.add_face(v[std::size_t(m.F(f, 0))], v[std::size_t(m.F(f, 1))], v[std::size_t(m.F(f, 2))]) ==
        Surface::null_face())
      throw std::runtime_error("CGAL rejected face " + std::to_string(f));
  return s;
}

// CGAL's pipeline as in its Ridges_3 example: enough rings for the 10 coefficients of the cubic
// jet (T_PolyhedralSurf_rings::collect_enough_rings with 10 points), the fit, the Monge form
// made to agree with the average face normal, then the crest ridges.
run_result run_cgal(const Surface& mesh) {
  Surface P = mesh;  // property maps are added to a copy, outside the clock
  FT_map k1 = P.add_property_map<vertex_descriptor, double>("v:k1", 0).first;
  FT_map k2 = P.add_property_map<vertex_descriptor, double>("v:k2", 0).first;
  FT_map b0 = P.add_property_map<vertex_descriptor, double>("v:b0", 0).first;
  FT_map b3 = P.add_property_map<vertex_descriptor, double>("v:b3", 0).first;
  FT_map P1 = P.add_property_map<vertex_descriptor, double>("v:P1", 0).first;
  FT_map P2 = P.add_property_map<vertex_descriptor, double>("v:P2", 0).first;
  Vector_map d1 = P.add_property_map<vertex_descriptor, Vector_3>("v:d1", Vector_3(0, 0, 0)).first;
  Vector_map d2 = P.add_property_map<vertex_descriptor, Vector_3>("v:d2", Vector_3(0, 0, 0)).first;
  auto face_normal = P.add_property_map<face_descriptor, Vector_3>("f:n", Vector_3(0, 0, 0)).first;

  geomhair::stopwatch clock;
  const double cpu0 = cpu_seconds();
  for (face_descriptor f : faces(P)) {
    auto h = halfedge(f, P);
    const Point_3 p = P.point(target(h, P)), q = P.point(target(next(h, P), P)),
                  r = P.point(target(next(next(h, P), P), P));
    Vector_3 n = CGAL::cross_product(q - p, r - p);
    face_normal[f] = n / std::sqrt(n.squared_length());
  }
  const std::size_t nv = num_vertices(P);
  std::vector<int> ring_index(nv, -1);
  std::vector<vertex_descriptor> gathered, current, next_ring;
  std::vector<Point_3> points;
  for (vertex_descriptor v : vertices(P)) {
    // collect_enough_rings(v, 10): whole rings until at least 10 vertices.
    gathered.assign(1, v);
    current.assign(1, v);
    ring_index[v.idx()] = 0;
    for (int ring = 1; gathered.size() < 10 && !current.empty(); ++ring) {
      next_ring.clear();
      for (vertex_descriptor c : current)
        for (auto h : CGAL::halfedges_around_target(c, P)) {
          const vertex_descriptor w = source(h, P);
          if (ring_index[w.idx()] != -1) continue;
          ring_index[w.idx()] = ring;
          next_ring.push_back(w);
          gathered.push_back(w);
        }
      current.swap(next_ring);
    }
    for (vertex_descriptor w : gathered) ring_index[w.idx()] = -1;
    if (gathered.size() < 10) continue;  // too small a component for a cubic
    points.clear();
    for (vertex_descriptor w : gathered) points.push_back(P.point(w));
    Monge_fitting fitting;
    Monge_fitting::Monge_form monge = fitting(points.begin(), points.end(), 3, 3);
    Vector_3 normal(0, 0, 0);
    for (face_descriptor f : CGAL::faces_around_target(halfedge(v, P), P))
      if (f != Surface::null_face()) normal = normal + face_normal[f];
    normal = normal / std::sqrt(normal.squared_length());
    monge.comply_wrt_given_normal(normal);
    d1[v] = monge.maximal_principal_direction();
    d2[v] = monge.minimal_principal_direction();
    k1[v] = monge.coefficients()[0];
    k2[v] = monge.coefficients()[1];
    b0[v] = monge.coefficients()[2];
    b3[v] = monge.coefficients()[5];
  }
  Ridge_approximation approximation(P, k1, k2, b0, b3, d1, d2, P1, P2);
  std::vector<Ridge_line*> lines;
  approximation.compute_crest_ridges(std::back_inserter(lines), CGAL::Ridge_order_3);
  run_result r;
  r.seconds = clock.seconds();
  r.cpu = cpu_seconds() - cpu0;
  r.lines = lines.size();
  const Ridge_line* best = nullptr;
  // CGAL measures heights along the given normal, so with outward normals a convex crest is a
  // MIN_CREST_RIDGE (k_min most negative); take the strongest crest of either type.
  for (const Ridge_line* line : lines)
    if (!best || std::abs(line->strength()) > std::abs(best->strength())) best = line;
  if (best) {
    r.strongest = std::abs(best->strength());
    for (const auto& [h, w] : *best->line()) {
      const Point_3 p = P.point(source(h, P)), q = P.point(target(h, P));
      r.points.emplace_back(w * p.x() + (1 - w) * q.x(), w * p.y() + (1 - w) * q.y(), w * p.z() + (1 - w) * q.z());
      r.max_abs_z = std::max(r.max_abs_z, std::abs(r.points.back().z()));
    }
  }
  for (Ridge_line* line : lines) delete line;
  return r;
}

run_result run_geomhair(const geomhair::HalfedgeMesh& mesh, int threads, bool auto_scale = true) {
  const int previous = geomhair::thread_count();
  geomhair::set_thread_count(threads);
  geomhair::crest_params params;
  params.auto_scale = auto_scale;
  geomhair::stopwatch clock;
  const double cpu0 = cpu_seconds();
  const auto result = geomhair::crest_lines(mesh, params);
  run_result r;
  r.seconds = clock.seconds();
  r.cpu = cpu_seconds() - cpu0;
  geomhair::set_thread_count(previous);
  r.lines = result.lines.size();
  if (!result.lines.empty()) {  // strongest first
    const auto& line = result.lines.front();
    r.strongest = line.strength;
    r.points = line.points;
    for (const auto& p : line.points) r.max_abs_z = std::max(r.max_abs_z, std::abs(p.z()));
  }
  return r;
}

void print_row(const char* mesh, std::size_t vertices, const char* who, const run_result& r, double truth,
               double diagonal) {
  std::printf("  %-26s %7zu  %-15s %7.3f s wall %8.3f s cpu  lines %5zu  strongest %9.4f", mesh, vertices, who,
              r.seconds, r.cpu, r.lines, r.strongest);
  if (truth > 0 && diagonal > 0)
    std::printf("  error %.4f%%  max|z|/D %.6f", 100 * std::abs(r.strongest / truth - 1), r.max_abs_z / diagonal);
  else if (truth > 0) std::printf("  error %.4f%%", 100 * std::abs(r.strongest / truth - 1));
  std::printf("\n");
}

// CGAL's data meshes, from the libcgal-demo tarball (extracted once next to the benchmark).
std::vector<std::string> cgal_data_meshes(bool quick) {
  const std::string tarball = "/usr/share/doc/libcgal-demo/data.tar.gz";
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "geomhair_bench_crest_data";
  std::vector<std::string> names = {"ellipsoid.off", "poly2x^2+y^2-0.062500.off"};
  if (!quick)
    for (const char* n : {"fandisk.off", "elephant.off", "bunny00.off", "anchor_dense.off", "dragknob.off"})
      names.push_back(n);
  std::vector<std::string> found;
  if (!std::filesystem::exists(tarball)) return found;
  std::filesystem::create_directories(dir);
  for (const auto& n : names) {
    const auto path = dir / "data" / "meshes" / n;
    if (!std::filesystem::exists(path)) {
      const std::string cmd = "tar xzf " + tarball + " -C '" + dir.string() + "' 'data/meshes/" + n + "' 2>/dev/null";
      if (std::system(cmd.c_str()) != 0) continue;
    }
    if (std::filesystem::exists(path)) found.push_back(path.string());
  }
  return found;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--quick") quick = true;
    else {
      std::fprintf(stderr, "usage: bench_crest [--quick]\n");
      return 2;
    }
  }
  const int all_threads = geomhair::thread_count();
  std::printf("bench_crest: geomhair crest_lines vs CGAL Ridges_3 (Monge_via_jet_fitting d=3 m=3, Ridge_order_3)\n");
  std::printf("threads: geomhair 1 and %d, CGAL 1\n\n", all_threads);

  // 1. The ellipsoid with analytic truth.
  const double a = 1.0, b = 0.7, c = 0.4, truth = 2 * M_PI * a * b / (c * c);
  const int frequency = quick ? 20 : 150;  // 10 n² + 2 vertices: 4 002 or 225 002
  const auto ellipsoid = geomhair_test::geodesic_ellipsoid(a, b, c, frequency);
  const double diagonal = geomhair_test::diagonal(ellipsoid);
  const geomhair::HalfedgeMesh mesh(ellipsoid.V, ellipsoid.F);
  const Surface surface = to_surface(ellipsoid);
  std::printf("ellipsoid a=%g b=%g c=%g, %ld vertices, truth strength %.4f\n", a, b, c, long(ellipsoid.V.rows()),
              truth);
  const run_result ours1 = run_geomhair(mesh, 1);
  const run_result oursN = run_geomhair(mesh, all_threads);
  const run_result cgal = run_cgal(surface);
  print_row("ellipsoid", std::size_t(ellipsoid.V.rows()), "geomhair 1t", ours1, truth, diagonal);
  print_row("ellipsoid", std::size_t(ellipsoid.V.rows()), "geomhair", oursN, truth, diagonal);
  print_row("ellipsoid", std::size_t(ellipsoid.V.rows()), "CGAL", cgal, truth, diagonal);
  std::printf("  time ratio CGAL/geomhair: %.1fx on one thread, %.1fx with %d threads\n\n",
              cgal.seconds / ours1.seconds, cgal.seconds / oursN.seconds, all_threads);

  // 2. CGAL's data meshes.
  const auto files = cgal_data_meshes(quick);
  if (files.empty()) std::printf("CGAL data meshes: not found (/usr/share/doc/libcgal-demo/data.tar.gz)\n");
  else std::printf("CGAL data meshes (libcgal-demo):\n");
  double ours_total = 0, cgal_total = 0;
  for (const auto& file : files) {
    const auto arrays = geomhair::read_mesh(file);
    geomhair_test::VF m{arrays.V, arrays.F};
    const geomhair::HalfedgeMesh h(m.V, m.F);
    geomhair_test::VF clean{h.V(), h.F()};  // CGAL gets the same repaired mesh
    Surface s;
    try {
      s = to_surface(clean);
    } catch (const std::exception& e) {
      std::printf("  %s: CGAL cannot take it (%s), skipped\n", file.c_str(), e.what());
      continue;
    }
    const std::string name = std::filesystem::path(file).filename().string();
    const run_result fixed = run_geomhair(h, 1, false);
    const run_result o1 = run_geomhair(h, 1);
    const run_result on = run_geomhair(h, all_threads);
    const run_result cg = run_cgal(s);
    // The patch z = 2x² + y² of [-1, 1]²: its crest on x = 0 has k = 4 / sqrt(1 + 4y²) and
    // ds = sqrt(1 + 4y²) dy, so a line covering [y0, y1] has strength 4 (y1 - y0).
    auto truth_of = [&](const run_result& r) {
      if (name.rfind("poly2x", 0) != 0 || r.points.empty()) return 0.0;
      double lo = r.points[0].y(), hi = lo;
      for (const auto& p : r.points) {
        lo = std::min(lo, p.y());
        hi = std::max(hi, p.y());
      }
      return 4 * (hi - lo);
    };
    print_row(name.c_str(), h.num_vertices(), "geomhair 2r 1t", fixed, truth_of(fixed), 0);
    print_row(name.c_str(), h.num_vertices(), "geomhair 1t", o1, truth_of(o1), 0);
    print_row(name.c_str(), h.num_vertices(), "geomhair", on, truth_of(on), 0);
    print_row(name.c_str(), h.num_vertices(), "CGAL", cg, truth_of(cg), 0);
    ours_total += fixed.seconds;
    cgal_total += cg.seconds;
  }
  if (!files.empty())
    std::printf(
        "  data meshes in all, same 2-ring neighbourhoods (geomhair 2r = --fixed-scale, 1 thread): geomhair %.3f s, "
        "CGAL %.3f s, ratio %.1fx\n  (geomhair 1t / geomhair: default noise-adaptive scale, one / all threads; "
        "geomhair filters its lines, CGAL reports all)\n\n",
        ours_total, cgal_total, cgal_total / ours_total);

  // 3. Scaling of geomhair (all threads).
  std::printf("geomhair scaling (all %d threads; wall and CPU seconds, microseconds of CPU per vertex):\n",
              all_threads);
  const std::vector<int> frequencies = quick ? std::vector<int>{10, 20} : std::vector<int>{79, 158, 316};
  for (int n : frequencies) {
    const auto e = geomhair_test::geodesic_ellipsoid(a, b, c, n);
    const geomhair::HalfedgeMesh h(e.V, e.F);
    const run_result r = run_geomhair(h, all_threads);
    std::printf("  %8ld vertices  %7.3f s wall  %7.3f s cpu  %6.2f us/vertex  strength error %6.3f%%\n",
                long(e.V.rows()), r.seconds, r.cpu, 1e6 * r.cpu / double(e.V.rows()),
                100 * std::abs(r.strongest / truth - 1));
  }
  std::printf("\n");
  std::printf("bench_crest: ours=%.4f peer=%.4f ratio=%.2f\n", ours1.seconds, cgal.seconds,
              cgal.seconds / ours1.seconds);
  return 0;
}
