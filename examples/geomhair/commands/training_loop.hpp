#pragma once
// The step loop of the driver's training commands (codec-train, prior-train): a progress line with
// the rate and the ETA at most every 10 s (and after the first and the last step), and a checkpoint
// every `every` steps but the last (the caller writes the result itself).

#include <algorithm>
#include <cstdint>
#include <string>

#include <geomhair/core/progress_bar.hpp>
#include <geomhair/core/stopwatch.hpp>

namespace geomhair_cli {

/// Calls `one_step()` (which advances `step`) until `step` reaches `steps`; `print(rate, eta)` writes a
/// progress line (steps per second and the ETA as text) unless `quiet`; `checkpoint()` saves the state.
template <class Step, class Print, class Checkpoint>
void training_loop(const std::int64_t& step, std::int64_t steps, long long every, bool quiet, Step one_step,
                   Print print, Checkpoint checkpoint) {
  geomhair::stopwatch clock;
  const std::int64_t first = step;
  double last_print = -1e9;
  while (step < steps) {
    one_step();
    const double t = clock.seconds();
    const bool final_step = step == steps;
    if (!quiet && (t - last_print >= 10 || final_step || step == first + 1)) {
      const double rate = double(step - first) / std::max(t, 1e-9);
      print(rate, geomhair::progress_bar::format_seconds(double(steps - step) / std::max(rate, 1e-9)));
      last_print = t;
    }
    if (step % every == 0 && !final_step) checkpoint();
  }
}

}  // namespace geomhair_cli
