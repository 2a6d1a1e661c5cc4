// geomhair codec-train: trains the learned strand codec (a VAE on nn's batch GEMM) on streamed
// procedural strands of every family, with checkpoints and exact resume.

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <geomhair/core/file_io.hpp>
#include <geomhair/core/stopwatch.hpp>
#include <geomhair/recon/codec_train.hpp>
#include <geomhair/recon/pca_codec_v0.hpp>

#include "cli.hpp"
#include "training_loop.hpp"

namespace {

int run_codec_train(geomhair_cli::arguments& args) {
  args.value_option("--output", "CODEC.safetensors", "the codec file to write", "-o");
  args.value_option("--steps", "N", "training steps (default 12000)");
  args.value_option("--seed", "S", "seed of the initialisation, the strands and the VAE noise (default 1)");
  args.value_option("--batch", "B", "strands per step (default 512)");
  args.value_option("--lr", "LR", "peak learning rate (default 0.001)");
  args.value_option("--init", "WHAT", "pca (start at the PCA codec v0's solution, default) or random");
  args.value_option("--kl", "BETA", "KL weight (default 1e-5 with --init pca, 3e-4 random)");
  args.value_option("--hidden", "H", "hidden width of encoder and decoder (default 256)");
  args.value_option("--checkpoint-every", "N", "steps between checkpoints OUT.ckpt (default 500)");
  args.flag_option("--resume",
                   "continue from OUT.ckpt (same settings; the result has the same bytes as an uninterrupted run)");
  args.value_option("--validate", "N", "held-out strands per family for the final report (default 500)");
  if (!args.parse(0, 0)) return 0;
  const std::string out = args.require("--output");
  geomhair::codec_train_params p;
  p.steps = args.integer("--steps", p.steps, 1, 100000000);
  p.seed = std::uint64_t(args.integer("--seed", 1, 0));
  p.batch = int(args.integer("--batch", p.batch, 1, 65536));
  p.lr = args.number("--lr", p.lr, 1e-8, 1.0);
  p.pca_init = args.choice("--init", {"pca", "random"}, "pca") == "pca";
  p.kl_weight = args.number("--kl", p.pca_init ? 1e-5 : 3e-4, 0, 1e3);
  if (p.pca_init && p.lr == 1e-3 && !args.has("--lr")) p.lr = 5e-4;
  p.config.hidden = int(args.integer("--hidden", p.config.hidden, 4, 4096));
  const long long every = args.integer("--checkpoint-every", 500, 1);
  const int nval = int(args.integer("--validate", 500, 0, 1000000));
  const std::string ckpt = out + ".ckpt";
  geomhair::codec_train_state s;
  if (args.has("--resume") && std::filesystem::exists(ckpt)) {
    s = geomhair::load_codec_checkpoint(geomhair::read_file(ckpt), p, ckpt);
    if (!args.quiet()) std::fprintf(stderr, "resuming %s at step %lld\n", ckpt.c_str(), (long long)s.step);
  } else {
    if (args.has("--resume") && !args.quiet())
      std::fprintf(stderr, "no checkpoint %s: starting afresh\n", ckpt.c_str());
    const geomhair::pca_strand_codec pca = geomhair::default_pca_codec();
    s = geomhair::start_codec_training(p, &pca);
  }
  std::printf("codec-train: %zu parameters (latent %d, hidden %d), %lld steps of %d strands, seed %llu, %d threads\n",
              s.codec.parameters().size(), p.config.latent, p.config.hidden, (long long)p.steps, p.batch,
              (unsigned long long)p.seed, geomhair::thread_count());
  std::fflush(stdout);
  geomhair::stopwatch clock;
  double avg_loss = 0, avg_mm = 0, last_kl = 0;
  int avg_n = 0;
  geomhair_cli::training_loop(
      s.step, p.steps, every, args.quiet(),
      [&] {
        const geomhair::codec_step_report r = geomhair::codec_train_step(s, p);
        avg_loss += r.loss;
        avg_mm += r.mean_mm;
        last_kl = r.kl;
        ++avg_n;
      },
      [&](double rate, const std::string& eta) {
        std::fprintf(stderr, "step %lld/%lld  loss %.4g  mean %.3f mm  kl %.1f  lr %.2e  %.1f steps/s  ETA %s\n",
                     (long long)s.step, (long long)p.steps, avg_loss / avg_n, avg_mm / avg_n, last_kl,
                     geomhair::codec_learning_rate(p, s.step - 1), rate, eta.c_str());
        avg_loss = avg_mm = 0;
        avg_n = 0;
      },
      [&] { geomhair::write_file_atomically(ckpt, geomhair::codec_checkpoint_bytes(s, p)); });
  // The result: the codec and its settings (no timing, so the bytes depend on the settings only).
  auto meta = geomhair::codec_train_metadata(p);
  meta.emplace_back("training_data", "procedural strand families (strand_families.hpp), streamed");
  std::string command =
      "geomhair codec-train -o " + out + " --steps " + std::to_string(p.steps) + " --seed " + std::to_string(p.seed);
  if (args.has("--batch")) command += " --batch " + std::to_string(p.batch);
  if (args.has("--lr")) command += " --lr " + args.get("--lr");
  if (args.has("--hidden")) command += " --hidden " + std::to_string(p.config.hidden);
  if (args.has("--init")) command += " --init " + args.get("--init");
  if (args.has("--kl")) command += " --kl " + args.get("--kl");
  meta.emplace_back("command", command);
  geomhair::write_learned_codec(out, s.codec, meta);
  std::printf("wrote %s (%lld steps, %.1f s this run)\n", out.c_str(), (long long)s.step, clock.seconds());
  if (nval > 0) {
    std::printf(
        "held-out error per family (%d strands each; mean / median / p90 / max point distance, median angle; pca-v0 "
        "mean):\n",
        nval);
    const geomhair::pca_strand_codec pca = geomhair::default_pca_codec();
    for (geomhair::strand_family f : geomhair::all_strand_families()) {
      geomhair::strand_rows X;
      geomhair::validation_strands(f, nval, p.config.points_per_strand, X);
      const geomhair::codec_error e = geomhair::measure_codec(s.codec, X);
      const geomhair::codec_error q = geomhair::measure_codec(pca, X);
      std::printf("  %-9s %7.3f %7.3f %7.3f %8.3f mm  %6.2f deg   pca-v0 %7.3f mm %6.2f deg\n",
                  geomhair::strand_family_name(f), e.mean_mm, e.median_mm, e.p90_mm, e.max_mm, e.median_angle_deg,
                  q.mean_mm, q.median_angle_deg);
    }
  }
  return 0;
}

geomhair_cli::registrar reg_codec_train{{"codec-train",
                                         "-o CODEC.safetensors [--steps N] [--seed S] [--threads T] [--resume]",
                                         "train the learned strand codec on procedural strands", run_codec_train}};

}  // namespace
