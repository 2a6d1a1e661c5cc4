// geomhair edm: the EDM toolkit from the command line (noise schedules, training densities, and
// the samplers on 1-D Gaussian data with its exact denoiser), for checking numbers against
// k-diffusion by hand.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include <geomhair/diffusion.hpp>

#include "cli.hpp"

namespace {

using geomhair_cli::arguments;
using geomhair_cli::usage_error;

// Options each subcommand accepts (besides --quiet, --threads, --help).
const std::vector<std::string>& allowed_options(const std::string& sub) {
  static const std::vector<std::string> sigmas = {"--n", "--sigma-min", "--sigma-max", "--rho"};
  static const std::vector<std::string> density = {"--u",          "--image-d", "--noise-d-low", "--noise-d-high",
                                                   "--sigma-data", "--min",     "--max",         "--p-mean",
                                                   "--p-std",      "--loc",     "--scale"};
  static const std::vector<std::string> toy = {"--sampler", "--n",      "--sigma-min", "--sigma-max",  "--x",
                                               "--eta",     "--noise",  "--rho",       "--sigma-data", "--seed",
                                               "--s-churn", "--s-tmin", "--s-tmax",    "--s-noise"};
  if (sub == "sigmas") return sigmas;
  if (sub == "density") return density;
  if (sub == "toy") return toy;
  throw usage_error("unknown subcommand '" + sub + "' (sigmas, density, toy)");
}

void reject_foreign_options(const arguments& args, const std::string& sub) {
  static const std::vector<std::string> every = {
      "--n",           "--sigma-min",    "--sigma-max",  "--rho",     "--u",      "--image-d",
      "--noise-d-low", "--noise-d-high", "--sigma-data", "--min",     "--max",    "--p-mean",
      "--p-std",       "--loc",          "--scale",      "--sampler", "--x",      "--eta",
      "--noise",       "--seed",         "--s-churn",    "--s-tmin",  "--s-tmax", "--s-noise"};
  const std::vector<std::string>& allowed = allowed_options(sub);
  const std::set<std::string> ok(allowed.begin(), allowed.end());
  for (const auto& name : every)
    if (args.has(name) && !ok.count(name)) throw usage_error("option " + name + " does not apply to `edm " + sub + "`");
}

void print_number(double value, const char* format) {
  if (std::isinf(value)) {
    std::printf("%s\n", value > 0 ? "inf" : "-inf");
  } else {
    std::printf(format, value);
    std::printf("\n");
  }
}

int run_sigmas(const arguments& args) {
  if (args.positionals().size() != 1)
    throw usage_error("usage: geomhair edm sigmas --n N --sigma-min A --sigma-max B [--rho R]");
  args.require("--n");
  args.require("--sigma-min");
  args.require("--sigma-max");
  const long long n = args.integer("--n", 0, 1, 100000000);
  const double sigma_min = args.number("--sigma-min", 0, 0);
  const double sigma_max = args.number("--sigma-max", 0, 0);
  const double rho = args.number("--rho", 7.0);
  for (double s : geomhair::karras_sigmas(int(n), sigma_min, sigma_max, rho)) print_number(s, "%.10g");
  return 0;
}

int run_density(const arguments& args) {
  if (args.positionals().size() != 2)
    throw usage_error(
        "usage: geomhair edm density NAME --u U [parameters]; NAME is lognormal, loguniform, "
        "loglogistic, v-diffusion or cosine-interpolated");
  const geomhair::sigma_density_kind kind = geomhair::parse_sigma_density_kind(args.positional(1));
  args.require("--u");
  const double u = args.number("--u", 0, 0, 1);
  const double inf = std::numeric_limits<double>::infinity();
  const double sigma_data = args.number("--sigma-data", 1.0);
  geomhair::sigma_density d;
  switch (kind) {
    case geomhair::sigma_density_kind::log_normal:
      d = geomhair::log_normal_density(args.number("--p-mean", -1.2), args.number("--p-std", 1.2));
      break;
    case geomhair::sigma_density_kind::log_uniform:
      d = geomhair::log_uniform_density(args.number("--min", 0.002), args.number("--max", 80.0));
      break;
    case geomhair::sigma_density_kind::log_logistic:
      d = geomhair::log_logistic_density(args.number("--loc", std::log(sigma_data)), args.number("--scale", 0.5),
                                         args.number("--min", 0.0), args.number("--max", inf));
      break;
    case geomhair::sigma_density_kind::v_diffusion:
      d = geomhair::v_diffusion_density(sigma_data, args.number("--min", 0.0), args.number("--max", inf));
      break;
    case geomhair::sigma_density_kind::cosine_interpolated:
      d = geomhair::cosine_interpolated_density(args.number("--image-d", 32), args.number("--noise-d-low", 32),
                                                args.number("--noise-d-high", 32), sigma_data,
                                                args.number("--min", 1e-3), args.number("--max", 1e3));
      break;
  }
  // Parameters of other densities are refused rather than silently ignored.
  const std::vector<std::string> used_by_kind[] = {
      {"--p-mean", "--p-std"},
      {"--min", "--max"},
      {"--loc", "--scale", "--min", "--max", "--sigma-data"},
      {"--sigma-data", "--min", "--max"},
      {"--image-d", "--noise-d-low", "--noise-d-high", "--sigma-data", "--min", "--max"}};
  const std::vector<std::string>& used = used_by_kind[int(kind)];
  for (const auto& name : allowed_options("density"))
    if (name != "--u" && args.has(name) && std::find(used.begin(), used.end(), name) == used.end())
      throw usage_error("option " + name + " does not apply to the " + std::string(geomhair::sigma_density_name(kind)) +
                        " density");
  print_number(geomhair::sigma_from_uniform(d, u), "%.10g");
  return 0;
}

int run_toy(const arguments& args) {
  if (args.positionals().size() != 1)
    throw usage_error(
        "usage: geomhair edm toy --sampler euler|euler-ancestral|heun --n N --sigma-min A "
        "--sigma-max B --x X [--eta E] [--noise Z]");
  const std::string name = args.choice("--sampler", {"euler", "euler-ancestral", "heun", "dpmpp-2m"}, "");
  if (name.empty()) throw usage_error("option --sampler is required");
  const geomhair::sampler_kind kind = geomhair::parse_sampler_kind(name);
  args.require("--n");
  const long long n = args.integer("--n", 0, 1, 10000000);
  args.require("--sigma-min");
  args.require("--sigma-max");
  args.require("--x");
  const double sigma_min = args.number("--sigma-min", 0, 0);
  const double sigma_max = args.number("--sigma-max", 0, 0);
  const double sigma_data = args.number("--sigma-data", 0.5, 1e-300);
  const double rho = args.number("--rho", 7.0);
  if (args.has("--eta") && kind != geomhair::sampler_kind::euler_ancestral)
    throw usage_error("option --eta applies to --sampler euler-ancestral only");
  if ((args.has("--s-churn") || args.has("--s-tmin") || args.has("--s-tmax")) &&
      kind != geomhair::sampler_kind::euler && kind != geomhair::sampler_kind::heun)
    throw usage_error("the churn options apply to --sampler euler and heun only");

  geomhair::sampler_params params;
  params.eta = args.number("--eta", 1.0, 0.0);
  params.s_churn = args.number("--s-churn", 0.0, 0.0);
  params.s_tmin = args.number("--s-tmin", 0.0, 0.0);
  params.s_tmax = args.number("--s-tmax", std::numeric_limits<double>::infinity(), 0.0);
  params.s_noise = args.number("--s-noise", 1.0);

  // 1-D data N(0, σd²): D(x, σ) = x·σd²/(σ² + σd²).
  const geomhair::denoiser_function<double> model =
      geomhair::gaussian_mixture_denoiser<double>(geomhair::single_gaussian(Eigen::VectorXd::Zero(1), sigma_data));
  geomhair::diffusion_batch<double> x(1, 1);
  x(0, 0) = args.number("--x", 0.0);
  geomhair::rng random(std::uint64_t(args.integer("--seed", 0, 0)));
  const geomhair::noise_source noise = args.has("--noise")
                                           ? geomhair::noise_source::constant(args.number("--noise", 0.0))
                                           : geomhair::noise_source(random);
  geomhair::sample(kind, model, x, geomhair::karras_sigmas(int(n), sigma_min, sigma_max, rho), noise,
                   geomhair::diffusion_batch<double>(), params);
  print_number(x(0, 0), "%.17g");
  return 0;
}

int run_edm(arguments& args) {
  args.value_option("--n", "N", "sigmas, toy: number of noise levels (steps)");
  args.value_option("--sigma-min", "A", "sigmas, toy: smallest noise level");
  args.value_option("--sigma-max", "B", "sigmas, toy: largest noise level");
  args.value_option("--rho", "R", "sigmas, toy: Karras rho (default 7)");
  args.value_option("--u", "U", "density: the uniform value in [0, 1] to map to sigma");
  args.value_option("--image-d", "D", "density cosine-interpolated: image size (default 32)");
  args.value_option("--noise-d-low", "D", "density cosine-interpolated: low noise size (default 32)");
  args.value_option("--noise-d-high", "D", "density cosine-interpolated: high noise size (default 32)");
  args.value_option("--sigma-data", "S", "density: sigma_data (default 1); toy: data std (default 0.5)");
  args.value_option("--min", "A", "density: smallest sigma (k-diffusion min_value)");
  args.value_option("--max", "B", "density: largest sigma (k-diffusion max_value)");
  args.value_option("--p-mean", "M", "density lognormal: mean of ln sigma (default -1.2)");
  args.value_option("--p-std", "S", "density lognormal: std of ln sigma (default 1.2)");
  args.value_option("--loc", "L", "density loglogistic: location of ln sigma (default ln sigma_data)");
  args.value_option("--scale", "S", "density loglogistic: scale of ln sigma (default 0.5)");
  args.value_option("--sampler", "NAME", "toy: euler, euler-ancestral, heun or dpmpp-2m");
  args.value_option("--x", "X", "toy: the starting value at sigma-max");
  args.value_option("--eta", "E", "toy euler-ancestral: eta (default 1)");
  args.value_option("--noise", "Z", "toy: use the constant Z for every Gaussian draw");
  args.value_option("--seed", "S", "toy: seed of the Gaussian draws when --noise is absent (default 0)");
  args.value_option("--s-churn", "C", "toy euler, heun: EDM S_churn (default 0)");
  args.value_option("--s-tmin", "T", "toy euler, heun: churn from this sigma (default 0)");
  args.value_option("--s-tmax", "T", "toy euler, heun: churn up to this sigma (default inf)");
  args.value_option("--s-noise", "S", "toy: noise scale S_noise (default 1)");
  if (!args.parse(1, 2)) return 0;
  const std::string sub = args.positional(0);
  reject_foreign_options(args, sub);
  if (sub == "sigmas") return run_sigmas(args);
  if (sub == "density") return run_density(args);
  return run_toy(args);
}

geomhair_cli::registrar reg_edm{{"edm", "sigmas|density NAME|toy [options]",
                                 "EDM noise schedules, training densities and samplers (k-diffusion conventions)",
                                 run_edm}};

}  // namespace
