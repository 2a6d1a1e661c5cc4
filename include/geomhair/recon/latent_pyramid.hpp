#pragma once
/// \file latent_pyramid.hpp
/// The latent map as free latents at several resolutions: the latent at (u, v) is the sum over
/// levels of a bilinear lookup in each level's grid.
///
/// Coarse levels move whole regions of the hair map at once (a single Adam step on a 16×16
/// level reshapes every strand under a cell), fine levels add per-texel detail; the sum is a
/// coarse-to-fine parametrisation without a network. Because a lookup is linear in the values,
/// its adjoint (the gradient of the values given the gradient of a latent) is exact and cheap,
/// and so is the whole chain latent → strand (a linear PCA codec) → per-point losses.
///
/// Grids are square, level l has sizes[l]² cells of `channels` floats, stored row-major and
/// channel-last (cell (row, column) starts at ((row·size + column)·channels)). A grid samples
/// cell centres: the texel-centre convention of hair_map.hpp, so a level of the hair map's
/// resolution reproduces one latent per texel exactly.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "../core/error.hpp"

namespace geomhair {

/// Bilinear weights of one lookup in one level: four cells and their weights.
struct bilinear_taps {
  std::size_t cell[4];
  float weight[4];
};

/// Bilinear taps at (u, v) in [0, 1]^2 on a size × size grid of cell centres (clamped at the
/// border).
inline bilinear_taps bilinear_lookup(int size, double u, double v) {
  const double x = std::clamp(u * size - 0.5, 0.0, double(size - 1));
  const double y = std::clamp(v * size - 0.5, 0.0, double(size - 1));
  const int x0 = std::min(int(x), size - 1), y0 = std::min(int(y), size - 1);
  const int x1 = std::min(x0 + 1, size - 1), y1 = std::min(y0 + 1, size - 1);
  const float fx = float(x - x0), fy = float(y - y0);
  bilinear_taps t;
  t.cell[0] = std::size_t(y0) * std::size_t(size) + std::size_t(x0);
  t.cell[1] = std::size_t(y0) * std::size_t(size) + std::size_t(x1);
  t.cell[2] = std::size_t(y1) * std::size_t(size) + std::size_t(x0);
  t.cell[3] = std::size_t(y1) * std::size_t(size) + std::size_t(x1);
  t.weight[0] = (1 - fx) * (1 - fy);
  t.weight[1] = fx * (1 - fy);
  t.weight[2] = (1 - fx) * fy;
  t.weight[3] = fx * fy;
  return t;
}

/// Free latents at several resolutions (see the file comment).
class latent_pyramid {
 public:
  latent_pyramid() = default;
  /// \param channels  C, the latent size
  /// \param sizes     grid sizes, coarse to fine (each >= 1)
  latent_pyramid(int channels, std::vector<int> sizes) : channels_(channels), sizes_(std::move(sizes)) {
    if (channels_ < 1 || sizes_.empty()) throw error("a latent pyramid needs channels and levels", "latent_pyramid");
    std::size_t total = 0;
    for (int s : sizes_) {
      if (s < 1 || s > 4096) throw error("latent grid sizes must be in [1, 4096]", "latent_pyramid");
      offsets_.push_back(total);
      total += std::size_t(s) * std::size_t(s) * std::size_t(channels_);
    }
    values_.assign(total, 0.0f);
  }

  int channels() const { return channels_; }
  const std::vector<int>& sizes() const { return sizes_; }
  std::size_t levels() const { return sizes_.size(); }
  /// Total number of floats (all levels).
  std::size_t parameters() const { return values_.size(); }
  std::vector<float>& values() { return values_; }
  const std::vector<float>& values() const { return values_; }
  /// Offset of level l in values().
  std::size_t level_offset(std::size_t l) const { return offsets_.at(l); }

  /// out[0..C) = the latent at (u, v).
  void evaluate(double u, double v, float* out) const {
    std::fill(out, out + channels_, 0.0f);
    const std::size_t C = std::size_t(channels_);
    for (std::size_t l = 0; l < sizes_.size(); ++l) {
      const bilinear_taps t = bilinear_lookup(sizes_[l], u, v);
      const float* base = values_.data() + offsets_[l];
      for (int k = 0; k < 4; ++k) {
        if (t.weight[k] == 0.0f) continue;
        const float* cell = base + t.cell[k] * C;
        const float w = t.weight[k];
        for (std::size_t c = 0; c < C; ++c) out[c] += w * cell[c];
      }
    }
  }

