#include "geomhair_test.hpp"

#include <geomhair/diffusion.hpp>

#include <cmath>
#include <memory>

using batch = geomhair::diffusion_batch<double>;

namespace {

// Wraps a denoiser to record every call (rows and the σ it was given).
struct recorder {
  geomhair::denoiser_function<double> inner;
  std::vector<int> rows;
  std::vector<Eigen::VectorXd> sigmas;
};

geomhair::denoiser_function<double> recording(std::shared_ptr<recorder> r) {
  return [r](const auto& x, const auto& s, const auto& c) {
    r->rows.push_back(int(x.rows()));
    r->sigmas.push_back(s);
    return r->inner(x, s, c);
  };
}

geomhair::geomhair_prior_params small_schedule() {
  geomhair::geomhair_prior_params p;
  p.warmup_iterations = 5;
  return p;
}

}  // namespace

TEST_CASE("GeomHair prior: phase boundaries and sigma schedules fall where configured") {
  const geomhair::geomhair_prior_params defaults;
  CHECK(defaults.warmup_iterations == 10000);
  CHECK(defaults.warmup_steps == 2);
  CHECK(defaults.warmup_guidance == 4.0);
  CHECK(geomhair::geomhair_prior_phase(0, defaults) == 1);
  CHECK(geomhair::geomhair_prior_phase(9999, defaults) == 1);
  CHECK(geomhair::geomhair_prior_phase(10000, defaults) == 2);
  const std::vector<double> karras = geomhair::karras_sigmas(10000, 0.5, 80);
  CHECK(geomhair::geomhair_prior_warmup_sigma(0, defaults) == 80.0);
  CHECK(geomhair::geomhair_prior_warmup_sigma(9999, defaults) == doctest::Approx(0.5).epsilon(1e-14));
  for (long long i : {1LL, 1234LL, 9998LL})
    CHECK(geomhair::geomhair_prior_warmup_sigma(i, defaults) == karras[std::size_t(i)]);
  CHECK_THROWS_AS(geomhair::geomhair_prior_warmup_sigma(10000, defaults), geomhair::error);
  // get_sigmas_karras(2, 0.5, σ) = [σ, 0.5, 0].
  const std::vector<double> steps = geomhair::geomhair_prior_warmup_steps(17.0, defaults);
  REQUIRE(steps.size() == 3);
  CHECK(steps[0] == doctest::Approx(17.0).epsilon(1e-15));
  CHECK(steps[1] == doctest::Approx(0.5).epsilon(1e-15));
  CHECK(steps[2] == 0.0);

  // Through the loss: warm-up runs K = 2 guided steps (2 calls of 2B rows, σ_i then σ_min, one σ for
  // every row); phase two one guided pass of 2B rows with a σ per row from the density.
  auto r = std::make_shared<recorder>();
  r->inner = geomhair::gaussian_mixture_denoiser<double>(geomhair::single_gaussian(Eigen::VectorXd::Zero(6), 0.5));
  const auto model = recording(r);
  const geomhair::geomhair_prior_params p = small_schedule();
  geomhair::rng random(1);
  const batch x = batch::Constant(4, 6, 0.3);
  const batch cond = batch::Ones(1, 5);
  for (long long it = 0; it < 8; ++it) {
    r->rows.clear();
    r->sigmas.clear();
    const auto result = geomhair::geomhair_prior_loss(model, x, it, random, cond, batch(), batch(), p);
    if (it < 5) {
      CHECK(result.phase == 1);
      REQUIRE(r->rows.size() == 2);
      CHECK(r->rows[0] == 8);
      CHECK(r->sigmas[0].cwiseAbs().maxCoeff() == doctest::Approx(geomhair::karras_sigma(it, 5, 0.5, 80)));
      CHECK(r->sigmas[0].minCoeff() == r->sigmas[0].maxCoeff());
      CHECK(r->sigmas[1].maxCoeff() == doctest::Approx(0.5).epsilon(1e-14));
      CHECK(result.sigma[0] == doctest::Approx(geomhair::karras_sigma(it, 5, 0.5, 80)));
    } else {
      CHECK(result.phase == 2);
      REQUIRE(r->rows.size() == 1);
      CHECK(r->rows[0] == 8);
      // One σ per row (the two halves of the guidance batch share them).
      CHECK((r->sigmas[0].head(4) - result.sigma).cwiseAbs().maxCoeff() == 0.0);
      CHECK(result.sigma.maxCoeff() > result.sigma.minCoeff());
      for (int b = 0; b < 4; ++b) {
        CHECK(result.sigma[b] >= 1e-3);
        CHECK(result.sigma[b] <= 1e3);
      }
    }
  }
}

