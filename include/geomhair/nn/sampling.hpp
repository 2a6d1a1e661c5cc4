#pragma once
/// \file sampling.hpp
/// Differentiable bilinear sampling of feature maps at continuous positions
/// (torch.nn.functional.grid_sample, bilinear, zero padding), e.g. a latent map at the UV
/// coordinates of hair roots.

#include <cmath>
#include <string>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "ops.hpp"
#include "tape.hpp"

namespace geomhair {
namespace nn {

/// input [N, H, W, C], grid [N, P, 2] with (x, y) in [−1, 1] (x along W, y along H; −1 and 1
/// are the outer pixel edges, or the outer pixel centres with align_corners) → [N, P, C].
/// Positions outside the map read zeros. Differentiable in input and grid.
inline var grid_sample(const var& input, const var& grid, bool align_corners = false) {
  if (input.rank() != 4 || grid.rank() != 3 || grid.dim(2) != 2 || grid.dim(0) != input.dim(0))
    throw error("input " + input.shape().str() + " and grid " + grid.shape().str() + " do not match",
                "nn::grid_sample");
  const index_t N = input.dim(0), H = input.dim(1), W = input.dim(2), C = input.dim(3), P = grid.dim(1);
  // Pixel coordinate of a normalised one, and its derivative.
  const double sx = align_corners ? 0.5 * double(W - 1) : 0.5 * double(W);
  const double sy = align_corners ? 0.5 * double(H - 1) : 0.5 * double(H);
  auto to_pixel = [align_corners](double g, index_t size) {
    return align_corners ? (g + 1.0) * 0.5 * double(size - 1) : ((g + 1.0) * double(size) - 1.0) * 0.5;
  };
  struct corners {
    index_t x0, y0;
    float wx, wy;  // weights of x0 + 1 and y0 + 1
  };
  auto locate = [=](const float* gp) {
    const double ix = to_pixel(gp[0], W), iy = to_pixel(gp[1], H);
    const double fx = std::floor(ix), fy = std::floor(iy);
    return corners{static_cast<index_t>(fx), static_cast<index_t>(fy), static_cast<float>(ix - fx),
                   static_cast<float>(iy - fy)};
  };
  auto inside = [=](index_t y, index_t x) { return y >= 0 && y < H && x >= 0 && x < W; };
  auto fwd = [=](node& n) {
    const float* in = n.in(0).data();
    const float* gr = n.in(1).data();
    float* out = n.value.data();
    detail::for_chunks(
        N * P,
        [&](index_t lo, index_t hi) {
          for (index_t q = lo; q < hi; ++q) {
            const index_t b = q / P;
            const corners k = locate(gr + q * 2);
            float* o = out + q * C;
            for (index_t c = 0; c < C; ++c) o[c] = 0.0f;
            const float w[4] = {(1 - k.wy) * (1 - k.wx), (1 - k.wy) * k.wx, k.wy * (1 - k.wx), k.wy * k.wx};
            for (int t = 0; t < 4; ++t) {
              const index_t y = k.y0 + t / 2, x = k.x0 + t % 2;
              if (!inside(y, x)) continue;
              const float* v = in + ((b * H + y) * W + x) * C;
              for (index_t c = 0; c < C; ++c) o[c] += w[t] * v[c];
            }
          }
        },
        std::max<index_t>(1, 4096 / std::max<index_t>(C, 1)));
  };
  auto bwd = [=](node& n) {
    const float* in = n.in(0).data();
    const float* gr = n.in(1).data();
    const float* g = n.grad.data();
    float* gin = n.needs_grad(0) ? n.input_grad(0).data() : nullptr;
    float* ggrid = n.needs_grad(1) ? n.input_grad(1).data() : nullptr;
    // One task per sample: the scatter into the map stays inside the sample's slice.
    parallel_for(0, static_cast<std::size_t>(N), [&](std::size_t bi) {
      const index_t b = static_cast<index_t>(bi);
      for (index_t p = 0; p < P; ++p) {
        const index_t q = b * P + p;
        const corners k = locate(gr + q * 2);
        const float* go = g + q * C;
        const float w[4] = {(1 - k.wy) * (1 - k.wx), (1 - k.wy) * k.wx, k.wy * (1 - k.wx), k.wy * k.wx};
        double dx = 0, dy = 0;
        for (int t = 0; t < 4; ++t) {
          const index_t y = k.y0 + t / 2, x = k.x0 + t % 2;
          if (!inside(y, x)) continue;
          const index_t off = ((b * H + y) * W + x) * C;
          if (gin)
            for (index_t c = 0; c < C; ++c) gin[off + c] += w[t] * go[c];
          if (ggrid) {
            double dot = 0;
            for (index_t c = 0; c < C; ++c) dot += double(go[c]) * in[off + c];
            // d w / d ix and d w / d iy of this corner.
            const double dwx = (t % 2 ? 1.0 : -1.0) * (t / 2 ? k.wy : 1 - k.wy);
            const double dwy = (t / 2 ? 1.0 : -1.0) * (t % 2 ? k.wx : 1 - k.wx);
            dx += dot * dwx;
            dy += dot * dwy;
          }
        }
        if (ggrid) {
          ggrid[q * 2] += static_cast<float>(dx * sx);
          ggrid[q * 2 + 1] += static_cast<float>(dy * sy);
        }
      }
    });
  };
  return input.owner().record("grid_sample", {input, grid}, {N, P, C}, fwd, bwd);
}

/// Clamps values to [lo, hi] (gradient 1 inside, 0 outside).
inline var clamp(const var& x, float lo, float hi) {
  return detail::unary_op(
      x, "clamp", [lo, hi](float v) { return std::min(hi, std::max(lo, v)); },
      [lo, hi](float v, float) { return v >= lo && v <= hi ? 1.0f : 0.0f; });
}

}  // namespace nn
}  // namespace geomhair
