#pragma once
/// \file samplers.hpp
/// Samplers of k-diffusion (`k_diffusion/sampling.py`), line for line: Euler and Heun with EDM's
/// stochastic churn (Karras et al. 2022, Algorithm 2), Euler-ancestral, DPM-Solver++(2M).
///
/// Each takes a denoiser (see denoiser.hpp), the batch x (B by F, updated in place: the initial
/// noise σ0·ε on entry, the sample on return), the noise levels σ0 > σ1 > ... ≥ 0 (a schedule such
/// as `karras_sigmas`, its trailing 0 included), a source of Gaussian draws (a geomhair::rng, or any
/// other `noise_source`), the conditioning rows, the parameters and an optional per-step callback.
/// Every row uses the same σ_i, as k-diffusion's `sigmas[i] * s_in`.
///
/// Determinism: draws are taken in row-major order of x, only when a step needs them (k-diffusion's
/// Heun/Euler draw ε on every step and discard it when γ = 0; the formulas are the same).

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "../core/error.hpp"
#include "../core/random.hpp"
#include "denoiser.hpp"

namespace geomhair {

/// Where a sampler's Gaussian draws come from.
class noise_source {
 public:
  /// Standard normal draws from `random` (kept by reference: it must outlive the source).
  noise_source(rng& random) : random_(&random) {}  // NOLINT: implicit on purpose, samplers take an rng
  /// Every draw is `value` (the `geomhair edm toy --noise Z` mode; 0 makes a sampler deterministic).
  static noise_source constant(double value) {
    noise_source s;
    s.constant_ = value;
    return s;
  }
  /// Draws from a function, one value per call (e.g. replaying another program's noise).
  static noise_source from_function(std::function<double()> draw) {
    noise_source s;
    s.draw_ = std::move(draw);
    return s;
  }

  double next() const {
    if (random_) return random_->normal();
    if (draw_) return draw_();
    return constant_;
  }
  /// Fills `out` with draws in row-major order.
  template <class Matrix>
  void fill(Matrix& out) const {
    for (Eigen::Index r = 0; r < out.rows(); ++r)
      for (Eigen::Index c = 0; c < out.cols(); ++c) out(r, c) = typename Matrix::Scalar(next());
  }

