#include "diffusion_test_support.hpp"
#include "geomhair_test.hpp"

#include <geomhair/diffusion.hpp>

#include <cmath>
#include <cstdio>

using batch = geomhair::diffusion_batch<double>;

namespace {

geomhair::gaussian_mixture mixture_1d() {
  geomhair::gaussian_mixture g;
  g.means.resize(3, 1);
  g.means << -2.0, 0.5, 2.5;
  g.stddevs.resize(3);
  g.stddevs << 0.4, 0.3, 0.7;
  g.weights.resize(3);
  g.weights << 0.3, 0.2, 0.5;
  return g;
}

// Eight Gaussians on a ring of radius 2 with unequal weights.
geomhair::gaussian_mixture ring_2d() {
  geomhair::gaussian_mixture g;
  g.means.resize(8, 2);
  g.stddevs = Eigen::VectorXd::Constant(8, 0.2);
  g.weights.resize(8);
  for (int k = 0; k < 8; ++k) {
    const double a = 2 * 3.14159265358979323846 * k / 8;
    g.means.row(k) << 2 * std::cos(a), 2 * std::sin(a);
    g.weights[k] = 1.0 + k;
  }
  g.weights /= g.weights.sum();
  return g;
}

batch initial_noise(Eigen::Index n, Eigen::Index d, double sigma_max, geomhair::rng& random) {
  batch x(n, d);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = sigma_max * random.normal();
  return x;
}

struct sampler_case {
  const char* name;
  geomhair::sampler_kind kind;
  int steps;
  geomhair::sampler_params params;
};

std::vector<sampler_case> sampler_cases() {
  geomhair::sampler_params churn;
  churn.s_churn = 40;
  churn.s_tmin = 0.05;
  churn.s_tmax = 50;
  // EDM's S_noise = 1.003 inflates the noise on purpose (for learned denoisers that over-smooth);
  // with an exact denoiser it shows as +3% variance, so the statistical tests use 1.
  // Stochastic samplers are first-order in their noise: Euler-ancestral needs ~400 steps here
  // before its variance bias (−5% at 100 steps) is below what 4000 samples resolve.
  return {{"euler", geomhair::sampler_kind::euler, 100, {}},
          {"euler-ancestral", geomhair::sampler_kind::euler_ancestral, 400, {}},
          {"heun", geomhair::sampler_kind::heun, 40, {}},
          {"heun+churn", geomhair::sampler_kind::heun, 80, churn},
          {"dpmpp-2m", geomhair::sampler_kind::dpmpp_2m, 40, {}}};
}

}  // namespace

TEST_CASE("get_ancestral_step matches the reference step 80 -> 0.5") {
  const geomhair::ancestral_step s = geomhair::get_ancestral_step(80.0, 0.5);
  CHECK(s.sigma_down == doctest::Approx(0.003125).epsilon(1e-9));
  CHECK(s.sigma_up == doctest::Approx(0.49999023428).epsilon(1e-11));
  // σ_down² + σ_up² = σ_to², and η scales σ_up (capped at σ_to); η = 0 is a plain Euler step.
  for (double eta : {0.0, 0.3, 1.0, 5.0}) {
    const geomhair::ancestral_step t = geomhair::get_ancestral_step(2.0, 1.2, eta);
    CHECK(t.sigma_down * t.sigma_down + t.sigma_up * t.sigma_up == doctest::Approx(1.44).epsilon(1e-14));
    CHECK(t.sigma_up == doctest::Approx(std::fmin(1.2, eta * std::sqrt(1.44 * (4 - 1.44) / 4))).epsilon(1e-14));
  }
  CHECK(geomhair::get_ancestral_step(0.5, 0.0).sigma_up == 0.0);
  CHECK(geomhair::get_ancestral_step(0.5, 0.0).sigma_down == 0.0);
}

TEST_CASE("Heun converges to the exact probability-flow solution") {
  // Data N(μ, s²): the ODE keeps (x − μ)/√(σ² + s²) constant.
  const double mu = 0.3, s = 0.5, sigma_min = 0.002, sigma_max = 80, x0 = 80 * 1.3;
  const auto model =
      geomhair::gaussian_mixture_denoiser<double>(geomhair::single_gaussian(Eigen::VectorXd::Constant(1, mu), s));
  geomhair::rng random(0);
  const double exact_min = geomhair::gaussian_probability_flow(x0, sigma_max, sigma_min, mu, s);
  const double exact_zero = geomhair::gaussian_probability_flow(x0, sigma_max, 0.0, mu, s);
  std::printf("Heun, %g -> %g, x(80) = %g, data N(%g, %g^2)\n", sigma_max, sigma_min, x0, mu, s);
  std::printf("%6s %24s %24s\n", "steps", "|error| at sigma_min", "|error| at 0 (Euler last)");
  double previous = 1e300, error_200 = 0;
  for (int n : {18, 50, 200, 1000}) {
    batch a = batch::Constant(1, 1, x0), b = a;
    geomhair::sample_heun(model, a, geomhair::karras_sigmas(n, sigma_min, sigma_max, 7.0, false), random);
    geomhair::sample_heun(model, b, geomhair::karras_sigmas(n, sigma_min, sigma_max), random);
    const double e_min = std::fabs(a(0, 0) - exact_min), e_zero = std::fabs(b(0, 0) - exact_zero);
    std::printf("%6d %24.6e %24.6e\n", n, e_min, e_zero);
    // Second order: each increase of the step count must cut the error by well over its ratio.
    CHECK(e_min < previous / 4);
    if (n == 200) error_200 = e_min;
    previous = e_min;
  }
  // The observed order between 200 and 1000 steps is Heun's 2.
  const double order = std::log(error_200 / previous) / std::log(1000.0 / 200.0);
  MESSAGE("observed order " << order);
  CHECK(order > 1.8);
  CHECK(order < 2.2);
  // The last step to σ = 0 is an Euler step (x ← D(x, σ_min)), whose error
  // (x − μ)·(s/√(σ² + s²) − s²/(σ² + s²)) ≈ (x − μ)·σ²/(2s²) remains as steps grow.
}

