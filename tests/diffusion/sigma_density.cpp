#include "diffusion_test_support.hpp"
#include "geomhair_test.hpp"

#include <geomhair/diffusion/sigma_density.hpp>

#include <cmath>

TEST_CASE("cosine-interpolated density matches the reference at u = 0.5") {
  const geomhair::sigma_density d = geomhair::cosine_interpolated_density(32, 32, 32, 0.5, 1e-3, 1e3);
  CHECK(geomhair::sigma_from_uniform(d, 0.5) == doctest::Approx(0.50075056).epsilon(1e-8));
  // Derived by hand: with image_d = noise_d_* the shift is 0 and logsnr(u) = −2 ln tan(t_min + u (t_max − t_min)),
  // so σ(u) = σd·tan(atan(max/σd) + u·(atan(min/σd) − atan(max/σd))).
  for (double u : {0.0, 0.1, 0.37, 0.9, 1.0}) {
    const double expected = 0.5 * std::tan(std::atan(1e3 / 0.5) + u * (std::atan(1e-3 / 0.5) - std::atan(1e3 / 0.5)));
    CHECK(geomhair::sigma_from_uniform(d, u) == doctest::Approx(expected).epsilon(1e-12));
  }
  // The ends are the range and the map decreases.
  const geomhair::sigma_density shifted = geomhair::cosine_interpolated_density(64, 32, 128, 0.7, 0.01, 80);
  CHECK(geomhair::sigma_from_uniform(shifted, 0.0) == doctest::Approx(80.0).epsilon(1e-12));
  CHECK(geomhair::sigma_from_uniform(shifted, 1.0) == doctest::Approx(0.01).epsilon(1e-12));
  double previous = 1e300;
  for (int i = 0; i <= 1000; ++i) {
    const double s = geomhair::sigma_from_uniform(shifted, i / 1000.0);
    CHECK(s < previous);
    previous = s;
  }
}

TEST_CASE("normal_quantile inverts the normal distribution to double precision") {
  CHECK(std::fabs(geomhair::normal_quantile(0.5)) < 1e-16);
  CHECK(geomhair::normal_quantile(0.975) == doctest::Approx(1.959963984540054).epsilon(1e-15));
  CHECK(geomhair::normal_quantile(0.025) == doctest::Approx(-1.959963984540054).epsilon(1e-15));
  CHECK(geomhair::normal_quantile(1e-10) == doctest::Approx(-6.361340902404056).epsilon(1e-14));
  for (double p : {1e-300, 1e-200, 1e-50, 1e-12, 1e-5, 0.01, 0.2, 0.4999, 0.6, 0.93, 0.999999}) {
    const double x = geomhair::normal_quantile(p);
    CHECK(geomhair::normal_cdf(x) == doctest::Approx(p).epsilon(p < 1e-290 ? 1e-4 : 1e-13));
  }
  CHECK(std::isinf(geomhair::normal_quantile(0.0)));
  CHECK(std::isinf(geomhair::normal_quantile(1.0)));
  CHECK_THROWS_AS(geomhair::normal_quantile(1.5), geomhair::error);
}

