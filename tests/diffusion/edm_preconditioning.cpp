#include "geomhair_test.hpp"

#include <geomhair/diffusion/edm_preconditioning.hpp>
#include <geomhair/diffusion/gaussian_mixture_denoiser.hpp>

#include <cmath>

TEST_CASE("edm_preconditioning matches the reference at sigma = 1, sigma_data = 0.5") {
  const geomhair::edm_scalings c = geomhair::edm_preconditioning(1.0, 0.5);
  CHECK(c.c_skip == doctest::Approx(0.2).epsilon(1e-12));
  CHECK(c.c_out == doctest::Approx(0.4472135955).epsilon(1e-10));
  CHECK(c.c_in == doctest::Approx(0.894427191).epsilon(1e-9));
  CHECK(c.c_noise == 0.0);
  CHECK(geomhair::edm_loss_weight(geomhair::loss_weighting::karras, 1.0, 0.5) == doctest::Approx(5.0).epsilon(1e-14));
  CHECK(geomhair::edm_preconditioning(1.0, 0.5, geomhair::noise_conditioning::raw_sigma).c_noise == 1.0);
  CHECK(geomhair::edm_preconditioning(std::exp(2.0), 0.5).c_noise == doctest::Approx(0.5).epsilon(1e-15));
}

TEST_CASE("EDM coefficients satisfy the design constraints of Karras et al. Appendix B.6") {
  for (double sd : {0.25, 0.5, 1.0}) {
    for (double sigma : {0.002, 0.1, 0.5, 1.0, 7.3, 80.0}) {
      const geomhair::edm_scalings c = geomhair::edm_preconditioning(sigma, sd);
      // Unit variance of the network input: c_in² (σ² + σd²) = 1.
      CHECK(c.c_in * c.c_in * (sigma * sigma + sd * sd) == doctest::Approx(1.0).epsilon(1e-14));
      // Unit variance of the training target F = (x0 − c_skip (x0 + σ ε))/c_out for Var(x0) = σd².
      const double target_var =
          ((1 - c.c_skip) * (1 - c.c_skip) * sd * sd + c.c_skip * c.c_skip * sigma * sigma) / (c.c_out * c.c_out);
      CHECK(target_var == doctest::Approx(1.0).epsilon(1e-12));
      // c_skip minimises c_out: c_out² = σ²·c_skip·... = σ² σd² / (σ² + σd²).
      CHECK(c.c_out * c.c_out == doctest::Approx(sigma * sigma * c.c_skip).epsilon(1e-14));
      // λ = w_F / c_out² for every weighting; karras is EDM's λ = 1/c_out².
      for (auto w :
           {geomhair::loss_weighting::karras, geomhair::loss_weighting::soft_min_snr, geomhair::loss_weighting::snr})
        CHECK(geomhair::edm_loss_weight(w, sigma, sd) ==
              doctest::Approx(geomhair::edm_output_loss_weight(w, sigma, sd) / (c.c_out * c.c_out)).epsilon(1e-12));
      CHECK(geomhair::edm_loss_weight(geomhair::loss_weighting::karras, sigma, sd) ==
            doctest::Approx(1.0 / (c.c_out * c.c_out)).epsilon(1e-13));
      // snr: the ε-prediction loss ‖ε̂ − ε‖² = ‖D − x0‖²/σ².
      CHECK(geomhair::edm_loss_weight(geomhair::loss_weighting::snr, sigma, sd) ==
            doctest::Approx(1.0 / (sigma * sigma)).epsilon(1e-13));
      // soft-min-snr in k-diffusion's form: w_F = snr/(1 + snr)² with snr = σd²/σ².
      const double snr = sd * sd / (sigma * sigma);
      CHECK(geomhair::edm_output_loss_weight(geomhair::loss_weighting::soft_min_snr, sigma, sd) ==
            doctest::Approx(snr / ((1 + snr) * (1 + snr))).epsilon(1e-12));
    }
  }
  CHECK(geomhair::parse_loss_weighting("soft-min-snr") == geomhair::loss_weighting::soft_min_snr);
  CHECK_THROWS_AS(geomhair::parse_loss_weighting("min-snr"), geomhair::error);
  CHECK_THROWS_AS(geomhair::edm_preconditioning(0.0, 0.5), geomhair::error);
  CHECK_THROWS_AS(geomhair::edm_preconditioning(1.0, -0.5), geomhair::error);
}

TEST_CASE("edm_precondition wraps a network as c_skip x + c_out F(c_in x, c_noise)") {
  using batch = geomhair::diffusion_batch<double>;
  batch seen_x;
  Eigen::VectorXd seen_noise;
  const geomhair::denoiser_function<double> network = [&](const geomhair::diffusion_batch_view<double>& x,
                                                          const geomhair::diffusion_vector_view<double>& c_noise,
                                                          const geomhair::diffusion_batch_view<double>& cond) {
    seen_x = x;
    seen_noise = c_noise;
    batch out = x.array() * 2.0 + 1.0;
    if (cond.cols() == 1) out.col(0) += cond.col(0);
    return out;
  };
  const auto denoiser = geomhair::edm_precondition<double>(network, 0.5);
  batch x(2, 3);
  x << 1, 2, 3, -4, 5, -6;
  Eigen::VectorXd sigma(2);
  sigma << 0.3, 11.0;
  batch cond(2, 1);
  cond << 10, 20;
  const batch d = denoiser(x, sigma, cond);
  for (int b = 0; b < 2; ++b) {
    const geomhair::edm_scalings c = geomhair::edm_preconditioning(sigma[b], 0.5);
    CHECK(seen_noise[b] == doctest::Approx(c.c_noise));
    for (int f = 0; f < 3; ++f) {
      CHECK(seen_x(b, f) == doctest::Approx(c.c_in * x(b, f)));
      const double net = 2 * c.c_in * x(b, f) + 1 + (f == 0 ? cond(b, 0) : 0.0);
      CHECK(d(b, f) == doctest::Approx(c.c_skip * x(b, f) + c.c_out * net).epsilon(1e-13));
    }
  }
  // For N(0, σd²) data the optimal network output is 0: the preconditioned zero network is the exact denoiser.
  const auto zero = geomhair::edm_precondition<double>(
      [](const geomhair::diffusion_batch_view<double>& in, const geomhair::diffusion_vector_view<double>&,
         const geomhair::diffusion_batch_view<double>&) { return batch(batch::Zero(in.rows(), in.cols())); },
      0.5);
  const auto exact =
      geomhair::gaussian_mixture_denoiser<double>(geomhair::single_gaussian(Eigen::VectorXd::Zero(3), 0.5));
  CHECK((zero(x, sigma, batch()) - exact(x, sigma, batch())).cwiseAbs().maxCoeff() < 1e-14);
}
