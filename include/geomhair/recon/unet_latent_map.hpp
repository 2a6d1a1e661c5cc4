#pragma once
/// \file unet_latent_map.hpp
/// The research code's latent map: a U-Net (nn area) maps a positional encoding of the UV grid
/// (NeRF-style, `frequencies` octaves of u and v) to an S × S × C latent map; the optimiser
/// trains the network's weights (Adam of the nn area), and latents are bilinear lookups in its
/// output. Each iteration runs the whole network forwards and backwards, which is what makes
/// this parametrisation expensive on a CPU; bench_reconstruct measures it against the free
/// latent pyramid. Not resumable from checkpoints (the nn optimiser keeps its moments private).

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "../nn/module.hpp"
#include "../nn/optim.hpp"
#include "../nn/tape.hpp"
#include "../nn/unet.hpp"

#include "../core/error.hpp"
#include "../core/math.hpp"
#include "../core/random.hpp"
#include "latent_map_model.hpp"

namespace geomhair {

struct unet_latent_map_params {
  int resolution = 64;                           ///< S, side of the output map
  int frequencies = 6;                           ///< octaves of the positional encoding
  std::vector<nn::index_t> channels = {32, 64};  ///< U-Net widths per level
  int res_blocks = 1;
  int norm_groups = 8;
  std::uint64_t seed = 3;
};

class unet_latent_map final : public latent_map_model {
 public:
  unet_latent_map(int latent_channels, const unet_latent_map_params& p = {}) : C_(latent_channels), S_(p.resolution) {
    if (S_ < 4 || latent_channels < 1) throw error("invalid U-Net latent map settings", "unet_latent_map");
    const int F = p.frequencies, E = 2 * (2 * F + 1);
    nn::unet_options o;
    o.in_channels = E;
    o.out_channels = latent_channels;
    o.channels = p.channels;
    o.res_blocks = p.res_blocks;
    o.attention_levels = {};
    o.mid_attention = false;
    o.norm_groups = p.norm_groups;
    rng init(p.seed);
    net_ = nn::unet(store_, "unet", o, init);
    adam_ = std::make_unique<nn::adam>(store_.trainable(), nn::adam_options{});
    // The encoding of texel centres: [x, sin(2^k π x), cos(2^k π x)] for x = u and x = v.
    std::vector<float> pe(std::size_t(S_) * std::size_t(S_) * std::size_t(E));
    for (int r = 0; r < S_; ++r)
      for (int c = 0; c < S_; ++c) {
        float* e = pe.data() + (std::size_t(r) * std::size_t(S_) + std::size_t(c)) * std::size_t(E);
        const double x[2] = {(c + 0.5) / S_, (r + 0.5) / S_};
        int k = 0;
        for (int d = 0; d < 2; ++d) e[k++] = float(x[d]);
        for (int f = 0; f < F; ++f)
          for (int d = 0; d < 2; ++d) {
            const double a = std::ldexp(pi, f) * x[d];
            e[k++] = float(std::sin(a));
            e[k++] = float(std::cos(a));
          }
      }
    encoding_ = nn::tensor(nn::tensor_shape{1, S_, S_, E}, pe);
    noise_ = nn::tensor(nn::tensor_shape{1});
    seed_ = nn::tensor(nn::tensor_shape{1, S_, S_, C_});
  }

  int channels() const override { return C_; }
  std::size_t parameters() const override { return std::size_t(store_.numel()); }
  void begin_iteration() override {
    tape_.reset();
    const nn::var x = tape_.input(encoding_);
    const nn::var t = tape_.input(noise_);
    out_ = net_(x, t);
  }
  void evaluate(double u, double v, float* out) const override {
    const bilinear_taps t = bilinear_lookup(S_, u, v);
    const float* map = out_.value().data();
    for (int c = 0; c < C_; ++c) out[c] = 0;
    for (int k = 0; k < 4; ++k) {
      const float* cell = map + t.cell[k] * std::size_t(C_);
      for (int c = 0; c < C_; ++c) out[c] += t.weight[k] * cell[c];
    }
  }
  void zero_gradient() override { seed_.set_zero(); }
  void accumulate_gradient(double u, double v, const float* g) override {
    const bilinear_taps t = bilinear_lookup(S_, u, v);
    float* map = seed_.data();
    for (int k = 0; k < 4; ++k) {
      float* cell = map + t.cell[k] * std::size_t(C_);
      for (int c = 0; c < C_; ++c) cell[c] += t.weight[k] * g[c];
    }
  }
  void step(double learning_rate) override {
    tape_.backward(out_, seed_);
    adam_->set_lr(learning_rate);
    adam_->step();
    adam_->zero_grad();
  }
  std::string name() const override { return "unet"; }

 private:
  int C_, S_;
  nn::parameter_store store_;
  nn::unet net_;
  std::unique_ptr<nn::adam> adam_;
  nn::tape tape_;
  nn::tensor encoding_, noise_, seed_;
  nn::var out_;
};

}  // namespace geomhair
