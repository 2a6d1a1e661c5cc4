#pragma once
/// \file prior_loss.hpp
/// Diffusion-prior losses for optimisation (the prior keeps an optimised latent map among the
/// maps a pre-trained denoiser finds plausible), as reusable components on any denoiser.
///
/// **GeomHair's prior** (paper §3, research code `optimizable_textured_strands.py`), per iteration i
/// of the prior (counted from 0 at the first iteration the prior is active):
///   phase 1, i < N_warmup:  σ_i = karras_sigmas(N_warmup, σmin, σmax)[i], the same for every row;
///                           x̃ = x + σ_i·ε; target = K Euler-ancestral steps along
///                           karras_sigmas(K, σmin, σ_i) = [σ_i, …, σmin, 0] from x̃ with guidance;
///   phase 2, i ≥ N_warmup:  σ_b from the cosine-interpolated density, one per row b;
///                           x̃_b = x_b + σ_b·ε_b; target = one guided denoiser pass D(x̃, σ);
///   loss = ½·mean(mask·(sg(target) − x)²), gradient = mask·(x − target)/N (N = all elements).
/// Unlike the research code (which broadcasts its batch of σ across the map's width) every row has
/// its own σ.
///
/// **Neural Haircut's prior** (`DenoiserWithVariance.loss_wo_logvar`): σ_b from a density,
///   loss = ½·mean(mask·λ(σ_b)·(D(x̃, σ) − x)²) with gradients through the frozen denoiser:
///   ∂loss/∂x = v·∂D/∂x̃ − v, v = mask·λ·(D − x)/N. With λ = "karras" this is k-diffusion's unit-weight
///   loss on the network output, ½·mean(mask·(F − F_target)²), which is what Neural Haircut uses.
///
/// x is the batch of latent patches (B by F, e.g. 32 patches of 32×32×64 flattened channel-last);
/// cond/uncond the conditioning rows (see classifier_free_guidance.hpp); mask B by F, 1 by F
/// (shared by all rows) or empty (all ones).

#include <string>
#include <vector>

#include "../core/error.hpp"
#include "../core/random.hpp"
#include "classifier_free_guidance.hpp"
#include "denoiser.hpp"
#include "edm_preconditioning.hpp"
#include "karras_sigmas.hpp"
#include "samplers.hpp"
#include "sigma_density.hpp"

