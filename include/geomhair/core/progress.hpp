#pragma once
/// \file progress.hpp
/// Progress reporting for long algorithms.
///
/// A long algorithm takes a `const progress_callback&` (empty by default) and calls
/// `report_progress(callback, stage, done, total, detail)` from the thread that called it (never
/// from inside a parallel region), so a callback needs no locking. A callback may throw to cancel
/// the work; the exception propagates out of the algorithm, which leaves its outputs untouched or
/// in a documented state. `core/progress_bar.hpp` turns events into a terminal bar or plain lines.

#include <cstdint>
#include <functional>
#include <string_view>

namespace geomhair {

/// One progress report.
struct progress_event {
  std::string_view stage;   ///< what is running, e.g. "crest lines: fitting"
  std::uint64_t done = 0;   ///< units of work finished
  std::uint64_t total = 0;  ///< units of work in all; 0 when unknown
  std::string_view detail;  ///< free text for the end of the line, e.g. "loss 0.0123"
};

/// Receives progress events. Empty means nobody listens.
using progress_callback = std::function<void(const progress_event&)>;

/// Calls `callback` when it is set.
inline void report_progress(const progress_callback& callback, std::string_view stage, std::uint64_t done,
                            std::uint64_t total, std::string_view detail = {}) {
  if (callback) callback(progress_event{stage, done, total, detail});
}

/// Reports at most about `steps` times over a loop of `total` iterations, plus at the end.
/// \code
///   progress_throttle tick(callback, "fitting", n);
///   for (size_t i = 0; i < n; ++i) { ...; tick(i + 1); }
/// \endcode
class progress_throttle {
 public:
  progress_throttle(const progress_callback& callback, std::string_view stage, std::uint64_t total,
                    std::uint64_t steps = 100)
      : callback_(callback), stage_(stage), total_(total), stride_(steps == 0 ? total : total / steps) {
    if (stride_ == 0) stride_ = 1;
  }
  /// `done` units are finished; reports when a stride was crossed or the work is complete.
  void operator()(std::uint64_t done, std::string_view detail = {}) {
    if (!callback_) return;
    if (done >= next_ || done >= total_) {
      report_progress(callback_, stage_, done, total_, detail);
      next_ = done + stride_;
    }
  }

 private:
  const progress_callback& callback_;
  std::string_view stage_;
  std::uint64_t total_;
  std::uint64_t stride_;
  std::uint64_t next_ = 0;
};

}  // namespace geomhair