  /// gradient[...] += the adjoint of evaluate(u, v) applied to g[0..C); `gradient` has
  /// parameters() entries. Not thread-safe for overlapping cells: call from one thread, or
  /// use `scatter_gradients`.
  void accumulate_gradient(double u, double v, const float* g, float* gradient) const {
    const std::size_t C = std::size_t(channels_);
    for (std::size_t l = 0; l < sizes_.size(); ++l) {
      const bilinear_taps t = bilinear_lookup(sizes_[l], u, v);
      float* base = gradient + offsets_[l];
      for (int k = 0; k < 4; ++k) {
        if (t.weight[k] == 0.0f) continue;
        float* cell = base + t.cell[k] * C;
        const float w = t.weight[k];
        for (std::size_t c = 0; c < C; ++c) cell[c] += w * g[c];
      }
    }
  }

  /// Sets every level but the finest to zero and the finest to the mean of the latents Z_i of
  /// the points uv_i in each of its cells; cells without points take the value of a touched
  /// neighbour (repeated dilation), so that interpolation near the region's border stays
  /// sensible.
  /// \param uv  #P (u, v) pairs, Z  #P by C (row-major)
  void set_finest(const std::vector<double>& uv, const std::vector<float>& Z) {
    const std::size_t C = std::size_t(channels_);
    if (uv.size() % 2 != 0 || Z.size() != uv.size() / 2 * C)
      throw error("uv and Z disagree", "latent_pyramid::set_finest");
    std::fill(values_.begin(), values_.end(), 0.0f);
    const int s = sizes_.back();
    float* base = values_.data() + offsets_.back();
    std::vector<double> sum(std::size_t(s) * std::size_t(s) * C, 0.0);
    std::vector<unsigned> count(std::size_t(s) * std::size_t(s), 0);
    for (std::size_t p = 0; p < uv.size() / 2; ++p) {
      const int x = std::clamp(int(std::floor(uv[2 * p] * s)), 0, s - 1);
      const int y = std::clamp(int(std::floor(uv[2 * p + 1] * s)), 0, s - 1);
      const std::size_t cell = std::size_t(y) * std::size_t(s) + std::size_t(x);
      for (std::size_t c = 0; c < C; ++c) sum[cell * C + c] += Z[p * C + c];
      ++count[cell];
    }
    std::vector<int> touched(count.size(), 0);
    for (std::size_t cell = 0; cell < count.size(); ++cell) {
      if (!count[cell]) continue;
      touched[cell] = 1;
      for (std::size_t c = 0; c < C; ++c) base[cell * C + c] = float(sum[cell * C + c] / count[cell]);
    }
    fill_untouched(base, touched, s);
  }

 private:
  // Untouched cells copy a touched neighbour by repeated dilation (4-neighbourhood, fixed
  // order: deterministic).
  void fill_untouched(float* base, std::vector<int>& touched, int s) const {
    const std::size_t C = std::size_t(channels_);
    bool any = false;
    for (int t : touched) any = any || t != 0;
    if (!any) return;
    for (;;) {
      std::vector<int> next = touched;
      bool changed = false;
      for (int y = 0; y < s; ++y)
        for (int x = 0; x < s; ++x) {
          const std::size_t cell = std::size_t(y) * std::size_t(s) + std::size_t(x);
          if (touched[cell]) continue;
          const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
          for (int k = 0; k < 4; ++k) {
            if (nx[k] < 0 || ny[k] < 0 || nx[k] >= s || ny[k] >= s) continue;
            const std::size_t n = std::size_t(ny[k]) * std::size_t(s) + std::size_t(nx[k]);
            if (!touched[n]) continue;
            std::copy(base + n * C, base + (n + 1) * C, base + cell * C);
            next[cell] = 1;
            changed = true;
            break;
          }
        }
      touched.swap(next);
      if (!changed) break;
    }
  }

  int channels_ = 0;
  std::vector<int> sizes_;
  std::vector<std::size_t> offsets_;
  std::vector<float> values_;
};

}  // namespace geomhair
