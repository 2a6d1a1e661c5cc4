#pragma once
/// \file edm_preconditioning.hpp
/// EDM preconditioning (Karras et al. 2022, Table 1) and the loss weightings of k-diffusion.
///
/// A network F is wrapped into a denoiser D(x, σ) = c_skip(σ)·x + c_out(σ)·F(c_in(σ)·x, c_noise(σ)):
///   c_skip = σd² / (σ² + σd²),  c_out = σ·σd / √(σ² + σd²),  c_in = 1 / √(σ² + σd²),
///   c_noise = ln(σ)/4 (EDM) or σ itself (k-diffusion's Denoiser passes raw σ; HAAR's U-Net embeds it).
///
/// Loss weightings, named as k-diffusion's `Denoiser(weighting=...)`. k-diffusion weights the loss
/// of the network output, w_F(σ)·‖F − F_target‖², with F_target = (x0 − c_skip·x̃)/c_out; since
/// F − F_target = (D − x0)/c_out this is λ(σ)·‖D − x0‖² with λ = w_F / c_out²:
///   "karras"        w_F = 1                          λ = 1/c_out² = (σ² + σd²)/(σ·σd)²   (EDM's λ)
///   "soft-min-snr"  w_F = (σ·σd)² / (σ² + σd²)²      λ = 1/(σ² + σd²)
///   "snr"           w_F = σd² / (σ² + σd²)           λ = 1/σ²  (the ε-prediction loss)

#include <cmath>
#include <string>

#include "../core/error.hpp"
#include "denoiser.hpp"

namespace geomhair {

/// What the network receives as its noise-level input.
enum class noise_conditioning {
  log_sigma_quarter,  ///< c_noise = ln(σ)/4 (EDM)
  raw_sigma,          ///< c_noise = σ (k-diffusion's Denoiser, HAAR)
};

/// The four EDM coefficients at one noise level.
struct edm_scalings {
  double c_skip = 0;
  double c_out = 0;
  double c_in = 0;
  double c_noise = 0;
};

/// c_skip, c_out, c_in, c_noise at σ > 0 for data of standard deviation σd > 0.
inline edm_scalings edm_preconditioning(double sigma, double sigma_data = 0.5,
                                        noise_conditioning noise = noise_conditioning::log_sigma_quarter) {
  if (!(sigma > 0) || !std::isfinite(sigma))
    throw error("sigma must be positive and finite, got " + std::to_string(sigma), "edm_preconditioning");
  if (!(sigma_data > 0) || !std::isfinite(sigma_data))
    throw error("sigma_data must be positive, got " + std::to_string(sigma_data), "edm_preconditioning");
  const double s2 = sigma * sigma + sigma_data * sigma_data;
  edm_scalings c;
  c.c_skip = sigma_data * sigma_data / s2;
  c.c_out = sigma * sigma_data / std::sqrt(s2);
  c.c_in = 1.0 / std::sqrt(s2);
  c.c_noise = noise == noise_conditioning::log_sigma_quarter ? std::log(sigma) / 4.0 : sigma;
  return c;
}

/// Loss weightings (see the file comment).
enum class loss_weighting { karras, soft_min_snr, snr };

/// "karras", "soft-min-snr" or "snr" (k-diffusion's names).
inline loss_weighting parse_loss_weighting(const std::string& name) {
  if (name == "karras") return loss_weighting::karras;
  if (name == "soft-min-snr") return loss_weighting::soft_min_snr;
  if (name == "snr") return loss_weighting::snr;
  throw error("unknown loss weighting '" + name + "' (karras, soft-min-snr, snr)", "parse_loss_weighting");
}
inline const char* loss_weighting_name(loss_weighting w) {
  switch (w) {
    case loss_weighting::karras:
      return "karras";
    case loss_weighting::soft_min_snr:
      return "soft-min-snr";
    case loss_weighting::snr:
      return "snr";
  }
  return "?";
}

/// k-diffusion's `Denoiser.weighting(σ)`: the weight w_F of the network-output loss ‖F − F_target‖².
inline double edm_output_loss_weight(loss_weighting w, double sigma, double sigma_data = 0.5) {
  const double sd2 = sigma_data * sigma_data;
  const double s2 = sigma * sigma;
  switch (w) {
    case loss_weighting::karras:
      return 1.0;
    case loss_weighting::soft_min_snr:
      return s2 * sd2 / ((s2 + sd2) * (s2 + sd2));
    case loss_weighting::snr:
      return sd2 / (s2 + sd2);
  }
  return 1.0;
}

/// λ(σ), the weight of the denoiser loss ‖D − x0‖² (= w_F / c_out²); "karras" gives EDM's λ = 1/c_out².
inline double edm_loss_weight(loss_weighting w, double sigma, double sigma_data = 0.5) {
  if (!(sigma > 0)) throw error("sigma must be positive, got " + std::to_string(sigma), "edm_loss_weight");
  const double sd2 = sigma_data * sigma_data;
  const double s2 = sigma * sigma;
  switch (w) {
    case loss_weighting::karras:
      return (s2 + sd2) / (s2 * sd2);
    case loss_weighting::soft_min_snr:
      return 1.0 / (s2 + sd2);
    case loss_weighting::snr:
      return 1.0 / s2;
  }
  return 1.0;
}

/// Wraps a network F into the preconditioned denoiser D = c_skip·x + c_out·F(c_in·x, c_noise, cond).
///
/// `network` has the denoiser signature, but receives the scaled input c_in·x (B by F) and the
/// noise-level input c_noise (B) in place of x and σ; it returns F (B by F).
template <class Scalar>
denoiser_function<Scalar> edm_precondition(denoiser_function<Scalar> network, double sigma_data = 0.5,
                                           noise_conditioning noise = noise_conditioning::log_sigma_quarter) {
  if (!network) throw error("no network given", "edm_precondition");
  return [network = std::move(network), sigma_data, noise](const diffusion_batch_view<Scalar>& x,
                                                           const diffusion_vector_view<Scalar>& sigma,
                                                           const diffusion_batch_view<Scalar>& cond) {
    const Eigen::Index batch = x.rows();
    if (sigma.size() != batch)
      throw error("got " + std::to_string(sigma.size()) + " noise levels for a batch of " + std::to_string(batch),
                  "edm_precondition");
    diffusion_batch<Scalar> scaled(batch, x.cols());
    diffusion_vector<Scalar> c_noise(batch);
    diffusion_vector<Scalar> c_skip(batch), c_out(batch);
    for (Eigen::Index b = 0; b < batch; ++b) {
      const edm_scalings c = edm_preconditioning(double(sigma[b]), sigma_data, noise);
      scaled.row(b) = x.row(b) * Scalar(c.c_in);
      c_noise[b] = Scalar(c.c_noise);
      c_skip[b] = Scalar(c.c_skip);
      c_out[b] = Scalar(c.c_out);
    }
    const diffusion_batch<Scalar> f = detail::call_denoiser<Scalar>(network, scaled, c_noise, cond, "edm_precondition");
    diffusion_batch<Scalar> denoised(batch, x.cols());
    for (Eigen::Index b = 0; b < batch; ++b) denoised.row(b) = c_skip[b] * x.row(b) + c_out[b] * f.row(b);
    return denoised;
  };
}

}  // namespace geomhair
