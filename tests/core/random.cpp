#include <geomhair/core/random.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "geomhair_test.hpp"

TEST_CASE("rng: same seed, same numbers, different seeds differ") {
  geomhair::rng a(42), b(42), c(43);
  bool all_same = true, any_differs_c = false;
  for (int i = 0; i < 1000; ++i) {
    const auto x = a(), y = b(), z = c();
    all_same = all_same && x == y;
    any_differs_c = any_differs_c || x != z;
  }
  CHECK(all_same);
  CHECK(any_differs_c);
}

TEST_CASE("rng: splitmix64 reference values") {
  // Reference values of splitmix64 from seed 1234567 (Vigna's splitmix64.c).
  std::uint64_t s = 1234567;
  CHECK(geomhair::splitmix64(s) == 6457827717110365317ULL);
  CHECK(geomhair::splitmix64(s) == 3203168211198807973ULL);
  CHECK(geomhair::splitmix64(s) == 9817491932198370423ULL);
}

TEST_CASE("rng: uniform moments and range") {
  geomhair::rng r(1);
  const int n = 200000;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    REQUIRE(u >= 0.0);
    REQUIRE(u < 1.0);
    sum += u;
    sum2 += u * u;
  }
  CHECK(sum / n == doctest::Approx(0.5).epsilon(0.01));
  CHECK(sum2 / n - (sum / n) * (sum / n) == doctest::Approx(1.0 / 12).epsilon(0.02));
}

TEST_CASE("rng: normal moments") {
  geomhair::rng r(2);
  const int n = 200000;
  double sum = 0, sum2 = 0, sum4 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = r.normal();
    sum += x;
    sum2 += x * x;
    sum4 += x * x * x * x;
  }
  CHECK(std::fabs(sum / n) < 0.01);
  CHECK(sum2 / n == doctest::Approx(1.0).epsilon(0.02));
  CHECK(sum4 / n == doctest::Approx(3.0).epsilon(0.05));
}

TEST_CASE("rng: below is unbiased and in range") {
  geomhair::rng r(3);
  std::vector<int> counts(7, 0);
  for (int i = 0; i < 70000; ++i) {
    const auto k = r.below(7);
    REQUIRE(k < 7);
    ++counts[k];
  }
  for (int c : counts) CHECK(std::abs(c - 10000) < 500);
}

TEST_CASE("rng: streams are independent and reproducible") {
  auto s1 = geomhair::rng::stream(5, 0), s2 = geomhair::rng::stream(5, 1), s1b = geomhair::rng::stream(5, 0);
  CHECK(s1() == s1b());
  CHECK(s1() != s2());
}

TEST_CASE("rng: shuffle is a permutation and deterministic") {
  std::vector<int> a(100), b(100);
  std::iota(a.begin(), a.end(), 0);
  b = a;
  geomhair::rng r1(9), r2(9);
  r1.shuffle(a.begin(), a.end());
  r2.shuffle(b.begin(), b.end());
  CHECK(a == b);
  std::vector<int> sorted = a;
  std::sort(sorted.begin(), sorted.end());
  for (int i = 0; i < 100; ++i) CHECK(sorted[std::size_t(i)] == i);
  bool moved = false;
  for (int i = 0; i < 100; ++i) moved = moved || a[std::size_t(i)] != i;
  CHECK(moved);
}
