#pragma once
// Statistics and small helpers shared by the diffusion tests.

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include <geomhair/diffusion.hpp>

namespace diffusion_test {

/// Kolmogorov-Smirnov statistic sup |F_n(x) − F(x)| of the samples against the CDF `cdf`.
inline double ks_statistic(std::vector<double> samples, const std::function<double(double)>& cdf) {
  std::sort(samples.begin(), samples.end());
  const double n = double(samples.size());
  double d = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double f = cdf(samples[i]);
    d = std::max({d, double(i + 1) / n - f, f - double(i) / n});
  }
  return d;
}

/// Asymptotic p-value of the KS statistic for n samples (Kolmogorov distribution, with Stephens'
/// small-sample correction λ = (√n + 0.12 + 0.11/√n)·D).
inline double ks_p_value(double d, std::size_t n) {
  const double sn = std::sqrt(double(n));
  const double lambda = (sn + 0.12 + 0.11 / sn) * d;
  if (lambda < 0.2) return 1.0;
  double p = 0;
  for (int k = 1; k <= 100; ++k) p += 2.0 * ((k % 2) ? 1.0 : -1.0) * std::exp(-2.0 * k * k * lambda * lambda);
  return std::clamp(p, 0.0, 1.0);
}

/// CDF of a 1-D Gaussian mixture.
inline double mixture_cdf(const geomhair::gaussian_mixture& g, double x) {
  double total = g.weights.sum(), f = 0;
  for (Eigen::Index k = 0; k < g.components(); ++k)
    f += g.weights[k] / total * geomhair::normal_cdf((x - g.means(k, 0)) / g.stddevs[k]);
  return f;
}

/// Mean (d) and covariance (d by d) of an isotropic mixture.
inline void mixture_moments(const geomhair::gaussian_mixture& g, Eigen::VectorXd& mean, Eigen::MatrixXd& cov) {
  const Eigen::VectorXd w = g.weights / g.weights.sum();
  const Eigen::Index d = g.dimension();
  mean = g.means.transpose() * w;
  cov = Eigen::MatrixXd::Zero(d, d);
  for (Eigen::Index k = 0; k < g.components(); ++k) {
    const Eigen::VectorXd dm = g.means.row(k).transpose() - mean;
    cov += w[k] * (dm * dm.transpose() + g.stddevs[k] * g.stddevs[k] * Eigen::MatrixXd::Identity(d, d));
  }
}

/// The chi-square statistic of counts against expected probabilities.
inline double chi_square(const std::vector<int>& counts, const Eigen::VectorXd& probabilities) {
  double n = 0, chi = 0;
  for (int c : counts) n += c;
  for (std::size_t k = 0; k < counts.size(); ++k) {
    const double e = n * probabilities[Eigen::Index(k)];
    chi += (counts[k] - e) * (counts[k] - e) / e;
  }
  return chi;
}

/// Index of the nearest mixture mean of a point.
inline int nearest_component(const geomhair::gaussian_mixture& g, const Eigen::RowVectorXd& x) {
  Eigen::Index best = 0;
  (g.means.rowwise() - x).rowwise().squaredNorm().minCoeff(&best);
  return int(best);
}

}  // namespace diffusion_test
