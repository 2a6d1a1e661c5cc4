#pragma once
/// \file progress_bar.hpp
/// A progress display for command-line tools: a redrawn bar with ETA on a terminal, plain
/// lines (at most one every few seconds per stage, plus the last one) otherwise.

#include <chrono>
#include <cstdio>
#include <string>

#include "progress.hpp"

#if defined(_WIN32)
#include <io.h>
#define GEOMHAIR_ISATTY _isatty
#define GEOMHAIR_FILENO _fileno
#else
#include <unistd.h>
#define GEOMHAIR_ISATTY isatty
#define GEOMHAIR_FILENO fileno
#endif

namespace geomhair {

/// Draws progress events on a stream (stderr by default).
///
/// Not thread-safe: feed it from one thread, as algorithms do. `callback()` gives a
/// `progress_callback` that refers to this object, which must outlive it.
class progress_bar {
 public:
  using clock = std::chrono::steady_clock;

  explicit progress_bar(std::FILE* stream = stderr, bool quiet = false)
      : stream_(stream), quiet_(quiet), tty_(stream && GEOMHAIR_ISATTY(GEOMHAIR_FILENO(stream)) != 0) {}
  progress_bar(std::FILE* stream, bool quiet, bool force_tty) : stream_(stream), quiet_(quiet), tty_(force_tty) {}
  ~progress_bar() { finish_line(); }
  progress_bar(const progress_bar&) = delete;
  progress_bar& operator=(const progress_bar&) = delete;

  /// A callback that draws on this bar.
  progress_callback callback() {
    return [this](const progress_event& event) { draw(event); };
  }

  /// Seconds as "1h02m", "3m05s" or "12.3s".
  static std::string format_seconds(double seconds) {
    char buffer[32];
    if (!(seconds >= 0) || seconds > 1e7) return "--";
    const long total = static_cast<long>(seconds + 0.5);
    if (total >= 3600) std::snprintf(buffer, sizeof buffer, "%ldh%02ldm", total / 3600, (total / 60) % 60);
    else if (total >= 60) std::snprintf(buffer, sizeof buffer, "%ldm%02lds", total / 60, total % 60);
    else std::snprintf(buffer, sizeof buffer, "%.1fs", seconds);
    return buffer;
  }

  /// Draws one event: a new stage restarts the clock used for the ETA.
  void draw(const progress_event& event) {
    if (quiet_ || !stream_) return;
    const auto now = clock::now();
    if (event.stage != stage_) {
      finish_line();
      stage_ = std::string(event.stage);
      stage_start_ = now;
      last_plain_ = now - std::chrono::hours(1);
    }
    const double elapsed = std::chrono::duration<double>(now - stage_start_).count();
    const bool complete = event.total > 0 && event.done >= event.total;
    std::string eta;
    if (event.total > 0 && event.done > 0 && !complete)
      eta = " ETA " + format_seconds(elapsed * double(event.total - event.done) / double(event.done));
    char counts[96];
    if (event.total > 0)
      std::snprintf(counts, sizeof counts, "%3d%% %llu/%llu", int(100.0 * double(event.done) / double(event.total)),
                    static_cast<unsigned long long>(event.done), static_cast<unsigned long long>(event.total));
    else std::snprintf(counts, sizeof counts, "%llu", static_cast<unsigned long long>(event.done));
    std::string detail = event.detail.empty() ? std::string() : "  " + std::string(event.detail);
    if (tty_) {
      std::string bar;
      if (event.total > 0) {
        const int width = 24;
        int filled = int(width * double(event.done) / double(event.total) + 1e-9);
        filled = filled < 0 ? 0 : (filled > width ? width : filled);
        bar.reserve(width + 3);
        bar.push_back('[');
        bar.append(std::size_t(filled), '#');
        bar.append(std::size_t(width - filled), '.');
        bar.append("] ");
      }
      std::fprintf(stream_, "\r\033[K%s %s%s %s%s%s", stage_.c_str(), bar.c_str(), counts,
                   format_seconds(elapsed).c_str(), eta.c_str(), detail.c_str());
      std::fflush(stream_);
      open_line_ = true;
      if (complete) finish_line();
    } else {
      if (!complete && now - last_plain_ < std::chrono::seconds(5)) return;
      last_plain_ = now;
      std::fprintf(stream_, "%s: %s %s%s%s\n", stage_.c_str(), counts, format_seconds(elapsed).c_str(), eta.c_str(),
                   detail.c_str());
      std::fflush(stream_);
    }
  }

 private:
  void finish_line() {
    if (open_line_ && stream_) {
      std::fputc('\n', stream_);
      std::fflush(stream_);
    }
    open_line_ = false;
  }

  std::FILE* stream_;
  bool quiet_;
  bool tty_;
  bool open_line_ = false;
  std::string stage_;
  clock::time_point stage_start_{};
  clock::time_point last_plain_{};
};

}  // namespace geomhair

#undef GEOMHAIR_ISATTY
#undef GEOMHAIR_FILENO
