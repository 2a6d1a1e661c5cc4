#pragma once
/// \file karras_sigmas.hpp
/// The noise-level discretisation of Karras et al. (2022), eq. 5: k-diffusion's `get_sigmas_karras`.

#include <cmath>
#include <string>
#include <vector>

#include "../core/error.hpp"

namespace geomhair {

namespace detail {

inline void check_karras(long long n, double sigma_min, double sigma_max, double rho) {
  const char* where = "karras_sigmas";
  if (n < 1) throw error("n must be at least 1, got " + std::to_string(n), where);
  if (!(sigma_min > 0) || !std::isfinite(sigma_min))
    throw error("sigma_min must be positive and finite, got " + std::to_string(sigma_min), where);
  if (!(sigma_max >= sigma_min) || !std::isfinite(sigma_max))
    throw error("sigma_max must be finite and at least sigma_min, got " + std::to_string(sigma_max), where);
  if (!(rho > 0) || !std::isfinite(rho)) throw error("rho must be positive, got " + std::to_string(rho), where);
}

// Element i of the schedule, computed exactly as karras_sigmas does.
inline double karras_sigma_unchecked(long long i, long long n, double sigma_min, double sigma_max, double rho) {
  const double min_inv_rho = std::pow(sigma_min, 1.0 / rho);
  const double max_inv_rho = std::pow(sigma_max, 1.0 / rho);
  const double ramp = n == 1 ? 0.0 : double(i) / double(n - 1);
  return std::pow(max_inv_rho + ramp * (min_inv_rho - max_inv_rho), rho);
}

}  // namespace detail

/// σ_i = (σmax^(1/ρ) + i/(n−1)·(σmin^(1/ρ) − σmax^(1/ρ)))^ρ for i = 0..n−1, from σmax down to σmin
/// (n = 1 gives σmax alone, as torch.linspace(0, 1, 1) = [0]), followed by a 0 when `append_zero`.
///
/// \param n          number of noise levels (≥ 1); a sampler run over the list takes n steps
/// \param sigma_min  last noise level, > 0
/// \param sigma_max  first noise level, ≥ sigma_min
/// \param rho        ρ > 0; 7 in EDM, larger values put more steps near σmin
/// \return n (+1) values in float64, as k-diffusion computes them in float64
/// \throw geomhair::error on n < 1, non-positive or unordered bounds, ρ ≤ 0
inline std::vector<double> karras_sigmas(int n, double sigma_min, double sigma_max, double rho = 7.0,
                                         bool append_zero = true) {
  detail::check_karras(n, sigma_min, sigma_max, rho);
  std::vector<double> sigmas;
  sigmas.reserve(std::size_t(n) + 1);
  for (int i = 0; i < n; ++i) sigmas.push_back(detail::karras_sigma_unchecked(i, n, sigma_min, sigma_max, rho));
  if (append_zero) sigmas.push_back(0.0);
  return sigmas;
}

/// Element i (0 ≤ i < n) of `karras_sigmas(n, sigma_min, sigma_max, rho)`, bit for bit, without
/// building the list (GeomHair's warm-up walks a 10,000-element schedule one element per iteration).
inline double karras_sigma(long long i, long long n, double sigma_min, double sigma_max, double rho = 7.0) {
  detail::check_karras(n, sigma_min, sigma_max, rho);
  if (i < 0 || i >= n)
    throw error("index " + std::to_string(i) + " outside a schedule of " + std::to_string(n), "karras_sigma");
  return detail::karras_sigma_unchecked(i, n, sigma_min, sigma_max, rho);
}

}  // namespace geomhair
