#pragma once
/// \file sigma_density.hpp
/// Training noise-level densities of k-diffusion (`k_diffusion/utils.py`, `rand_*`), each written as a
/// deterministic map σ(u) of a uniform u ∈ [0, 1] so it can be tested, stratified and replayed:
///
///   lognormal            σ = exp(P_mean + P_std·Φ⁻¹(u))                       (EDM: −1.2, 1.2)
///   loguniform           σ = exp(ln min + u·(ln max − ln min))
///   loglogistic          c(s) = sigmoid((ln s − loc)/scale); σ = exp(loc + scale·logit(c(min) + u·(c(max) − c(min))))
///   v-diffusion          c(s) = atan(s/σd)·2/π;             σ = σd·tan(π/2·(c(min) + u·(c(max) − c(min))))
///   cosine-interpolated  the "simple diffusion" cosine schedule in log-SNR, shifted by 2·ln(noise_d/image_d)
///                        for noise_d_low and noise_d_high and interpolated linearly in u
///                        (`rand_cosine_interpolated`; u = 0 gives max, u = 1 gives min)
///
/// k-diffusion draws u with torch.rand (cosine-interpolated: stratified over the batch); here
/// `sample_sigma_density` draws u from a geomhair::rng, optionally stratified ((i + u_i)/n).

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "../core/error.hpp"
#include "../core/math.hpp"
#include "../core/random.hpp"

