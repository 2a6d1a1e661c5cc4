#pragma once
/// \file stopwatch.hpp
/// Wall-clock timing for reports and benchmarks.

#include <chrono>

namespace geomhair {

/// Measures elapsed wall time from construction or the last `restart()`.
class stopwatch {
 public:
  using clock = std::chrono::steady_clock;
  stopwatch() : start_(clock::now()) {}
  void restart() { start_ = clock::now(); }
  /// Seconds since the start.
  double seconds() const { return std::chrono::duration<double>(clock::now() - start_).count(); }
  /// Seconds since the start, then restarts (for per-stage timing).
  double lap() {
    const auto now = clock::now();
    const double s = std::chrono::duration<double>(now - start_).count();
    start_ = now;
    return s;
  }

 private:
  clock::time_point start_;
};

}  // namespace geomhair