TEST_CASE("every density is the k-diffusion formula as a function of u") {
  const double pi = 3.14159265358979323846;
  for (double u : {0.001, 0.2, 0.5, 0.8, 0.999}) {
    // Log-normal: ln σ = P_mean + P_std Φ⁻¹(u).
    CHECK(std::log(geomhair::sigma_from_uniform(geomhair::log_normal_density(-1.2, 1.2), u)) ==
          doctest::Approx(-1.2 + 1.2 * geomhair::normal_quantile(u)).epsilon(1e-13));
    // Log-uniform: geometric interpolation.
    CHECK(geomhair::sigma_from_uniform(geomhair::log_uniform_density(0.002, 80), u) ==
          doctest::Approx(0.002 * std::pow(80 / 0.002, u)).epsilon(1e-12));
    // Untruncated log-logistic: ln σ = loc + scale·logit(u).
    CHECK(std::log(geomhair::sigma_from_uniform(geomhair::log_logistic_density(std::log(0.5), 0.5), u)) ==
          doctest::Approx(std::log(0.5) + 0.5 * std::log(u / (1 - u))).epsilon(1e-12));
    // Untruncated v-diffusion: σ = σd tan(π u / 2).
    CHECK(geomhair::sigma_from_uniform(geomhair::v_diffusion_density(0.5), u) ==
          doctest::Approx(0.5 * std::tan(pi * u / 2)).epsilon(1e-12));
  }
  // Truncated densities stay inside their range and reach its ends.
  const geomhair::sigma_density ll = geomhair::log_logistic_density(-0.4, 0.8, 0.01, 50.0);
  CHECK(geomhair::sigma_from_uniform(ll, 0.0) == doctest::Approx(0.01).epsilon(1e-12));
  CHECK(geomhair::sigma_from_uniform(ll, 1.0) == doctest::Approx(50.0).epsilon(1e-12));
  const geomhair::sigma_density vd = geomhair::v_diffusion_density(0.5, 1e-3, 1e3);
  CHECK(geomhair::sigma_from_uniform(vd, 0.0) == doctest::Approx(1e-3).epsilon(1e-12));
  CHECK(geomhair::sigma_from_uniform(vd, 1.0) == doctest::Approx(1e3).epsilon(1e-10));
  CHECK(geomhair::parse_sigma_density_kind("log-normal") == geomhair::sigma_density_kind::log_normal);
  CHECK_THROWS_AS(geomhair::parse_sigma_density_kind("cosine"), geomhair::error);
  CHECK_THROWS_AS(geomhair::sigma_from_uniform(geomhair::log_uniform_density(1.0, 0.5), 0.5), geomhair::error);
  CHECK_THROWS_AS(geomhair::sigma_from_uniform(geomhair::log_normal_density(), -0.1), geomhair::error);
}

TEST_CASE("sample_sigma_density draws u uniformly, or one per stratum") {
  geomhair::rng random(7);
  const int n = 4000;
  // Log-normal draws: ln σ passes a KS test against N(P_mean, P_std²).
  const std::vector<double> s = geomhair::sample_sigma_density(geomhair::log_normal_density(-1.2, 1.2), n, random);
  std::vector<double> logs;
  for (double v : s) logs.push_back(std::log(v));
  const double d = diffusion_test::ks_statistic(logs, [](double x) { return geomhair::normal_cdf((x + 1.2) / 1.2); });
  MESSAGE("lognormal KS D = " << d << ", p = " << diffusion_test::ks_p_value(d, logs.size()));
  CHECK(diffusion_test::ks_p_value(d, logs.size()) > 0.01);
  // The same draws against a wrong P_std (1.5) fail: the test has power.
  const double wrong =
      diffusion_test::ks_statistic(logs, [](double x) { return geomhair::normal_cdf((x + 1.2) / 1.5); });
  CHECK(diffusion_test::ks_p_value(wrong, logs.size()) < 1e-3);
  // Stratified: the i-th draw of the cosine-interpolated density lies in the image of [i/n, (i+1)/n).
  const geomhair::sigma_density cos = geomhair::cosine_interpolated_density(32, 32, 32, 0.5);
  const int m = 64;
  const std::vector<double> strata = geomhair::sample_sigma_density(cos, m, random, true);
  for (int i = 0; i < m; ++i) {
    CHECK(strata[std::size_t(i)] <= geomhair::sigma_from_uniform(cos, double(i) / m));
    CHECK(strata[std::size_t(i)] >= geomhair::sigma_from_uniform(cos, double(i + 1) / m));
  }
  // Same seed, same values.
  geomhair::rng a(3), b(3);
  CHECK(geomhair::sample_sigma_density(cos, 10, a) == geomhair::sample_sigma_density(cos, 10, b));
}
