#pragma once
/// \file edm_training_loss.hpp
/// The EDM denoiser training loss with a chosen noise density and weighting (k-diffusion's
/// `Denoiser.loss`), split so that any network can be trained with it:
///
///   1. `make_edm_training_batch` draws σ_b from the density (one per row) and ε, and gives the
///      network input c_in·x̃ (x̃ = x0 + σ·ε), its noise-level input c_noise, the output target
///      F_target = (x0 − c_skip·x̃)/c_out and the weight w_F(σ_b);
///   2. the network computes F on its own tape (the neural engine), and
///   3. `edm_training_loss` gives L = mean_b w_b·mean_f (F − F_target)² and ∂L/∂F, to run the tape
///      backwards from. The denoiser of the trained network is edm_precondition(F) with the same
///      σd and noise conditioning.
///
/// `edm_denoiser_loss` evaluates the same loss for any denoiser D (it equals
/// mean_b λ(σ_b)·mean_f (D − x0)² with λ = w_F/c_out²), e.g. to check that an exact denoiser
/// scores lower than a trained one.

#include <string>
#include <vector>

#include "../core/error.hpp"
#include "../core/random.hpp"
#include "denoiser.hpp"
#include "edm_preconditioning.hpp"
#include "sigma_density.hpp"

namespace geomhair {

/// How training noise levels are drawn and the loss weighted. Defaults: EDM's log-normal density
/// and weighting with HAAR's σd = 0.5 (HAAR itself trains with cosine-interpolated and soft-min-snr).
struct edm_training_params {
  sigma_density density = log_normal_density(-1.2, 1.2);
  loss_weighting weighting = loss_weighting::karras;
  double sigma_data = 0.5;
  noise_conditioning noise = noise_conditioning::log_sigma_quarter;
  bool stratified = false;  ///< stratify the σ draws over the batch
};

/// One training batch (B rows of F features).
template <class Scalar>
struct edm_training_batch {
  diffusion_vector<Scalar> sigma;         ///< σ_b
  diffusion_batch<Scalar> noised;         ///< x̃ = x0 + σ·ε
  diffusion_batch<Scalar> network_input;  ///< c_in·x̃
  diffusion_vector<Scalar> noise_input;   ///< c_noise(σ_b)
  diffusion_batch<Scalar> target;         ///< F_target = (x0 − c_skip·x̃)/c_out
  diffusion_vector<Scalar> weight;        ///< w_F(σ_b), k-diffusion's c_weight
  diffusion_vector<Scalar> c_skip;        ///< to form D = c_skip·x̃ + c_out·F
  diffusion_vector<Scalar> c_out;
};

namespace detail {

template <class Scalar>
edm_training_batch<Scalar> make_edm_training_batch(const diffusion_batch_view<Scalar>& x0, rng& random,
                                                   const edm_training_params& p) {
  const char* where = "make_edm_training_batch";
  if (x0.rows() < 1 || x0.cols() < 1) throw error("empty batch", where);
  const Eigen::Index batch = x0.rows(), features = x0.cols();
  const std::vector<double> sigmas = sample_sigma_density(p.density, int(batch), random, p.stratified);
  edm_training_batch<Scalar> t;
  t.sigma.resize(batch);
  t.noise_input.resize(batch);
  t.weight.resize(batch);
  t.c_skip.resize(batch);
  t.c_out.resize(batch);
  t.noised.resize(batch, features);
  t.network_input.resize(batch, features);
  t.target.resize(batch, features);
  for (Eigen::Index b = 0; b < batch; ++b) {
    const double sigma = sigmas[std::size_t(b)];
    const edm_scalings c = edm_preconditioning(sigma, p.sigma_data, p.noise);
    t.sigma[b] = Scalar(sigma);
    t.noise_input[b] = Scalar(c.c_noise);
    t.weight[b] = Scalar(edm_output_loss_weight(p.weighting, sigma, p.sigma_data));
    t.c_skip[b] = Scalar(c.c_skip);
    t.c_out[b] = Scalar(c.c_out);
    for (Eigen::Index f = 0; f < features; ++f) {
      const double noised = double(x0(b, f)) + sigma * random.normal();
      t.noised(b, f) = Scalar(noised);
      t.network_input(b, f) = Scalar(c.c_in * noised);
      t.target(b, f) = Scalar((double(x0(b, f)) - c.c_skip * noised) / c.c_out);
    }
  }
  return t;
}

template <class Scalar>
double edm_training_loss(const edm_training_batch<Scalar>& t, const diffusion_batch_view<Scalar>& output,
                         diffusion_batch<Scalar>* gradient) {
  const Eigen::Index batch = t.target.rows(), features = t.target.cols();
  if (output.rows() != batch || output.cols() != features)
    throw error("network output is " + std::to_string(output.rows()) + " by " + std::to_string(output.cols()) +
                    ", the batch " + std::to_string(batch) + " by " + std::to_string(features),
                "edm_training_loss");
  if (gradient) gradient->resize(batch, features);
  const double n = double(batch) * double(features);
  double loss = 0;
  for (Eigen::Index b = 0; b < batch; ++b) {
    const double w = double(t.weight[b]);
    double row = 0;
    for (Eigen::Index f = 0; f < features; ++f) {
      const double diff = double(output(b, f)) - double(t.target(b, f));
      row += diff * diff;
      if (gradient) (*gradient)(b, f) = Scalar(2.0 * w * diff / n);
    }
    loss += w * row;
  }
  return loss / n;
}

template <class Scalar>
double edm_denoiser_loss(const denoiser_function<Scalar>& model, const diffusion_batch_view<Scalar>& x0, rng& random,
                         const diffusion_batch_view<Scalar>& cond, const edm_training_params& p) {
  const edm_training_batch<Scalar> t = make_edm_training_batch<Scalar>(x0, random, p);
  const diffusion_batch<Scalar> denoised = call_denoiser<Scalar>(model, t.noised, t.sigma, cond, "edm_denoiser_loss");
  // F = (D − c_skip·x̃)/c_out, the network output that would give this D.
  diffusion_batch<Scalar> output(denoised.rows(), denoised.cols());
  for (Eigen::Index b = 0; b < denoised.rows(); ++b)
    output.row(b) = (denoised.row(b) - t.c_skip[b] * t.noised.row(b)) / t.c_out[b];
  return edm_training_loss<Scalar>(t, output, nullptr);
}

}  // namespace detail

#define GEOMHAIR_DIFFUSION_TRAINING_LOSS(Scalar)                                                                       \
  /** Draws σ and ε for the clean batch x0 (B by F) and forms the network's inputs and targets. */                   \
  inline edm_training_batch<Scalar> make_edm_training_batch(const diffusion_batch_view<Scalar>& x0, rng& random,       \
                                                            const edm_training_params& params = {}) {                  \
    return detail::make_edm_training_batch<Scalar>(x0, random, params);                                                \
  }                                                                                                                    \
  /** L = mean_b w_b·mean_f (F − F_target)² for the network output F (B by F); ∂L/∂F into `gradient`. */       \
  inline double edm_training_loss(const edm_training_batch<Scalar>& batch, const diffusion_batch_view<Scalar>& output, \
                                  diffusion_batch<Scalar>* gradient = nullptr) {                                       \
    return detail::edm_training_loss<Scalar>(batch, output, gradient);                                                 \
  }                                                                                                                    \
  /** The same loss for any denoiser D on the clean batch x0 (one draw of σ and ε). */                               \
  inline double edm_denoiser_loss(const denoiser_function<Scalar>& model, const diffusion_batch_view<Scalar>& x0,      \
                                  rng& random,                                                                         \
                                  const diffusion_batch_view<Scalar>& cond = detail::no_condition<Scalar>(),           \
                                  const edm_training_params& params = {}) {                                            \
    return detail::edm_denoiser_loss<Scalar>(model, x0, random, cond, params);                                         \
  }

GEOMHAIR_DIFFUSION_TRAINING_LOSS(double)
GEOMHAIR_DIFFUSION_TRAINING_LOSS(float)
#undef GEOMHAIR_DIFFUSION_TRAINING_LOSS

}  // namespace geomhair
