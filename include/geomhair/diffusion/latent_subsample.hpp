#pragma once
/// \file latent_subsample.hpp
/// The low-resolution views GeomHair feeds its diffusion prior, and the way back.
///
/// The prior runs at the denoiser's resolution n (HAAR: 32) on a latent map of H = W = n·s texels
/// (GeomHair: 256, s = 8). The research code (`downsample_texture`) takes, for every batch row, one
/// random phase (a, b) ∈ [0, s)² and keeps the texel (i·s + a, j·s + b) of every cell (i, j): an
/// n×n subsampled map, not a blurred one. Gathering B such views gives the B by (n·n·C) batch of
/// the prior loss; scattering the loss gradient back (the adjoint) gives the map's gradient.
///
/// Layout: the map is channel-last, row-major [H, W, C] (a float32 neural-engine tensor of shape
/// [1, H, W, C] or [H, W, C]); a batch row is the n×n×C view in the same order.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "../core/error.hpp"
#include "../core/random.hpp"
#include "denoiser.hpp"

namespace geomhair {

/// The phase (row offset a, column offset b) of one subsampled view, both in [0, stride).
struct subsample_phase {
  int row = 0;
  int col = 0;
};

/// `count` phases drawn uniformly from the stride² positions of a cell (as torch.randint(0, s²)).
inline std::vector<subsample_phase> draw_subsample_phases(int count, int stride, rng& random) {
  if (count < 0 || stride < 1) throw error("need count >= 0 and stride >= 1", "draw_subsample_phases");
  std::vector<subsample_phase> phases(static_cast<std::size_t>(count));
  for (auto& p : phases) {
    const int idx = int(random.below(std::uint64_t(stride) * std::uint64_t(stride)));
    p.row = idx / stride;
    p.col = idx % stride;
  }
  return phases;
}

namespace detail {

inline void check_subsample(int height, int width, int channels, int size, const std::vector<subsample_phase>& phases,
                            const char* where) {
  if (height < 1 || width < 1 || channels < 1 || size < 1) throw error("empty map or view", where);
  if (height % size != 0 || width % size != 0 || height / size != width / size)
    throw error("a " + std::to_string(height) + " by " + std::to_string(width) + " map does not split into " +
                    std::to_string(size) + " by " + std::to_string(size) + " cells of one stride",
                where);
  const int stride = height / size;
  for (std::size_t i = 0; i < phases.size(); ++i)
    if (phases[i].row < 0 || phases[i].row >= stride || phases[i].col < 0 || phases[i].col >= stride)
      throw error("phase " + std::to_string(i) + " lies outside the stride " + std::to_string(stride), where);
}

}  // namespace detail

/// Gathers one n×n×C view per phase from the H×W×C map (`map` holds H·W·C floats, channel-last).
///
/// \param size   n, the view's side; H and W must be n·stride for one integer stride
/// \return       #phases by n·n·C batch
template <class Scalar>
diffusion_batch<Scalar> gather_latent_subsamples(const Scalar* map, int height, int width, int channels, int size,
                                                 const std::vector<subsample_phase>& phases) {
  detail::check_subsample(height, width, channels, size, phases, "gather_latent_subsamples");
  const int stride = height / size;
  diffusion_batch<Scalar> out(Eigen::Index(phases.size()), Eigen::Index(size) * size * channels);
  for (std::size_t b = 0; b < phases.size(); ++b) {
    Scalar* row = out.row(Eigen::Index(b)).data();
    for (int i = 0; i < size; ++i)
      for (int j = 0; j < size; ++j) {
        const Scalar* texel = map + (std::size_t(i * stride + phases[b].row) * std::size_t(width) +
                                     std::size_t(j * stride + phases[b].col)) *
                                        std::size_t(channels);
        for (int c = 0; c < channels; ++c) row[(std::size_t(i) * size + j) * channels + c] = texel[c];
      }
  }
  return out;
}

/// The adjoint of the gather: adds each view's gradient (B by n·n·C) into `map_gradient`
/// (H·W·C floats, channel-last) at the texels it came from.
template <class Scalar>
void scatter_latent_subsamples(const diffusion_batch_view<Scalar>& gradient, int height, int width, int channels,
                               int size, const std::vector<subsample_phase>& phases, Scalar* map_gradient) {
  detail::check_subsample(height, width, channels, size, phases, "scatter_latent_subsamples");
  if (gradient.rows() != Eigen::Index(phases.size()) || gradient.cols() != Eigen::Index(size) * size * channels)
    throw error("gradient is " + std::to_string(gradient.rows()) + " by " + std::to_string(gradient.cols()) +
                    ", expected one row of n·n·C per phase",
                "scatter_latent_subsamples");
  const int stride = height / size;
  for (std::size_t b = 0; b < phases.size(); ++b)
    for (int i = 0; i < size; ++i)
      for (int j = 0; j < size; ++j) {
        Scalar* texel = map_gradient + (std::size_t(i * stride + phases[b].row) * std::size_t(width) +
                                        std::size_t(j * stride + phases[b].col)) *
                                           std::size_t(channels);
        for (int c = 0; c < channels; ++c)
          texel[c] += gradient(Eigen::Index(b), (Eigen::Index(i) * size + j) * channels + c);
      }
}

}  // namespace geomhair