TEST_CASE("GeomHair prior: the gradient is mask (x - sg(D)) / N and matches finite differences") {
  const auto model =
      geomhair::gaussian_mixture_denoiser<double>(geomhair::single_gaussian(Eigen::VectorXd::Zero(3), 0.5));
  batch x(2, 3);
  x << 0.5, -1.0, 2.0, 0.1, 0.2, -0.3;
  batch mask(1, 3);
  mask << 1.0, 0.0, 2.0;
  for (long long it : {0LL, 3LL, 7LL}) {
    geomhair::rng random(4);
    const auto result = geomhair::geomhair_prior_loss(model, x, it, random, batch(), batch(), mask, small_schedule());
    // The loss as a function of x with the stop-gradient target held fixed.
    const auto loss_of = [&](const batch& y) {
      double s = 0;
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 3; ++c) s += mask(0, c) * (result.target(r, c) - y(r, c)) * (result.target(r, c) - y(r, c));
      return 0.5 * s / 6.0;
    };
    CHECK(result.loss == doctest::Approx(loss_of(x)).epsilon(1e-14));
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 3; ++c) {
        batch plus = x, minus = x;
        plus(r, c) += 1e-6;
        minus(r, c) -= 1e-6;
        CHECK(result.gradient(r, c) == doctest::Approx((loss_of(plus) - loss_of(minus)) / 2e-6).epsilon(1e-6));
        CHECK(result.gradient(r, c) ==
              doctest::Approx(mask(0, c) * (x(r, c) - result.target(r, c)) / 6.0).epsilon(1e-14));
      }
    // Masked-out features get no gradient.
    CHECK(result.gradient.col(1).cwiseAbs().maxCoeff() == 0.0);
  }
  geomhair::rng random(4);
  CHECK_THROWS_AS(geomhair::geomhair_prior_loss(model, x, 0, random, batch(), batch(), batch::Ones(2, 2)),
                  geomhair::error);
}

TEST_CASE("GeomHair prior: gradient descent on the loss alone pulls x to the prior's mode") {
  // Prior N(μ, 0.5²) in 16 dimensions, x far away; plain gradient descent on the prior loss.
  Eigen::VectorXd mu(16);
  for (int i = 0; i < 16; ++i) mu[i] = std::sin(double(i));
  const auto model = geomhair::gaussian_mixture_denoiser<double>(geomhair::single_gaussian(mu, 0.5));
  geomhair::geomhair_prior_params p;
  p.warmup_iterations = 100;
  batch x = batch::Constant(8, 16, 3.0);
  const double start = (x.rowwise() - mu.transpose()).rowwise().norm().mean();
  geomhair::rng random(2);
  double last_loss = 0;
  for (long long it = 0; it < 400; ++it) {
    const auto result = geomhair::geomhair_prior_loss(model, x, it, random, batch(), batch(), batch(), p);
    x -= 64.0 * result.gradient;  // the gradient is (x − target)/N with N = 128: half-way to the target
    last_loss = result.loss;
  }
  const double end = (x.rowwise() - mu.transpose()).rowwise().norm().mean();
  const Eigen::RowVectorXd batch_mean = x.colwise().mean();
  MESSAGE("mean distance to the mode: " << start << " -> " << end << ", batch mean error "
                                        << (batch_mean - mu.transpose()).norm() << ", last loss " << last_loss);
  CHECK(end < 0.25 * start);
  CHECK((batch_mean - mu.transpose()).norm() < 0.1 * start);
}

TEST_CASE("Neural Haircut prior: weighted denoising loss with gradients through the denoiser") {
  geomhair::gaussian_mixture g;
  g.means.resize(2, 3);
  g.means << -1.0, 0.5, 0.0, 1.0, -0.5, 0.5;
  g.stddevs = Eigen::Vector2d(0.4, 0.6);
  g.weights = Eigen::Vector2d(0.6, 0.4);
  const auto model = geomhair::differentiable_gaussian_mixture_denoiser<double>(g);
  batch x(2, 3), mask(2, 3);
  x << 0.3, -0.2, 0.4, -0.8, 0.1, 0.9;
  mask << 1, 1, 0.5, 2, 1, 1;
  for (auto w :
       {geomhair::loss_weighting::karras, geomhair::loss_weighting::soft_min_snr, geomhair::loss_weighting::snr}) {
    geomhair::neural_haircut_prior_params p;
    p.weighting = w;
    p.density = geomhair::log_uniform_density(0.3, 3.0);
    // The same seed gives the same σ and ε, so the loss is a deterministic function of x.
    const auto loss_of = [&](const batch& y) {
      geomhair::rng random(8);
      return geomhair::neural_haircut_prior_loss(model, y, random, batch(), mask, p).loss;
    };
    geomhair::rng random(8);
    const auto result = geomhair::neural_haircut_prior_loss(model, x, random, batch(), mask, p);
    // The value: ½ mean(mask λ (D − x)²).
    double expected = 0;
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 3; ++c)
        expected += mask(r, c) * geomhair::edm_loss_weight(w, result.sigma[r], 0.5) *
                    std::pow(result.target(r, c) - x(r, c), 2);
    CHECK(result.loss == doctest::Approx(0.5 * expected / 6).epsilon(1e-13));
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 3; ++c) {
        batch plus = x, minus = x;
        plus(r, c) += 1e-6;
        minus(r, c) -= 1e-6;
        CHECK(result.gradient(r, c) == doctest::Approx((loss_of(plus) - loss_of(minus)) / 2e-6).epsilon(1e-6));
      }
  }
  // With "karras" weighting the loss is k-diffusion's unit-weight loss on the network output:
  // ½ mean((F − F_target)²) with F = (D − c_skip x̃)/c_out and F_target = (x − c_skip x̃)/c_out.
  geomhair::neural_haircut_prior_params p;
  geomhair::rng random(8);
  const auto result = geomhair::neural_haircut_prior_loss(model, x, random, batch(), batch(), p);
  double f_loss = 0;
  for (int r = 0; r < 2; ++r) {
    const geomhair::edm_scalings c = geomhair::edm_preconditioning(result.sigma[r], 0.5);
    for (int j = 0; j < 3; ++j) f_loss += std::pow((result.target(r, j) - x(r, j)) / c.c_out, 2);
  }
  CHECK(result.loss == doctest::Approx(0.5 * f_loss / 6).epsilon(1e-12));
}
