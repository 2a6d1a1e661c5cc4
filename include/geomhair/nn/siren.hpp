#pragma once
/// \file siren.hpp
/// SIREN layers (sin(ω0·(Wx + b))) and the modulated SIREN of the Neural Strands / Neural
/// Haircut strand decoder (lucidrains' SirenNet + Modulator + SirenWrapper).
///
/// Parameter names follow that code under the module's prefix, so its checkpoints load:
///   <name>.net.layers.<i>.weight/bias, <name>.net.last_layer.weight/bias,
///   <name>.modulator.layers.<i>.0.weight/bias, and the frozen buffer <name>.grid [length, 1].

#include <cmath>
#include <string>
#include <vector>

#include "../core/error.hpp"
#include "module.hpp"
#include "ops.hpp"

namespace geomhair {
namespace nn {

/// One SIREN layer: y = sin(w0·(x·Wᵀ + b)), or the plain affine map when `activate` is false.
struct siren_layer {
  parameter* weight = nullptr;
  parameter* bias = nullptr;
  float w0 = 1.0f;
  bool activate = true;

  siren_layer() = default;
  /// SIREN initialisation: U(±1/in) for the first layer, U(±√(c/in)/w0) otherwise (c = 6).
  siren_layer(parameter_store& store, const std::string& name, index_t in, index_t out, float w0_, bool is_first,
              bool activate_, rng& g, double c = 6.0)
      : w0(w0_), activate(activate_) {
    weight = &store.add(join_name(name, "weight"), {out, in});
    bias = &store.add(join_name(name, "bias"), {out});
    const double bound = is_first ? 1.0 / double(in) : std::sqrt(c / double(in)) / double(w0_);
    init_uniform(weight->value, -bound, bound, g);
    init_uniform(bias->value, -bound, bound, g);
  }
  /// With `mod` [B, H] (x [B, L, in]): sin(w0·(Wx + b))·mod.
  var operator()(const var& x, const var& mod = var()) const {
    tape& t = x.owner();
    var y = linear(x, t.param(*weight), t.param(*bias));
    return activate ? modulated_sine(y, w0, mod) : y;
  }
};

struct siren_options {
  index_t in_features = 1;
  index_t hidden = 256;
  index_t out_features = 3;
  int layers = 8;  ///< SIREN layers before the final affine layer
  float w0 = 1.0f;
  float w0_initial = 30.0f;
  index_t latent = 64;  ///< modulation latent size; 0 = plain SIREN
  index_t length = 99;  ///< samples of the built-in coordinate grid linspace(-1, 1); 0 = none
};

/// A SIREN whose hidden layers are multiplied by ReLU-MLP modulations of a latent code.
struct modulated_siren {
  std::vector<siren_layer> layers;
  siren_layer last_layer;
  std::vector<linear_layer> modulator;
  parameter* grid = nullptr;
  siren_options options;

  modulated_siren() = default;
  modulated_siren(parameter_store& store, const std::string& name, const siren_options& opt, rng& g) : options(opt) {
    if (opt.layers < 1) throw error("a SIREN needs at least one layer", name);
    for (int i = 0; i < opt.layers; ++i)
      layers.emplace_back(store, join_name(name, "net.layers." + std::to_string(i)),
                          i == 0 ? opt.in_features : opt.hidden, opt.hidden, i == 0 ? opt.w0_initial : opt.w0, i == 0,
                          true, g);
    last_layer =
        siren_layer(store, join_name(name, "net.last_layer"), opt.hidden, opt.out_features, opt.w0, false, false, g);
    if (opt.latent > 0)
      for (int i = 0; i < opt.layers; ++i)
        modulator.emplace_back(store, join_name(name, "modulator.layers." + std::to_string(i) + ".0"),
                               i == 0 ? opt.latent : opt.hidden + opt.latent, opt.hidden, g);
    if (opt.length > 0) {
      grid = &store.add(join_name(name, "grid"), {opt.length, 1}, false);
      for (index_t i = 0; i < opt.length; ++i)
        grid->value[i] = opt.length > 1 ? static_cast<float>(-1.0 + 2.0 * double(i) / double(opt.length - 1)) : -1.0f;
    }
  }

  /// The modulations [B, hidden] per layer from latents z [B, latent].
  std::vector<var> modulations(const var& z) const {
    std::vector<var> mods;
    var x = z;
    for (std::size_t i = 0; i < modulator.size(); ++i) {
      x = relu(modulator[i](x));
      mods.push_back(x);
      if (i + 1 < modulator.size()) x = concat({x, z}, -1);
    }
    return mods;
  }

  /// Points [B, L, out] at coordinates coords [B, L, in] for latents z [B, latent] (z may be
  /// undefined without modulation). Without coords, the built-in grid is used for every latent.
  var operator()(const var& z, var coords = var()) const {
    tape& t = z.defined() ? z.owner() : coords.owner();
    if (!coords.defined()) {
      if (!grid) throw error("no coordinates and no grid", "nn::modulated_siren");
      const index_t B = z.dim(0);
      tensor c = t.allocate({B, options.length, 1}, false);
      for (index_t b = 0; b < B; ++b)
        std::memcpy(c.data() + b * options.length, grid->value.data(),
                    static_cast<std::size_t>(options.length) * sizeof(float));
      coords = t.constant(c);
    }
    if (coords.rank() != 3)
      throw error("coords must be [B, L, in], got " + coords.shape().str(), "nn::modulated_siren");
    const index_t B = coords.dim(0);
    std::vector<var> mods;
    if (!modulator.empty()) mods = modulations(z);
    var x = coords;
    for (std::size_t i = 0; i < layers.size(); ++i) x = layers[i](x, mods.empty() ? var() : mods[i]);
    (void)B;
    return last_layer(x);
  }
};

}  // namespace nn
}  // namespace geomhair
