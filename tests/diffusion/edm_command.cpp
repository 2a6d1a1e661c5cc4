#include "geomhair_test.hpp"

#include <geomhair/diffusion.hpp>

#include <cstdlib>
#include <sstream>

namespace {

std::string cli() { return std::string("'") + GEOMHAIR_CLI + "'"; }

std::vector<double> numbers(const std::string& text) {
  std::istringstream in(text);
  std::vector<double> v;
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) v.push_back(line == "inf" ? HUGE_VAL : std::strtod(line.c_str(), nullptr));
  return v;
}

}  // namespace

TEST_CASE("geomhair edm sigmas prints the Karras schedule with %.10g, trailing 0 included") {
  std::string out;
  REQUIRE(geomhair_test::run(cli() + " edm sigmas --n 10 --sigma-min 0.002 --sigma-max 80", &out) == 0);
  CHECK(out ==
        "80\n42.41518932\n21.10867674\n9.723201355\n4.066123603\n1.501741979\n0.469979058\n0.1166385635\n"
        "0.02043533455\n0.002\n0\n");
  REQUIRE(geomhair_test::run(cli() + " edm sigmas --n 4 --sigma-min 1 --sigma-max 8 --rho 1", &out) == 0);
  CHECK(out == "8\n5.666666667\n3.333333333\n1\n0\n");
  CHECK(geomhair_test::run(cli() + " edm sigmas --n 0 --sigma-min 1 --sigma-max 8", &out) == 2);
  CHECK(geomhair_test::run(cli() + " edm sigmas --sigma-min 1 --sigma-max 8", &out) == 2);
  CHECK(geomhair_test::run(cli() + " edm sigmas --n 3 --sigma-min 2 --sigma-max 1", &out) == 1);
  CHECK(out.find("sigma_max") != std::string::npos);
  CHECK(geomhair_test::run(cli() + " edm sigmas --n 3 --sigma-min 1 --sigma-max 2 --u 0.5", &out) == 2);
  CHECK(geomhair_test::run(cli() + " edm frobnicate", &out) == 2);
}

TEST_CASE("geomhair edm density prints sigma(u) for each k-diffusion density") {
  std::string out;
  REQUIRE(geomhair_test::run(cli() + " edm density cosine-interpolated --u 0.5 --image-d 32 --noise-d-low 32 "
                                     "--noise-d-high 32 --sigma-data 0.5 --min 1e-3 --max 1e3",
                             &out) == 0);
  CHECK(out == "0.5007505617\n");
  struct expectation {
    std::string args;
    geomhair::sigma_density density;
    double u;
  };
  const std::vector<expectation> cases = {
      {"lognormal --u 0.3", geomhair::log_normal_density(-1.2, 1.2), 0.3},
      {"lognormal --u 0.9 --p-mean 0.5 --p-std 2", geomhair::log_normal_density(0.5, 2), 0.9},
      {"loguniform --u 0.25", geomhair::log_uniform_density(0.002, 80), 0.25},
      {"loglogistic --u 0.6 --sigma-data 0.5", geomhair::log_logistic_density(std::log(0.5), 0.5), 0.6},
      {"v-diffusion --u 0.4 --sigma-data 0.5 --min 0.01 --max 100", geomhair::v_diffusion_density(0.5, 0.01, 100), 0.4},
      {"cosine-interpolated --u 0.1 --image-d 64 --noise-d-high 64",
       geomhair::cosine_interpolated_density(64, 32, 64, 1.0, 1e-3, 1e3), 0.1}};
  for (const expectation& e : cases) {
    REQUIRE(geomhair_test::run(cli() + " edm density " + e.args, &out) == 0);
    const std::vector<double> v = numbers(out);
    REQUIRE(v.size() == 1);
    CHECK(v[0] == doctest::Approx(geomhair::sigma_from_uniform(e.density, e.u)).epsilon(1e-9));
  }
  CHECK(geomhair_test::run(cli() + " edm density lognormal --u 1.5", &out) == 2);
  CHECK(geomhair_test::run(cli() + " edm density lognormal --u 0.5 --image-d 3", &out) == 2);
  CHECK(geomhair_test::run(cli() + " edm density cosine --u 0.5", &out) == 1);
  CHECK(geomhair_test::run(cli() + " edm density --u 0.5", &out) == 2);
}