namespace geomhair {

/// Φ⁻¹(p), the standard normal quantile, to full double precision for p in (0, 1); −inf at 0, +inf at 1.
///
/// A rational first guess (Abramowitz & Stegun 26.2.23, |error| < 4.5e-4) refined by three Halley
/// steps on Φ(x) = erfc(−x/√2)/2, each of which cubes the relative error.
inline double normal_quantile(double p) {
  if (!(p >= 0.0 && p <= 1.0))
    throw error("probability must be in [0, 1], got " + std::to_string(p), "normal_quantile");
  if (p == 0.0) return -std::numeric_limits<double>::infinity();
  if (p == 1.0) return std::numeric_limits<double>::infinity();
  // Work in the lower tail, where p is represented with full relative precision.
  const bool upper = p > 0.5;
  const double q = upper ? 1.0 - p : p;
  const double t = std::sqrt(-2.0 * std::log(q));
  double x = -(t - (2.515517 + t * (0.802853 + t * 0.010328)) / (1.0 + t * (1.432788 + t * (0.189269 + t * 0.001308))));
  const double sqrt_2pi = 2.5066282746310002;
  // Below 1e-300 the density at x underflows; the first guess is then already within 1e-5 relative.
  for (int iteration = 0; iteration < 3 && q >= 1e-300; ++iteration) {
    const double cdf = 0.5 * std::erfc(-x / 1.4142135623730951);
    const double e = (cdf - q) * sqrt_2pi * std::exp(0.5 * x * x);
    x -= e / (1.0 + 0.5 * x * e);
  }
  return upper ? -x : x;
}

/// Φ(x), the standard normal distribution function.
inline double normal_cdf(double x) { return 0.5 * std::erfc(-x / 1.4142135623730951); }

enum class sigma_density_kind { log_normal, log_uniform, log_logistic, v_diffusion, cosine_interpolated };

/// A noise-level density and its parameters. Build one with the functions below, which take
/// k-diffusion's parameter names and defaults; only the fields of `kind` are used.
struct sigma_density {
  sigma_density_kind kind = sigma_density_kind::cosine_interpolated;
  double p_mean = -1.2;  ///< lognormal: mean of ln σ (k-diffusion `loc`)
  double p_std = 1.2;    ///< lognormal: std of ln σ (k-diffusion `scale`)
  double loc = 0.0;      ///< loglogistic: location of ln σ
  double scale = 1.0;    ///< loglogistic: scale of ln σ
  double sigma_data = 1.0;
  double min_value = 1e-3;
  double max_value = 1e3;
  double image_d = 32;  ///< cosine-interpolated: image size the schedule is shifted for
  double noise_d_low = 32;
  double noise_d_high = 32;
};

/// EDM's training density: ln σ ~ N(P_mean, P_std²).
inline sigma_density log_normal_density(double p_mean = -1.2, double p_std = 1.2) {
  sigma_density d;
  d.kind = sigma_density_kind::log_normal;
  d.p_mean = p_mean;
  d.p_std = p_std;
  return d;
}
/// ln σ uniform on [ln min, ln max].
inline sigma_density log_uniform_density(double min_value, double max_value) {
  sigma_density d;
  d.kind = sigma_density_kind::log_uniform;
  d.min_value = min_value;
  d.max_value = max_value;
  return d;
}
/// ln σ logistic(loc, scale) truncated to [min, max]; k-diffusion's config defaults are
/// loc = ln σd, scale = 0.5, min = 0, max = ∞.
inline sigma_density log_logistic_density(double loc, double scale = 0.5, double min_value = 0.0,
                                          double max_value = std::numeric_limits<double>::infinity()) {
  sigma_density d;
  d.kind = sigma_density_kind::log_logistic;
  d.loc = loc;
  d.scale = scale;
  d.min_value = min_value;
  d.max_value = max_value;
  return d;
}
/// The truncated v-diffusion density (σ/σd = tan(π/2·t), t uniform).
inline sigma_density v_diffusion_density(double sigma_data = 1.0, double min_value = 0.0,
                                         double max_value = std::numeric_limits<double>::infinity()) {
  sigma_density d;
  d.kind = sigma_density_kind::v_diffusion;
  d.sigma_data = sigma_data;
  d.min_value = min_value;
  d.max_value = max_value;
  return d;
}
/// k-diffusion's `rand_cosine_interpolated` (the density HAAR and GeomHair train and sample with;
/// they use image_d = noise_d_low = noise_d_high = 32, σd = 0.5, range [1e-3, 1e3]).
inline sigma_density cosine_interpolated_density(double image_d = 32, double noise_d_low = 32, double noise_d_high = 32,
                                                 double sigma_data = 1.0, double min_value = 1e-3,
                                                 double max_value = 1e3) {
  sigma_density d;
  d.kind = sigma_density_kind::cosine_interpolated;
  d.image_d = image_d;
  d.noise_d_low = noise_d_low;
  d.noise_d_high = noise_d_high;
  d.sigma_data = sigma_data;
  d.min_value = min_value;
  d.max_value = max_value;
  return d;
}

/// k-diffusion's name of a density: lognormal, loguniform, loglogistic, v-diffusion, cosine-interpolated.
inline const char* sigma_density_name(sigma_density_kind kind) {
  switch (kind) {
    case sigma_density_kind::log_normal:
      return "lognormal";
    case sigma_density_kind::log_uniform:
      return "loguniform";
    case sigma_density_kind::log_logistic:
      return "loglogistic";
    case sigma_density_kind::v_diffusion:
      return "v-diffusion";
    case sigma_density_kind::cosine_interpolated:
      return "cosine-interpolated";
  }
  return "?";
}
/// The kind named by k-diffusion's name or its hyphenated spelling (log-normal, log-uniform, log-logistic).
inline sigma_density_kind parse_sigma_density_kind(const std::string& name) {
  if (name == "lognormal" || name == "log-normal") return sigma_density_kind::log_normal;
  if (name == "loguniform" || name == "log-uniform") return sigma_density_kind::log_uniform;
  if (name == "loglogistic" || name == "log-logistic") return sigma_density_kind::log_logistic;
  if (name == "v-diffusion") return sigma_density_kind::v_diffusion;
  if (name == "cosine-interpolated") return sigma_density_kind::cosine_interpolated;
  throw error("unknown density '" + name + "' (lognormal, loguniform, loglogistic, v-diffusion, cosine-interpolated)",
              "parse_sigma_density_kind");
}

namespace detail {

inline void check_density(const sigma_density& d) {
  const char* where = "sigma_density";
  auto positive = [&](double v, const char* name) {
    if (!(v > 0) || std::isnan(v))
      throw error(std::string(name) + " must be positive, got " + std::to_string(v), where);
  };
  switch (d.kind) {
    case sigma_density_kind::log_normal:
      if (!std::isfinite(d.p_mean)) throw error("p_mean must be finite", where);
      positive(d.p_std, "p_std");
      break;
    case sigma_density_kind::log_uniform:
      positive(d.min_value, "min");
      if (!(d.max_value >= d.min_value) || !std::isfinite(d.max_value))
        throw error("max must be finite and at least min", where);
      break;
    case sigma_density_kind::log_logistic:
      if (!std::isfinite(d.loc)) throw error("loc must be finite", where);
      positive(d.scale, "scale");
      if (!(d.min_value >= 0) || !(d.max_value > d.min_value)) throw error("need 0 <= min < max", where);
      break;
    case sigma_density_kind::v_diffusion:
      positive(d.sigma_data, "sigma_data");
      if (!(d.min_value >= 0) || !(d.max_value > d.min_value)) throw error("need 0 <= min < max", where);
      break;
    case sigma_density_kind::cosine_interpolated:
      positive(d.sigma_data, "sigma_data");
      positive(d.image_d, "image_d");
      positive(d.noise_d_low, "noise_d_low");
      positive(d.noise_d_high, "noise_d_high");
      positive(d.min_value, "min");
      if (!(d.max_value > d.min_value) || !std::isfinite(d.max_value))
        throw error("max must be finite and above min", where);
      break;
  }
}

inline double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }
inline double logit(double p) { return std::log(p / (1.0 - p)); }

// k-diffusion's logsnr_schedule_cosine(t, logsnr_min, logsnr_max).
inline double logsnr_schedule_cosine(double t, double logsnr_min, double logsnr_max) {
  const double t_min = std::atan(std::exp(-0.5 * logsnr_max));
  const double t_max = std::atan(std::exp(-0.5 * logsnr_min));
  return -2.0 * std::log(std::tan(t_min + t * (t_max - t_min)));
}
inline double logsnr_schedule_cosine_shifted(double t, double image_d, double noise_d, double logsnr_min,
                                             double logsnr_max) {
  const double shift = 2.0 * std::log(noise_d / image_d);
  return logsnr_schedule_cosine(t, logsnr_min - shift, logsnr_max - shift) + shift;
}

}  // namespace detail

