// bench_nn: geomhair's neural engine against PyTorch 1.13 on the same thread count, in the same run.
//  1. forward + backward (MSE loss) of the conditional U-Net on 32×32×64 maps, batch 8
//     (channels 64/128, two residual blocks per level, attention at 16×16, FiLM + cross-attention);
//  2. forward (inference) of TEED at 512×512.
// Prints median times (after two warm-up runs), the peak memory each workload adds (VmHWM after
// /proc/self/clear_refs, minus the resident size before the first run, with the model and inputs
// already built; PyTorch runs each workload in its own process), and the ratio line.
//
// usage: bench_nn [--quick] [--threads T] [--reps R]
#include <geomhair/core/stopwatch.hpp>
#include <geomhair/nn.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "geomhair_test.hpp"

namespace nn = geomhair::nn;

namespace {
long status_kb(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::string k = std::string(key) + ":";
  while (std::getline(in, line))
    if (line.rfind(k, 0) == 0) return std::atol(line.c_str() + k.size());
  return 0;
}
void reset_peak() {
  std::ofstream f("/proc/self/clear_refs");
  f << "5";
}
template <class F>
double timed(F&& f, int reps) {
  for (int i = 0; i < 2; ++i) f();
  std::vector<double> t;
  for (int i = 0; i < reps; ++i) {
    geomhair::stopwatch w;
    f();
    t.push_back(w.seconds());
  }
  std::sort(t.begin(), t.end());
  return t.size() % 2 ? t[t.size() / 2] : 0.5 * (t[t.size() / 2 - 1] + t[t.size() / 2]);
}
nn::tensor randn(const nn::tensor_shape& s, std::uint64_t seed, double scale = 1.0) {
  nn::tensor t(s);
  geomhair::rng g(seed);
  for (float& v : t) v = static_cast<float>(g.normal() * scale);
  return t;
}
double number_after(const std::string& json, const std::string& key) {
  const auto p = json.find("\"" + key + "\":");
  if (p == std::string::npos) return -1;
  return std::atof(json.c_str() + p + key.size() + 3);
}
}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  int threads = 2, reps = 10;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") quick = true;
    else if (a == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (a == "--reps" && i + 1 < argc) reps = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "usage: bench_nn [--quick] [--threads T] [--reps R]\n");
      return 2;
    }
  }
  const int batch = quick ? 2 : 8, size = quick ? 8 : 32, cin = quick ? 8 : 64, ch0 = quick ? 32 : 64,
            ch1 = quick ? 64 : 128, cond = quick ? 16 : 128, teed_size = quick ? 64 : 512;
  if (quick) reps = std::min(reps, 3);
  geomhair::set_thread_count(threads);
  std::printf("bench_nn: %d threads, SIMD %s%s\n", geomhair::thread_count(), nn::simd_level_name(nn::cpu_simd_level()),
              quick ? " (quick sizes)" : "");

  // --- geomhair: U-Net training step
  double ours_unet, ours_unet_mb, ours_teed, ours_teed_mb, ours_process_mb;
  long unet_params, teed_params;
  {
    nn::parameter_store store;
    geomhair::rng g(1);
    nn::unet_options o;
    o.in_channels = o.out_channels = cin;
    o.channels = {ch0, ch1};
    o.res_blocks = 2;
    o.attention_levels = {1};
    o.heads = 4;
    o.norm_groups = 32;
    o.cond_dim = cond;
    nn::unet net(store, "", o, g);
    unet_params = static_cast<long>(store.numel());
    nn::tensor x = randn({batch, size, size, cin}, 2), target = randn({batch, size, size, cin}, 3);
    nn::tensor noise({batch}), c = randn({batch, cond}, 5);
    geomhair::rng gn(4);
    for (float& v : noise) v = static_cast<float>(gn.uniform());
    nn::tape t;
    auto step = [&] {
      store.zero_grad();
      nn::var loss = nn::mse_loss(net(t.input(x), t.input(noise), t.input(c)), t.constant(target));
      t.backward(loss);
      t.reset();
    };
    // Baseline before the first step: the peak then includes every buffer the workload makes.
    reset_peak();
    const long base = status_kb("VmRSS");
    ours_unet = timed(step, reps);
    ours_unet_mb = double(status_kb("VmHWM") - base) / 1024.0;
    ours_process_mb = double(status_kb("VmHWM")) / 1024.0;
  }
  // --- geomhair: TEED inference
  {
    nn::parameter_store store;
    geomhair::rng g(6);
    nn::teed edges(store, "", g);
    teed_params = static_cast<long>(store.numel());
    nn::tensor img = randn({1, teed_size, teed_size, 3}, 7, 50.0);
    nn::tape t;
    auto infer = [&] {
      nn::no_grad guard(t);
      auto outs = edges(t.input(img));
      (void)outs;
    };
    reset_peak();
    const long base = status_kb("VmRSS");
    ours_teed = timed(infer, reps);
    ours_teed_mb = double(status_kb("VmHWM") - base) / 1024.0;
  }
  ours_process_mb = std::max(ours_process_mb, double(status_kb("VmHWM")) / 1024.0);
  double peer_process_mb = 0;

  // --- PyTorch, same sizes and threads, one process per workload (as ours, each workload's peak
  // then counts every buffer it needs rather than reusing what the previous one left in the heap).
  if (!geomhair_test::python_has("torch")) {
    std::printf("GEOMHAIR_SKIPPED: %s cannot import torch (Debian python3-torch)\n", geomhair_test::python().c_str());
    return 0;
  }
  std::string peer_json;
  for (const char* workload : {"unet", "teed"}) {
    const std::string cmd = "'" + geomhair_test::python() + "' '" + geomhair_test::source_dir() +
                            "/tests/nn/bench_nn_peer.py' " + std::to_string(threads) + " " + std::to_string(batch) +
                            " " + std::to_string(size) + " " + std::to_string(cin) + " " + std::to_string(ch0) + " " +
                            std::to_string(ch1) + " " + std::to_string(cond) + " " + std::to_string(teed_size) + " " +
                            std::to_string(reps) + " " + workload;
    std::string part;
    const int status = geomhair_test::run(cmd, &part);
    if (status != 0 || part.find(std::string("\"") + workload + "_seconds") == std::string::npos) {
      // A peer that is present but fails makes the benchmark fail: a ratio without its peer means nothing.
      std::printf("%s\n", part.c_str());
      std::fprintf(stderr, "bench_nn: the PyTorch peer failed on the %s workload (exit status %d)\n", workload, status);
      return 1;
    }
    peer_json += part;
    peer_process_mb = std::max(peer_process_mb, number_after(part, "process_peak_mb"));
  }
  {
    // Which BLAS serves PyTorch and with how many threads: Debian's torch calls the libblas.so.3
    // alternative, the reference BLAS unless OpenBLAS (libopenblas0-pthread, in .ci/deps) is installed.
    const auto at = peer_json.find("\"blas\": \"");
    const std::string blas =
        at == std::string::npos ? "unknown" : peer_json.substr(at + 9, peer_json.find('"', at + 9) - at - 9);
    std::printf("peer: PyTorch, %d threads, BLAS %s\n", int(number_after(peer_json, "threads") + 0.5), blas.c_str());
  }
  const double peer_unet = number_after(peer_json, "unet_seconds"), peer_teed = number_after(peer_json, "teed_seconds");
  std::printf(
      "U-Net %dx%dx%d batch %d, channels %d/%d, 2 res blocks/level, attention 16x16: %ld parameters (peer %.0f)\n",
      size, size, cin, batch, ch0, ch1, unet_params, number_after(peer_json, "unet_parameters"));
  std::printf("  forward+backward  ours %8.2f ms   peer %8.2f ms   ratio %.2f\n", ours_unet * 1e3, peer_unet * 1e3,
              peer_unet / ours_unet);
  std::printf("  peak memory added ours %8.1f MB   peer %8.1f MB\n", ours_unet_mb,
              number_after(peer_json, "unet_peak_mb"));
  std::printf("TEED %dx%d inference: %ld parameters (peer %.0f)\n", teed_size, teed_size, teed_params,
              number_after(peer_json, "teed_parameters"));
  std::printf("  forward           ours %8.2f ms   peer %8.2f ms   ratio %.2f\n", ours_teed * 1e3, peer_teed * 1e3,
              peer_teed / ours_teed);
  std::printf("  peak memory added ours %8.1f MB   peer %8.1f MB\n", ours_teed_mb,
              number_after(peer_json, "teed_peak_mb"));
  std::printf("process peak RSS   ours %8.1f MB   peer %8.1f MB (includes the libraries)\n", ours_process_mb,
              peer_process_mb);
  const double ours = ours_unet + ours_teed, peer = peer_unet + peer_teed;
  std::printf("bench_nn: ours=%.4f peer=%.4f ratio=%.3f\n", ours, peer, peer / ours);
  return 0;
}
