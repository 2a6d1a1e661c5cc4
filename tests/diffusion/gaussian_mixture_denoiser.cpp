#include "geomhair_test.hpp"

#include <geomhair/diffusion/gaussian_mixture_denoiser.hpp>

#include <cmath>

using batch = geomhair::diffusion_batch<double>;

namespace {

geomhair::gaussian_mixture three_blobs() {
  geomhair::gaussian_mixture g;
  g.means.resize(3, 2);
  g.means << -1.0, 0.5, 1.5, -0.25, 0.25, 2.0;
  g.stddevs.resize(3);
  g.stddevs << 0.3, 0.6, 0.45;
  g.weights.resize(3);
  g.weights << 0.5, 0.3, 0.2;
  return g;
}

// ln p_σ(x) of the noised mixture, for Tweedie's formula.
double log_density(const geomhair::gaussian_mixture& g, const Eigen::RowVectorXd& x, double sigma) {
  double p = 0;
  const double d = double(g.dimension());
  for (Eigen::Index k = 0; k < g.components(); ++k) {
    const double v = g.stddevs[k] * g.stddevs[k] + sigma * sigma;
    p += g.weights[k] / g.weights.sum() * std::exp(-0.5 * (x - g.means.row(k)).squaredNorm() / v) /
         std::pow(2 * 3.14159265358979323846 * v, d / 2);
  }
  return std::log(p);
}

}  // namespace

TEST_CASE("the mixture denoiser satisfies Tweedie's formula D = x + sigma^2 grad ln p_sigma") {
  const geomhair::gaussian_mixture g = three_blobs();
  batch x(4, 2);
  x << 0.1, -0.3, 3.0, 1.0, -2.0, 2.5, 0.4, 0.4;
  for (double sigma : {0.05, 0.4, 1.0, 7.5}) {
    const batch d = geomhair::gaussian_mixture_denoise<double>(g, x, Eigen::VectorXd::Constant(4, sigma));
    for (int r = 0; r < 4; ++r) {
      for (int j = 0; j < 2; ++j) {
        const double h = 1e-5 * std::fmax(1.0, sigma);
        Eigen::RowVectorXd plus = x.row(r), minus = x.row(r);
        plus[j] += h;
        minus[j] -= h;
        const double grad = (log_density(g, plus, sigma) - log_density(g, minus, sigma)) / (2 * h);
        CHECK(d(r, j) == doctest::Approx(x(r, j) + sigma * sigma * grad).epsilon(1e-6));
      }
    }
  }
  // One Gaussian: D = μ + s²/(s² + σ²)(x − μ); σ → 0 returns x; far-away points go to their component.
  const geomhair::gaussian_mixture one = geomhair::single_gaussian(Eigen::Vector2d(1, -1), 0.5);
  const batch d1 = geomhair::gaussian_mixture_denoise<double>(one, x, Eigen::VectorXd::Constant(4, 2.0));
  CHECK(d1(1, 0) == doctest::Approx(1 + 0.25 / 4.25 * 2.0));
  CHECK((geomhair::gaussian_mixture_denoise<double>(g, x, Eigen::VectorXd::Zero(4)) - x).cwiseAbs().maxCoeff() < 1e-12);
  batch far(1, 2);
  far << 40.0, -10.0;
  const batch dfar = geomhair::gaussian_mixture_denoise<double>(g, far, Eigen::VectorXd::Constant(1, 0.01));
  CHECK(std::isfinite(dfar(0, 0)));
}

TEST_CASE("the mixture denoiser's vector-Jacobian product matches finite differences") {
  const geomhair::gaussian_mixture g = three_blobs();
  batch x(3, 2), v(3, 2);
  x << 0.1, -0.3, 1.0, 1.0, -2.0, 2.5;
  v << 0.7, -1.1, 0.2, 0.9, -0.4, 0.3;
  const Eigen::VectorXd sigma = Eigen::Vector3d(0.2, 0.9, 3.0);
  const batch vjp = geomhair::gaussian_mixture_denoise_vjp<double>(g, x, sigma, v);
  const double h = 1e-6;
  for (int r = 0; r < 3; ++r)
    for (int j = 0; j < 2; ++j) {
      batch plus = x, minus = x;
      plus(r, j) += h;
      minus(r, j) -= h;
      const batch dd = (geomhair::gaussian_mixture_denoise<double>(g, plus, sigma) -
                        geomhair::gaussian_mixture_denoise<double>(g, minus, sigma)) /
                       (2 * h);
      // (vᵀ J)_j = Σ_i v_i ∂D_i/∂x_j for the row r.
      CHECK(vjp(r, j) == doctest::Approx(v.row(r).dot(dd.row(r))).epsilon(1e-7));
    }
  const auto pair = geomhair::differentiable_gaussian_mixture_denoiser<double>(g);
  CHECK((pair.vjp(x, sigma, batch(), v) - vjp).cwiseAbs().maxCoeff() == 0.0);
}

TEST_CASE("mixture sampling and validation") {
  geomhair::rng random(3);
  Eigen::VectorXi component;
  const geomhair::gaussian_mixture g = three_blobs();
  const Eigen::MatrixXd s = geomhair::sample_gaussian_mixture(g, 20000, random, &component);
  for (int k = 0; k < 3; ++k) {
    const double share = double((component.array() == k).count()) / 20000;
    CHECK(share == doctest::Approx(g.weights[k]).epsilon(0.05));
  }
  geomhair::gaussian_mixture bad = g;
  bad.stddevs[1] = 0;
  CHECK_THROWS_AS(bad.check(), geomhair::error);
  bad = g;
  bad.weights.resize(2);
  CHECK_THROWS_AS(geomhair::gaussian_mixture_denoiser<double>(bad), geomhair::error);
  CHECK_THROWS_AS(geomhair::gaussian_mixture_denoise<double>(g, batch::Zero(2, 3), Eigen::VectorXd::Ones(2)),
                  geomhair::error);
  // The probability-flow solution is the identity from σ to σ and scales by √(σ² + s²).
  CHECK(geomhair::gaussian_probability_flow(3.0, 2.0, 2.0, 0.5, 0.7) == doctest::Approx(3.0));
  CHECK(geomhair::gaussian_probability_flow(10.0, 3.0, 0.0, 0.0, 4.0) == doctest::Approx(8.0));
}
