#pragma once
/// \file conv.hpp
/// Convolutions on channel-last images: conv2d (stride, padding, dilation, groups, depthwise)
/// and conv_transpose2d, as im2col + the packed GEMM (gemm.hpp), with direct kernels for
/// depthwise convolutions.
///
/// Shapes: x [N, H, W, Cin]; conv2d weight [Cout, Cin/groups, kH, kW] and conv_transpose2d
/// weight [Cin, Cout/groups, kH, kW] (PyTorch's layouts, so state_dict tensors load as they
/// are); bias [Cout]. Output sizes follow torch.nn.functional.conv2d / conv_transpose2d.
///
/// Determinism: every output element is a sum in a fixed order (the GEMM's k order, or the
/// kernel offsets in order); threads split output rows only, and the weight gradient sums over
/// pixels in fixed chunks, in order.

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "gemm.hpp"
#include "ops.hpp"
#include "tape.hpp"
#include "tensor.hpp"
#include "vmath.hpp"

namespace geomhair {
namespace nn {

/// Geometry of a 2D convolution (or of the convolution a transposed convolution is the adjoint of).
struct conv2d_options {
  int stride_h = 1, stride_w = 1;
  int pad_h = 0, pad_w = 0;
  int dilation_h = 1, dilation_w = 1;
  int groups = 1;
  /// conv_transpose2d only: extra rows/columns at the bottom/right of the output.
  int output_pad_h = 0, output_pad_w = 0;