TEST_CASE("samplers are first/second order and agree with each other on the Gaussian ODE") {
  const double s = 0.5, x0 = 37.0;
  const auto model =
      geomhair::gaussian_mixture_denoiser<double>(geomhair::single_gaussian(Eigen::VectorXd::Zero(1), s));
  const double exact = geomhair::gaussian_probability_flow(x0, 80, 0.01, 0.0, s);
  const auto error = [&](geomhair::sampler_kind kind, int n) {
    batch x = batch::Constant(1, 1, x0);
    geomhair::rng random(1);
    geomhair::sampler_params p;
    p.eta = 0.0;  // deterministic Euler-ancestral = Euler
    geomhair::sample(kind, model, x, geomhair::karras_sigmas(n, 0.01, 80, 7.0, false), random, batch(), p);
    return std::fabs(x(0, 0) - exact);
  };
  // Euler: first order; DPM-Solver++(2M): second order.
  CHECK(error(geomhair::sampler_kind::euler, 400) < error(geomhair::sampler_kind::euler, 100) / 3.0);
  CHECK(error(geomhair::sampler_kind::dpmpp_2m, 400) < error(geomhair::sampler_kind::dpmpp_2m, 100) / 10.0);
  CHECK(error(geomhair::sampler_kind::euler_ancestral, 100) == error(geomhair::sampler_kind::euler, 100));
  CHECK(error(geomhair::sampler_kind::heun, 200) < 1e-4);
}

TEST_CASE("samplers report every step and keep float maps in place") {
  const auto model = geomhair::gaussian_mixture_denoiser<float>(ring_2d());
  std::vector<float> storage(6 * 2);
  geomhair::rng random(5);
  for (float& v : storage) v = float(10 * random.normal());
  Eigen::Map<geomhair::diffusion_batch<float>> x(storage.data(), 6, 2);
  const std::vector<double> sigmas = geomhair::karras_sigmas(12, 0.01, 10);
  std::vector<double> seen;
  geomhair::sample_euler_ancestral(model, x, sigmas, random, geomhair::diffusion_batch<float>(), {},
                                   [&](const geomhair::sampler_step<float>& step) {
                                     CHECK(step.i == int(seen.size()));
                                     CHECK(step.x.rows() == 6);
                                     CHECK(step.denoised.cols() == 2);
                                     seen.push_back(step.sigma);
                                   });
  REQUIRE(seen.size() == 12);
  for (int i = 0; i < 12; ++i) CHECK(seen[std::size_t(i)] == sigmas[std::size_t(i)]);
  // The samples were written into the caller's memory and landed near the ring.
  for (int r = 0; r < 6; ++r)
    CHECK(std::hypot(storage[2 * r], storage[2 * r + 1]) == doctest::Approx(2.0).epsilon(0.3));
  // Heun reports σ̂ with churn.
  geomhair::sampler_params churn;
  churn.s_churn = 10;
  std::vector<double> hats;
  geomhair::sample_heun(
      model, x, sigmas, random, geomhair::diffusion_batch<float>(), churn,
      [&](const geomhair::sampler_step<float>& step) { hats.push_back(step.sigma_hat / step.sigma); });
  CHECK(hats.front() == doctest::Approx(1.0 + std::fmin(10.0 / 12, std::sqrt(2.0) - 1)).epsilon(1e-12));
}

TEST_CASE("samplers are deterministic for a seed and reject bad schedules") {
  const auto model = geomhair::gaussian_mixture_denoiser<double>(mixture_1d());
  const std::vector<double> sigmas = geomhair::karras_sigmas(20, 0.01, 20);
  geomhair::rng r1(9), r2(9);
  batch a = initial_noise(50, 1, 20, r1), b = initial_noise(50, 1, 20, r2);
  geomhair::sample_euler_ancestral(model, a, sigmas, r1);
  geomhair::sample_euler_ancestral(model, b, sigmas, r2);
  CHECK((a - b).cwiseAbs().maxCoeff() == 0.0);
  CHECK_THROWS_AS(geomhair::sample_euler(model, a, {1.0}, r1), geomhair::error);
  CHECK_THROWS_AS(geomhair::sample_euler(model, a, {1.0, 0.0, 0.5}, r1), geomhair::error);
  CHECK_THROWS_AS(geomhair::sample_euler(model, a, {1.0, -0.1}, r1), geomhair::error);
  const geomhair::denoiser_function<double> wrong =
      [](const geomhair::diffusion_batch_view<double>& x, const geomhair::diffusion_vector_view<double>&,
         const geomhair::diffusion_batch_view<double>&) { return batch(batch::Zero(x.rows() + 1, x.cols())); };
  CHECK_THROWS_AS(geomhair::sample_dpmpp_2m(wrong, a, sigmas), geomhair::error);
}

