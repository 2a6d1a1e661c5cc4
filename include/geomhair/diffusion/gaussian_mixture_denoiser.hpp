#pragma once
/// \file gaussian_mixture_denoiser.hpp
/// The reference denoiser: the exact D(x, σ) = E[x0 | x0 + σε = x] of data from a mixture of
/// isotropic Gaussians, with its exact input vector-Jacobian product, and the exact solution of the
/// probability-flow ODE for a single Gaussian. Used to test samplers, guidance and prior losses
/// against analytic truth, and by `geomhair edm toy`.
///
/// Data: x0 ~ Σ_k w_k N(μ_k, s_k² I) in d dimensions. Noised: x ~ Σ_k w_k N(μ_k, (s_k² + σ²) I), so
///   r_k(x) = posterior weight of component k ∝ w_k N(x; μ_k, (s_k² + σ²) I),
///   D(x, σ) = Σ_k r_k (μ_k + a_k (x − μ_k)),  a_k = s_k² / (s_k² + σ²),
///   ∂D/∂x   = Σ_k r_k a_k I + Σ_k r_k m_k (g_k − ḡ)ᵀ,  m_k = μ_k + a_k (x − μ_k),
///             g_k = −(x − μ_k)/(s_k² + σ²), ḡ = Σ_k r_k g_k   (a symmetric matrix).

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <string>

#include "../core/error.hpp"
#include "../core/random.hpp"
#include "denoiser.hpp"

namespace geomhair {

/// A mixture of isotropic Gaussians.
struct gaussian_mixture {
  Eigen::MatrixXd means;    ///< K by d component means
  Eigen::VectorXd stddevs;  ///< K per-component standard deviations s_k > 0
  Eigen::VectorXd weights;  ///< K mixture weights (normalised when used)

  Eigen::Index components() const { return means.rows(); }
  Eigen::Index dimension() const { return means.cols(); }

  /// Throws geomhair::error unless the sizes agree, K ≥ 1, s_k > 0 and the weights are positive.
  void check() const {
    const char* where = "gaussian_mixture";
    if (means.rows() < 1 || means.cols() < 1) throw error("need at least one component of dimension >= 1", where);
    if (stddevs.size() != means.rows() || weights.size() != means.rows())
      throw error("means, stddevs and weights disagree on the number of components", where);
    for (Eigen::Index k = 0; k < means.rows(); ++k) {
      if (!(stddevs[k] > 0) || !std::isfinite(stddevs[k]))
        throw error("stddev of component " + std::to_string(k) + " must be positive", where);
      if (!(weights[k] > 0) || !std::isfinite(weights[k]))
        throw error("weight of component " + std::to_string(k) + " must be positive", where);
    }
    if (!means.allFinite()) throw error("means must be finite", where);
  }
};

/// One isotropic Gaussian N(μ, s² I).
inline gaussian_mixture single_gaussian(const Eigen::VectorXd& mean, double stddev) {
  gaussian_mixture g;
  g.means = mean.transpose();
  g.stddevs = Eigen::VectorXd::Constant(1, stddev);
  g.weights = Eigen::VectorXd::Ones(1);
  g.check();
  return g;
}

/// n samples of the mixture (n by d), drawn with `random` (component, then coordinates).
inline Eigen::MatrixXd sample_gaussian_mixture(const gaussian_mixture& g, Eigen::Index n, rng& random,
                                               Eigen::VectorXi* component = nullptr) {
  g.check();
  const double total = g.weights.sum();
  Eigen::MatrixXd x(n, g.dimension());
  if (component) component->resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    double u = random.uniform() * total;
    Eigen::Index k = 0;
    while (k + 1 < g.components() && u >= g.weights[k]) u -= g.weights[k++];
    for (Eigen::Index j = 0; j < g.dimension(); ++j) x(i, j) = g.means(k, j) + g.stddevs[k] * random.normal();
    if (component) (*component)[i] = int(k);
  }
  return x;
}

namespace detail {

// Posterior weights r_k of one row (in double, with a log-sum-exp so tiny σ do not underflow).
inline void mixture_posterior(const gaussian_mixture& g, const double* x, double sigma, Eigen::VectorXd& r,
                              Eigen::VectorXd& variance) {
  const Eigen::Index K = g.components(), d = g.dimension();
  r.resize(K);
  variance.resize(K);
  const double total = g.weights.sum();
  double best = -std::numeric_limits<double>::infinity();
  for (Eigen::Index k = 0; k < K; ++k) {
    variance[k] = g.stddevs[k] * g.stddevs[k] + sigma * sigma;
    double dist2 = 0;
    for (Eigen::Index j = 0; j < d; ++j) dist2 += (x[j] - g.means(k, j)) * (x[j] - g.means(k, j));
    r[k] = std::log(g.weights[k] / total) - 0.5 * dist2 / variance[k] - 0.5 * double(d) * std::log(variance[k]);
    best = std::fmax(best, r[k]);
  }
  for (Eigen::Index k = 0; k < K; ++k) r[k] = std::exp(r[k] - best);
  r /= r.sum();
}

template <class Scalar>
void check_mixture_batch(const gaussian_mixture& g, const diffusion_batch_view<Scalar>& x,
                         const diffusion_vector_view<Scalar>& sigma, const char* where) {
  if (x.cols() != g.dimension())
    throw error("batch has " + std::to_string(x.cols()) + " features, the mixture " + std::to_string(g.dimension()) +
                    " dimensions",
                where);
  if (sigma.size() != x.rows()) throw error("need one noise level per batch row", where);
}

}  // namespace detail