  static conv2d_options make(int stride = 1, int pad = 0, int dilation = 1, int groups = 1) {
    conv2d_options o;
    o.stride_h = o.stride_w = stride;
    o.pad_h = o.pad_w = pad;
    o.dilation_h = o.dilation_w = dilation;
    o.groups = groups;
    return o;
  }
};

namespace detail {

/// A convolution from an input image [N, H, W, ci] to an output image [N, ho, wo, co].
struct conv_geometry {
  index_t n = 0, h = 0, w = 0, ci = 0;
  index_t ho = 0, wo = 0, co = 0;
  index_t kh = 1, kw = 1;
  index_t sh = 1, sw = 1, ph = 0, pw = 0, dh = 1, dw = 1, groups = 1;
  index_t ci_g() const { return ci / groups; }
  index_t co_g() const { return co / groups; }
  index_t k() const { return kh * kw * ci_g(); }
  index_t pixels_out() const { return n * ho * wo; }
  bool pointwise() const { return kh == 1 && kw == 1 && sh == 1 && sw == 1 && ph == 0 && pw == 0; }
  bool depthwise() const { return ci_g() == 1 && groups > 1; }
};

/// Rows [m0, m1) of the im2col matrix of group g: row = output pixel, columns (ky, kx, c).
inline void im2col_rows(const conv_geometry& G, const float* x, index_t g, index_t m0, index_t m1, float* col) {
  const index_t cig = G.ci_g(), K = G.k();
  for (index_t m = m0; m < m1; ++m) {
    const index_t ox = m % G.wo;
    const index_t oy = (m / G.wo) % G.ho;
    const index_t b = m / (G.wo * G.ho);
    float* dst = col + (m - m0) * K;
    for (index_t ky = 0; ky < G.kh; ++ky) {
      const index_t iy = oy * G.sh - G.ph + ky * G.dh;
      for (index_t kx = 0; kx < G.kw; ++kx) {
        const index_t ix = ox * G.sw - G.pw + kx * G.dw;
        float* d = dst + (ky * G.kw + kx) * cig;
        if (iy < 0 || iy >= G.h || ix < 0 || ix >= G.w) {
          std::memset(d, 0, static_cast<std::size_t>(cig) * sizeof(float));
        } else {
          std::memcpy(d, x + ((b * G.h + iy) * G.w + ix) * G.ci + g * cig,
                      static_cast<std::size_t>(cig) * sizeof(float));
        }
      }
    }
  }
}

/// The GEMM matrix of group g: wmat[(ky, kx, c), o] = W[g*co_g + o, c, ky, kx].
inline void weight_matrix(const conv_geometry& G, const float* wt, index_t g, float* wmat) {
  const index_t cig = G.ci_g(), cog = G.co_g();
  for (index_t o = 0; o < cog; ++o)
    for (index_t c = 0; c < cig; ++c)
      for (index_t ky = 0; ky < G.kh; ++ky)
        for (index_t kx = 0; kx < G.kw; ++kx)
          wmat[((ky * G.kw + kx) * cig + c) * cog + o] = wt[(((g * cog + o) * cig + c) * G.kh + ky) * G.kw + kx];
}

/// Splits [0, n) into at most `parts` contiguous ranges, calls f(lo, hi) for each in parallel.
template <class F>
void split_ranges(index_t n, index_t min_size, F&& f) {
  if (n <= 0) return;
  const index_t threads = in_parallel_region() ? 1 : thread_count();
  index_t parts = std::min<index_t>(4 * threads, (n + min_size - 1) / min_size);
  if (parts <= 1) {
    f(index_t(0), n);
    return;
  }
  parallel_for(0, static_cast<std::size_t>(parts), [&](std::size_t p) {
    const index_t lo = n * static_cast<index_t>(p) / parts;
    const index_t hi = n * (static_cast<index_t>(p) + 1) / parts;
    f(lo, hi);
  });
}

/// y [N, ho, wo, co] = conv(x, W) (+ bias); y is overwritten.
inline void conv_forward(const conv_geometry& G, const float* x, const float* wt, const float* bias, float* y,
                         memory_pool* pool = nullptr) {
  const index_t M = G.pixels_out(), cig = G.ci_g(), cog = G.co_g(), K = G.k();
  if (G.depthwise()) {
    // Direct kernel, one output row at a time: for every tap, output pixels accumulate
    // input pixels (channels repeated `mult` times) times the tap's weights, contiguous over
    // the output channels.
    const index_t taps = G.kh * G.kw, Co = G.co, mult = cog;
    float_buffer wk(pool, static_cast<std::size_t>(taps * Co));
    for (index_t o = 0; o < Co; ++o)
      for (index_t t = 0; t < taps; ++t) wk.data()[t * Co + o] = wt[o * taps + t];
    // Each tap's weights repeated along an output row (stride 1), for row-long multiply-adds.
    float_buffer tiled(pool, static_cast<std::size_t>(G.sw == 1 ? taps * G.wo * Co : 1));
    if (G.sw == 1)
      for (index_t t = 0; t < taps; ++t)
        for (index_t ox = 0; ox < G.wo; ++ox)
          std::memcpy(tiled.data() + (t * G.wo + ox) * Co, wk.data() + t * Co,
                      static_cast<std::size_t>(Co) * sizeof(float));
    const simd_level level = cpu_simd_level();
    split_ranges(G.n * G.ho, 2, [&](index_t r0, index_t r1) {
      // Input rows with each channel repeated `mult` times, cached by row (kh slots), so that
      // consecutive output rows reuse them.
      float_buffer expanded(pool, static_cast<std::size_t>(mult > 1 ? G.kh * G.w * Co : 1));
      std::vector<index_t> slot_row(static_cast<std::size_t>(G.kh), -1);
      for (index_t r = r0; r < r1; ++r) {
        const index_t b = r / G.ho, oy = r % G.ho;
        float* yrow = y + r * G.wo * Co;
        for (index_t ox = 0; ox < G.wo; ++ox)
          for (index_t o = 0; o < Co; ++o) yrow[ox * Co + o] = bias ? bias[o] : 0.0f;
        for (index_t ky = 0; ky < G.kh; ++ky) {
          const index_t iy = oy * G.sh - G.ph + ky * G.dh;
          if (iy < 0 || iy >= G.h) continue;
          const float* src = x + (b * G.h + iy) * G.w * G.ci;
          if (mult > 1) {
            const index_t key = b * G.h + iy;
            const std::size_t slot = static_cast<std::size_t>(iy % G.kh);
            float* e = expanded.data() + static_cast<index_t>(slot) * G.w * Co;
            if (slot_row[slot] != key) {
              for (index_t i = 0; i < G.w * G.ci; ++i) std::fill_n(e + i * mult, mult, src[i]);
              slot_row[slot] = key;
            }
            src = e;
          }
          for (index_t kx = 0; kx < G.kw; ++kx) {
            const index_t tap = ky * G.kw + kx;
            // Output columns whose input column ox·sw − pw + kx·dw is inside the image.
            const index_t off = kx * G.dw - G.pw;
            const index_t lo = off >= 0 ? 0 : (-off + G.sw - 1) / G.sw;
            const index_t hi = std::min<index_t>(G.wo, off >= G.w ? 0 : (G.w - 1 - off) / G.sw + 1);
            if (hi <= lo) continue;
            if (G.sw == 1) {
              // One long contiguous multiply-add over the row, against the tap's tiled weights.
              multiply_add(yrow + lo * Co, src + (lo + off) * Co, tiled.data() + (tap * G.wo + lo) * Co, (hi - lo) * Co,
                           level);
            } else {
              const float* wtap = wk.data() + tap * Co;
              for (index_t ox = lo; ox < hi; ++ox)
                multiply_add(yrow + ox * Co, src + (ox * G.sw + off) * Co, wtap, Co, level);
            }
          }
        }
      }
    });
    return;
  }
  float_buffer wmat(pool, static_cast<std::size_t>(K * cog));
  for (index_t g = 0; g < G.groups; ++g) {
    weight_matrix(G, wt, g, wmat.data());
    const gemm_packed_b packed(false, K, cog, wmat.data(), cog, cpu_simd_level(), pool);
    const index_t block = 96;
    split_ranges(M, block, [&](index_t lo, index_t hi) {
      float_buffer col(pool), scratch(pool);
      if (G.pointwise()) {
        packed.multiply(lo, hi, 0, cog, false, x + g * cig, G.ci, 1.0f, 0.0f, y + g * cog, G.co, scratch);
        return;
      }
      col.resize(static_cast<std::size_t>(block * K));
      for (index_t m0 = lo; m0 < hi; m0 += block) {
        const index_t m1 = std::min(hi, m0 + block);
        im2col_rows(G, x, g, m0, m1, col.data());
        packed.multiply(0, m1 - m0, 0, cog, false, col.data(), K, 1.0f, 0.0f, y + m0 * G.co + g * cog, G.co, scratch);
      }
    });
  }
  if (bias) {
    split_ranges(M, 256, [&](index_t lo, index_t hi) {
      for (index_t m = lo; m < hi; ++m)
        for (index_t o = 0; o < G.co; ++o) y[m * G.co + o] += bias[o];
    });
  }
}

/// dx [N, H, W, ci] += conv's adjoint applied to dy [N, ho, wo, co].
inline void conv_backward_input(const conv_geometry& G, const float* dy, const float* wt, float* dx,
                                memory_pool* pool = nullptr) {
  const index_t cig = G.ci_g(), cog = G.co_g(), K = G.k();
  if (G.depthwise()) {
    const index_t mult = cog;
    // Gather per input pixel: every output that reads it, in kernel order.
    split_ranges(G.n * G.h, 4, [&](index_t r0, index_t r1) {
      for (index_t r = r0; r < r1; ++r) {
        const index_t b = r / G.h, iy = r % G.h;
        for (index_t ix = 0; ix < G.w; ++ix) {
          float* dxi = dx + (r * G.w + ix) * G.ci;
          for (index_t ky = 0; ky < G.kh; ++ky) {
            const index_t ty = iy + G.ph - ky * G.dh;
            if (ty < 0 || ty % G.sh) continue;
            const index_t oy = ty / G.sh;
            if (oy >= G.ho) continue;
            for (index_t kx = 0; kx < G.kw; ++kx) {
              const index_t tx = ix + G.pw - kx * G.dw;
              if (tx < 0 || tx % G.sw) continue;
              const index_t ox = tx / G.sw;
              if (ox >= G.wo) continue;
              const float* g = dy + ((b * G.ho + oy) * G.wo + ox) * G.co;
              for (index_t c = 0; c < G.ci; ++c) {
                float s = 0.0f;
                for (index_t j = 0; j < mult; ++j) s += g[c * mult + j] * wt[((c * mult + j) * G.kh + ky) * G.kw + kx];
                dxi[c] += s;
              }
            }
          }
        }
      }
    });
    return;
  }
  float_buffer wmat(pool, static_cast<std::size_t>(K * cog));
  const index_t per_image = G.ho * G.wo;
  float_buffer dcol(pool);
  for (index_t g = 0; g < G.groups; ++g) {
    weight_matrix(G, wt, g, wmat.data());
    if (G.pointwise()) {
      // dx[:, g] += dy[:, g] · wmatᵀ directly.
      gemm(false, true, G.pixels_out(), cig, cog, 1.0f, dy + g * cog, G.co, wmat.data(), cog, 1.0f, dx + g * cig, G.ci,
           cpu_simd_level(), pool);
      continue;
    }
    // wmatᵀ packed once for all images: dcol = dy_b · wmatᵀ gives K values per output pixel,
    // then every input pixel gathers the values of the outputs that read it (no write races).
    const gemm_packed_b packed(true, cog, K, wmat.data(), cog, cpu_simd_level(), pool);
    auto gather_rows = [&](index_t b, const float* dc, index_t y0, index_t y1) {
      for (index_t iy = y0; iy < y1; ++iy)
        for (index_t ix = 0; ix < G.w; ++ix) {
          float* dxi = dx + ((b * G.h + iy) * G.w + ix) * G.ci + g * cig;
          for (index_t ky = 0; ky < G.kh; ++ky) {
            const index_t ty = iy + G.ph - ky * G.dh;
            if (ty < 0 || ty % G.sh) continue;
            const index_t oy = ty / G.sh;
            if (oy >= G.ho) continue;
            for (index_t kx = 0; kx < G.kw; ++kx) {
              const index_t tx = ix + G.pw - kx * G.dw;
              if (tx < 0 || tx % G.sw) continue;
              const index_t ox = tx / G.sw;
              if (ox >= G.wo) continue;
              const float* src = dc + (oy * G.wo + ox) * K + (ky * G.kw + kx) * cig;
              for (index_t c = 0; c < cig; ++c) dxi[c] += src[c];
            }
          }
        }
    };
    const index_t threads = in_parallel_region() ? 1 : thread_count();
    if (G.n >= threads && threads > 1) {
      // One task per image (one parallel region per convolution).
      parallel_for(0, static_cast<std::size_t>(G.n), [&](std::size_t bi) {
        const index_t b = static_cast<index_t>(bi);
        float_buffer dc(pool, static_cast<std::size_t>(per_image * K)), scratch(pool);
        const float* dyb = dy + b * per_image * G.co + g * cog;
        for (index_t m0 = 0; m0 < per_image; m0 += 96)
          packed.multiply(m0, std::min(per_image, m0 + 96), 0, K, false, dyb, G.co, 1.0f, 0.0f, dc.data(), K, scratch);
        gather_rows(b, dc.data(), 0, G.h);
      });
      continue;
    }
    dcol.resize(static_cast<std::size_t>(per_image * K));
    for (index_t b = 0; b < G.n; ++b) {
      const float* dyb = dy + b * per_image * G.co + g * cog;
      split_ranges(per_image, 48, [&](index_t lo, index_t hi) {
        float_buffer scratch(pool);
        for (index_t m0 = lo; m0 < hi; m0 += 96) {
          const index_t m1 = std::min(hi, m0 + 96);
          packed.multiply(m0, m1, 0, K, false, dyb, G.co, 1.0f, 0.0f, dcol.data(), K, scratch);
        }
      });
      split_ranges(G.h, 2, [&](index_t y0, index_t y1) { gather_rows(b, dcol.data(), y0, y1); });
    }
  }
}

/// dW [co, ci_g, kh, kw] += gradient of the weights from input x and output gradient dy.
inline void conv_backward_weight(const conv_geometry& G, const float* x, const float* dy, float* dw,
                                 memory_pool* pool = nullptr) {
  const index_t M = G.pixels_out(), cig = G.ci_g(), cog = G.co_g(), K = G.k();
  if (G.depthwise()) {
    const index_t mult = cog, taps = G.kh * G.kw;
    // One task per output channel: sums over all pixels in order.
    parallel_for(0, static_cast<std::size_t>(G.co), [&](std::size_t oc) {
      const index_t o = static_cast<index_t>(oc), c = o / mult;
      for (index_t t = 0; t < taps; ++t) {
        const index_t ky = t / G.kw, kx = t % G.kw;
        double s = 0;
        for (index_t m = 0; m < M; ++m) {
          const index_t ox = m % G.wo, oy = (m / G.wo) % G.ho, b = m / (G.wo * G.ho);
          const index_t iy = oy * G.sh - G.ph + ky * G.dh, ix = ox * G.sw - G.pw + kx * G.dw;
          if (iy < 0 || iy >= G.h || ix < 0 || ix >= G.w) continue;
          s += double(dy[m * G.co + o]) * x[((b * G.h + iy) * G.w + ix) * G.ci + c];
        }
        dw[o * taps + t] += static_cast<float>(s);
      }
    });
    return;
  }
  float_buffer dwmat(pool, static_cast<std::size_t>(K * cog));
  // The sum over pixels runs chunk after chunk; chunks of at most ~16 MB of im2col, sized by the
  // geometry only (never by the thread count).
  const index_t chunk = std::max<index_t>(1024, (index_t(1) << 22) / std::max<index_t>(K, 1));
  float_buffer col(pool);
  for (index_t g = 0; g < G.groups; ++g) {
    std::fill(dwmat.data(), dwmat.data() + K * cog, 0.0f);
    for (index_t m0 = 0; m0 < M; m0 += chunk) {
      const index_t m1 = std::min(M, m0 + chunk);
      const float* a;
      index_t lda;
      if (G.pointwise()) {
        a = x + m0 * G.ci + g * cig;
        lda = G.ci;
      } else {
        col.resize(static_cast<std::size_t>(chunk * K));
        split_ranges(m1 - m0, 64,
                     [&](index_t lo, index_t hi) { im2col_rows(G, x, g, m0 + lo, m0 + hi, col.data() + lo * K); });
        a = col.data();
        lda = K;
      }
      gemm(true, false, K, cog, m1 - m0, 1.0f, a, lda, dy + m0 * G.co + g * cog, G.co, 1.0f, dwmat.data(), cog,
           cpu_simd_level(), pool);
    }
    for (index_t o = 0; o < cog; ++o)
      for (index_t c = 0; c < cig; ++c)
        for (index_t ky = 0; ky < G.kh; ++ky)
          for (index_t kx = 0; kx < G.kw; ++kx)
            dw[(((g * cog + o) * cig + c) * G.kh + ky) * G.kw + kx] +=
                dwmat.data()[((ky * G.kw + kx) * cig + c) * cog + o];
  }
}

inline void check_image(const var& x, const char* op) {
  if (x.rank() != 4) throw error("expects an image [N, H, W, C], got " + x.shape().str(), where(op));
}

}  // namespace detail

/// 2D convolution: x [N, H, W, Cin], weight [Cout, Cin/groups, kH, kW], bias [Cout] or undefined.
inline var conv2d(const var& x, const var& weight, const var& bias = var(), const conv2d_options& o = {}) {
  detail::check_image(x, "conv2d");
  if (weight.rank() != 4)
    throw error("weight must be [Cout, Cin/groups, kH, kW], got " + weight.shape().str(), "nn::conv2d");
  detail::conv_geometry G;
  G.n = x.dim(0);
  G.h = x.dim(1);
  G.w = x.dim(2);
  G.ci = x.dim(3);
  G.co = weight.dim(0);
  G.kh = weight.dim(2);
  G.kw = weight.dim(3);
  G.sh = o.stride_h;
  G.sw = o.stride_w;
  G.ph = o.pad_h;
  G.pw = o.pad_w;
  G.dh = o.dilation_h;
  G.dw = o.dilation_w;
  G.groups = o.groups;
  if (G.groups < 1 || G.ci % G.groups || G.co % G.groups || weight.dim(1) * G.groups != G.ci)
    throw error("input " + x.shape().str() + ", weight " + weight.shape().str() + " and groups " +
                    std::to_string(G.groups) + " do not match",
                "nn::conv2d");
  if (G.sh < 1 || G.sw < 1 || G.dh < 1 || G.dw < 1 || G.ph < 0 || G.pw < 0)
    throw error("stride and dilation must be positive, padding non-negative", "nn::conv2d");
  G.ho = (G.h + 2 * G.ph - G.dh * (G.kh - 1) - 1) / G.sh + 1;
  G.wo = (G.w + 2 * G.pw - G.dw * (G.kw - 1) - 1) / G.sw + 1;
  if (G.h + 2 * G.ph < G.dh * (G.kh - 1) + 1 || G.w + 2 * G.pw < G.dw * (G.kw - 1) + 1)
    throw error("kernel larger than the padded input " + x.shape().str(), "nn::conv2d");
  if (bias.defined() && (bias.rank() != 1 || bias.dim(0) != G.co))
    throw error("bias " + bias.shape().str() + " for " + std::to_string(G.co) + " channels", "nn::conv2d");
  const bool has_bias = bias.defined();
  auto fwd = [G, has_bias](node& n) {
    detail::conv_forward(G, n.in(0).data(), n.in(1).data(), has_bias ? n.in(2).data() : nullptr, n.value.data(),
                         n.owner->pool().get());
  };
  auto bwd = [G, has_bias](node& n) {
    const float* g = n.grad.data();
    memory_pool* pool = n.owner->pool().get();
    if (n.needs_grad(0)) detail::conv_backward_input(G, g, n.in(1).data(), n.input_grad(0).data(), pool);
    if (n.needs_grad(1)) detail::conv_backward_weight(G, n.in(0).data(), g, n.input_grad(1).data(), pool);
    if (has_bias && n.needs_grad(2)) detail::column_sums(g, G.pixels_out(), G.co, n.input_grad(2).data(), true);
  };
  std::vector<var> inputs = {x, weight};
  if (has_bias) inputs.push_back(bias);
  return x.owner().record("conv2d", std::move(inputs), {G.n, G.ho, G.wo, G.co}, fwd, bwd);
}

/// Transposed 2D convolution (the adjoint of conv2d): x [N, H, W, Cin], weight
/// [Cin, Cout/groups, kH, kW], bias [Cout]; output H' = (H−1)·stride − 2·pad + dilation·(kH−1) +
/// output_pad + 1 (torch.nn.ConvTranspose2d).
inline var conv_transpose2d(const var& x, const var& weight, const var& bias = var(), const conv2d_options& o = {}) {
  detail::check_image(x, "conv_transpose2d");
  if (weight.rank() != 4)
    throw error("weight must be [Cin, Cout/groups, kH, kW], got " + weight.shape().str(), "nn::conv_transpose2d");
  // The convolution this op is the adjoint of: from the output [N, H', W', Cout] to x.
  detail::conv_geometry G;
  G.groups = o.groups;
  G.n = x.dim(0);
  G.ho = x.dim(1);
  G.wo = x.dim(2);
  G.co = x.dim(3);
  if (G.groups < 1 || weight.dim(0) != G.co || G.co % G.groups)
    throw error("input " + x.shape().str() + " and weight " + weight.shape().str() + " do not match",
                "nn::conv_transpose2d");
  G.ci = weight.dim(1) * G.groups;
  G.kh = weight.dim(2);
  G.kw = weight.dim(3);
  G.sh = o.stride_h;
  G.sw = o.stride_w;
  G.ph = o.pad_h;
  G.pw = o.pad_w;
  G.dh = o.dilation_h;
  G.dw = o.dilation_w;
  if (o.output_pad_h < 0 || o.output_pad_w < 0 || o.output_pad_h >= std::max(G.sh, G.dh) ||
      o.output_pad_w >= std::max(G.sw, G.dw))
    throw error("output padding must be smaller than stride or dilation", "nn::conv_transpose2d");
  G.h = (G.ho - 1) * G.sh - 2 * G.ph + G.dh * (G.kh - 1) + o.output_pad_h + 1;
  G.w = (G.wo - 1) * G.sw - 2 * G.pw + G.dw * (G.kw - 1) + o.output_pad_w + 1;
  if (G.h <= 0 || G.w <= 0) throw error("output would be empty for input " + x.shape().str(), "nn::conv_transpose2d");
  if (bias.defined() && (bias.rank() != 1 || bias.dim(0) != G.ci))
    throw error("bias " + bias.shape().str() + " for " + std::to_string(G.ci) + " channels", "nn::conv_transpose2d");
  const bool has_bias = bias.defined();
  auto fwd = [G, has_bias](node& n) {
    float* y = n.value.data();
    const index_t count = G.n * G.h * G.w;
    if (has_bias) {
      const float* b = n.in(2).data();
      for (index_t p = 0; p < count; ++p)
        for (index_t c = 0; c < G.ci; ++c) y[p * G.ci + c] = b[c];
    } else {
      std::memset(y, 0, static_cast<std::size_t>(count * G.ci) * sizeof(float));
    }
    detail::conv_backward_input(G, n.in(0).data(), n.in(1).data(), y, n.owner->pool().get());
  };
  auto bwd = [G, has_bias](node& n) {
    const float* g = n.grad.data();
    if (n.needs_grad(0)) {
      tensor tmp = n.allocate(n.in(0).shape(), false);
      detail::conv_forward(G, g, n.in(1).data(), nullptr, tmp.data(), n.owner->pool().get());
      float* gx = n.input_grad(0).data();
      for (index_t i = 0; i < tmp.numel(); ++i) gx[i] += tmp[i];
    }
    if (n.needs_grad(1))
      detail::conv_backward_weight(G, g, n.in(0).data(), n.input_grad(1).data(), n.owner->pool().get());
    if (has_bias && n.needs_grad(2)) detail::column_sums(g, G.n * G.h * G.w, G.ci, n.input_grad(2).data(), true);
  };
  std::vector<var> inputs = {x, weight};
  if (has_bias) inputs.push_back(bias);
  return x.owner().record("conv_transpose2d", std::move(inputs), {G.n, G.h, G.w, G.ci}, fwd, bwd);
}

// ---------------------------------------------------------------------------------------------
// Pooling, upsampling, pixel shuffle

/// Max pooling (torch.nn.MaxPool2d: padding counts as −∞; the first maximum wins).
inline var max_pool2d(const var& x, int kernel, int stride = 0, int pad = 0) {
  detail::check_image(x, "max_pool2d");
  if (stride <= 0) stride = kernel;
  if (kernel < 1 || pad < 0 || 2 * pad > kernel) throw error("bad kernel or padding", "nn::max_pool2d");
  const index_t N = x.dim(0), H = x.dim(1), W = x.dim(2), C = x.dim(3);
  const index_t Ho = (H + 2 * pad - kernel) / stride + 1, Wo = (W + 2 * pad - kernel) / stride + 1;
  if (Ho <= 0 || Wo <= 0) throw error("input " + x.shape().str() + " smaller than the kernel", "nn::max_pool2d");
  auto fwd = [=](node& n) {
    const float* xi = n.in(0).data();
    float* y = n.value.data();
    // The window offset of each maximum (exact as a float), kept only for the backward pass.
    if (n.requires_grad && n.saved.empty()) n.saved.push_back(n.allocate(n.value.shape(), false));
    float* arg = n.requires_grad ? n.saved[0].data() : nullptr;
    detail::split_ranges(N * Ho, 2, [&](index_t r0, index_t r1) {
      for (index_t r = r0; r < r1; ++r) {
        const index_t b = r / Ho, oy = r % Ho;
        const int ky0 = static_cast<int>(std::max<index_t>(0, pad - oy * stride));
        const int ky1 = static_cast<int>(std::min<index_t>(kernel, H + pad - oy * stride));
        for (index_t ox = 0; ox < Wo; ++ox) {
          const int kx0 = static_cast<int>(std::max<index_t>(0, pad - ox * stride));
          const int kx1 = static_cast<int>(std::min<index_t>(kernel, W + pad - ox * stride));
          float* yo = y + (r * Wo + ox) * C;
          float* ao = arg ? arg + (r * Wo + ox) * C : nullptr;
          bool first = true;
          for (int ky = ky0; ky < ky1; ++ky)
            for (int kx = kx0; kx < kx1; ++kx) {
              const float* xv = xi + ((b * H + oy * stride - pad + ky) * W + ox * stride - pad + kx) * C;
              const float tap = static_cast<float>(ky * kernel + kx);
              if (first) {
                for (index_t c = 0; c < C; ++c) yo[c] = xv[c];
                if (ao)
                  for (index_t c = 0; c < C; ++c) ao[c] = tap;
                first = false;
                continue;
              }
              // torch's rule: a larger value or a NaN replaces the maximum.
              if (ao) {
                for (index_t c = 0; c < C; ++c) {
                  const bool take = xv[c] > yo[c] || xv[c] != xv[c];
                  yo[c] = take ? xv[c] : yo[c];
                  ao[c] = take ? tap : ao[c];
                }
              } else {
                for (index_t c = 0; c < C; ++c) yo[c] = (xv[c] > yo[c] || xv[c] != xv[c]) ? xv[c] : yo[c];
              }
            }
        }
      }
    });
  };
  auto bwd = [=](node& n) {
    if (!n.needs_grad(0)) return;
    const float* g = n.grad.data();
    const float* arg = n.saved[0].data();
    float* gx = n.input_grad(0).data();
    // Serial scatter: overlapping windows may share a maximum.
    for (index_t r = 0; r < N * Ho; ++r) {
      const index_t b = r / Ho, oy = r % Ho;
      for (index_t ox = 0; ox < Wo; ++ox)
        for (index_t c = 0; c < C; ++c) {
          const index_t o = (r * Wo + ox) * C + c;
          const int tap = static_cast<int>(arg[o]);
          const index_t iy = oy * stride - pad + tap / kernel, ix = ox * stride - pad + tap % kernel;
          gx[((b * H + iy) * W + ix) * C + c] += g[o];
        }
    }
  };
  return x.owner().record("max_pool2d", {x}, {N, Ho, Wo, C}, fwd, bwd);
}

/// Average pooling (torch.nn.AvgPool2d with count_include_pad = true).
inline var avg_pool2d(const var& x, int kernel, int stride = 0, int pad = 0) {
  detail::check_image(x, "avg_pool2d");
  if (stride <= 0) stride = kernel;
  if (kernel < 1 || pad < 0 || 2 * pad > kernel) throw error("bad kernel or padding", "nn::avg_pool2d");
  const index_t N = x.dim(0), H = x.dim(1), W = x.dim(2), C = x.dim(3);
  const index_t Ho = (H + 2 * pad - kernel) / stride + 1, Wo = (W + 2 * pad - kernel) / stride + 1;
  if (Ho <= 0 || Wo <= 0) throw error("input " + x.shape().str() + " smaller than the kernel", "nn::avg_pool2d");
  const float inv = 1.0f / static_cast<float>(kernel * kernel);
  auto fwd = [=](node& n) {
    const float* xi = n.in(0).data();
    float* y = n.value.data();
    detail::split_ranges(N * Ho, 2, [&](index_t r0, index_t r1) {
      for (index_t r = r0; r < r1; ++r) {
        const index_t b = r / Ho, oy = r % Ho;
        for (index_t ox = 0; ox < Wo; ++ox) {
          float* yo = y + (r * Wo + ox) * C;
          for (index_t c = 0; c < C; ++c) yo[c] = 0.0f;
          for (int ky = 0; ky < kernel; ++ky) {
            const index_t iy = oy * stride - pad + ky;
            if (iy < 0 || iy >= H) continue;
            for (int kx = 0; kx < kernel; ++kx) {
              const index_t ix = ox * stride - pad + kx;
              if (ix < 0 || ix >= W) continue;
              const float* xv = xi + ((b * H + iy) * W + ix) * C;
              for (index_t c = 0; c < C; ++c) yo[c] += xv[c];
            }
          }
          for (index_t c = 0; c < C; ++c) yo[c] *= inv;
        }
      }
    });
  };
  auto bwd = [=](node& n) {
    if (!n.needs_grad(0)) return;
    const float* g = n.grad.data();
    float* gx = n.input_grad(0).data();
    for (index_t r = 0; r < N * Ho; ++r) {
      const index_t b = r / Ho, oy = r % Ho;
      for (index_t ox = 0; ox < Wo; ++ox) {
        const float* go = g + (r * Wo + ox) * C;
        for (int ky = 0; ky < kernel; ++ky) {
          const index_t iy = oy * stride - pad + ky;
          if (iy < 0 || iy >= H) continue;
          for (int kx = 0; kx < kernel; ++kx) {
            const index_t ix = ox * stride - pad + kx;
            if (ix < 0 || ix >= W) continue;
            float* gv = gx + ((b * H + iy) * W + ix) * C;
            for (index_t c = 0; c < C; ++c) gv[c] += go[c] * inv;
          }
        }
      }
    }
  };
  return x.owner().record("avg_pool2d", {x}, {N, Ho, Wo, C}, fwd, bwd);
}

/// Nearest-neighbour upsampling to [N, Ho, Wo, C] (torch 'nearest': source = floor(dst·in/out)).
inline var upsample_nearest(const var& x, index_t out_h, index_t out_w) {
  detail::check_image(x, "upsample_nearest");
  const index_t N = x.dim(0), H = x.dim(1), W = x.dim(2), C = x.dim(3);
  if (out_h <= 0 || out_w <= 0) throw error("output size must be positive", "nn::upsample_nearest");
  auto src = [](index_t d, index_t in, index_t out) {
    return std::min(in - 1, static_cast<index_t>(std::floor(double(d) * (double(in) / double(out)))));
  };
  auto fwd = [=](node& n) {
    const float* xi = n.in(0).data();
    float* y = n.value.data();
    detail::split_ranges(N * out_h, 4, [&](index_t r0, index_t r1) {
      for (index_t r = r0; r < r1; ++r) {
        const index_t b = r / out_h, oy = r % out_h, iy = src(oy, H, out_h);
        for (index_t ox = 0; ox < out_w; ++ox)
          std::memcpy(y + (r * out_w + ox) * C, xi + ((b * H + iy) * W + src(ox, W, out_w)) * C,
                      static_cast<std::size_t>(C) * sizeof(float));
      }
    });
  };
  auto bwd = [=](node& n) {
    if (!n.needs_grad(0)) return;
    const float* g = n.grad.data();
    float* gx = n.input_grad(0).data();
    for (index_t r = 0; r < N * out_h; ++r) {
      const index_t b = r / out_h, oy = r % out_h, iy = src(oy, H, out_h);
      for (index_t ox = 0; ox < out_w; ++ox) {
        float* d = gx + ((b * H + iy) * W + src(ox, W, out_w)) * C;
        const float* s = g + (r * out_w + ox) * C;
        for (index_t c = 0; c < C; ++c) d[c] += s[c];
      }
    }
  };
  return x.owner().record("upsample_nearest", {x}, {N, out_h, out_w, C}, fwd, bwd);
}

/// Bilinear upsampling to [N, Ho, Wo, C] (torch 'bilinear', align_corners false or true).
inline var upsample_bilinear(const var& x, index_t out_h, index_t out_w, bool align_corners = false) {
  detail::check_image(x, "upsample_bilinear");
  const index_t N = x.dim(0), H = x.dim(1), W = x.dim(2), C = x.dim(3);
  if (out_h <= 0 || out_w <= 0) throw error("output size must be positive", "nn::upsample_bilinear");
  struct tap {
    index_t i0, i1;
    float w1;
  };
  auto taps = [align_corners](index_t in, index_t out) {
    std::vector<tap> t(static_cast<std::size_t>(out));
    for (index_t d = 0; d < out; ++d) {
      double s;
      if (align_corners) {
        s = out > 1 ? double(d) * double(in - 1) / double(out - 1) : 0.0;
      } else {
        s = (double(d) + 0.5) * (double(in) / double(out)) - 0.5;
        if (s < 0) s = 0;
      }
      index_t i0 = std::min(in - 1, static_cast<index_t>(std::floor(s)));
      const index_t i1 = std::min(in - 1, i0 + 1);
      t[static_cast<std::size_t>(d)] = {i0, i1, static_cast<float>(s - double(i0))};
    }
    return t;
  };
  const std::vector<tap> ty = taps(H, out_h), tx = taps(W, out_w);
  auto fwd = [=](node& n) {
    const float* xi = n.in(0).data();
    float* y = n.value.data();
    detail::split_ranges(N * out_h, 4, [&](index_t r0, index_t r1) {
      for (index_t r = r0; r < r1; ++r) {
        const index_t b = r / out_h;
        const tap& a = ty[static_cast<std::size_t>(r % out_h)];
        for (index_t ox = 0; ox < out_w; ++ox) {
          const tap& c = tx[static_cast<std::size_t>(ox)];
          const float* p00 = xi + ((b * H + a.i0) * W + c.i0) * C;
          const float* p01 = xi + ((b * H + a.i0) * W + c.i1) * C;
          const float* p10 = xi + ((b * H + a.i1) * W + c.i0) * C;
          const float* p11 = xi + ((b * H + a.i1) * W + c.i1) * C;
          float* yo = y + (r * out_w + ox) * C;
          const float wy1 = a.w1, wy0 = 1.0f - a.w1, wx1 = c.w1, wx0 = 1.0f - c.w1;
          for (index_t k = 0; k < C; ++k)
            yo[k] = wy0 * (wx0 * p00[k] + wx1 * p01[k]) + wy1 * (wx0 * p10[k] + wx1 * p11[k]);
        }
      }
    });
  };
  auto bwd = [=](node& n) {
    if (!n.needs_grad(0)) return;
    const float* g = n.grad.data();
    float* gx = n.input_grad(0).data();
    for (index_t r = 0; r < N * out_h; ++r) {
      const index_t b = r / out_h;
      const tap& a = ty[static_cast<std::size_t>(r % out_h)];
      for (index_t ox = 0; ox < out_w; ++ox) {
        const tap& c = tx[static_cast<std::size_t>(ox)];
        const float* go = g + (r * out_w + ox) * C;
        const float wy1 = a.w1, wy0 = 1.0f - a.w1, wx1 = c.w1, wx0 = 1.0f - c.w1;
        float* p00 = gx + ((b * H + a.i0) * W + c.i0) * C;
        float* p01 = gx + ((b * H + a.i0) * W + c.i1) * C;
        float* p10 = gx + ((b * H + a.i1) * W + c.i0) * C;
        float* p11 = gx + ((b * H + a.i1) * W + c.i1) * C;
        for (index_t k = 0; k < C; ++k) {
          p00[k] += go[k] * wy0 * wx0;
          p01[k] += go[k] * wy0 * wx1;
          p10[k] += go[k] * wy1 * wx0;
          p11[k] += go[k] * wy1 * wx1;
        }
      }
    }
  };
  return x.owner().record("upsample_bilinear", {x}, {N, out_h, out_w, C}, fwd, bwd);
}

/// Pixel shuffle (torch.nn.PixelShuffle(r)): [N, H, W, C·r²] → [N, H·r, W·r, C], input channel
/// c·r² + i·r + j going to output pixel (h·r + i, w·r + j), channel c.
inline var pixel_shuffle(const var& x, int r) {
  detail::check_image(x, "pixel_shuffle");
  const index_t N = x.dim(0), H = x.dim(1), W = x.dim(2), Cin = x.dim(3);
  if (r < 1 || Cin % (index_t(r) * r))
    throw error("channels " + std::to_string(Cin) + " not divisible by r²", "nn::pixel_shuffle");
  const index_t C = Cin / (index_t(r) * r);
  auto map = [=](index_t o, index_t& i) {
    // o indexes the output [N, H*r, W*r, C]; i the input.
    const index_t c = o % C;
    const index_t ox = (o / C) % (W * r);
    const index_t oy = (o / (C * W * r)) % (H * r);
    const index_t b = o / (C * W * r * H * r);
    i = ((b * H + oy / r) * W + ox / r) * Cin + c * r * r + (oy % r) * r + (ox % r);
  };
  auto fwd = [map](node& n) {
    const float* xi = n.in(0).data();
    float* y = n.value.data();
    for (index_t o = 0; o < n.value.numel(); ++o) {
      index_t i;
      map(o, i);
      y[o] = xi[i];
    }
  };
  auto bwd = [map](node& n) {
    if (!n.needs_grad(0)) return;
    const float* g = n.grad.data();
    float* gx = n.input_grad(0).data();
    for (index_t o = 0; o < n.value.numel(); ++o) {
      index_t i;
      map(o, i);
      gx[i] += g[o];
    }
  };
  return x.owner().record("pixel_shuffle", {x}, {N, H * r, W * r, C}, fwd, bwd);
}

}  // namespace nn
}  // namespace geomhair
