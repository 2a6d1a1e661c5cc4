#pragma once
/// \file latent_map_model.hpp
/// How the optimiser's latent map is parametrised: it asks the model for the latents at some
/// UVs, gives back their gradients, and lets the model take its optimiser step.
///
/// `pyramid_latent_map` (the default) is a latent_pyramid trained by Adam directly;
/// `unet_latent_map` (unet_latent_map.hpp) is the research code's choice, a U-Net over a
/// positional encoding of the UV grid whose weights are trained. Both are measured in
/// bench_reconstruct.

#include <cstddef>
#include <string>
#include <vector>

#include "flat_adam.hpp"
#include "latent_pyramid.hpp"

namespace geomhair {

/// The interface (see the file comment). Per iteration the optimiser calls begin_iteration,
/// evaluate (from several threads), zero_gradient, accumulate_gradient (one thread) and step.
class latent_map_model {
 public:
  virtual ~latent_map_model() = default;
  virtual int channels() const = 0;
  /// Trainable scalars.
  virtual std::size_t parameters() const = 0;
  /// A network runs its forward pass here; free latents do nothing.
  virtual void begin_iteration() {}
  /// out[0..C) = the latent at (u, v). Thread-safe.
  virtual void evaluate(double u, double v, float* out) const = 0;
  virtual void zero_gradient() = 0;
  /// The gradient of the latent at (u, v) is g[0..C) (accumulated).
  virtual void accumulate_gradient(double u, double v, const float* g) = 0;
  /// One optimiser step at this learning rate with the accumulated gradient.
  virtual void step(double learning_rate) = 0;
  virtual std::string name() const = 0;
};

/// Free latents at several resolutions, trained by Adam (see latent_pyramid.hpp).
class pyramid_latent_map final : public latent_map_model {
 public:
  pyramid_latent_map(int channels, std::vector<int> sizes) : pyramid_(channels, std::move(sizes)) {
    gradient_.assign(pyramid_.parameters(), 0.0f);
  }
  int channels() const override { return pyramid_.channels(); }
  std::size_t parameters() const override { return pyramid_.parameters(); }
  void evaluate(double u, double v, float* out) const override { pyramid_.evaluate(u, v, out); }
  void zero_gradient() override { std::fill(gradient_.begin(), gradient_.end(), 0.0f); }
  void accumulate_gradient(double u, double v, const float* g) override {
    pyramid_.accumulate_gradient(u, v, g, gradient_.data());
  }
  void step(double learning_rate) override { adam_step(pyramid_.values(), gradient_, adam_, learning_rate); }
  std::string name() const override { return "pyramid"; }

  latent_pyramid& pyramid() { return pyramid_; }
  const latent_pyramid& pyramid() const { return pyramid_; }
  adam_state& adam() { return adam_; }
  const adam_state& adam() const { return adam_; }

 private:
  latent_pyramid pyramid_;
  std::vector<float> gradient_;
  adam_state adam_;
};

}  // namespace geomhair