 private:
  noise_source() = default;
  rng* random_ = nullptr;
  std::function<double()> draw_;
  double constant_ = 0.0;
};

/// Parameters of the samplers; each sampler reads only the fields listed for it.
struct sampler_params {
  double s_churn = 0.0;  ///< Euler, Heun: total churn; γ_i = min(s_churn/N, √2 − 1) (N = steps)
  double s_tmin = 0.0;   ///< Euler, Heun: churn only where s_tmin ≤ σ_i ≤ s_tmax
  double s_tmax = std::numeric_limits<double>::infinity();
  double s_noise = 1.0;  ///< Euler, Heun, Euler-ancestral: scale of the added noise
  double eta = 1.0;      ///< Euler-ancestral: 0 deterministic (Euler), 1 full ancestral step
};

/// What a sampler reports after evaluating the denoiser at step i (k-diffusion's callback dict).
template <class Scalar>
struct sampler_step {
  sampler_step(int i_, double sigma_, double sigma_hat_, const diffusion_batch_view<Scalar>& x_,
               const diffusion_batch_view<Scalar>& denoised_)
      : i(i_), sigma(sigma_), sigma_hat(sigma_hat_), x(x_), denoised(denoised_) {}
  int i;
  double sigma;                           ///< σ_i
  double sigma_hat;                       ///< σ̂_i = σ_i·(1 + γ_i), where the denoiser was evaluated
  diffusion_batch_view<Scalar> x;         ///< the state the denoiser saw
  diffusion_batch_view<Scalar> denoised;  ///< D(x, σ̂_i)
};
template <class Scalar>
using sampler_callback = std::function<void(const sampler_step<Scalar>&)>;

/// σ_down and σ_up of an ancestral step from σ_from to σ_to (k-diffusion's `get_ancestral_step`):
/// σ_up = min(σ_to, η·√(σ_to²(σ_from² − σ_to²)/σ_from²)), σ_down = √(σ_to² − σ_up²); η = 0 gives (σ_to, 0).
struct ancestral_step {
  double sigma_down = 0;
  double sigma_up = 0;
};
inline ancestral_step get_ancestral_step(double sigma_from, double sigma_to, double eta = 1.0) {
  if (eta == 0.0) return {sigma_to, 0.0};
  if (!(sigma_from > 0)) throw error("sigma_from must be positive", "get_ancestral_step");
  const double up =
      std::fmin(sigma_to, eta * std::sqrt(sigma_to * sigma_to * (sigma_from * sigma_from - sigma_to * sigma_to) /
                                          (sigma_from * sigma_from)));
  return {std::sqrt(sigma_to * sigma_to - up * up), up};
}

/// The samplers by name (`geomhair edm toy --sampler`).
enum class sampler_kind { euler, euler_ancestral, heun, dpmpp_2m };
inline sampler_kind parse_sampler_kind(const std::string& name) {
  if (name == "euler") return sampler_kind::euler;
  if (name == "euler-ancestral" || name == "euler_ancestral") return sampler_kind::euler_ancestral;
  if (name == "heun") return sampler_kind::heun;
  if (name == "dpmpp-2m" || name == "dpmpp_2m") return sampler_kind::dpmpp_2m;
  throw error("unknown sampler '" + name + "' (euler, euler-ancestral, heun, dpmpp-2m)", "parse_sampler_kind");
}

namespace detail {

inline void check_sigmas(const std::vector<double>& sigmas, const char* where) {
  if (sigmas.size() < 2) throw error("need at least two noise levels (one step)", where);
  for (std::size_t i = 0; i < sigmas.size(); ++i) {
    if (!(sigmas[i] >= 0) || !std::isfinite(sigmas[i]))
      throw error("noise level " + std::to_string(i) + " is " + std::to_string(sigmas[i]) + "; need finite σ ≥ 0",
                  where);
    if (i + 1 < sigmas.size() && !(sigmas[i] > 0))
      throw error("only the last noise level may be 0 (level " + std::to_string(i) + ")", where);
  }
}

template <class Scalar>
void report(const sampler_callback<Scalar>& callback, int i, double sigma, double sigma_hat,
            const diffusion_batch_view<Scalar>& x, const diffusion_batch_view<Scalar>& denoised) {
  if (callback) callback(sampler_step<Scalar>(i, sigma, sigma_hat, x, denoised));
}

// Euler (heun = false) and Heun (heun = true) steps with churn: Karras et al. Algorithm 2.
template <class Scalar>
void sample_euler_heun(bool heun, const denoiser_function<Scalar>& model, Eigen::Ref<diffusion_batch<Scalar>> x,
                       const std::vector<double>& sigmas, const noise_source& noise,
                       const diffusion_batch_view<Scalar>& cond, const sampler_params& p,
                       const sampler_callback<Scalar>& callback) {
  const char* where = heun ? "sample_heun" : "sample_euler";
  check_sigmas(sigmas, where);
  const Eigen::Index batch = x.rows();
  const int steps = int(sigmas.size()) - 1;
  diffusion_batch<Scalar> eps(batch, x.cols());
  for (int i = 0; i < steps; ++i) {
    const double sigma = sigmas[std::size_t(i)], sigma_next = sigmas[std::size_t(i) + 1];
    const double gamma =
        (p.s_tmin <= sigma && sigma <= p.s_tmax) ? std::fmin(p.s_churn / double(steps), std::sqrt(2.0) - 1.0) : 0.0;
    const double sigma_hat = sigma * (gamma + 1.0);
    if (gamma > 0) {
      noise.fill(eps);
      x += eps * Scalar(p.s_noise * std::sqrt(sigma_hat * sigma_hat - sigma * sigma));
    }
    const diffusion_vector<Scalar> s_hat = diffusion_vector<Scalar>::Constant(batch, Scalar(sigma_hat));
    const diffusion_batch<Scalar> denoised = call_denoiser<Scalar>(model, x, s_hat, cond, where);
    const diffusion_batch<Scalar> d = (x - denoised) / Scalar(sigma_hat);
    report<Scalar>(callback, i, sigma, sigma_hat, x, denoised);
    const Scalar dt = Scalar(sigma_next - sigma_hat);
    if (!heun || sigma_next == 0) {
      x += d * dt;
    } else {
      const diffusion_batch<Scalar> x_2 = x + d * dt;
      const diffusion_vector<Scalar> s_next = diffusion_vector<Scalar>::Constant(batch, Scalar(sigma_next));
      const diffusion_batch<Scalar> denoised_2 = call_denoiser<Scalar>(model, x_2, s_next, cond, where);
      const diffusion_batch<Scalar> d_2 = (x_2 - denoised_2) / Scalar(sigma_next);
      x += (d + d_2) * (dt / Scalar(2));
    }
  }
}

template <class Scalar>
void sample_euler_ancestral(const denoiser_function<Scalar>& model, Eigen::Ref<diffusion_batch<Scalar>> x,
                            const std::vector<double>& sigmas, const noise_source& noise,
                            const diffusion_batch_view<Scalar>& cond, const sampler_params& p,
                            const sampler_callback<Scalar>& callback) {
  const char* where = "sample_euler_ancestral";
  check_sigmas(sigmas, where);
  const Eigen::Index batch = x.rows();
  diffusion_batch<Scalar> eps(batch, x.cols());
  for (int i = 0; i + 1 < int(sigmas.size()); ++i) {
    const double sigma = sigmas[std::size_t(i)], sigma_next = sigmas[std::size_t(i) + 1];
    const diffusion_vector<Scalar> s = diffusion_vector<Scalar>::Constant(batch, Scalar(sigma));
    const diffusion_batch<Scalar> denoised = call_denoiser<Scalar>(model, x, s, cond, where);
    const ancestral_step step = get_ancestral_step(sigma, sigma_next, p.eta);
    report<Scalar>(callback, i, sigma, sigma, x, denoised);
    const diffusion_batch<Scalar> d = (x - denoised) / Scalar(sigma);
    x += d * Scalar(step.sigma_down - sigma);
    if (sigma_next > 0) {
      noise.fill(eps);
      x += eps * Scalar(p.s_noise * step.sigma_up);
    }
  }
}

template <class Scalar>
void sample_dpmpp_2m(const denoiser_function<Scalar>& model, Eigen::Ref<diffusion_batch<Scalar>> x,
                     const std::vector<double>& sigmas, const diffusion_batch_view<Scalar>& cond,
                     const sampler_callback<Scalar>& callback) {
  const char* where = "sample_dpmpp_2m";
  check_sigmas(sigmas, where);
  const Eigen::Index batch = x.rows();
  diffusion_batch<Scalar> old_denoised;
  for (int i = 0; i + 1 < int(sigmas.size()); ++i) {
    const double sigma = sigmas[std::size_t(i)], sigma_next = sigmas[std::size_t(i) + 1];
    const diffusion_vector<Scalar> s = diffusion_vector<Scalar>::Constant(batch, Scalar(sigma));
    diffusion_batch<Scalar> denoised = call_denoiser<Scalar>(model, x, s, cond, where);
    report<Scalar>(callback, i, sigma, sigma, x, denoised);
    if (sigma_next == 0) {
      // t_next = −ln 0 = ∞: the exponential-integrator step lands on the denoised estimate.
      x = denoised;
    } else {
      const double t = -std::log(sigma), t_next = -std::log(sigma_next);
      const double h = t_next - t;
      const Scalar ratio = Scalar(sigma_next / sigma);  // sigma_fn(t_next) / sigma_fn(t)
      const Scalar weight = Scalar(-std::expm1(-h));    // −(−h).expm1()
      if (old_denoised.size() == 0) {
        x = ratio * x + weight * denoised;
      } else {
        const double h_last = t - (-std::log(sigmas[std::size_t(i) - 1]));
        const double r = h_last / h;
        const Scalar a = Scalar(1.0 + 1.0 / (2.0 * r)), b = Scalar(1.0 / (2.0 * r));
        x = ratio * x + weight * (a * denoised - b * old_denoised);
      }
    }
    old_denoised = std::move(denoised);
  }
}

}  // namespace detail

// The public samplers, for float and double batches (overloads rather than templates so that a
// lambda passes as the model and an Eigen::Map of a tensor passes as x without naming the scalar).

#define GEOMHAIR_DIFFUSION_SAMPLERS(Scalar)                                                                            \
  /** Euler steps with optional churn (k-diffusion `sample_euler`; reads s_churn, s_tmin, s_tmax, s_noise). */         \
  inline void sample_euler(const denoiser_function<Scalar>& model, Eigen::Ref<diffusion_batch<Scalar>> x,              \
                           const std::vector<double>& sigmas, const noise_source& noise,                               \
                           const diffusion_batch_view<Scalar>& cond = detail::no_condition<Scalar>(),                  \
                           const sampler_params& params = {}, const sampler_callback<Scalar>& callback = {}) {         \
    detail::sample_euler_heun<Scalar>(false, model, x, sigmas, noise, cond, params, callback);                         \
  }                                                                                                                    \
  /** Heun steps with EDM's churn, Euler on the last step to σ = 0 (k-diffusion `sample_heun`). */                    \
  inline void sample_heun(const denoiser_function<Scalar>& model, Eigen::Ref<diffusion_batch<Scalar>> x,               \
                          const std::vector<double>& sigmas, const noise_source& noise,                                \
                          const diffusion_batch_view<Scalar>& cond = detail::no_condition<Scalar>(),                   \
                          const sampler_params& params = {}, const sampler_callback<Scalar>& callback = {}) {          \
    detail::sample_euler_heun<Scalar>(true, model, x, sigmas, noise, cond, params, callback);                          \
  }                                                                                                                    \
  /** Ancestral sampling with Euler steps (k-diffusion `sample_euler_ancestral`; reads eta, s_noise). */               \
  inline void sample_euler_ancestral(const denoiser_function<Scalar>& model, Eigen::Ref<diffusion_batch<Scalar>> x,    \
                                     const std::vector<double>& sigmas, const noise_source& noise,                     \
                                     const diffusion_batch_view<Scalar>& cond = detail::no_condition<Scalar>(),        \
                                     const sampler_params& params = {},                                                \
                                     const sampler_callback<Scalar>& callback = {}) {                                  \
    detail::sample_euler_ancestral<Scalar>(model, x, sigmas, noise, cond, params, callback);                           \
  }                                                                                                                    \
  /** DPM-Solver++(2M) (k-diffusion `sample_dpmpp_2m`); deterministic. */                                              \
  inline void sample_dpmpp_2m(const denoiser_function<Scalar>& model, Eigen::Ref<diffusion_batch<Scalar>> x,           \
                              const std::vector<double>& sigmas,                                                       \
                              const diffusion_batch_view<Scalar>& cond = detail::no_condition<Scalar>(),               \
                              const sampler_callback<Scalar>& callback = {}) {                                         \
    detail::sample_dpmpp_2m<Scalar>(model, x, sigmas, cond, callback);                                                 \
  }                                                                                                                    \
  /** Any sampler by kind (DPM-Solver++(2M) ignores the noise source). */                                              \
  inline void sample(sampler_kind kind, const denoiser_function<Scalar>& model, Eigen::Ref<diffusion_batch<Scalar>> x, \
                     const std::vector<double>& sigmas, const noise_source& noise,                                     \
                     const diffusion_batch_view<Scalar>& cond = detail::no_condition<Scalar>(),                        \
                     const sampler_params& params = {}, const sampler_callback<Scalar>& callback = {}) {               \
    switch (kind) {                                                                                                    \
      case sampler_kind::euler:                                                                                        \
        detail::sample_euler_heun<Scalar>(false, model, x, sigmas, noise, cond, params, callback);                     \
        break;                                                                                                         \
      case sampler_kind::heun:                                                                                         \
        detail::sample_euler_heun<Scalar>(true, model, x, sigmas, noise, cond, params, callback);                      \
        break;                                                                                                         \
      case sampler_kind::euler_ancestral:                                                                              \
        detail::sample_euler_ancestral<Scalar>(model, x, sigmas, noise, cond, params, callback);                       \
        break;                                                                                                         \
      case sampler_kind::dpmpp_2m:                                                                                     \
        detail::sample_dpmpp_2m<Scalar>(model, x, sigmas, cond, callback);                                             \
        break;                                                                                                         \
    }                                                                                                                  \
  }

GEOMHAIR_DIFFUSION_SAMPLERS(double)
GEOMHAIR_DIFFUSION_SAMPLERS(float)
#undef GEOMHAIR_DIFFUSION_SAMPLERS

}  // namespace geomhair
