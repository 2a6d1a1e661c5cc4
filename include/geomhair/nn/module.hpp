#pragma once
/// \file module.hpp
/// Parameters by name, initialisers, and the simplest modules (linear layer, MLP).
///
/// A model's parameters live in a `parameter_store` under their PyTorch `state_dict` names
/// ("encoder.0.weight"); a module is a small struct that creates its parameters in the store at
/// construction (under a prefix) and keeps pointers to them. Calling a module records ops on the
/// tape of its input: `var y = layer(x);`. The store is what optimizers, EMA and safetensors IO
/// work on, so a PyTorch checkpoint converted to safetensors loads by name.

#include <cmath>
#include <deque>
#include <map>
#include <string>
#include <vector>

#include "../core/error.hpp"
#include "../core/random.hpp"
#include "ops.hpp"
#include "tape.hpp"
#include "tensor.hpp"

namespace geomhair {
namespace nn {

/// "prefix.name", or "name" when the prefix is empty.
inline std::string join_name(const std::string& prefix, const std::string& name) {
  return prefix.empty() ? name : prefix + "." + name;
}

/// Owns named parameters (stable addresses, insertion order).
class parameter_store {
 public:
  parameter_store() = default;
  parameter_store(const parameter_store&) = delete;
  parameter_store& operator=(const parameter_store&) = delete;

  /// A new zero-filled parameter; the name must be new.
  parameter& add(const std::string& name, const tensor_shape& shape, bool trainable = true) {
    if (index_.count(name)) throw error("parameter '" + name + "' exists already", "parameter_store");
    params_.push_back(parameter{name, tensor(shape), tensor(shape), trainable});
    index_[name] = params_.size() - 1;
    return params_.back();
  }
  parameter* find(const std::string& name) {
    auto it = index_.find(name);
    return it == index_.end() ? nullptr : &params_[it->second];
  }
  const parameter* find(const std::string& name) const {
    auto it = index_.find(name);
    return it == index_.end() ? nullptr : &params_[it->second];
  }
  parameter& get(const std::string& name) {
    parameter* p = find(name);
    if (!p) throw error("no parameter named '" + name + "'", "parameter_store");
    return *p;
  }
  /// All parameters in creation order.
  std::vector<parameter*> all() {
    std::vector<parameter*> out;
    for (auto& p : params_) out.push_back(&p);
    return out;
  }
  std::vector<const parameter*> all() const {
    std::vector<const parameter*> out;
    for (auto& p : params_) out.push_back(&p);
    return out;
  }
  /// Trainable parameters in creation order.
  std::vector<parameter*> trainable() {
    std::vector<parameter*> out;
    for (auto& p : params_)
      if (p.trainable) out.push_back(&p);
    return out;
  }
  void zero_grad() {
    for (auto& p : params_) p.grad.set_zero();
  }
  std::size_t size() const { return params_.size(); }
  /// Total number of scalar parameters.
  index_t numel() const {
    index_t n = 0;
    for (auto& p : params_) n += p.value.numel();
    return n;
  }