/// D(x, σ) for every row of x (B by d) with its own σ (B); σ = 0 returns x.
template <class Scalar>
diffusion_batch<Scalar> gaussian_mixture_denoise(const gaussian_mixture& g, const diffusion_batch_view<Scalar>& x,
                                                 const diffusion_vector_view<Scalar>& sigma) {
  detail::check_mixture_batch<Scalar>(g, x, sigma, "gaussian_mixture_denoise");
  const Eigen::Index K = g.components(), d = g.dimension();
  diffusion_batch<Scalar> out(x.rows(), d);
  Eigen::VectorXd row(d), r, variance, acc(d);
  for (Eigen::Index b = 0; b < x.rows(); ++b) {
    for (Eigen::Index j = 0; j < d; ++j) row[j] = double(x(b, j));
    const double s = double(sigma[b]);
    detail::mixture_posterior(g, row.data(), s, r, variance);
    acc.setZero();
    for (Eigen::Index k = 0; k < K; ++k) {
      const double a = g.stddevs[k] * g.stddevs[k] / variance[k];
      for (Eigen::Index j = 0; j < d; ++j) acc[j] += r[k] * (g.means(k, j) + a * (row[j] - g.means(k, j)));
    }
    for (Eigen::Index j = 0; j < d; ++j) out(b, j) = Scalar(acc[j]);
  }
  return out;
}

/// v·∂D/∂x for every row (B by d), with the analytic Jacobian of the file comment.
template <class Scalar>
diffusion_batch<Scalar> gaussian_mixture_denoise_vjp(const gaussian_mixture& g, const diffusion_batch_view<Scalar>& x,
                                                     const diffusion_vector_view<Scalar>& sigma,
                                                     const diffusion_batch_view<Scalar>& v) {
  detail::check_mixture_batch<Scalar>(g, x, sigma, "gaussian_mixture_denoise_vjp");
  if (v.rows() != x.rows() || v.cols() != x.cols())
    throw error("v must have the shape of x", "gaussian_mixture_denoise_vjp");
  const Eigen::Index K = g.components(), d = g.dimension();
  diffusion_batch<Scalar> out(x.rows(), d);
  Eigen::VectorXd row(d), vr(d), r, variance, acc(d), g_mean(d);
  Eigen::MatrixXd m(K, d), grad(K, d);
  for (Eigen::Index b = 0; b < x.rows(); ++b) {
    for (Eigen::Index j = 0; j < d; ++j) {
      row[j] = double(x(b, j));
      vr[j] = double(v(b, j));
    }
    detail::mixture_posterior(g, row.data(), double(sigma[b]), r, variance);
    double a_mean = 0;
    g_mean.setZero();
    for (Eigen::Index k = 0; k < K; ++k) {
      const double a = g.stddevs[k] * g.stddevs[k] / variance[k];
      a_mean += r[k] * a;
      m.row(k) = g.means.row(k) + a * (row.transpose() - g.means.row(k));
      grad.row(k) = -(row.transpose() - g.means.row(k)) / variance[k];
      g_mean += r[k] * grad.row(k).transpose();
    }
    // vᵀJ = ā v + Σ_k r_k (m_k · v)(g_k − ḡ).
    acc = a_mean * vr;
    for (Eigen::Index k = 0; k < K; ++k) acc += r[k] * (m.row(k).dot(vr)) * (grad.row(k).transpose() - g_mean);
    for (Eigen::Index j = 0; j < d; ++j) out(b, j) = Scalar(acc[j]);
  }
  return out;
}

/// The exact mixture denoiser as a `denoiser_function` (the conditioning is ignored).
template <class Scalar>
denoiser_function<Scalar> gaussian_mixture_denoiser(gaussian_mixture g) {
  g.check();
  return
      [g = std::move(g)](const diffusion_batch_view<Scalar>& x, const diffusion_vector_view<Scalar>& sigma,
                         const diffusion_batch_view<Scalar>&) { return gaussian_mixture_denoise<Scalar>(g, x, sigma); };
}

/// The exact mixture denoiser with its vector-Jacobian product.
template <class Scalar>
differentiable_denoiser<Scalar> differentiable_gaussian_mixture_denoiser(gaussian_mixture g) {
  g.check();
  differentiable_denoiser<Scalar> out;
  out.denoise = gaussian_mixture_denoiser<Scalar>(g);
  out.vjp = [g = std::move(g)](const diffusion_batch_view<Scalar>& x, const diffusion_vector_view<Scalar>& sigma,
                               const diffusion_batch_view<Scalar>&, const diffusion_batch_view<Scalar>& v) {
    return gaussian_mixture_denoise_vjp<Scalar>(g, x, sigma, v);
  };
  return out;
}

/// Exact probability-flow ODE solution for data N(μ, s² I): dx/dσ = (x − D)/σ keeps
/// (x − μ)/√(σ² + s²) constant, so x(σ_to) = μ + (x(σ_from) − μ)·√(σ_to² + s²)/√(σ_from² + s²).
inline double gaussian_probability_flow(double x_from, double sigma_from, double sigma_to, double mean, double stddev) {
  return mean + (x_from - mean) * std::sqrt(sigma_to * sigma_to + stddev * stddev) /
                    std::sqrt(sigma_from * sigma_from + stddev * stddev);
}

}  // namespace geomhair
