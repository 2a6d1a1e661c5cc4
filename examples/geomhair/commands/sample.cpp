// geomhair sample: a hairstyle sampled from the hair prior (text → attributes by keywords,
// Euler-ancestral sampling with classifier-free guidance, decoding on the head proxy).

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <geomhair/recon/hair_prior.hpp>
#include <geomhair/recon/hair_prompt.hpp>
#include <geomhair/strands/strand_io.hpp>

#include "cli.hpp"
#include "codec_choice.hpp"
#include "embedded_models.hpp"

namespace {

int run_sample(geomhair_cli::arguments& args) {
  args.value_option("--prompt", "TEXT",
                    "what to sample, e.g. \"long curly hair\" (vocabulary: recon/hair_prompt.hpp, README)");
  args.value_option("--output", "HAIR", "output strands (.hair .ply .data .bin .obj .npy .usda)", "-o");
  args.value_option("--seed", "S", "seed of the sampler's noise (default 1)");
  args.value_option("--prior", "FILE|builtin", "the hair prior (default builtin)");
  args.value_option("--codec", "FILE|learned", "the codec the prior was trained for (default learned)");
  args.value_option("--steps", "N", "sampler steps (default 40)");
  args.value_option("--guidance", "G", "classifier-free guidance scale (default 4)");
  args.value_option("--resolution", "R", "decode an R x R grid of strands (default 100)");
  args.flag_option("--unconditional", "ignore the prompt: sample from the unconditional prior");
  if (!args.parse(0, 0)) return 0;
  const std::string out = args.output_file("--output", geomhair_cli::strand_extensions());
  args.require("--output");
  const std::uint64_t seed = std::uint64_t(args.integer("--seed", 1, 0));
  const int steps = int(args.integer("--steps", 40, 1, 10000));
  const double guidance = args.number("--guidance", 4.0, 0.0, 100.0);
  const int resolution = int(args.integer("--resolution", 100, 2, 1024));
  const geomhair::hair_prompt_result pr = geomhair::parse_hair_prompt(args.get("--prompt", ""));
  if (!pr.unknown.empty() && !args.quiet()) {
    std::string w;
    for (const auto& x : pr.unknown) w += " '" + x + "'";
    std::fprintf(stderr, "--prompt: unknown words ignored:%s\n", w.c_str());
  }
  const std::string prior_name = args.get("--prior", "builtin");
  geomhair::hair_prior prior;
  if (prior_name == "builtin") {
    const auto m = geomhair_cli::embedded_model("hair_prior");
    if (!m)
      throw geomhair_cli::usage_error(
          "--prior builtin: this build has no built-in prior (models/hair_prior.safetensors)");
    prior = geomhair::parse_hair_prior(*m, "builtin hair_prior.safetensors");
  } else {
    prior = geomhair::read_hair_prior(prior_name);
  }
  const auto codec = geomhair_cli::load_codec_choice(args.get("--codec", "learned"));
  geomhair::check_prior_codec(prior, *codec, prior_name);
  const std::vector<float> attributes = args.has("--unconditional") ? std::vector<float>() : pr.attributes;
  std::printf("sample: attributes");
  for (std::size_t k = 0; k < pr.attributes.size(); ++k)
    std::printf(" %s=%g", geomhair::hair_attribute_names()[k].c_str(), double(pr.attributes[k]));
  std::printf("%s, seed %llu, %d steps, guidance %g\n", attributes.empty() ? " (unconditional)" : "",
              (unsigned long long)seed, steps, guidance);
  const std::vector<float> map = geomhair::sample_hair_map(prior, attributes, seed, steps, guidance);
  const geomhair::strand_set strands = geomhair::decode_hair_map(*codec, map, prior.config().size, resolution);
  geomhair::write_strands(out, strands);
  std::printf("wrote %s (%zu strands on the head proxy, metres, Y-up)\n", out.c_str(), strands.num_strands());
  return 0;
}

geomhair_cli::registrar reg_sample{{"sample", "--prompt TEXT -o HAIR [--seed S] [--prior FILE]",
                                    "sample a hairstyle from the hair prior (text to strands)", run_sample}};

}  // namespace
