#pragma once
/// \file optim.hpp
/// Optimizers (SGD with momentum, Adam, AdamW), learning-rate schedules (MultiStepLR, cosine),
/// gradient clipping and an exponential moving average of weights.
///
/// The update formulas are PyTorch 1.13's (torch.optim.SGD / Adam / AdamW, single-tensor code
/// path), so a model trained here follows the same trajectory as in PyTorch up to rounding.
/// Each parameter is updated by its own loop, split across threads by element ranges, so the
/// result does not depend on the thread count.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "../core/error.hpp"
#include "../core/math.hpp"
#include "module.hpp"
#include "ops.hpp"
#include "tape.hpp"

namespace geomhair {
namespace nn {

struct sgd_options {
  double lr = 1e-2;
  double momentum = 0.0;
  double dampening = 0.0;
  double weight_decay = 0.0;
  bool nesterov = false;
};

/// torch.optim.SGD.
class sgd {
 public:
  sgd(std::vector<parameter*> params, sgd_options options = {}) : params_(std::move(params)), options_(options) {
    momentum_.resize(params_.size());
  }
  void step() {
    const float lr = static_cast<float>(options_.lr), mom = static_cast<float>(options_.momentum);
    const float damp = static_cast<float>(options_.dampening), wd = static_cast<float>(options_.weight_decay);
    for (std::size_t k = 0; k < params_.size(); ++k) {
      parameter& p = *params_[k];
      if (!p.trainable) continue;
      if (mom != 0.0f && !momentum_[k].defined()) momentum_[k] = tensor(p.value.shape());
      const bool first = !started_;
      float* w = p.value.data();
      const float* g = p.grad.data();
      float* b = mom != 0.0f ? momentum_[k].data() : nullptr;
      const bool nesterov = options_.nesterov;
      detail::for_chunks(p.value.numel(), [&](index_t lo, index_t hi) {
        for (index_t i = lo; i < hi; ++i) {
          float d = g[i];
          if (wd != 0.0f) d += wd * w[i];
          if (b) {
            b[i] = first ? d : mom * b[i] + (1.0f - damp) * d;
            d = nesterov ? d + mom * b[i] : b[i];
          }
          w[i] -= lr * d;
        }
      });
    }
    started_ = true;
  }
  void zero_grad() {
    for (parameter* p : params_) p->grad.set_zero();
  }
  double lr() const { return options_.lr; }
  void set_lr(double lr) { options_.lr = lr; }

 private:
  std::vector<parameter*> params_;
  sgd_options options_;
  std::vector<tensor> momentum_;
  bool started_ = false;
};

struct adam_options {
  double lr = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0.0;
  /// true: AdamW (decay applied to the weights, not added to the gradient).
  bool decoupled_weight_decay = false;
};

/// torch.optim.Adam (or AdamW with decoupled_weight_decay; see `adamw_options`).
class adam {
 public:
  adam(std::vector<parameter*> params, adam_options options = {}) : params_(std::move(params)), options_(options) {
    m_.resize(params_.size());
    v_.resize(params_.size());
  }
  void step() {
    ++step_;
    const double bc1 = 1.0 - std::pow(options_.beta1, double(step_));
    const double bc2 = 1.0 - std::pow(options_.beta2, double(step_));
    const float step_size = static_cast<float>(options_.lr / bc1);
    const float bc2_sqrt = static_cast<float>(std::sqrt(bc2));
    const float b1 = static_cast<float>(options_.beta1), b2 = static_cast<float>(options_.beta2);
    const float eps = static_cast<float>(options_.eps), wd = static_cast<float>(options_.weight_decay);
    const float decay = static_cast<float>(1.0 - options_.lr * options_.weight_decay);
    const bool decoupled = options_.decoupled_weight_decay;
    for (std::size_t k = 0; k < params_.size(); ++k) {
      parameter& p = *params_[k];
      if (!p.trainable) continue;
      if (!m_[k].defined()) {
        m_[k] = tensor(p.value.shape());
        v_[k] = tensor(p.value.shape());
      }
      float* w = p.value.data();
      const float* g = p.grad.data();
      float* m = m_[k].data();
      float* v = v_[k].data();
      detail::for_chunks(p.value.numel(), [&](index_t lo, index_t hi) {
        for (index_t i = lo; i < hi; ++i) {
          float gi = g[i];
          if (decoupled) {
            w[i] *= decay;
          } else if (wd != 0.0f) {
            gi += wd * w[i];
          }
          m[i] = m[i] * b1 + (1.0f - b1) * gi;
          v[i] = v[i] * b2 + (1.0f - b2) * gi * gi;
          const float denom = std::sqrt(v[i]) / bc2_sqrt + eps;
          w[i] -= step_size * (m[i] / denom);
        }
      });
    }
  }
  void zero_grad() {
    for (parameter* p : params_) p->grad.set_zero();
  }
  double lr() const { return options_.lr; }
  void set_lr(double lr) { options_.lr = lr; }
  std::int64_t steps() const { return step_; }