 private:
  std::deque<parameter> params_;
  std::map<std::string, std::size_t> index_;
};

// ---------------------------------------------------------------------------------------------
// Initialisers (PyTorch's formulas; geomhair's own random stream)

/// Fan-in and fan-out as torch.nn.init computes them: dims 1 and 0 times the receptive field.
inline void fans(const tensor_shape& s, double& fan_in, double& fan_out) {
  if (s.rank() < 2) {
    fan_in = fan_out = static_cast<double>(s.rank() ? s[0] : 1);
    return;
  }
  const double receptive = static_cast<double>(s.product(2, s.rank()));
  fan_in = static_cast<double>(s[1]) * receptive;
  fan_out = static_cast<double>(s[0]) * receptive;
}
inline void init_uniform(tensor& t, double lo, double hi, rng& g) {
  for (float& v : t) v = static_cast<float>(g.uniform(lo, hi));
}
inline void init_normal(tensor& t, double mean, double stddev, rng& g) {
  for (float& v : t) v = static_cast<float>(g.normal(mean, stddev));
}
/// PyTorch's default for Linear and Conv weights: U(±1/√fan_in) (kaiming_uniform, a = √5).
inline void init_default_weight(tensor& t, rng& g) {
  double fi, fo;
  fans(t.shape(), fi, fo);
  const double bound = fi > 0 ? 1.0 / std::sqrt(fi) : 0.0;
  init_uniform(t, -bound, bound, g);
}
/// Xavier (Glorot) normal: N(0, gain²·2/(fan_in + fan_out)), as TEED initialises its convs.
inline void init_xavier_normal(tensor& t, rng& g, double gain = 1.0) {
  double fi, fo;
  fans(t.shape(), fi, fo);
  init_normal(t, 0.0, gain * std::sqrt(2.0 / std::max(1.0, fi + fo)), g);
}
/// Xavier uniform: U(±gain·√(6/(fan_in + fan_out))).
inline void init_xavier_uniform(tensor& t, rng& g, double gain = 1.0) {
  double fi, fo;
  fans(t.shape(), fi, fo);
  const double bound = gain * std::sqrt(6.0 / std::max(1.0, fi + fo));
  init_uniform(t, -bound, bound, g);
}

// ---------------------------------------------------------------------------------------------
// Activations by name

enum class activation { none, relu, leaky_relu, silu, gelu, tanh, sigmoid, sin, smish, softplus };

inline var apply_activation(const var& x, activation a) {
  switch (a) {
    case activation::relu:
      return relu(x);
    case activation::leaky_relu:
      return leaky_relu(x);
    case activation::silu:
      return silu(x);
    case activation::gelu:
      return gelu(x);
    case activation::tanh:
      return tanh(x);
    case activation::sigmoid:
      return sigmoid(x);
    case activation::sin:
      return sin(x);
    case activation::smish:
      return smish(x);
    case activation::softplus:
      return softplus(x);
    default:
      return x;
  }
}

// ---------------------------------------------------------------------------------------------
// Modules

/// y = x·Wᵀ + b (torch.nn.Linear): "<name>.weight" [out, in], "<name>.bias" [out].
struct linear_layer {
  parameter* weight = nullptr;
  parameter* bias = nullptr;

  linear_layer() = default;
  linear_layer(parameter_store& store, const std::string& name, index_t in, index_t out, rng& g,
               bool with_bias = true) {
    weight = &store.add(join_name(name, "weight"), {out, in});
    init_default_weight(weight->value, g);
    if (with_bias) {
      bias = &store.add(join_name(name, "bias"), {out});
      const double bound = in > 0 ? 1.0 / std::sqrt(double(in)) : 0.0;
      init_uniform(bias->value, -bound, bound, g);
    }
  }
  index_t in_features() const { return weight->value.dim(1); }
  index_t out_features() const { return weight->value.dim(0); }
  var operator()(const var& x) const {
    tape& t = x.owner();
    return linear(x, t.param(*weight), bias ? t.param(*bias) : var());
  }
};

/// Multi-layer perceptron options: sizes = {in, hidden..., out}.
struct mlp_options {
  std::vector<index_t> sizes;
  activation hidden_activation = activation::relu;
  activation output_activation = activation::none;
  bool bias = true;
};

/// A stack of linear layers with activations between them, named like torch.nn.Sequential of
/// (Linear, activation) pairs: layers at "<name>.0", "<name>.2", "<name>.4", ...
struct mlp {
  std::vector<linear_layer> layers;
  mlp_options options;

  mlp() = default;
  mlp(parameter_store& store, const std::string& name, const mlp_options& opt, rng& g) : options(opt) {
    if (opt.sizes.size() < 2) throw error("an MLP needs at least input and output sizes", "nn::mlp");
    for (std::size_t i = 0; i + 1 < opt.sizes.size(); ++i)
      layers.emplace_back(store, join_name(name, std::to_string(2 * i)), opt.sizes[i], opt.sizes[i + 1], g, opt.bias);
  }
  var operator()(var x) const {
    for (std::size_t i = 0; i < layers.size(); ++i) {
      x = layers[i](x);
      x = apply_activation(x, i + 1 < layers.size() ? options.hidden_activation : options.output_activation);
    }
    return x;
  }
};

}  // namespace nn
}  // namespace geomhair
