#pragma once
/// \file random.hpp
/// A seeded, portable random number generator (xoshiro256**, seeded by splitmix64).
///
/// Unlike `std::normal_distribution` and friends, every draw here is specified by this file, so
/// the same seed gives the same numbers with any standard library. For parallel loops, give
/// every work item its own stream with `rng::stream(seed, item)`: results then do not depend
/// on how items are scheduled on threads.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>

namespace geomhair {

/// splitmix64 step: a good 64-bit mixer, used for seeding and for hashing stream ids.
inline std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// xoshiro256** generator. Models UniformRandomBitGenerator.
class rng {
 public:
  using result_type = std::uint64_t;

  explicit rng(std::uint64_t seed = 0) { reseed(seed); }

  /// An independent generator for work item `stream` of a computation seeded with `seed`.
  static rng stream(std::uint64_t seed, std::uint64_t stream) {
    std::uint64_t mix = seed ^ 0x5851f42d4c957f2dULL;
    const std::uint64_t a = splitmix64(mix);
    mix = stream + 0x14057b7ef767814fULL;
    const std::uint64_t b = splitmix64(mix);
    return rng(a ^ (b * 0x9e3779b97f4a7c15ULL) ^ (stream << 1));
  }

  void reseed(std::uint64_t seed) {
    std::uint64_t s = seed;
    for (auto& word : state_) word = splitmix64(s);
    has_spare_normal_ = false;
  }

  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return std::numeric_limits<result_type>::max(); }

  /// The next 64 random bits.
  result_type operator()() {
    const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }

  /// Uniform in [0, 1), 53 random bits.
  double uniform() { return double((*this)() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform float in [0, 1), 24 random bits.
  float uniform_float() { return float((*this)() >> 40) * 0x1.0p-24f; }

  /// Uniform integer in [0, n), unbiased (Lemire's method). n must be > 0.
  std::uint64_t below(std::uint64_t n) {
    // Rejection on the low word of the 128-bit product keeps every value equally likely.
    std::uint64_t x = (*this)();
    __uint128_t m = __uint128_t(x) * __uint128_t(n);
    std::uint64_t low = std::uint64_t(m);
    if (low < n) {
      const std::uint64_t threshold = (0 - n) % n;
      while (low < threshold) {
        x = (*this)();
        m = __uint128_t(x) * __uint128_t(n);
        low = std::uint64_t(m);
      }
    }
    return std::uint64_t(m >> 64);
  }

  /// Standard normal draw (Marsaglia's polar method; the second value is kept for the next call).
  double normal() {
    if (has_spare_normal_) {
      has_spare_normal_ = false;
      return spare_normal_;
    }
    double u, v, s;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double factor = std::sqrt(-2.0 * std::log(s) / s);
    spare_normal_ = v * factor;
    has_spare_normal_ = true;
    return u * factor;
  }
  /// Normal draw with the given mean and standard deviation.
  double normal(double mean, double stddev) { return mean + stddev * normal(); }

  /// Fisher-Yates shuffle of [first, last), identical on every platform.
  template <class RandomIt>
  void shuffle(RandomIt first, RandomIt last) {
    const auto n = static_cast<std::uint64_t>(last - first);
    for (std::uint64_t i = n; i > 1; --i) {
      const std::uint64_t j = below(i);
      using std::swap;
      swap(first[static_cast<std::ptrdiff_t>(i - 1)], first[static_cast<std::ptrdiff_t>(j)]);
    }
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t state_[4];
  double spare_normal_ = 0.0;
  bool has_spare_normal_ = false;
};

}  // namespace geomhair
