// geomhair teed-train: trains the TEED edge detector on streamed head-light renders of scan-like
// meshes of procedural hairstyles, labelled from their strands, with checkpoints and exact resume.

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <geomhair/core/file_io.hpp>
#include <geomhair/core/stopwatch.hpp>
#include <geomhair/recon/teed_train.hpp>

#include "cli.hpp"
#include "training_loop.hpp"

namespace {

int run_teed_train(geomhair_cli::arguments& args) {
  args.value_option("--output", "TEED.safetensors", "the weights file to write", "-o");
  args.value_option("--steps", "N", "training steps (default 2000)");
  args.value_option("--seed", "S", "seed of the initialisation, the scenes and the views (default 1)");
  args.value_option("--batch", "B", "views per step (default 4)");
  args.value_option("--size", "PX", "side of the training views in pixels, a multiple of 4 (default 128)");
  args.value_option("--views-per-scene", "N", "views drawn from each generated scene (default 48)");
  args.value_option("--strands", "N", "strands per generated hairstyle (default 3000)");
  args.value_option("--voxel", "M", "scan mesh voxel in metres (default 0.0016)");
  args.value_option("--lr", "LR", "peak learning rate (default 0.001)");
  args.value_option("--checkpoint-every", "N", "steps between checkpoints OUT.ckpt (default 100)");
  args.flag_option("--resume",
                   "continue from OUT.ckpt (same settings; the result has the same bytes as an uninterrupted run)");
  args.value_option("--validate", "N", "held-out views for the final report (default 32; 0: none)");
  if (!args.parse(0, 0)) return 0;
  const std::string out = args.require("--output");
  geomhair_cli::check_output_file("--output", out, {"safetensors"});
  geomhair::teed_train_params p;
  p.steps = args.integer("--steps", p.steps, 1, 100000000);
  p.seed = std::uint64_t(args.integer("--seed", 1, 0));
  p.batch = int(args.integer("--batch", p.batch, 1, 1024));
  p.data.size = int(args.integer("--size", p.data.size, 8, 2048));
  if (p.data.size % 4) throw geomhair_cli::usage_error("--size must be a multiple of 4");
  p.views_per_scene = int(args.integer("--views-per-scene", p.views_per_scene, 1, 1000000));
  p.data.strands = int(args.integer("--strands", p.data.strands, 10, 1000000));
  p.data.voxel = args.number("--voxel", p.data.voxel, 1e-4, 0.05);
  p.lr = args.number("--lr", p.lr, 1e-8, 1.0);
  const long long every = args.integer("--checkpoint-every", 100, 1);
  const int nval = int(args.integer("--validate", 32, 0, 100000));
  const std::string ckpt = out + ".ckpt";
  geomhair::teed_train_state s;
  if (args.has("--resume") && std::filesystem::exists(ckpt)) {
    s = geomhair::load_teed_checkpoint(geomhair::read_file(ckpt), p, ckpt);
    if (!args.quiet()) std::fprintf(stderr, "resuming %s at step %lld\n", ckpt.c_str(), (long long)s.step);
  } else {
    if (args.has("--resume") && !args.quiet())
      std::fprintf(stderr, "no checkpoint %s: starting afresh\n", ckpt.c_str());
    s = geomhair::start_teed_training(p);
  }
  std::printf(
      "teed-train: %zu parameters, %lld steps of %d views of %dx%d (%d per scene of %d strands), seed %llu, %d "
      "threads\n",
      s.theta.size(), (long long)p.steps, p.batch, p.data.size, p.data.size, p.views_per_scene, p.data.strands,
      (unsigned long long)p.seed, geomhair::thread_count());
  std::fflush(stdout);
  geomhair::teed_scene_cache cache;
  geomhair::stopwatch clock;
  double avg = 0, avg_fused = 0;
  int avg_n = 0;
  geomhair_cli::training_loop(
      s.step, p.steps, every, args.quiet(),
      [&] {
        const geomhair::teed_step_report r = geomhair::teed_train_step(s, p, cache);
        avg += r.loss;
        avg_fused += r.fused;
        ++avg_n;
      },
      [&](double rate, const std::string& eta) {
        std::fprintf(stderr, "step %lld/%lld  loss %.4g  fused %.4g  lr %.2e  %.2f steps/s  ETA %s\n",
                     (long long)s.step, (long long)p.steps, avg / avg_n, avg_fused / avg_n,
                     geomhair::teed_learning_rate(p, s.step - 1), rate, eta.c_str());
        avg = avg_fused = 0;
        avg_n = 0;
      },
      [&] { geomhair::write_file_atomically(ckpt, geomhair::teed_checkpoint_bytes(s, p)); });
  auto meta = geomhair::teed_train_metadata(p);
  meta.emplace_back("format", "teed");
  meta.emplace_back("training_data",
                    "head-light renders of scan-like meshes of procedural hairstyles, labelled from their strands "
                    "(recon/teed_data.hpp), streamed");
  std::string command =
      "geomhair teed-train -o " + out + " --steps " + std::to_string(p.steps) + " --seed " + std::to_string(p.seed);
  for (const char* o : {"--batch", "--size", "--views-per-scene", "--strands", "--voxel", "--lr"})
    if (args.has(o)) command += std::string(" ") + o + " " + args.get(o);
  meta.emplace_back("command", command);
  geomhair::write_file_atomically(out, geomhair::nn::safetensors_bytes(geomhair::nn::state_dict(s.model->store), meta));
  std::printf("wrote %s (%lld steps, %.1f s this run)\n", out.c_str(), (long long)s.step, clock.seconds());
  if (nval > 0) {
    const geomhair::teed_validation_result v = geomhair::teed_validation(*s.model, nval, 8, p.data);
    std::printf("held-out views (%d): fused loss %.4f, best F1 %.4f at threshold %.2f\n", nval, v.fused_loss, v.best_f1,
                v.threshold);
  }
  return 0;
}

geomhair_cli::registrar reg_teed_train{{"teed-train", "-o TEED.safetensors [--steps N] [--seed S] [--resume]",
                                        "train the TEED edge detector on head-light renders of procedural hair",
                                        run_teed_train}};

}  // namespace