 private:
  std::vector<parameter*> params_;
  adam_options options_;
  std::vector<tensor> m_, v_;
  std::int64_t step_ = 0;
};

/// AdamW options (PyTorch's defaults: weight decay 0.01, decoupled).
inline adam_options adamw_options(double lr = 1e-3, double weight_decay = 1e-2, double beta1 = 0.9,
                                  double beta2 = 0.999, double eps = 1e-8) {
  adam_options o;
  o.lr = lr;
  o.weight_decay = weight_decay;
  o.beta1 = beta1;
  o.beta2 = beta2;
  o.eps = eps;
  o.decoupled_weight_decay = true;
  return o;
}

// ---------------------------------------------------------------------------------------------
// Schedules: pure functions of the step (epoch) count.

/// torch.optim.lr_scheduler.MultiStepLR: base · γ^(number of milestones ≤ step).
inline double multistep_lr(double base, const std::vector<std::int64_t>& milestones, double gamma, std::int64_t step) {
  int passed = 0;
  for (std::int64_t m : milestones) passed += step >= m ? 1 : 0;
  return base * std::pow(gamma, passed);
}

/// Cosine annealing (torch CosineAnnealingLR's closed form) from base to min_lr over
/// total_steps, after `warmup_steps` of linear warm-up from 0; min_lr after the end.
inline double cosine_lr(double base, std::int64_t step, std::int64_t total_steps, double min_lr = 0.0,
                        std::int64_t warmup_steps = 0) {
  if (warmup_steps > 0 && step < warmup_steps) return base * double(step + 1) / double(warmup_steps);
  const std::int64_t t = step - warmup_steps;
  const std::int64_t span = std::max<std::int64_t>(1, total_steps - warmup_steps);
  if (t >= span) return min_lr;
  return min_lr + (base - min_lr) * 0.5 * (1.0 + std::cos(pi * double(t) / double(span)));
}

/// The schedule of geomhair's trainers: linear warm-up over `warmup` steps, then cosine from base
/// to floor_fraction · base at total_steps (and there after the end). The arithmetic is fixed:
/// the shipped weights are the bytes it gives.
inline double warmup_cosine_lr(double base, std::int64_t step, std::int64_t total_steps, double warmup,
                               double floor_fraction = 0.02) {
  if (double(step) < warmup) return base * double(step + 1) / warmup;
  const double t = std::clamp((double(step) - warmup) / std::max(1.0, double(total_steps) - warmup), 0.0, 1.0);
  const double lo = floor_fraction * base;
  return lo + 0.5 * (base - lo) * (1 + std::cos(pi * t));
}

// ---------------------------------------------------------------------------------------------
// Gradient clipping

/// Scales all gradients so that their joint L2 norm is at most max_norm (torch's
/// clip_grad_norm_: factor max_norm/(norm + 1e-6) when below 1). Returns the norm before clipping.
inline double clip_grad_norm(const std::vector<parameter*>& params, double max_norm) {
  double total = 0;
  for (const parameter* p : params) {
    const float* g = p->grad.data();
    total += detail::chunked_sum(p->grad.numel(), [&](index_t lo, index_t hi) {
      double s = 0;
      for (index_t i = lo; i < hi; ++i) s += double(g[i]) * double(g[i]);
      return s;
    });
  }
  const double norm = std::sqrt(total);
  const double coef = max_norm / (norm + 1e-6);
  if (coef < 1.0) {
    const float c = static_cast<float>(coef);
    for (parameter* p : params)
      for (float& g : p->grad) g *= c;
  }
  return norm;
}

/// Clamps every gradient value to [-limit, limit].
inline void clip_grad_value(const std::vector<parameter*>& params, float limit) {
  for (parameter* p : params)
    for (float& g : p->grad) g = std::min(limit, std::max(-limit, g));
}

// ---------------------------------------------------------------------------------------------
// Exponential moving average of weights

struct ema_options {
  /// Fixed decay, used when power == 0.
  double decay = 0.999;
  /// Warm-up (k-diffusion's EMAWarmup): decay = 1 − (1 + step/inv_gamma)^(−power), clamped to
  /// [min_decay, max_decay]; HAAR uses power 2/3.
  double power = 0.0;
  double inv_gamma = 1.0;
  double min_decay = 0.0;
  double max_decay = 0.9999;
};

/// Shadow copies of parameters: shadow ← decay·shadow + (1 − decay)·value after each update().
class ema {
 public:
  ema(std::vector<parameter*> params, ema_options options = {}) : params_(std::move(params)), options_(options) {
    for (parameter* p : params_) shadow_.push_back(p->value.clone());
  }
  /// The decay the next update() uses.
  double current_decay() const {
    if (options_.power <= 0.0) return options_.decay;
    const double d = 1.0 - std::pow(1.0 + double(updates_) / options_.inv_gamma, -options_.power);
    return std::min(options_.max_decay, std::max(options_.min_decay, d));
  }
  void update() {
    const float d = static_cast<float>(current_decay());
    for (std::size_t k = 0; k < params_.size(); ++k) {
      float* s = shadow_[k].data();
      const float* w = params_[k]->value.data();
      detail::for_chunks(shadow_[k].numel(), [&](index_t lo, index_t hi) {
        for (index_t i = lo; i < hi; ++i) s[i] = s[i] + (w[i] - s[i]) * (1.0f - d);
      });
    }
    ++updates_;
  }
  /// Averaged value of parameter k (same order as given).
  const tensor& shadow(std::size_t k) const { return shadow_.at(k); }
  /// Copies the averages into the parameters (e.g. for evaluation or export).
  void copy_to_parameters() {
    for (std::size_t k = 0; k < params_.size(); ++k) params_[k]->value.copy_from(shadow_[k]);
  }
  /// Exchanges averages and parameters (call twice to restore).
  void swap_with_parameters() {
    for (std::size_t k = 0; k < params_.size(); ++k) {
      float* s = shadow_[k].data();
      float* w = params_[k]->value.data();
      for (index_t i = 0; i < shadow_[k].numel(); ++i) std::swap(s[i], w[i]);
    }
  }
  std::int64_t updates() const { return updates_; }

 private:
  std::vector<parameter*> params_;
  ema_options options_;
  std::vector<tensor> shadow_;
  std::int64_t updates_ = 0;
};

}  // namespace nn
}  // namespace geomhair