/// σ(u) for u ∈ [0, 1] (see the file comment). The open ends of unbounded densities give 0 or ∞.
inline double sigma_from_uniform(const sigma_density& d, double u) {
  if (!(u >= 0.0 && u <= 1.0)) throw error("u must be in [0, 1], got " + std::to_string(u), "sigma_from_uniform");
  detail::check_density(d);
  switch (d.kind) {
    case sigma_density_kind::log_normal:
      return std::exp(d.p_mean + d.p_std * normal_quantile(u));
    case sigma_density_kind::log_uniform: {
      const double lo = std::log(d.min_value), hi = std::log(d.max_value);
      return std::exp(u * (hi - lo) + lo);
    }
    case sigma_density_kind::log_logistic: {
      const double min_cdf = detail::sigmoid((std::log(d.min_value) - d.loc) / d.scale);
      const double max_cdf = detail::sigmoid((std::log(d.max_value) - d.loc) / d.scale);
      const double c = u * (max_cdf - min_cdf) + min_cdf;
      return std::exp(detail::logit(c) * d.scale + d.loc);
    }
    case sigma_density_kind::v_diffusion: {
      const double min_cdf = std::atan(d.min_value / d.sigma_data) * 2.0 / pi;
      const double max_cdf = std::atan(d.max_value / d.sigma_data) * 2.0 / pi;
      const double t = u * (max_cdf - min_cdf) + min_cdf;
      return std::tan(t * pi / 2.0) * d.sigma_data;
    }
    case sigma_density_kind::cosine_interpolated: {
      const double logsnr_min = -2.0 * std::log(d.min_value / d.sigma_data);
      const double logsnr_max = -2.0 * std::log(d.max_value / d.sigma_data);
      const double low = detail::logsnr_schedule_cosine_shifted(u, d.image_d, d.noise_d_low, logsnr_min, logsnr_max);
      const double high = detail::logsnr_schedule_cosine_shifted(u, d.image_d, d.noise_d_high, logsnr_min, logsnr_max);
      const double logsnr = low + u * (high - low);  // torch.lerp(low, high, u)
      return std::exp(-logsnr / 2.0) * d.sigma_data;
    }
  }
  return 0.0;
}

/// n noise levels drawn from the density with `random`: u uniform in [0, 1), or stratified,
/// u_i = (i + uniform)/n, one draw per stratum (as k-diffusion's `stratified_uniform` for one group).
inline std::vector<double> sample_sigma_density(const sigma_density& d, int n, rng& random, bool stratified = false) {
  if (n < 0) throw error("n must be non-negative", "sample_sigma_density");
  detail::check_density(d);
  std::vector<double> sigmas(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    double u = random.uniform();
    if (stratified) u = (double(i) + u) / double(n);
    // Log-normal and unbounded densities are 0 or infinite at the closed end u = 0; uniform() never
    // returns 1, and a 0 (probability 2^-53) becomes 2^-54 so every σ is finite and positive.
    if (u == 0.0) u = 0x1.0p-54;
    sigmas[std::size_t(i)] = sigma_from_uniform(d, u);
  }
  return sigmas;
}

}  // namespace geomhair
