#include "geomhair_test.hpp"

#include <geomhair/diffusion.hpp>

#include <cmath>

using batch = geomhair::diffusion_batch<double>;

TEST_CASE("EDM training batch: inputs, targets and weights are k-diffusion's") {
  geomhair::rng random(3);
  batch x0(3, 4);
  x0 << 0.1, -0.2, 0.3, 0.4, 1.0, 0.5, -0.5, 0.0, -1.0, 2.0, 0.25, -0.75;
  geomhair::edm_training_params p;
  p.weighting = geomhair::loss_weighting::soft_min_snr;
  p.noise = geomhair::noise_conditioning::raw_sigma;
  const auto t = geomhair::make_edm_training_batch(x0, random, p);
  for (int b = 0; b < 3; ++b) {
    const geomhair::edm_scalings c = geomhair::edm_preconditioning(t.sigma[b], 0.5, p.noise);
    CHECK(t.noise_input[b] == t.sigma[b]);
    CHECK(t.weight[b] == doctest::Approx(geomhair::edm_output_loss_weight(p.weighting, t.sigma[b], 0.5)));
    for (int f = 0; f < 4; ++f) {
      CHECK(t.network_input(b, f) == doctest::Approx(c.c_in * t.noised(b, f)).epsilon(1e-14));
      CHECK(t.target(b, f) == doctest::Approx((x0(b, f) - c.c_skip * t.noised(b, f)) / c.c_out).epsilon(1e-13));
      // The target is the network output that makes D exact: c_skip x̃ + c_out F_target = x0.
      CHECK(t.c_skip[b] * t.noised(b, f) + t.c_out[b] * t.target(b, f) == doctest::Approx(x0(b, f)).epsilon(1e-12));
    }
  }
  // The loss and its gradient with respect to the network output.
  batch output = t.target;
  output(1, 2) += 0.3;
  output(2, 0) -= 0.1;
  batch gradient;
  const double loss = geomhair::edm_training_loss(t, output, &gradient);
  CHECK(loss == doctest::Approx((t.weight[1] * 0.09 + t.weight[2] * 0.01) / 12).epsilon(1e-12));
  for (int b = 0; b < 3; ++b)
    for (int f = 0; f < 4; ++f) {
      batch plus = output, minus = output;
      plus(b, f) += 1e-6;
      minus(b, f) -= 1e-6;
      const double fd = (geomhair::edm_training_loss(t, plus) - geomhair::edm_training_loss(t, minus)) / 2e-6;
      CHECK(gradient(b, f) == doctest::Approx(fd).epsilon(1e-6));
    }
  CHECK(geomhair::edm_training_loss(t, t.target) == 0.0);
  CHECK_THROWS_AS(geomhair::edm_training_loss(t, batch::Zero(2, 4)), geomhair::error);
}

TEST_CASE("the exact denoiser of N(0, sigma_data^2) has unit expected EDM loss at every sigma") {
  // λ_karras(σ)·E‖D* − x0‖² = (σ² + σd²)/(σσd)² · σ²σd²/(σ² + σd²) = 1 per feature.
  const auto exact =
      geomhair::gaussian_mixture_denoiser<double>(geomhair::single_gaussian(Eigen::VectorXd::Zero(8), 0.5));
  geomhair::rng random(12);
  const Eigen::MatrixXd data =
      geomhair::sample_gaussian_mixture(geomhair::single_gaussian(Eigen::VectorXd::Zero(8), 0.5), 4000, random);
  const batch x0 = data;
  const double loss = geomhair::edm_denoiser_loss(exact, x0, random);
  MESSAGE("Monte Carlo EDM loss of the exact denoiser: " << loss);
  CHECK(loss == doctest::Approx(1.0).epsilon(0.03));
  // A worse denoiser (too little shrinkage) scores higher on the same draws.
  const auto worse =
      geomhair::gaussian_mixture_denoiser<double>(geomhair::single_gaussian(Eigen::VectorXd::Zero(8), 0.7));
  geomhair::rng r1(5), r2(5);
  CHECK(geomhair::edm_denoiser_loss(worse, x0, r1) > geomhair::edm_denoiser_loss(exact, x0, r2));
}
