#pragma once
/// \file flat_adam.hpp
/// Adam over one flat float array, with its state in the open so that a checkpoint can save
/// and restore it (a resumed run must take exactly the steps an uninterrupted one takes).
///
/// The update is torch.optim.Adam's (single-tensor path, no weight decay, no amsgrad):
/// m ← β1·m + (1 − β1)·g, v ← β2·v + (1 − β2)·g², x ← x − (lr / (1 − β1^t))·m / (√v / √(1 − β2^t) + ε).
/// Elements are independent, so the result does not depend on the thread count.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "../core/error.hpp"
#include "../core/parallel.hpp"

namespace geomhair {

/// Adam's moments and step count for one array.
struct adam_state {
  std::vector<float> m, v;
  std::int64_t step = 0;
};

struct adam_params {
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
};

/// One Adam step on x with gradient g at learning rate lr (see the file comment).
inline void adam_step(std::vector<float>& x, const std::vector<float>& g, adam_state& state, double lr,
                      const adam_params& params = {}) {
  if (g.size() != x.size()) throw error("gradient and parameters disagree", "adam_step");
  if (state.m.size() != x.size()) state.m.assign(x.size(), 0.0f);
  if (state.v.size() != x.size()) state.v.assign(x.size(), 0.0f);
  ++state.step;
  const double bc1 = 1.0 - std::pow(params.beta1, double(state.step));
  const double bc2 = 1.0 - std::pow(params.beta2, double(state.step));
  const float step_size = float(lr / bc1), bc2_sqrt = float(std::sqrt(bc2));
  const float b1 = float(params.beta1), b2 = float(params.beta2), eps = float(params.eps);
  const std::size_t n = x.size(), chunk = 1 << 15;
  float* xp = x.data();
  float* m = state.m.data();
  float* v = state.v.data();
  const float* gp = g.data();
  parallel_for(0, (n + chunk - 1) / chunk, [&](std::size_t c) {
    const std::size_t hi = std::min(n, (c + 1) * chunk);
    for (std::size_t i = c * chunk; i < hi; ++i) {
      const float gi = gp[i];
      m[i] = m[i] * b1 + (1.0f - b1) * gi;
      v[i] = v[i] * b2 + (1.0f - b2) * gi * gi;
      xp[i] -= step_size * (m[i] / (std::sqrt(v[i]) / bc2_sqrt + eps));
    }
  });
}

}  // namespace geomhair
