// bench_samplers: Heun sampling (k-diffusion's sample_heun, 2·steps − 1 denoiser calls) of N points
// from a 2-D mixture of eight Gaussians with its exact denoiser: geomhair (double) against the same
// algorithm in torch float64 (tests/diffusion/bench_samplers_peer.py), on the same threads.
// Prints both best-of-R wall times and the ratio line.

#include "geomhair_test.hpp"

#include <geomhair/core/parallel.hpp>
#include <geomhair/core/stopwatch.hpp>
#include <geomhair/diffusion.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const int n = quick ? 2000 : 50000, steps = quick ? 10 : 40, repeats = quick ? 1 : 3;
  const int threads = geomhair::thread_count();

  geomhair::gaussian_mixture g;
  g.means.resize(8, 2);
  g.stddevs = Eigen::VectorXd::Constant(8, 0.2);
  g.weights.resize(8);
  for (int k = 0; k < 8; ++k) {
    const double a = 2 * 3.14159265358979323846 * k / 8;
    g.means.row(k) << 2 * std::cos(a), 2 * std::sin(a);
    g.weights[k] = (1.0 + k) / 36.0;
  }
  // The mixture denoiser is row-wise; run it over row blocks in parallel, as torch does.
  const geomhair::denoiser_function<double> model = [&g](const geomhair::diffusion_batch_view<double>& x,
                                                         const geomhair::diffusion_vector_view<double>& sigma,
                                                         const geomhair::diffusion_batch_view<double>&) {
    geomhair::diffusion_batch<double> out(x.rows(), x.cols());
    const Eigen::Index block = 1024, blocks = (x.rows() + block - 1) / block;
    geomhair::parallel_for(std::size_t(0), std::size_t(blocks), [&](std::size_t b) {
      const Eigen::Index first = Eigen::Index(b) * block, count = std::min(block, x.rows() - first);
      out.middleRows(first, count) =
          geomhair::gaussian_mixture_denoise<double>(g, x.middleRows(first, count), sigma.segment(first, count));
    });
    return out;
  };
  const std::vector<double> sigmas = geomhair::karras_sigmas(steps, 0.002, 80.0);
  geomhair::rng random(0);
  geomhair::diffusion_batch<double> x0(n, 2);
  for (Eigen::Index i = 0; i < x0.size(); ++i) x0.data()[i] = 80 * random.normal();

  double ours = 1e300, check = 0;
  for (int r = 0; r < repeats; ++r) {
    geomhair::diffusion_batch<double> x = x0;
    geomhair::stopwatch watch;
    geomhair::sample_heun(model, x, sigmas, random);
    ours = std::fmin(ours, watch.seconds());
    check = x.cwiseAbs().mean();
  }
  std::printf("geomhair: sample_heun, %d points, %d steps (%d denoiser calls), %d threads: %.4f s (mean |x| %.4f)\n", n,
              steps, 2 * steps - 1, threads, ours, check);

  if (!geomhair_test::python_has("torch")) {
    std::printf("GEOMHAIR_SKIPPED: python peer lacks torch\n");
    return 0;
  }
  std::string out;
  std::ostringstream cmd;
  cmd << "'" << geomhair_test::python() << "' '" << geomhair_test::source_dir()
      << "/tests/diffusion/bench_samplers_peer.py' " << n << " " << steps << " " << threads << " " << repeats;
  if (geomhair_test::run(cmd.str(), &out) != 0) {
    std::printf("peer failed: %s\n", out.c_str());
    return 1;
  }
  double peer = 0, peer_check = 0;
  std::istringstream(out) >> peer >> peer_check;
  std::printf("torch:    sample_heun, same workload, float64: %.4f s (mean |x| %.4f)\n", peer, peer_check);
  std::printf("bench_samplers: ours=%.4f peer=%.4f ratio=%.3f\n", ours, peer, peer / ours);
  return 0;
}
