#pragma once
/// \file parallel.hpp
/// Parallel loops whose results do not depend on scheduling.
///
/// With OpenMP (compile with -fopenmp, or link geomhair with GEOMHAIR_USE_OPENMP=ON) the loops
/// run on `thread_count()` threads; without it they run serially. Determinism is by contract:
/// `parallel_for` bodies write only to the outputs of their own index, and
/// `parallel_reduce` splits the range into chunks whose size depends on the range alone (never
/// on the thread count) and combines the partial results in chunk order, so floating-point
/// sums give the same bytes with any number of threads.
///
/// An exception thrown by a body is caught inside the parallel region and the one from the
/// lowest index is rethrown on the calling thread once the loop has stopped.

#include <algorithm>
#include <cstddef>
#include <exception>
#include <limits>
#include <mutex>
#include <utility>
#include <vector>

#if defined(_OPENMP)
#include <omp.h>
#endif

namespace geomhair {

/// Threads a parallel loop uses (1 without OpenMP).
inline int thread_count() {
#if defined(_OPENMP)
  return omp_get_max_threads();
#else
  return 1;
#endif
}

/// Sets the threads later parallel loops use; n <= 0 restores the default (all cores).
inline void set_thread_count(int n) {
#if defined(_OPENMP)
  if (n <= 0) n = omp_get_num_procs();
  omp_set_num_threads(n);
#else
  (void)n;
#endif
}

/// True when called from inside a parallel region (nested loops then run serially).
inline bool in_parallel_region() {
#if defined(_OPENMP)
  return omp_in_parallel() != 0;
#else
  return false;
#endif
}

namespace detail {
struct first_exception {
  std::mutex mutex;
  std::exception_ptr error;
  std::size_t index = std::numeric_limits<std::size_t>::max();
  void capture(std::size_t i) {
    std::lock_guard<std::mutex> lock(mutex);
    if (i < index) {
      index = i;
      error = std::current_exception();
    }
  }
  void rethrow() {
    if (error) std::rethrow_exception(error);
  }
};
}  // namespace detail

/// Calls body(i) for every i in [begin, end). `grain` is the smallest number of consecutive
/// indices a thread takes at once (use larger values for cheap bodies).
template <class Body>
void parallel_for(std::size_t begin, std::size_t end, Body&& body, std::size_t grain = 1) {
  if (end <= begin) return;
  if (grain == 0) grain = 1;
#if defined(_OPENMP)
  const std::size_t n = end - begin;
  if (n > grain && thread_count() > 1 && !in_parallel_region()) {
    detail::first_exception failure;
    const std::ptrdiff_t chunks = static_cast<std::ptrdiff_t>((n + grain - 1) / grain);
#pragma omp parallel for schedule(dynamic, 1)
    for (std::ptrdiff_t c = 0; c < chunks; ++c) {
      const std::size_t lo = begin + static_cast<std::size_t>(c) * grain;
      const std::size_t hi = std::min(end, lo + grain);
      std::size_t i = lo;
      try {
        for (; i < hi; ++i) body(i);
      } catch (...) {
        failure.capture(i);
      }
    }
    failure.rethrow();
    return;
  }
#endif
  for (std::size_t i = begin; i < end; ++i) body(i);
}

/// Deterministic reduction: chunk [begin, end) into pieces of `chunk` indices (the last one
/// shorter), compute `partial(lo, hi)` for each piece in parallel, then fold the pieces in order
/// with `combine(accumulator, piece)`, starting from `identity`.
template <class T, class Partial, class Combine>
T parallel_reduce(std::size_t begin, std::size_t end, std::size_t chunk, T identity, Partial&& partial,
                  Combine&& combine) {
  if (end <= begin) return identity;
  if (chunk == 0) chunk = 1;
  const std::size_t pieces = (end - begin + chunk - 1) / chunk;
  std::vector<T> results(pieces, identity);
  parallel_for(0, pieces, [&](std::size_t p) {
    const std::size_t lo = begin + p * chunk;
    results[p] = partial(lo, std::min(end, lo + chunk));
  });
  T accumulator = std::move(identity);
  for (auto& piece : results) accumulator = combine(std::move(accumulator), std::move(piece));
  return accumulator;
}

}  // namespace geomhair
