#include <geomhair/core/parallel.hpp>
#include <geomhair/core/random.hpp>

#include <cstring>
#include <stdexcept>
#include <vector>

#include "geomhair_test.hpp"

TEST_CASE("parallel_for visits every index once") {
  std::vector<int> hits(10007, 0);
  geomhair::parallel_for(
      0, hits.size(), [&](std::size_t i) { hits[i] += 1; }, 13);
  for (int h : hits) REQUIRE(h == 1);
}

TEST_CASE("parallel_reduce gives the same bytes for any thread count") {
  std::vector<double> values(100000);
  geomhair::rng r(11);
  for (auto& v : values) v = r.normal() * 1e6;
  auto sum_with = [&](int threads) {
    geomhair::set_thread_count(threads);
    return geomhair::parallel_reduce(
        0, values.size(), 1000, 0.0,
        [&](std::size_t lo, std::size_t hi) {
          double s = 0;
          for (std::size_t i = lo; i < hi; ++i) s += values[i];
          return s;
        },
        [](double a, double b) { return a + b; });
  };
  const double one = sum_with(1), two = sum_with(2), four = sum_with(4);
  geomhair::set_thread_count(0);
  CHECK(std::memcmp(&one, &two, sizeof one) == 0);
  CHECK(std::memcmp(&one, &four, sizeof one) == 0);
}

TEST_CASE("parallel_for rethrows the exception of the lowest failing index") {
  geomhair::set_thread_count(2);
  std::string message;
  try {
    geomhair::parallel_for(0, 1000, [](std::size_t i) {
      if (i == 123 || i == 777) throw std::runtime_error("failed at " + std::to_string(i));
    });
  } catch (const std::runtime_error& e) {
    message = e.what();
  }
  geomhair::set_thread_count(0);
  CHECK(message == "failed at 123");
}

TEST_CASE("nested parallel_for runs inner loops serially and completes") {
  std::vector<int> hits(64 * 64, 0);
  geomhair::parallel_for(
      0, 64, [&](std::size_t i) { geomhair::parallel_for(0, 64, [&](std::size_t j) { hits[i * 64 + j] += 1; }); });
  for (int h : hits) REQUIRE(h == 1);
}