namespace geomhair {

/// GeomHair's prior schedule; the defaults are the paper's and the research code's.
struct geomhair_prior_params {
  long long warmup_iterations = 10000;  ///< N_warmup
  double sigma_min = 0.5;
  double sigma_max = 80.0;
  double rho = 7.0;
  int warmup_steps = 2;          ///< K: Euler-ancestral steps per warm-up iteration (K levels, then 0)
  double warmup_guidance = 4.0;  ///< classifier-free guidance scale in phase 1
  double guidance = 4.0;         ///< scale of the single pass in phase 2 (the research code keeps 4.0)
  double eta = 1.0;              ///< Euler-ancestral η and noise scale in phase 1
  double s_noise = 1.0;
  /// Phase 2 density: HAAR's training density, over k-diffusion's default range [1e-3, 1e3] that
  /// the research code ends up with (min(σmin, 1e-3), max(σmax, 1e3)); the paper says [σmin, σmax].
  sigma_density density = cosine_interpolated_density(32, 32, 32, 0.5, 1e-3, 1e3);
  bool stratified = false;  ///< stratify the phase-2 draws over the batch (the research code does not)
};

/// Neural Haircut's prior loss parameters.
struct neural_haircut_prior_params {
  sigma_density density = cosine_interpolated_density(32, 32, 32, 0.5, 1e-3, 1e3);
  loss_weighting weighting = loss_weighting::karras;
  double sigma_data = 0.5;
  bool stratified = false;
};

/// One evaluation of a prior loss.
template <class Scalar>
struct prior_loss_result {
  double loss = 0;
  diffusion_batch<Scalar> gradient;  ///< ∂loss/∂x, B by F
  diffusion_batch<Scalar> target;    ///< GeomHair: sg(D), what x is pulled toward; Neural Haircut: D(x̃, σ)
  diffusion_vector<Scalar> sigma;    ///< the noise level of each row
  int phase = 0;                     ///< GeomHair: 1 (warm-up) or 2; Neural Haircut: 0
};

/// 1 while `iteration` < N_warmup, 2 afterwards.
inline int geomhair_prior_phase(long long iteration, const geomhair_prior_params& p) {
  if (iteration < 0) throw error("iteration must be non-negative", "geomhair_prior_phase");
  return iteration < p.warmup_iterations ? 1 : 2;
}

/// σ_i of a warm-up iteration: element i of karras_sigmas(N_warmup, σmin, σmax).
inline double geomhair_prior_warmup_sigma(long long iteration, const geomhair_prior_params& p) {
  if (geomhair_prior_phase(iteration, p) != 1)
    throw error("iteration is past the warm-up", "geomhair_prior_warmup_sigma");
  return karras_sigma(iteration, p.warmup_iterations, p.sigma_min, p.sigma_max, p.rho);
}

/// The local schedule of a warm-up iteration: karras_sigmas(K, σmin, σ_i) (σ_i … σmin, then 0).
inline std::vector<double> geomhair_prior_warmup_steps(double sigma_i, const geomhair_prior_params& p) {
  if (p.warmup_steps < 1) throw error("warmup_steps must be at least 1", "geomhair_prior_warmup_steps");
  if (!(sigma_i >= p.sigma_min)) throw error("sigma_i is below sigma_min", "geomhair_prior_warmup_steps");
  return karras_sigmas(p.warmup_steps, p.sigma_min, sigma_i, p.rho);
}

namespace detail {

template <class Scalar>
void check_prior_inputs(const diffusion_batch_view<Scalar>& x, const diffusion_batch_view<Scalar>& mask,
                        const char* where) {
  if (x.rows() < 1 || x.cols() < 1) throw error("empty batch", where);
  if (mask.size() > 0 && !(mask.cols() == x.cols() && (mask.rows() == x.rows() || mask.rows() == 1)))
    throw error("mask is " + std::to_string(mask.rows()) + " by " + std::to_string(mask.cols()) + " for a " +
                    std::to_string(x.rows()) + " by " + std::to_string(x.cols()) + " batch (need B or 1 rows of F)",
                where);
}

template <class Scalar>
Scalar mask_at(const diffusion_batch_view<Scalar>& mask, Eigen::Index r, Eigen::Index c) {
  if (mask.size() == 0) return Scalar(1);
  return mask(mask.rows() == 1 ? 0 : r, c);
}

// x̃ = x + σ_b·ε_b with ε drawn in row-major order.
template <class Scalar>
diffusion_batch<Scalar> noised(const diffusion_batch_view<Scalar>& x, const diffusion_vector<Scalar>& sigma,
                               rng& random) {
  diffusion_batch<Scalar> out(x.rows(), x.cols());
  for (Eigen::Index r = 0; r < x.rows(); ++r)
    for (Eigen::Index c = 0; c < x.cols(); ++c) out(r, c) = x(r, c) + sigma[r] * Scalar(random.normal());
  return out;
}

template <class Scalar>
diffusion_vector<Scalar> density_sigmas(const sigma_density& density, Eigen::Index n, rng& random, bool stratified) {
  const std::vector<double> s = sample_sigma_density(density, int(n), random, stratified);
  diffusion_vector<Scalar> out(n);
  for (Eigen::Index i = 0; i < n; ++i) out[i] = Scalar(s[std::size_t(i)]);
  return out;
}

template <class Scalar>
prior_loss_result<Scalar> geomhair_prior_loss(const denoiser_function<Scalar>& model,
                                              const diffusion_batch_view<Scalar>& x, long long iteration, rng& random,
                                              const diffusion_batch_view<Scalar>& cond,
                                              const diffusion_batch_view<Scalar>& uncond,
                                              const diffusion_batch_view<Scalar>& mask,
                                              const geomhair_prior_params& p) {
  const char* where = "geomhair_prior_loss";
  check_prior_inputs<Scalar>(x, mask, where);
  prior_loss_result<Scalar> result;
  result.phase = geomhair_prior_phase(iteration, p);
  const Eigen::Index batch = x.rows();
  if (result.phase == 1) {
    const double sigma_i = geomhair_prior_warmup_sigma(iteration, p);
    result.sigma = diffusion_vector<Scalar>::Constant(batch, Scalar(sigma_i));
    result.target = noised<Scalar>(x, result.sigma, random);
    const denoiser_function<Scalar> guided = [&](const diffusion_batch_view<Scalar>& xs,
                                                 const diffusion_vector_view<Scalar>& s,
                                                 const diffusion_batch_view<Scalar>& c) {
      return guided_denoise<Scalar>(model, xs, s, c, uncond, p.warmup_guidance);
    };
    sampler_params sp;
    sp.eta = p.eta;
    sp.s_noise = p.s_noise;
    detail::sample_euler_ancestral<Scalar>(guided, result.target, geomhair_prior_warmup_steps(sigma_i, p),
                                           noise_source(random), cond, sp, sampler_callback<Scalar>());
  } else {
    result.sigma = density_sigmas<Scalar>(p.density, batch, random, p.stratified);
    const diffusion_batch<Scalar> x_noised = noised<Scalar>(x, result.sigma, random);
    result.target = guided_denoise<Scalar>(model, x_noised, result.sigma, cond, uncond, p.guidance);
  }
  const double n = double(x.size());
  result.gradient.resize(batch, x.cols());
  double sum = 0;
  for (Eigen::Index r = 0; r < batch; ++r)
    for (Eigen::Index c = 0; c < x.cols(); ++c) {
      const Scalar m = mask_at<Scalar>(mask, r, c);
      const Scalar diff = x(r, c) - result.target(r, c);
      sum += double(m) * double(diff) * double(diff);
      result.gradient(r, c) = Scalar(double(m) * double(diff) / n);
    }
  result.loss = 0.5 * sum / n;
  return result;
}

template <class Scalar>
prior_loss_result<Scalar> neural_haircut_prior_loss(const differentiable_denoiser<Scalar>& model,
                                                    const diffusion_batch_view<Scalar>& x, rng& random,
                                                    const diffusion_batch_view<Scalar>& cond,
                                                    const diffusion_batch_view<Scalar>& mask,
                                                    const neural_haircut_prior_params& p) {
  const char* where = "neural_haircut_prior_loss";
  check_prior_inputs<Scalar>(x, mask, where);
  if (!model.denoise || !model.vjp) throw error("need both the denoiser and its vjp", where);
  prior_loss_result<Scalar> result;
  const Eigen::Index batch = x.rows();
  result.sigma = density_sigmas<Scalar>(p.density, batch, random, p.stratified);
  const diffusion_batch<Scalar> x_noised = noised<Scalar>(x, result.sigma, random);
  result.target = call_denoiser<Scalar>(model.denoise, x_noised, result.sigma, cond, where);
  const double n = double(x.size());
  diffusion_batch<Scalar> v(batch, x.cols());
  double sum = 0;
  for (Eigen::Index r = 0; r < batch; ++r) {
    const double lambda = edm_loss_weight(p.weighting, double(result.sigma[r]), p.sigma_data);
    for (Eigen::Index c = 0; c < x.cols(); ++c) {
      const double m = double(mask_at<Scalar>(mask, r, c));
      const double diff = double(result.target(r, c)) - double(x(r, c));
      sum += m * lambda * diff * diff;
      v(r, c) = Scalar(m * lambda * diff / n);
    }
  }
  result.loss = 0.5 * sum / n;
  const diffusion_batch<Scalar> through = model.vjp(x_noised, result.sigma, cond, v);
  if (through.rows() != batch || through.cols() != x.cols())
    throw error("the vjp returned a batch of the wrong shape", where);
  result.gradient = through - v;
  return result;
}

}  // namespace detail

#define GEOMHAIR_DIFFUSION_PRIOR_LOSSES(Scalar)                                                                        \
  /** GeomHair's two-phase prior loss at prior iteration `iteration` (see the file comment). */                        \
  inline prior_loss_result<Scalar> geomhair_prior_loss(                                                                \
      const denoiser_function<Scalar>& model, const diffusion_batch_view<Scalar>& x, long long iteration, rng& random, \
      const diffusion_batch_view<Scalar>& cond = detail::no_condition<Scalar>(),                                       \
      const diffusion_batch_view<Scalar>& uncond = detail::no_condition<Scalar>(),                                     \
      const diffusion_batch_view<Scalar>& mask = detail::no_condition<Scalar>(),                                       \
      const geomhair_prior_params& params = {}) {                                                                      \
    return detail::geomhair_prior_loss<Scalar>(model, x, iteration, random, cond, uncond, mask, params);               \
  }                                                                                                                    \
  /** Neural Haircut's weighted denoising loss with gradients through the frozen denoiser. */                          \
  inline prior_loss_result<Scalar> neural_haircut_prior_loss(                                                          \
      const differentiable_denoiser<Scalar>& model, const diffusion_batch_view<Scalar>& x, rng& random,                \
      const diffusion_batch_view<Scalar>& cond = detail::no_condition<Scalar>(),                                       \
      const diffusion_batch_view<Scalar>& mask = detail::no_condition<Scalar>(),                                       \
      const neural_haircut_prior_params& params = {}) {                                                                \
    return detail::neural_haircut_prior_loss<Scalar>(model, x, random, cond, mask, params);                            \
  }

GEOMHAIR_DIFFUSION_PRIOR_LOSSES(double)
GEOMHAIR_DIFFUSION_PRIOR_LOSSES(float)
#undef GEOMHAIR_DIFFUSION_PRIOR_LOSSES

}  // namespace geomhair