TEST_CASE("every sampler draws from a 1-D Gaussian mixture (KS test, fixed seed)") {
  const geomhair::gaussian_mixture g = mixture_1d();
  const auto model = geomhair::gaussian_mixture_denoiser<double>(g);
  const int n = 4000;
  for (const sampler_case& c : sampler_cases()) {
    geomhair::rng random(2024);
    batch x = initial_noise(n, 1, 80, random);
    geomhair::sample(c.kind, model, x, geomhair::karras_sigmas(c.steps, 0.002, 80), random, batch(), c.params);
    std::vector<double> samples(x.data(), x.data() + n);
    const double d = diffusion_test::ks_statistic(samples, [&](double v) { return diffusion_test::mixture_cdf(g, v); });
    const double p = diffusion_test::ks_p_value(d, samples.size());
    double mean = 0, m2 = 0;
    for (double v : samples) mean += v / n;
    for (double v : samples) m2 += (v - mean) * (v - mean) / (n - 1);
    Eigen::VectorXd true_mean;
    Eigen::MatrixXd true_cov;
    diffusion_test::mixture_moments(g, true_mean, true_cov);
    MESSAGE(std::string(c.name) << ": KS D = " << d << " p = " << p << ", mean " << mean << " (" << true_mean[0]
                                << "), var " << m2 << " (" << true_cov(0, 0) << ")");
    CHECK(p > 0.01);
    CHECK(std::fabs(mean - true_mean[0]) < 4 * std::sqrt(true_cov(0, 0) / n));
    CHECK(std::fabs(m2 / true_cov(0, 0) - 1) < 0.06);
  }
  // Power: the same KS test rejects samples of a mixture whose components are 20% too wide.
  geomhair::gaussian_mixture wide = g;
  wide.stddevs *= 1.2;
  geomhair::rng random(2024);
  batch x = initial_noise(n, 1, 80, random);
  geomhair::sample_heun(geomhair::gaussian_mixture_denoiser<double>(wide), x, geomhair::karras_sigmas(40, 0.002, 80),
                        random);
  std::vector<double> samples(x.data(), x.data() + n);
  CHECK(diffusion_test::ks_p_value(
            diffusion_test::ks_statistic(samples, [&](double v) { return diffusion_test::mixture_cdf(g, v); }),
            samples.size()) < 1e-3);
}

TEST_CASE("every sampler finds all eight modes of a 2-D ring with their weights") {
  const geomhair::gaussian_mixture g = ring_2d();
  const auto model = geomhair::gaussian_mixture_denoiser<double>(g);
  const int n = 4000;
  Eigen::VectorXd true_mean;
  Eigen::MatrixXd true_cov;
  diffusion_test::mixture_moments(g, true_mean, true_cov);
  for (const sampler_case& c : sampler_cases()) {
    geomhair::rng random(77);
    batch x = initial_noise(n, 2, 80, random);
    geomhair::sample(c.kind, model, x, geomhair::karras_sigmas(c.steps, 0.002, 80), random, batch(), c.params);
    std::vector<int> counts(8, 0);
    double radial_error = 0;
    for (int i = 0; i < n; ++i) {
      const int k = diffusion_test::nearest_component(g, x.row(i));
      ++counts[std::size_t(k)];
      radial_error = std::fmax(radial_error, (x.row(i) - g.means.row(k)).norm());
    }
    const double chi = diffusion_test::chi_square(counts, g.weights);
    const Eigen::RowVector2d mean = x.colwise().mean();
    const Eigen::MatrixXd centered = x.rowwise() - mean;
    const Eigen::Matrix2d cov = centered.transpose() * centered / (n - 1);
    MESSAGE(std::string(c.name) << ": chi2 (7 dof) = " << chi << ", mean (" << mean(0) << ", " << mean(1) << ") vs ("
                                << true_mean[0] << ", " << true_mean[1] << "), cov error " << (cov - true_cov).norm());
    CHECK(chi < 24.32);  // 7 degrees of freedom, p = 0.001
    for (int k = 0; k < 8; ++k) CHECK(counts[std::size_t(k)] > 0);
    CHECK((mean.transpose() - true_mean).norm() < 4 * std::sqrt(true_cov.trace() / n));
    CHECK((cov - true_cov).norm() < 0.08 * true_cov.norm());
    // Each sample lies on its mode: a radius of 6 standard deviations holds all 4000 with overwhelming probability.
    CHECK(radial_error < 6 * 0.2);
  }
}
