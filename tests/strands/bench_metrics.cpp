// bench_metrics: precision / recall / F1 / strand consistency of 50k x 100 predicted strands
// against 50k x 100 ground truth (the "under 10 s" target), and the same metrics against a
// peer with hair-gs semantics (scipy cKDTree + the per-point loop of loss/metrics.py) on a
// subset small enough for Python.
//
// Ground truth: a procedural hairstyle; prediction: the same hairstyle displaced by a smooth
// 3D field (up to about 3 mm, 2.5 cm wavelength), as a fair reconstruction would be.
//
// usage: bench_metrics [--quick]

#include <cstdio>
#include <ctime>
#include <string>

#include <geomhair/core/json.hpp>
#include <geomhair/core/stopwatch.hpp>
#include <geomhair/strands/hairstyle.hpp>
#include <geomhair/strands/npy_format.hpp>
#include <geomhair/strands/scan_mesh.hpp>
#include <geomhair/strands/strand_metrics.hpp>

#include "geomhair_test.hpp"
#include "strand_test_support.hpp"

namespace {

geomhair::strand_set displaced(const geomhair::strand_set& s, double amplitude, double wavelength) {
  geomhair::strand_set out = s;
  for (Eigen::Index i = 0; i < s.points.rows(); ++i) {
    const Eigen::Vector3d p = s.points.row(i).transpose();
    for (int k = 0; k < 3; ++k)
      out.points(i, k) += amplitude * geomhair::detail::value_noise(p, wavelength, 100 + std::uint64_t(k));
  }
  return out;
}

double cpu_seconds() { return double(std::clock()) / CLOCKS_PER_SEC; }

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::string(argv[1]) == "--quick";
  const int strands = quick ? 2000 : 50000;
  const int peer_strands = quick ? 150 : 1500;
  const geomhair::head_proxy head;
  const geomhair::ellipsoid_scalp scalp(head);
  geomhair::hairstyle_options o;
  o.style = geomhair::hairstyle::wavy;
  o.strands = strands;
  o.seed = 1;
  geomhair::stopwatch clock;
  const geomhair::strand_set gt = geomhair::generate_hairstyle(head, scalp, o);
  const geomhair::strand_set pred = displaced(gt, 0.003, 0.025);
  std::printf("data: %d x 100 strands, generated in %.1f s\n", strands, clock.lap());

  // The big evaluation (P/R/F1 on every point; strand consistency over the default sample).
  const double cpu0 = cpu_seconds();
  clock.restart();
  const geomhair::strand_metrics m = geomhair::evaluate_strands(pred, gt);
  const double wall = clock.lap(), cpu = cpu_seconds() - cpu0;
  // On a shared machine the wall time depends on the load; cpu / threads is what the
  // evaluation takes on otherwise idle cores.
  std::printf(
      "geomhair %d x 100 vs %d x 100: %.2f s wall, %.2f s cpu on %d threads = %.2f s per thread "
      "(strand consistency over %zu strands)\n",
      strands, strands, wall, cpu, geomhair::thread_count(), cpu / geomhair::thread_count(), m.consistency_strands);
  for (const auto& t : m.thresholds)
    std::printf("  %gmm %gdeg: precision %.4f recall %.4f f1 %.4f consistency %.4f\n", t.threshold.mm,
                t.threshold.degrees, t.precision, t.recall, t.f1, t.strand_consistency);

  // Against the peer on a subset.
  std::vector<std::size_t> subset;
  for (int i = 0; i < peer_strands; ++i)
    subset.push_back(std::size_t(i) * std::size_t(strands) / std::size_t(peer_strands));
  const geomhair::strand_set small_gt = geomhair::select_strands(gt, subset),
                             small_pred = geomhair::select_strands(pred, subset);
  clock.restart();
  geomhair::strand_metrics_options all;
  all.consistency_strands = 0;
  const geomhair::strand_metrics ours = geomhair::evaluate_strands(small_pred, small_gt, all);
  const double ours_seconds = clock.lap();
  if (!strands_test::python_has_modules("numpy scipy")) {
    std::printf("GEOMHAIR_SKIPPED: python peer lacks numpy or scipy\n");
    return 0;
  }
  geomhair_test::temp_dir dir("bench_metrics");
  geomhair::write_npy_strands(dir / "pred.npy", small_pred);
  geomhair::write_npy_strands(dir / "gt.npy", small_gt);
  std::string command;
  command += '\'';
  command += geomhair_test::python();
  command += "' '";
  command += geomhair_test::source_dir();
  command += "/tests/strands/peer_metrics.py' '";
  command += dir / "pred.npy";
  command += "' '";
  command += dir / "gt.npy";
  command += "' " + std::to_string(geomhair::thread_count());
  std::string output;
  if (geomhair_test::run(command, &output) != 0) {
    std::printf("peer failed: %s\n", output.c_str());
    return 1;
  }
  const geomhair::json peer = geomhair::json::parse(output.substr(output.find('{')));
  const double peer_seconds = peer.at("seconds").as_number();
  double worst = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    worst = std::max(worst, std::abs(peer.at("precision")[k].as_number() - ours.thresholds[k].precision));
    worst = std::max(worst, std::abs(peer.at("recall")[k].as_number() - ours.thresholds[k].recall));
    worst =
        std::max(worst, std::abs(peer.at("strand_consistency")[k].as_number() - ours.thresholds[k].strand_consistency));
  }
  std::printf(
      "subset %d x 100 vs %d x 100 with consistency over all strands: geomhair %.3f s, peer %.3f s; largest "
      "difference of any metric %.2e\n",
      peer_strands, peer_strands, ours_seconds, peer_seconds, worst);
  std::printf("threads: geomhair %d, peer %d processes (hair-gs's pool over the eight passes)\n",
              geomhair::thread_count(), int(peer.at("workers").as_number()));
  std::printf("bench_metrics: ours=%.4f peer=%.4f ratio=%.1f\n", ours_seconds, peer_seconds,
              peer_seconds / ours_seconds);
  return worst < 1e-3 ? 0 : 1;
}
