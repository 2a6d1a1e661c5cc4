#pragma once
/// \file latent_prior.hpp
/// Where a learned prior plugs into the reconstruction: it receives the low-resolution latent
/// map (the map Z_LR of the paper, e.g. 32×32×64 for HAAR's diffusion model) and returns a
/// loss and its gradient with respect to that map. The optimiser chains the gradient back into
/// its own latent parametrisation; the prior never sees strands, meshes or the optimiser.
///
/// The reconstruction makes Z_LR by sampling the full-resolution latent map every `stride`
/// texels from a phase drawn per iteration (the research code's strided sub-sampling), so over
/// the iterations the prior sees every texel. `no_latent_prior` is the default until the
/// learned prior arrives.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "../core/error.hpp"

namespace geomhair {

/// A low-resolution latent map, channel-last: cell (row, column) is
/// values[(row·width + column)·channels + c]. `mask` (width·height, may be empty) is 1 where
/// the cell's texel lies in the hair region.
struct latent_grid {
  int width = 0, height = 0, channels = 0;
  std::vector<float> values;
  std::vector<unsigned char> mask;
};

/// The interface (see the file comment).
class latent_prior {
 public:
  virtual ~latent_prior() = default;
  /// False when the prior adds nothing (the optimiser then skips building Z_LR).
  virtual bool enabled() const { return true; }
  /// The side of Z_LR the prior wants (the optimiser picks the stride from it).
  virtual int resolution() const { return 32; }
  /// Loss at `map`; `gradient` is resized to map.values.size() and gets dLoss/dvalues.
  /// \param iteration  the optimiser's iteration (for schedules such as the warm-up of σ)
  /// \param seed       a seed for this iteration's noise (deterministic runs)
  virtual double loss_and_gradient(const latent_grid& map, long long iteration, std::uint64_t seed,
                                   std::vector<float>& gradient) = 0;
  virtual std::string name() const = 0;
};

/// No prior: zero loss, zero gradient, and `enabled()` is false.
class no_latent_prior final : public latent_prior {
 public:
  bool enabled() const override { return false; }
  double loss_and_gradient(const latent_grid& map, long long, std::uint64_t, std::vector<float>& gradient) override {
    gradient.assign(map.values.size(), 0.0f);
    return 0;
  }
  std::string name() const override { return "none"; }
};

}  // namespace geomhair
