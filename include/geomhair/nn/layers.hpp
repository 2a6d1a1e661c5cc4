#pragma once
/// \file layers.hpp
/// Modules around the image ops: conv2d_layer, conv_transpose2d_layer, group_norm_layer,
/// layer_norm_layer, named like their torch.nn counterparts ("<name>.weight", "<name>.bias").

#include <cmath>
#include <numeric>
#include <string>

#include "conv.hpp"
#include "module.hpp"
#include "norm.hpp"

namespace geomhair {
namespace nn {

/// torch.nn.Conv2d: weight [Cout, Cin/groups, k, k], bias [Cout]; PyTorch's default init.
struct conv2d_layer {
  parameter* weight = nullptr;
  parameter* bias = nullptr;
  conv2d_options options;

  conv2d_layer() = default;
  conv2d_layer(parameter_store& store, const std::string& name, index_t in, index_t out, int kernel, rng& g,
               conv2d_options opt = {}, bool with_bias = true)
      : options(opt) {
    if (opt.groups < 1 || in % opt.groups || out % opt.groups)
      throw error("channels " + std::to_string(in) + " -> " + std::to_string(out) + " not divisible by groups", name);
    weight = &store.add(join_name(name, "weight"), {out, in / opt.groups, kernel, kernel});
    init_default_weight(weight->value, g);
    if (with_bias) {
      bias = &store.add(join_name(name, "bias"), {out});
      const double fan_in = double(in / opt.groups) * kernel * kernel;
      init_uniform(bias->value, -1.0 / std::sqrt(fan_in), 1.0 / std::sqrt(fan_in), g);
    }
  }
  var operator()(const var& x) const {
    tape& t = x.owner();
    return conv2d(x, t.param(*weight), bias ? t.param(*bias) : var(), options);
  }
};

/// torch.nn.ConvTranspose2d: weight [Cin, Cout/groups, k, k], bias [Cout].
struct conv_transpose2d_layer {
  parameter* weight = nullptr;
  parameter* bias = nullptr;
  conv2d_options options;

  conv_transpose2d_layer() = default;
  conv_transpose2d_layer(parameter_store& store, const std::string& name, index_t in, index_t out, int kernel, rng& g,
                         conv2d_options opt = {}, bool with_bias = true)
      : options(opt) {
    if (opt.groups < 1 || in % opt.groups || out % opt.groups)
      throw error("channels " + std::to_string(in) + " -> " + std::to_string(out) + " not divisible by groups", name);
    weight = &store.add(join_name(name, "weight"), {in, out / opt.groups, kernel, kernel});
    init_default_weight(weight->value, g);
    if (with_bias) {
      bias = &store.add(join_name(name, "bias"), {out});
      const double fan_in = double(out / opt.groups) * kernel * kernel;
      init_uniform(bias->value, -1.0 / std::sqrt(fan_in), 1.0 / std::sqrt(fan_in), g);
    }
  }
  var operator()(const var& x) const {
    tape& t = x.owner();
    return conv_transpose2d(x, t.param(*weight), bias ? t.param(*bias) : var(), options);
  }
};

/// torch.nn.GroupNorm(groups, C): weight (ones) and bias (zeros) [C].
struct group_norm_layer {
  parameter* weight = nullptr;
  parameter* bias = nullptr;
  int groups = 32;
  float eps = 1e-5f;

  group_norm_layer() = default;
  group_norm_layer(parameter_store& store, const std::string& name, int groups_, index_t channels, float eps_ = 1e-5f)
      : groups(groups_), eps(eps_) {
    weight = &store.add(join_name(name, "weight"), {channels});
    weight->value.fill(1.0f);
    bias = &store.add(join_name(name, "bias"), {channels});
  }
  var operator()(const var& x) const {
    tape& t = x.owner();
    return group_norm(x, groups, t.param(*weight), t.param(*bias), eps);
  }
};

/// torch.nn.LayerNorm(C): weight (ones) and bias (zeros) [C].
struct layer_norm_layer {
  parameter* weight = nullptr;
  parameter* bias = nullptr;
  float eps = 1e-5f;

  layer_norm_layer() = default;
  layer_norm_layer(parameter_store& store, const std::string& name, index_t channels, float eps_ = 1e-5f) : eps(eps_) {
    weight = &store.add(join_name(name, "weight"), {channels});
    weight->value.fill(1.0f);
    bias = &store.add(join_name(name, "bias"), {channels});
  }
  var operator()(const var& x) const {
    tape& t = x.owner();
    return layer_norm(x, t.param(*weight), t.param(*bias), eps);
  }
};

/// The largest group count ≤ wanted that divides channels (for GroupNorm on odd widths).
inline int norm_groups_for(index_t channels, int wanted) {
  int g = std::max(1, wanted);
  while (g > 1 && channels % g) --g;
  return g;
}

}  // namespace nn
}  // namespace geomhair