TEST_CASE("geomhair edm toy runs the samplers on N(0, sigma_data^2) with the exact denoiser") {
  std::string out;
  // With the constant noise Z the result is a closed-form function; compare with the library.
  struct expectation {
    std::string args;
    geomhair::sampler_kind kind;
    double eta;
    double z;
  };
  const std::vector<expectation> cases = {
      {"--sampler euler --noise 0", geomhair::sampler_kind::euler, 1.0, 0.0},
      {"--sampler heun --noise 0", geomhair::sampler_kind::heun, 1.0, 0.0},
      {"--sampler euler-ancestral --noise 0.5", geomhair::sampler_kind::euler_ancestral, 1.0, 0.5},
      {"--sampler euler-ancestral --eta 0.5 --noise -1", geomhair::sampler_kind::euler_ancestral, 0.5, -1.0}};
  const auto model =
      geomhair::gaussian_mixture_denoiser<double>(geomhair::single_gaussian(Eigen::VectorXd::Zero(1), 0.5));
  for (const expectation& e : cases) {
    REQUIRE(geomhair_test::run(cli() + " edm toy " + e.args + " --n 18 --sigma-min 0.002 --sigma-max 80 --x 37",
                               &out) == 0);
    geomhair::diffusion_batch<double> x = geomhair::diffusion_batch<double>::Constant(1, 1, 37.0);
    geomhair::sampler_params p;
    p.eta = e.eta;
    geomhair::sample(e.kind, model, x, geomhair::karras_sigmas(18, 0.002, 80), geomhair::noise_source::constant(e.z),
                     geomhair::diffusion_batch<double>(), p);
    const std::vector<double> v = numbers(out);
    REQUIRE(v.size() == 1);
    CHECK(v[0] == x(0, 0));  // %.17g round-trips
  }
  // Heun with many steps approaches the exact flow x·σd/√(σmax² + σd²).
  REQUIRE(geomhair_test::run(cli() + " edm toy --sampler heun --n 1000 --sigma-min 0.002 --sigma-max 80 --x 80",
                             &out) == 0);
  CHECK(numbers(out)[0] == doctest::Approx(80 * 0.5 / std::sqrt(6400.25)).epsilon(1e-5));
  // Euler with a single step from σmax to 0 lands on D(x, σmax).
  REQUIRE(geomhair_test::run(cli() + " edm toy --sampler euler --n 1 --sigma-min 1 --sigma-max 2 --x 3", &out) == 0);
  CHECK(numbers(out)[0] == doctest::Approx(3 * 0.25 / 4.25).epsilon(1e-15));
  // Gaussian draws are seeded.
  std::string a, b;
  REQUIRE(geomhair_test::run(
              cli() + " edm toy --sampler euler-ancestral --n 10 --sigma-min 0.01 --sigma-max 10 --x 1 --seed 4", &a) ==
          0);
  REQUIRE(geomhair_test::run(
              cli() + " edm toy --sampler euler-ancestral --n 10 --sigma-min 0.01 --sigma-max 10 --x 1 --seed 4", &b) ==
          0);
  CHECK(a == b);
  CHECK(geomhair_test::run(cli() + " edm toy --sampler heun --n 10 --sigma-min 0.01 --sigma-max 10 --x 1 --eta 0.5",
                           &out) == 2);
  CHECK(geomhair_test::run(cli() + " edm toy --sampler ddim --n 10 --sigma-min 0.01 --sigma-max 10 --x 1", &out) == 2);
  CHECK(geomhair_test::run(cli() + " edm toy --sampler heun --n 10 --sigma-min 0.01 --sigma-max 10", &out) == 2);
}
