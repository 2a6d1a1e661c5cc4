#include "geomhair_test.hpp"

#include <geomhair/diffusion/karras_sigmas.hpp>

#include <cmath>

TEST_CASE("karras_sigmas matches k-diffusion's get_sigmas_karras(10, 0.002, 80)") {
  // Reference values from issue 6 (float64 k-diffusion).
  const double expected[] = {80,
                             42.41518932,
                             21.10867674,
                             9.723201355,
                             4.066123603,
                             1.501741979,
                             0.469979058,
                             0.1166385635,
                             0.02043533455,
                             0.002,
                             0};
  const std::vector<double> s = geomhair::karras_sigmas(10, 0.002, 80);
  REQUIRE(s.size() == 11);
  for (int i = 0; i < 11; ++i) CHECK(s[std::size_t(i)] == doctest::Approx(expected[i]).epsilon(5e-10));
  CHECK(s.back() == 0.0);
}

TEST_CASE("karras_sigmas follows eq. 5 of Karras et al. and its edge cases") {
  // Derived by hand: with rho = 1 the schedule is linear in sigma.
  const std::vector<double> linear = geomhair::karras_sigmas(5, 1.0, 9.0, 1.0);
  const double expected[] = {9, 7, 5, 3, 1, 0};
  for (int i = 0; i < 6; ++i) CHECK(linear[std::size_t(i)] == doctest::Approx(expected[i]).epsilon(1e-14));
  // rho = 2: square roots equally spaced.
  const std::vector<double> quadratic = geomhair::karras_sigmas(3, 1.0, 9.0, 2.0, false);
  REQUIRE(quadratic.size() == 3);
  CHECK(quadratic[1] == doctest::Approx(4.0).epsilon(1e-14));
  // n = 1 is sigma_max alone (torch.linspace(0, 1, 1) = [0]); GeomHair's phase-two steps.
  const std::vector<double> one = geomhair::karras_sigmas(1, 0.5, 3.0);
  REQUIRE(one.size() == 2);
  CHECK(one[0] == doctest::Approx(3.0).epsilon(1e-15));
  // GeomHair's warm-up steps: karras(2, 0.5, sigma) = [sigma, 0.5, 0].
  const std::vector<double> two = geomhair::karras_sigmas(2, 0.5, 17.0);
  CHECK(two[0] == doctest::Approx(17.0).epsilon(1e-15));
  CHECK(two[1] == doctest::Approx(0.5).epsilon(1e-15));
  CHECK(two[2] == 0.0);
  // Monotone, and karras_sigma gives the same bits element by element.
  const std::vector<double> long_schedule = geomhair::karras_sigmas(10000, 0.5, 80.0);
  for (int i = 0; i + 1 < 10000; ++i) REQUIRE(long_schedule[std::size_t(i)] > long_schedule[std::size_t(i) + 1]);
  for (int i : {0, 1, 4999, 9998, 9999})
    CHECK(geomhair::karras_sigma(i, 10000, 0.5, 80.0) == long_schedule[std::size_t(i)]);
}

TEST_CASE("karras_sigmas rejects bad arguments") {
  CHECK_THROWS_AS(geomhair::karras_sigmas(0, 0.1, 1), geomhair::error);
  CHECK_THROWS_AS(geomhair::karras_sigmas(5, 0.0, 1), geomhair::error);
  CHECK_THROWS_AS(geomhair::karras_sigmas(5, 2.0, 1), geomhair::error);
  CHECK_THROWS_AS(geomhair::karras_sigmas(5, 0.1, 1, -1), geomhair::error);
  CHECK_THROWS_AS(geomhair::karras_sigmas(5, 0.1, std::nan("")), geomhair::error);
  CHECK_THROWS_AS(geomhair::karras_sigma(5, 5, 0.1, 1), geomhair::error);
}
