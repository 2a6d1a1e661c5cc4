// geomhair prior-train: trains the hair prior (a conditional U-Net with EDM preconditioning)
// on streamed latent hair maps of procedural hairstyles, with checkpoints and exact resume.

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <geomhair/core/file_io.hpp>
#include <geomhair/core/progress_bar.hpp>
#include <geomhair/core/stopwatch.hpp>
#include <geomhair/recon/prior_train.hpp>

#include "cli.hpp"
#include "codec_choice.hpp"
#include "training_loop.hpp"

namespace {

std::vector<geomhair::nn::index_t> parse_widths(const std::string& s) {
  std::vector<geomhair::nn::index_t> out;
  std::size_t i = 0;
  while (i <= s.size()) {
    const std::size_t j = std::min(s.find(',', i), s.size());
    const std::string item = s.substr(i, j - i);
    char* end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end || v < 4 || v > 1024 || v % 4)
      throw geomhair_cli::usage_error("--widths: '" + s + "' is not a list of multiples of 4 in [4, 1024]");
    out.push_back(v);
    i = j + 1;
  }
  if (out.empty() || out.size() > 4) throw geomhair_cli::usage_error("--widths: one to four levels");
  return out;
}

int run_prior_train(geomhair_cli::arguments& args) {
  args.value_option("--output", "PRIOR.safetensors", "the prior file to write", "-o");
  args.value_option("--steps", "N", "training steps (default 3000)");
  args.value_option("--seed", "S", "seed of the initialisation, the maps and the noise (default 1)");
  args.value_option("--codec", "FILE|learned|pca-v0",
                    "the strand codec whose latents the prior models (default learned)");
  args.value_option("--batch", "B", "maps per step (default 8)");
  args.value_option("--reuse", "R", "uses per generated map, on average (default 4)");
  args.value_option("--size", "S", "map side S (S x S x C maps; default 32)");
  args.value_option("--widths", "W0,W1", "U-Net channels per level (default 32,64)");
  args.value_option("--lr", "LR", "peak learning rate (default 0.001)");
  args.value_option("--stat-maps", "N", "maps for the latent normalisation (default 32)");
  args.value_option("--checkpoint-every", "N", "steps between checkpoints OUT.ckpt (default 200)");
  args.flag_option("--resume",
                   "continue from OUT.ckpt (same settings; the result has the same bytes as an uninterrupted run)");
  args.value_option("--validate", "N", "held-out maps for the final validation (default 16; 0: none)");
  if (!args.parse(0, 0)) return 0;
  const std::string out = args.require("--output");
  geomhair_cli::check_output_file("--output", out, {"safetensors"});
  geomhair::prior_train_params p;
  p.steps = args.integer("--steps", p.steps, 1, 100000000);
  p.seed = std::uint64_t(args.integer("--seed", 1, 0));
  p.batch = int(args.integer("--batch", p.batch, 1, 4096));
  p.reuse = int(args.integer("--reuse", p.reuse, 1, 1000));
  p.config.size = int(args.integer("--size", p.config.size, 4, 256));
  if (args.has("--widths")) p.config.widths = parse_widths(args.get("--widths"));
  const long long factor = 1LL << (p.config.widths.size() - 1);
  if (p.config.size % factor)
    throw geomhair_cli::usage_error("--size must be a multiple of " + std::to_string(factor) + " for " +
                                    std::to_string(p.config.widths.size()) + " levels");
  p.lr = args.number("--lr", p.lr, 1e-8, 1.0);
  p.stat_maps = int(args.integer("--stat-maps", p.stat_maps, 1, 100000));
  const long long every = args.integer("--checkpoint-every", 200, 1);
  const int nval = int(args.integer("--validate", 16, 0, 100000));
  const std::string codec_name = args.get("--codec", "learned");
  const auto codec = geomhair_cli::load_codec_choice(codec_name);
  const std::string ckpt = out + ".ckpt";
  geomhair::prior_train_state s;
  if (args.has("--resume") && std::filesystem::exists(ckpt)) {
    s = geomhair::load_prior_checkpoint(geomhair::read_file(ckpt), p, *codec, ckpt);
    if (!args.quiet()) std::fprintf(stderr, "resuming %s at step %lld\n", ckpt.c_str(), (long long)s.step);
  } else {
    if (args.has("--resume") && !args.quiet())
      std::fprintf(stderr, "no checkpoint %s: starting afresh\n", ckpt.c_str());
    s = geomhair::start_prior_training(*codec, p);
  }
  std::printf("prior-train: %zu parameters (U-Net", s.theta.size());
  for (auto w : p.config.widths) std::printf(" %lld", (long long)w);
  std::printf(", %dx%dx%d maps of codec %s), %lld steps of %d maps, seed %llu, %d threads\n", p.config.size,
              p.config.size, codec->latent_size(), codec->name().c_str(), (long long)p.steps, p.batch,
              (unsigned long long)p.seed, geomhair::thread_count());
  std::fflush(stdout);
  geomhair::prior_map_cache cache;
  geomhair::stopwatch clock;
  double avg = 0;
  int avg_n = 0;
  geomhair_cli::training_loop(
      s.step, p.steps, every, args.quiet(),
      [&] {
        avg += geomhair::prior_train_step(s, p, *codec, cache).loss;
        ++avg_n;
      },
      [&](double rate, const std::string& eta) {
        std::fprintf(stderr, "step %lld/%lld  loss %.4g  lr %.2e  %.2f steps/s  ETA %s\n", (long long)s.step,
                     (long long)p.steps, avg / avg_n, geomhair::prior_learning_rate(p, s.step - 1), rate, eta.c_str());
        avg = 0;
        avg_n = 0;
      },
      [&] { geomhair::write_file_atomically(ckpt, geomhair::prior_checkpoint_bytes(s, p)); });
  auto meta = s.prior.metadata();
  for (const auto& kv : geomhair::prior_train_metadata(p)) meta.push_back(kv);
  meta.emplace_back("training_data", "latent hair maps of procedural hairstyles (recon/prior_data.hpp), streamed");
  std::string command =
      "geomhair prior-train -o " + out + " --steps " + std::to_string(p.steps) + " --seed " + std::to_string(p.seed);
  for (const char* o : {"--codec", "--batch", "--reuse", "--size", "--widths", "--lr", "--stat-maps"})
    if (args.has(o)) command += std::string(" ") + o + " " + args.get(o);
  meta.emplace_back("command", command);
  geomhair::write_file_atomically(out, geomhair::nn::safetensors_bytes(s.prior.tensors(), meta));
  std::printf("wrote %s (%lld steps, %.1f s this run)\n", out.c_str(), (long long)s.step, clock.seconds());
  if (nval > 0) {
    const std::vector<double> sigmas = {0.1, 0.5, 2.0};
    const std::vector<double> v = geomhair::prior_validation(s.prior, *codec, nval, sigmas);
    std::printf("held-out relative denoising error (%d maps):", nval);
    for (std::size_t j = 0; j < v.size(); ++j) std::printf("  sigma %.1f: %.4f", sigmas[j], v[j]);
    std::printf("\n");
  }
  return 0;
}

geomhair_cli::registrar reg_prior_train{
    {"prior-train", "-o PRIOR.safetensors [--steps N] [--seed S] [--codec C] [--resume]",
     "train the hair prior (diffusion over latent hair maps) on procedural hairstyles", run_prior_train}};

}  // namespace
