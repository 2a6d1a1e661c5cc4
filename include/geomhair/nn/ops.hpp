#pragma once
/// \file ops.hpp
/// Differentiable tensor operations: arithmetic with broadcasting, activations, reductions,
/// losses, linear layers, matrix products, softmax and shape operations.
///
/// Every function takes `var`s recorded on one tape and returns a new `var` (one node).
/// Broadcasting follows NumPy/PyTorch: shapes are aligned on the right and a dimension of 1
/// stretches. Reductions sum in double within fixed chunks and combine the chunks in order, so
/// results do not depend on the thread count.

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "gemm.hpp"
#include "tape.hpp"
#include "tensor.hpp"
#include "vmath.hpp"

namespace geomhair {
namespace nn {

namespace detail {

/// Calls f(lo, hi) over [0, n) in chunks of `grain`, in parallel when large.
template <class F>
void for_chunks(index_t n, F&& f, index_t grain = 32768) {
  if (n <= 0) return;
  if (n <= 2 * grain || thread_count() == 1 || in_parallel_region()) {
    f(index_t(0), n);
    return;
  }
  const index_t chunks = (n + grain - 1) / grain;
  parallel_for(0, static_cast<std::size_t>(chunks), [&](std::size_t c) {
    const index_t lo = static_cast<index_t>(c) * grain;
    f(lo, std::min(n, lo + grain));
  });
}

/// Sum of f(lo, hi) partial sums over fixed chunks of 4096, combined in order.
template <class F>
double chunked_sum(index_t n, F&& partial) {
  const std::size_t chunk = 4096;
  return parallel_reduce(
      std::size_t(0), static_cast<std::size_t>(std::max<index_t>(n, 0)), chunk, 0.0,
      [&](std::size_t lo, std::size_t hi) { return partial(static_cast<index_t>(lo), static_cast<index_t>(hi)); },
      [](double a, double b) { return a + b; });
}

inline std::string where(const char* op) { return std::string("nn::") + op; }

inline void require_same_shape(const var& a, const var& b, const char* op) {
  if (a.shape() != b.shape())
    throw error("shapes " + a.shape().str() + " and " + b.shape().str() + " differ", where(op));
}

/// Broadcasting of two shapes, with dimensions merged where both operands are contiguous.
struct broadcast_plan {
  tensor_shape out;
  int rank = 0;
  index_t dims[tensor_shape::max_rank] = {};
  index_t sa[tensor_shape::max_rank] = {};
  index_t sb[tensor_shape::max_rank] = {};
  index_t inner() const { return rank ? dims[rank - 1] : 1; }
  index_t outer() const {
    index_t n = 1;
    for (int i = 0; i + 1 < rank; ++i) n *= dims[i];
    return n;
  }
  index_t inner_sa() const { return rank ? sa[rank - 1] : 0; }
  index_t inner_sb() const { return rank ? sb[rank - 1] : 0; }
  /// Offsets of operand a and b for outer row o.
  void offsets(index_t o, index_t& oa, index_t& ob) const {
    oa = 0;
    ob = 0;
    for (int i = rank - 2; i >= 0; --i) {
      const index_t d = dims[i];
      const index_t idx = o % d;
      o /= d;
      oa += idx * sa[i];
      ob += idx * sb[i];
    }
  }
};

inline broadcast_plan make_broadcast(const tensor_shape& a, const tensor_shape& b, const char* op) {
  broadcast_plan p;
  const int r = std::max(a.rank(), b.rank());
  index_t d[tensor_shape::max_rank], da[tensor_shape::max_rank], db[tensor_shape::max_rank];
  for (int i = 0; i < r; ++i) {
    const int ia = i - (r - a.rank());
    const int ib = i - (r - b.rank());
    da[i] = ia >= 0 ? a[ia] : 1;
    db[i] = ib >= 0 ? b[ib] : 1;
    if (da[i] != db[i] && da[i] != 1 && db[i] != 1)
      throw error("shapes " + a.str() + " and " + b.str() + " do not broadcast", where(op));
    d[i] = da[i] == 1 ? db[i] : da[i];
    p.out.push_back(d[i]);
  }
  // Contiguous strides of each operand, zero along stretched dimensions.
  index_t strides_a[tensor_shape::max_rank], strides_b[tensor_shape::max_rank];
  index_t ca = 1, cb = 1;
  for (int i = r - 1; i >= 0; --i) {
    strides_a[i] = (da[i] == 1) ? 0 : ca;
    strides_b[i] = (db[i] == 1) ? 0 : cb;
    ca *= da[i];
    cb *= db[i];
  }
  // Merge neighbours (dropping size-1 dimensions) when both operands stay affine.
  p.rank = 0;
  for (int i = 0; i < r; ++i) {
    if (d[i] == 1) continue;
    if (p.rank > 0) {
      const int j = p.rank - 1;
      if (p.sa[j] == strides_a[i] * d[i] && p.sb[j] == strides_b[i] * d[i]) {
        p.dims[j] *= d[i];
        p.sa[j] = strides_a[i];
        p.sb[j] = strides_b[i];
        continue;
      }
    }
    p.dims[p.rank] = d[i];
    p.sa[p.rank] = strides_a[i];
    p.sb[p.rank] = strides_b[i];
    ++p.rank;
  }
  return p;
}

enum class binary_kind { add, sub, mul, div };

inline float apply_binary(binary_kind k, float x, float y) {
  switch (k) {
    case binary_kind::add:
      return x + y;
    case binary_kind::sub:
      return x - y;
    case binary_kind::mul:
      return x * y;
    default:
      return x / y;
  }
}

template <binary_kind K>
inline void binary_row(const float* a, index_t sa, const float* b, index_t sb, float* out, index_t n) {
  if (sa == 1 && sb == 1) {
    for (index_t j = 0; j < n; ++j) out[j] = apply_binary(K, a[j], b[j]);
  } else if (sa == 1) {
    const float y = b[0];
    for (index_t j = 0; j < n; ++j) out[j] = apply_binary(K, a[j], y);
  } else if (sb == 1) {
    const float x = a[0];
    for (index_t j = 0; j < n; ++j) out[j] = apply_binary(K, x, b[j]);
  } else {
    const float v = apply_binary(K, a[0], b[0]);
    for (index_t j = 0; j < n; ++j) out[j] = v;
  }
}

template <binary_kind K>
inline void binary_forward(const broadcast_plan& p, const float* a, const float* b, float* out) {
  const index_t inner = p.inner(), outer = p.outer();
  const index_t sa = p.inner_sa(), sb = p.inner_sb();
  const index_t grain = std::max<index_t>(1, 16384 / std::max<index_t>(inner, 1));
  for_chunks(
      outer,
      [&](index_t lo, index_t hi) {
        for (index_t o = lo; o < hi; ++o) {
          index_t oa, ob;
          p.offsets(o, oa, ob);
          binary_row<K>(a + oa, sa, b + ob, sb, out + o * inner, inner);
        }
      },
      grain);
}

/// Accumulates the gradient of one operand: g_operand[...] += sum over stretched dims of
/// grad_out * factor, where factor(o_index) comes from `weight` (may be null for 1) and
/// `weight_other` (the other operand broadcast), as needed by mul and div.
/// which = 0 for a, 1 for b.
template <class RowFn>
inline void broadcast_backward(const broadcast_plan& p, int which, index_t operand_numel, RowFn&& row) {
  const index_t inner = p.inner(), outer = p.outer();
  const bool full = operand_numel == p.out.numel();
  auto body = [&](index_t lo, index_t hi) {
    for (index_t o = lo; o < hi; ++o) {
      index_t oa, ob;
      p.offsets(o, oa, ob);
      row(o * inner, oa, ob, inner, which == 0 ? p.inner_sa() : p.inner_sb());
    }
  };
  if (full) {
    for_chunks(outer, body, std::max<index_t>(1, 16384 / std::max<index_t>(inner, 1)));
  } else {
    body(0, outer);  // rows share operand elements: one thread, fixed order
  }
}

template <binary_kind K>
var binary_op(const var& a, const var& b, const char* name) {
  const broadcast_plan plan = make_broadcast(a.shape(), b.shape(), name);
  auto fwd = [plan](node& n) { binary_forward<K>(plan, n.in(0).data(), n.in(1).data(), n.value.data()); };
  auto bwd = [plan](node& n) {
    const float* g = n.grad.data();
    const float* av = n.in(0).data();
    const float* bv = n.in(1).data();
    for (int which = 0; which < 2; ++which) {
      if (!n.needs_grad(which)) continue;
      float* go = n.input_grad(which).data();
      broadcast_backward(plan, which, n.in(which).numel(),
                         [&](index_t off, index_t oa, index_t ob, index_t len, index_t s) {
                           float* dst = go + (which == 0 ? oa : ob);
                           const float* gr = g + off;
                           const index_t sa = plan.inner_sa(), sb = plan.inner_sb();
                           for (index_t j = 0; j < len; ++j) {
                             float d;
                             const float x = av[oa + j * sa], y = bv[ob + j * sb];
                             switch (K) {
                               case binary_kind::add:
                                 d = gr[j];
                                 break;
                               case binary_kind::sub:
                                 d = which == 0 ? gr[j] : -gr[j];
                                 break;
                               case binary_kind::mul:
                                 d = gr[j] * (which == 0 ? y : x);
                                 break;
                               default:
                                 d = which == 0 ? gr[j] / y : -gr[j] * x / (y * y);
                                 break;
                             }
                             dst[j * s] += d;
                           }
                         });
    }
  };
  return a.owner().record(name, {a, b}, plan.out, fwd, bwd);
}

/// Elementwise unary op; f(x) gives y, df(x, y) the derivative.
template <class F, class DF>
var unary_op(const var& x, const char* name, F f, DF df) {
  auto fwd = [f](node& n) {
    const float* xi = n.in(0).data();
    float* y = n.value.data();
    for_chunks(n.value.numel(), [&](index_t lo, index_t hi) {
      for (index_t i = lo; i < hi; ++i) y[i] = f(xi[i]);
    });
  };
  auto bwd = [df](node& n) {
    if (!n.needs_grad(0)) return;
    const float* xi = n.in(0).data();
    const float* y = n.value.data();
    const float* g = n.grad.data();
    float* gx = n.input_grad(0).data();
    for_chunks(n.value.numel(), [&](index_t lo, index_t hi) {
      for (index_t i = lo; i < hi; ++i) gx[i] += g[i] * df(xi[i], y[i]);
    });
  };
  return x.owner().record(name, {x}, x.shape(), fwd, bwd);
}

/// Chunked activation through exp: first e = exp(sign * x) into a small buffer, then a plain
/// loop computes y from (x, e). Same for the backward. `fe(x, e)` gives y, `dfe(x, e)` dy/dx.
constexpr index_t activation_block = 256;

template <class FE, class DFE>
var exp_activation(const var& x, const char* name, float sign, FE fe, DFE dfe) {
  auto fwd = [fe, sign](node& n) {
    const float* xi = n.in(0).data();
    float* y = n.value.data();
    const simd_level level = cpu_simd_level();
    for_chunks(n.value.numel(), [&](index_t lo, index_t hi) {
      constexpr index_t block = activation_block;
      alignas(64) float t[block];
      alignas(64) float e[block];
      for (index_t b = lo; b < hi; b += block) {
        const index_t len = std::min(block, hi - b);
        for (index_t i = 0; i < len; ++i) t[i] = sign * xi[b + i];
        exp_array(t, e, len, level);
        for (index_t i = 0; i < len; ++i) y[b + i] = fe(xi[b + i], e[i]);
      }
    });
  };
  auto bwd = [dfe, sign](node& n) {
    if (!n.needs_grad(0)) return;
    const float* xi = n.in(0).data();
    const float* g = n.grad.data();
    float* gx = n.input_grad(0).data();
    const simd_level level = cpu_simd_level();
    for_chunks(n.value.numel(), [&](index_t lo, index_t hi) {
      constexpr index_t block = activation_block;
      alignas(64) float t[block];
      alignas(64) float e[block];
      for (index_t b = lo; b < hi; b += block) {
        const index_t len = std::min(block, hi - b);
        for (index_t i = 0; i < len; ++i) t[i] = sign * xi[b + i];
        exp_array(t, e, len, level);
        for (index_t i = 0; i < len; ++i) gx[b + i] += g[b + i] * dfe(xi[b + i], e[i]);
      }
    });
  };
  return x.owner().record(name, {x}, x.shape(), fwd, bwd);
}

}  // namespace detail

// ---------------------------------------------------------------------------------------------
// Arithmetic

/// a + b with broadcasting.
inline var add(const var& a, const var& b) { return detail::binary_op<detail::binary_kind::add>(a, b, "add"); }
/// a - b with broadcasting.
inline var sub(const var& a, const var& b) { return detail::binary_op<detail::binary_kind::sub>(a, b, "sub"); }
/// a * b (elementwise) with broadcasting.
inline var mul(const var& a, const var& b) { return detail::binary_op<detail::binary_kind::mul>(a, b, "mul"); }
/// a / b (elementwise) with broadcasting.
inline var div(const var& a, const var& b) { return detail::binary_op<detail::binary_kind::div>(a, b, "div"); }

/// s * x.
inline var scale(const var& x, float s) {
  return detail::unary_op(
      x, "scale", [s](float v) { return s * v; }, [s](float, float) { return s; });
}
/// x + s.
inline var add_scalar(const var& x, float s) {
  return detail::unary_op(
      x, "add_scalar", [s](float v) { return v + s; }, [](float, float) { return 1.0f; });
}
inline var neg(const var& x) { return scale(x, -1.0f); }

inline var operator+(const var& a, const var& b) { return add(a, b); }
inline var operator-(const var& a, const var& b) { return sub(a, b); }
inline var operator*(const var& a, const var& b) { return mul(a, b); }
inline var operator/(const var& a, const var& b) { return div(a, b); }
inline var operator-(const var& a) { return neg(a); }
inline var operator*(const var& a, float s) { return scale(a, s); }
inline var operator*(float s, const var& a) { return scale(a, s); }
inline var operator+(const var& a, float s) { return add_scalar(a, s); }
inline var operator+(float s, const var& a) { return add_scalar(a, s); }
inline var operator-(const var& a, float s) { return add_scalar(a, -s); }

/// x².
inline var square(const var& x) {
  return detail::unary_op(
      x, "square", [](float v) { return v * v; }, [](float v, float) { return 2.0f * v; });
}
/// √x.
inline var sqrt(const var& x) {
  return detail::unary_op(
      x, "sqrt", [](float v) { return std::sqrt(v); }, [](float, float y) { return 0.5f / y; });
}
/// |x| (gradient 0 at 0, as PyTorch).
inline var abs(const var& x) {
  return detail::unary_op(
      x, "abs", [](float v) { return std::fabs(v); },
      [](float v, float) { return v > 0.0f ? 1.0f : (v < 0.0f ? -1.0f : 0.0f); });
}
/// eˣ.
inline var exp(const var& x) {
  return detail::exp_activation(
      x, "exp", 1.0f, [](float, float e) { return e; }, [](float, float e) { return e; });
}
/// ln x.
inline var log(const var& x) {
  return detail::unary_op(
      x, "log", [](float v) { return std::log(v); }, [](float v, float) { return 1.0f / v; });
}

// ---------------------------------------------------------------------------------------------
// Activations

inline var relu(const var& x) {
  return detail::unary_op(
      x, "relu", [](float v) { return v > 0.0f ? v : 0.0f; }, [](float v, float) { return v > 0.0f ? 1.0f : 0.0f; });
}
inline var leaky_relu(const var& x, float negative_slope = 0.01f) {
  return detail::unary_op(
      x, "leaky_relu", [negative_slope](float v) { return v > 0.0f ? v : negative_slope * v; },
      [negative_slope](float v, float) { return v > 0.0f ? 1.0f : negative_slope; });
}
/// Logistic sigmoid 1/(1+e⁻ˣ).
inline var sigmoid(const var& x) {
  return detail::exp_activation(
      x, "sigmoid", -1.0f, [](float, float e) { return 1.0f / (1.0f + e); },
      [](float, float e) {
        const float s = 1.0f / (1.0f + e);
        return s * (1.0f - s);
      });
}
/// x·sigmoid(x) (SiLU, swish).
inline var silu(const var& x) {
  return detail::exp_activation(
      x, "silu", -1.0f, [](float v, float e) { return v / (1.0f + e); },
      [](float v, float e) {
        const float s = 1.0f / (1.0f + e);
        return s * (1.0f + v * (1.0f - s));
      });
}
/// Smish, TEED's activation: x·tanh(ln(1+sigmoid(x))). With s = sigmoid(x) and u = s² + 2s,
/// tanh(ln(1+s)) = u/(u+2), which needs a single exponential and never cancels.
inline var smish(const var& x) {
  return detail::exp_activation(
      x, "smish", -1.0f,
      [](float v, float e) {
        const float s = 1.0f / (1.0f + e);
        const float u = s * (s + 2.0f);
        return v * u / (u + 2.0f);
      },
      [](float v, float e) {
        const float s = 1.0f / (1.0f + e);
        const float u = s * (s + 2.0f);
        const float w = u + 2.0f;
        return u / w + v * (2.0f / (w * w)) * (2.0f * s + 2.0f) * s * (1.0f - s);
      });
}
/// ln(1+eˣ) (PyTorch's softplus with beta 1, linear above 20).
inline var softplus(const var& x) {
  return detail::unary_op(
      x, "softplus", [](float v) { return v > 20.0f ? v : std::log1p(std::exp(v)); },
      [](float v, float) { return v > 20.0f ? 1.0f : 1.0f / (1.0f + std::exp(-v)); });
}
inline var tanh(const var& x) {
  return detail::unary_op(
      x, "tanh", [](float v) { return std::tanh(v); }, [](float, float y) { return 1.0f - y * y; });
}
/// GELU, exact (erf) form as PyTorch's default.
inline var gelu(const var& x) {
  return detail::unary_op(
      x, "gelu", [](float v) { return 0.5f * v * (1.0f + std::erf(v * 0.70710678118654752f)); },
      [](float v, float) {
        const float cdf = 0.5f * (1.0f + std::erf(v * 0.70710678118654752f));
        const float pdf = 0.39894228040143268f * std::exp(-0.5f * v * v);
        return cdf + v * pdf;
      });
}
/// GELU, tanh approximation (PyTorch approximate='tanh').
inline var gelu_tanh(const var& x) {
  return detail::unary_op(
      x, "gelu_tanh",
      [](float v) { return 0.5f * v * (1.0f + std::tanh(0.79788456080286536f * (v + 0.044715f * v * v * v))); },
      [](float v, float) {
        const float inner = 0.79788456080286536f * (v + 0.044715f * v * v * v);
        const float t = std::tanh(inner);
        const float dinner = 0.79788456080286536f * (1.0f + 3.0f * 0.044715f * v * v);
        return 0.5f * (1.0f + t) + 0.5f * v * (1.0f - t * t) * dinner;
      });
}
/// sin(ω·x) (SIREN layers apply it to Wx + b with ω = ω0).
inline var sin(const var& x, float frequency) {
  const float w = frequency;
  auto fwd = [w](node& n) {
    const float* xi = n.in(0).data();
    float* y = n.value.data();
    const simd_level level = cpu_simd_level();
    detail::for_chunks(n.value.numel(), [&](index_t lo, index_t hi) {
      if (w == 1.0f) return sin_array(xi + lo, y + lo, hi - lo, level);
      for (index_t i = lo; i < hi; ++i) y[i] = w * xi[i];
      sin_array(y + lo, y + lo, hi - lo, level);
    });
  };
  auto bwd = [w](node& n) {
    if (!n.needs_grad(0)) return;
    const float* xi = n.in(0).data();
    const float* g = n.grad.data();
    float* gx = n.input_grad(0).data();
    const simd_level level = cpu_simd_level();
    detail::for_chunks(n.value.numel(), [&](index_t lo, index_t hi) {
      constexpr index_t block = detail::activation_block;
      alignas(64) float t[block];
      for (index_t b = lo; b < hi; b += block) {
        const index_t len = std::min(block, hi - b);
        // cos(ωx) = sin(ωx + π/2), evaluated by the same kernel.
        for (index_t i = 0; i < len; ++i) t[i] = w * xi[b + i] + 1.57079632679489662f;
        sin_array(t, t, len, level);
        for (index_t i = 0; i < len; ++i) gx[b + i] += g[b + i] * w * t[i];
      }
    });
  };
  return x.owner().record("sin", {x}, x.shape(), fwd, bwd);
}

/// sin x.
inline var sin(const var& x) { return sin(x, 1.0f); }

/// sin(ω·y)·m, SIREN's modulated activation in one op: y [B, L, H], m [B, H] (undefined: no
/// modulation). Only y is kept for the backward pass (sin and cos are recomputed), which halves
/// the memory of a modulated SIREN against separate sin and multiply ops.
inline var modulated_sine(const var& y, float frequency, const var& mod = var()) {
  if (!mod.defined()) return sin(y, frequency);
  if (y.rank() != 3 || mod.rank() != 2 || mod.dim(0) != y.dim(0) || mod.dim(1) != y.dim(2))
    throw error("y " + y.shape().str() + " and modulation " + mod.shape().str() + " do not match",
                "nn::modulated_sine");
  const index_t B = y.dim(0), L = y.dim(1), H = y.dim(2);
  const float w = frequency;
  auto fwd = [=](node& n) {
    const float* yi = n.in(0).data();
    const float* m = n.in(1).data();
    float* out = n.value.data();
    const simd_level level = cpu_simd_level();
    detail::for_chunks(
        B * L,
        [&](index_t lo, index_t hi) {
          for (index_t r = lo; r < hi; ++r) {
            float* o = out + r * H;
            const float* mr = m + (r / L) * H;
            for (index_t h = 0; h < H; ++h) o[h] = w * yi[r * H + h];
            sin_array(o, o, H, level);
            for (index_t h = 0; h < H; ++h) o[h] *= mr[h];
          }
        },
        std::max<index_t>(1, 32768 / std::max<index_t>(H, 1)));
  };
  auto bwd = [=](node& n) {
    const float* yi = n.in(0).data();
    const float* m = n.in(1).data();
    const float* g = n.grad.data();
    float* gy = n.needs_grad(0) ? n.input_grad(0).data() : nullptr;
    float* gm = n.needs_grad(1) ? n.input_grad(1).data() : nullptr;
    const simd_level level = cpu_simd_level();
    // One task per sample: the modulation gradient sums over that sample's L rows in order.
    parallel_for(0, static_cast<std::size_t>(B), [&](std::size_t bi) {
      const index_t b = static_cast<index_t>(bi);
      std::vector<float> s(static_cast<std::size_t>(H)), c(static_cast<std::size_t>(H));
      std::vector<double> acc(static_cast<std::size_t>(H), 0.0);
      const float* mr = m + b * H;
      for (index_t l = 0; l < L; ++l) {
        const index_t r = b * L + l;
        for (index_t h = 0; h < H; ++h) {
          s[static_cast<std::size_t>(h)] = w * yi[r * H + h];
          c[static_cast<std::size_t>(h)] = s[static_cast<std::size_t>(h)] + 1.57079632679489662f;
        }
        sin_array(s.data(), s.data(), H, level);
        sin_array(c.data(), c.data(), H, level);
        const float* gr = g + r * H;
        if (gy)
          for (index_t h = 0; h < H; ++h) gy[r * H + h] += gr[h] * mr[h] * w * c[static_cast<std::size_t>(h)];
        if (gm)
          for (index_t h = 0; h < H; ++h)
            acc[static_cast<std::size_t>(h)] += double(gr[h]) * s[static_cast<std::size_t>(h)];
      }
      if (gm)
        for (index_t h = 0; h < H; ++h) gm[b * H + h] += static_cast<float>(acc[static_cast<std::size_t>(h)]);
    });
  };
  return y.owner().record("modulated_sine", {y, mod}, y.shape(), fwd, bwd);
}
/// cos x.
inline var cos(const var& x) {
  return detail::unary_op(
      x, "cos", [](float v) { return std::cos(v); }, [](float v, float) { return -std::sin(v); });
}

// ---------------------------------------------------------------------------------------------
// Reductions and losses

/// Sum of all elements (a scalar of shape []).
inline var sum(const var& x) {
  auto fwd = [](node& n) {
    const float* xi = n.in(0).data();
    n.value[0] = static_cast<float>(detail::chunked_sum(n.in(0).numel(), [&](index_t lo, index_t hi) {
      double s = 0;
      for (index_t i = lo; i < hi; ++i) s += xi[i];
      return s;
    }));
  };
  auto bwd = [](node& n) {
    if (!n.needs_grad(0)) return;
    const float g = n.grad[0];
    float* gx = n.input_grad(0).data();
    detail::for_chunks(n.in(0).numel(), [&](index_t lo, index_t hi) {
      for (index_t i = lo; i < hi; ++i) gx[i] += g;
    });
  };
  return x.owner().record("sum", {x}, tensor_shape{}, fwd, bwd);
}
/// Mean of all elements.
inline var mean(const var& x) { return scale(sum(x), 1.0f / static_cast<float>(std::max<index_t>(1, x.numel()))); }

/// Sum over dimension `dim` (kept as size 1 when keepdim).
inline var sum(const var& x, int dim, bool keepdim = false) {
  const tensor_shape& s = x.shape();
  const int d = dim < 0 ? dim + s.rank() : dim;
  if (d < 0 || d >= s.rank()) throw error("dimension " + std::to_string(dim) + " of " + s.str(), "nn::sum");
  const index_t outer = s.product(0, d), len = s[d], inner = s.product(d + 1, s.rank());
  tensor_shape out;
  for (int i = 0; i < s.rank(); ++i) {
    if (i != d) out.push_back(s[i]);
    else if (keepdim) out.push_back(1);
  }
  auto fwd = [outer, len, inner](node& n) {
    const float* xi = n.in(0).data();
    float* y = n.value.data();
    if (inner == 1) {
      // Sums of contiguous rows (e.g. over the channels of an image).
      detail::for_chunks(
          outer,
          [&](index_t lo, index_t hi) {
            for (index_t o = lo; o < hi; ++o) {
              const float* row = xi + o * len;
              double s = 0;
              for (index_t l = 0; l < len; ++l) s += row[l];
              y[o] = static_cast<float>(s);
            }
          },
          std::max<index_t>(1, 16384 / std::max<index_t>(1, len)));
      return;
    }
    detail::for_chunks(
        outer,
        [&](index_t lo, index_t hi) {
          std::vector<double> acc(static_cast<std::size_t>(inner));
          for (index_t o = lo; o < hi; ++o) {
            std::fill(acc.begin(), acc.end(), 0.0);
            for (index_t l = 0; l < len; ++l) {
              const float* row = xi + (o * len + l) * inner;
              for (index_t i = 0; i < inner; ++i) acc[static_cast<std::size_t>(i)] += row[i];
            }
            for (index_t i = 0; i < inner; ++i) y[o * inner + i] = static_cast<float>(acc[static_cast<std::size_t>(i)]);
          }
        },
        std::max<index_t>(1, 16384 / std::max<index_t>(1, len * inner)));
  };
  auto bwd = [outer, len, inner](node& n) {
    if (!n.needs_grad(0)) return;
    const float* g = n.grad.data();
    float* gx = n.input_grad(0).data();
    detail::for_chunks(
        outer,
        [&](index_t lo, index_t hi) {
          for (index_t o = lo; o < hi; ++o)
            for (index_t l = 0; l < len; ++l) {
              float* row = gx + (o * len + l) * inner;
              const float* gr = g + o * inner;
              for (index_t i = 0; i < inner; ++i) row[i] += gr[i];
            }
        },
        std::max<index_t>(1, 16384 / std::max<index_t>(1, len * inner)));
  };
  return x.owner().record("sum_dim", {x}, out, fwd, bwd);
}
/// Mean over dimension `dim`.
inline var mean(const var& x, int dim, bool keepdim = false) {
  const int d = dim < 0 ? dim + x.rank() : dim;
  const index_t len = (d >= 0 && d < x.rank()) ? x.dim(d) : 1;
  return scale(sum(x, dim, keepdim), 1.0f / static_cast<float>(std::max<index_t>(1, len)));
}

/// Mean squared error mean((a - b)²); shapes must match.
inline var mse_loss(const var& a, const var& b) {
  detail::require_same_shape(a, b, "mse_loss");
  const index_t count = a.numel();
  auto fwd = [count](node& n) {
    const float* x = n.in(0).data();
    const float* y = n.in(1).data();
    const double s = detail::chunked_sum(count, [&](index_t lo, index_t hi) {
      double acc = 0;
      for (index_t i = lo; i < hi; ++i) {
        const double d = double(x[i]) - double(y[i]);
        acc += d * d;
      }
      return acc;
    });
    n.value[0] = static_cast<float>(s / double(std::max<index_t>(count, 1)));
  };
  auto bwd = [count](node& n) {
    const float* x = n.in(0).data();
    const float* y = n.in(1).data();
    const float f = 2.0f * n.grad[0] / static_cast<float>(std::max<index_t>(count, 1));
    for (int w = 0; w < 2; ++w) {
      if (!n.needs_grad(w)) continue;
      float* g = n.input_grad(w).data();
      const float sign = w == 0 ? f : -f;
      detail::for_chunks(count, [&](index_t lo, index_t hi) {
        for (index_t i = lo; i < hi; ++i) g[i] += sign * (x[i] - y[i]);
      });
    }
  };
  return a.owner().record("mse_loss", {a, b}, tensor_shape{}, fwd, bwd);
}

/// Mean absolute error mean(|a - b|); shapes must match.
inline var l1_loss(const var& a, const var& b) {
  detail::require_same_shape(a, b, "l1_loss");
  const index_t count = a.numel();
  auto fwd = [count](node& n) {
    const float* x = n.in(0).data();
    const float* y = n.in(1).data();
    const double s = detail::chunked_sum(count, [&](index_t lo, index_t hi) {
      double acc = 0;
      for (index_t i = lo; i < hi; ++i) acc += std::fabs(double(x[i]) - double(y[i]));
      return acc;
    });
    n.value[0] = static_cast<float>(s / double(std::max<index_t>(count, 1)));
  };
  auto bwd = [count](node& n) {
    const float* x = n.in(0).data();
    const float* y = n.in(1).data();
    const float f = n.grad[0] / static_cast<float>(std::max<index_t>(count, 1));
    for (int w = 0; w < 2; ++w) {
      if (!n.needs_grad(w)) continue;
      float* g = n.input_grad(w).data();
      const float sign = w == 0 ? f : -f;
      detail::for_chunks(count, [&](index_t lo, index_t hi) {
        for (index_t i = lo; i < hi; ++i) {
          const float d = x[i] - y[i];
          g[i] += d > 0.0f ? sign : (d < 0.0f ? -sign : 0.0f);
        }
      });
    }
  };
  return a.owner().record("l1_loss", {a, b}, tensor_shape{}, fwd, bwd);
}

// ---------------------------------------------------------------------------------------------
// Linear maps

namespace detail {
/// out[j] (+)= sum over rows of m (rows by cols, row-major), columns split across threads.
inline void column_sums(const float* m, index_t rows, index_t cols, float* out, bool accumulate) {
  const index_t block = 64;
  const index_t blocks = (cols + block - 1) / block;
  auto body = [&](std::size_t b) {
    const index_t c0 = static_cast<index_t>(b) * block;
    const index_t c1 = std::min(cols, c0 + block);
    double acc[64];
    for (index_t c = c0; c < c1; ++c) acc[c - c0] = 0.0;
    for (index_t r = 0; r < rows; ++r) {
      const float* row = m + r * cols;
      for (index_t c = c0; c < c1; ++c) acc[c - c0] += row[c];
    }
    for (index_t c = c0; c < c1; ++c) out[c] = static_cast<float>(accumulate ? out[c] + acc[c - c0] : acc[c - c0]);
  };
  if (rows * cols > 65536) {
    parallel_for(0, static_cast<std::size_t>(blocks), body);
  } else {
    for (index_t b = 0; b < blocks; ++b) body(static_cast<std::size_t>(b));
  }
}
}  // namespace detail

/// y = x·Wᵀ + b: x [..., in], weight [out, in] (PyTorch layout), bias [out] or undefined.
inline var linear(const var& x, const var& weight, const var& bias = var()) {
  if (weight.rank() != 2 || x.rank() < 1 || x.dim(-1) != weight.dim(1))
    throw error("input " + x.shape().str() + " and weight " + weight.shape().str() + " do not match", "nn::linear");
  const index_t in = weight.dim(1), outf = weight.dim(0);
  if (bias.defined() && (bias.rank() != 1 || bias.dim(0) != outf))
    throw error("bias " + bias.shape().str() + " for " + std::to_string(outf) + " outputs", "nn::linear");
  tensor_shape out = x.shape();
  out[-1] = outf;
  const index_t m = x.numel() / std::max<index_t>(in, 1);
  const bool has_bias = bias.defined();
  auto fwd = [m, in, outf, has_bias](node& n) {
    float* y = n.value.data();
    gemm(false, true, m, outf, in, 1.0f, n.in(0).data(), in, n.in(1).data(), in, 0.0f, y, outf, cpu_simd_level(),
         n.owner->pool().get());
    if (has_bias) {
      const float* b = n.in(2).data();
      detail::for_chunks(
          m,
          [&](index_t lo, index_t hi) {
            for (index_t r = lo; r < hi; ++r)
              for (index_t j = 0; j < outf; ++j) y[r * outf + j] += b[j];
          },
          std::max<index_t>(1, 16384 / std::max<index_t>(outf, 1)));
    }
  };
  auto bwd = [m, in, outf, has_bias](node& n) {
    const float* g = n.grad.data();
    memory_pool* pool = n.owner->pool().get();
    const simd_level level = cpu_simd_level();
    if (n.needs_grad(0))
      gemm(false, false, m, in, outf, 1.0f, g, outf, n.in(1).data(), in, 1.0f, n.input_grad(0).data(), in, level, pool);
    if (n.needs_grad(1))
      gemm(true, false, outf, in, m, 1.0f, g, outf, n.in(0).data(), in, 1.0f, n.input_grad(1).data(), in, level, pool);
    if (has_bias && n.needs_grad(2)) detail::column_sums(g, m, outf, n.input_grad(2).data(), true);
  };
  std::vector<var> inputs = {x, weight};
  if (has_bias) inputs.push_back(bias);
  return x.owner().record("linear", std::move(inputs), out, fwd, bwd);
}

/// Batched matrix product op(a)·op(b): a [..., M, K] (or [..., K, M] when trans_a), b [..., K, N]
/// (or [..., N, K] when trans_b); b may also be a single matrix shared by the batch.
inline var matmul(const var& a, const var& b, bool trans_a = false, bool trans_b = false) {
  if (a.rank() < 2 || b.rank() < 2) throw error("matmul needs matrices", "nn::matmul");
  const index_t m = trans_a ? a.dim(-1) : a.dim(-2);
  const index_t k = trans_a ? a.dim(-2) : a.dim(-1);
  const index_t kb = trans_b ? b.dim(-1) : b.dim(-2);
  const index_t nn_ = trans_b ? b.dim(-2) : b.dim(-1);
  if (k != kb) throw error("inner sizes of " + a.shape().str() + " and " + b.shape().str() + " differ", "nn::matmul");
  const index_t batch = a.numel() / std::max<index_t>(1, m * k);
  const bool shared_b = b.rank() == 2 && a.rank() > 2;
  if (!shared_b && b.numel() / std::max<index_t>(1, k * nn_) != batch)
    throw error("batch sizes of " + a.shape().str() + " and " + b.shape().str() + " differ", "nn::matmul");
  tensor_shape out = a.shape();
  out[-2] = m;
  out[-1] = nn_;
  const index_t lda = a.dim(-1), ldb = b.dim(-1);
  auto fwd = [=](node& n) {
    const float* av = n.in(0).data();
    const float* bv = n.in(1).data();
    float* c = n.value.data();
    for (index_t i = 0; i < batch; ++i)
      gemm(trans_a, trans_b, m, nn_, k, 1.0f, av + i * m * k, lda, bv + (shared_b ? 0 : i * k * nn_), ldb, 0.0f,
           c + i * m * nn_, nn_);
  };
  auto bwd = [=](node& n) {
    const float* av = n.in(0).data();
    const float* bv = n.in(1).data();
    const float* g = n.grad.data();
    for (index_t i = 0; i < batch; ++i) {
      const float* gi = g + i * m * nn_;
      const float* ai = av + i * m * k;
      const float* bi = bv + (shared_b ? 0 : i * k * nn_);
      if (n.needs_grad(0)) {
        float* ga = n.input_grad(0).data() + i * m * k;
        // d op(a) = g · op(b)ᵀ; stored transposed when trans_a.
        if (!trans_a) gemm(false, !trans_b, m, k, nn_, 1.0f, gi, nn_, bi, ldb, 1.0f, ga, lda);
        else gemm(trans_b, true, k, m, nn_, 1.0f, bi, ldb, gi, nn_, 1.0f, ga, lda);
      }
      if (n.needs_grad(1)) {
        float* gb = n.input_grad(1).data() + (shared_b ? 0 : i * k * nn_);
        // d op(b) = op(a)ᵀ · g; stored transposed when trans_b.
        if (!trans_b) gemm(!trans_a, false, k, nn_, m, 1.0f, ai, lda, gi, nn_, 1.0f, gb, ldb);
        else gemm(true, trans_a, nn_, k, m, 1.0f, gi, nn_, ai, lda, 1.0f, gb, ldb);
      }
    }
  };
  return a.owner().record("matmul", {a, b}, out, fwd, bwd);
}

// ---------------------------------------------------------------------------------------------
// Softmax

/// Softmax over the last dimension.
inline var softmax(const var& x) {
  const index_t len = x.rank() ? x.dim(-1) : 1;
  const index_t rows = x.numel() / std::max<index_t>(len, 1);
  auto fwd = [len, rows](node& n) {
    const float* xi = n.in(0).data();
    float* y = n.value.data();
    const simd_level level = cpu_simd_level();
    detail::for_chunks(
        rows,
        [&](index_t lo, index_t hi) {
          for (index_t r = lo; r < hi; ++r) {
            const float* xr = xi + r * len;
            float* yr = y + r * len;
            float mx = -INFINITY;
            for (index_t j = 0; j < len; ++j) mx = std::max(mx, xr[j]);
            for (index_t j = 0; j < len; ++j) yr[j] = xr[j] - mx;
            exp_array(yr, yr, len, level);
            double s = 0;
            for (index_t j = 0; j < len; ++j) s += yr[j];
            const float inv = static_cast<float>(1.0 / s);
            for (index_t j = 0; j < len; ++j) yr[j] *= inv;
          }
        },
        std::max<index_t>(1, 16384 / std::max<index_t>(len, 1)));
  };
  auto bwd = [len, rows](node& n) {
    if (!n.needs_grad(0)) return;
    const float* y = n.value.data();
    const float* g = n.grad.data();
    float* gx = n.input_grad(0).data();
    detail::for_chunks(
        rows,
        [&](index_t lo, index_t hi) {
          for (index_t r = lo; r < hi; ++r) {
            const float* yr = y + r * len;
            const float* gr = g + r * len;
            double dot = 0;
            for (index_t j = 0; j < len; ++j) dot += double(gr[j]) * yr[j];
            const float d = static_cast<float>(dot);
            for (index_t j = 0; j < len; ++j) gx[r * len + j] += yr[j] * (gr[j] - d);
          }
        },
        std::max<index_t>(1, 16384 / std::max<index_t>(len, 1)));
  };
  return x.owner().record("softmax", {x}, x.shape(), fwd, bwd);
}

// ---------------------------------------------------------------------------------------------
// Shapes

/// The same values with another shape (a view: no copy). One dimension may be -1.
inline var reshape(const var& x, const tensor_shape& shape) {
  tensor view = x.value().reshape(shape);
  auto fwd = [](node&) {};
  auto bwd = [](node& n) {
    if (!n.needs_grad(0)) return;
    float* gx = n.input_grad(0).data();
    const float* g = n.grad.data();
    detail::for_chunks(n.value.numel(), [&](index_t lo, index_t hi) {
      for (index_t i = lo; i < hi; ++i) gx[i] += g[i];
    });
  };
  return x.owner().record("reshape", {x}, view.shape(), fwd, bwd, view);
}

/// Elements [begin, end) along dimension dim (copied).
inline var slice(const var& x, int dim, index_t begin, index_t end) {
  const tensor_shape& s = x.shape();
  const int d = dim < 0 ? dim + s.rank() : dim;
  if (d < 0 || d >= s.rank() || begin < 0 || end < begin || end > s[d])
    throw error("slice [" + std::to_string(begin) + ", " + std::to_string(end) + ") of dimension " +
                    std::to_string(dim) + " of " + s.str(),
                "nn::slice");
  const index_t outer = s.product(0, d), len = s[d], inner = s.product(d + 1, s.rank());
  const index_t part = end - begin;
  tensor_shape out = s;
  out[d] = part;
  auto fwd = [=](node& n) {
    const float* xi = n.in(0).data();
    float* y = n.value.data();
    for (index_t o = 0; o < outer; ++o)
      std::memcpy(y + o * part * inner, xi + (o * len + begin) * inner,
                  static_cast<std::size_t>(part * inner) * sizeof(float));
  };
  auto bwd = [=](node& n) {
    if (!n.needs_grad(0)) return;
    const float* g = n.grad.data();
    float* gx = n.input_grad(0).data();
    for (index_t o = 0; o < outer; ++o) {
      float* dst = gx + (o * len + begin) * inner;
      const float* src = g + o * part * inner;
      for (index_t i = 0; i < part * inner; ++i) dst[i] += src[i];
    }
  };
  return x.owner().record("slice", {x}, out, fwd, bwd);
}

/// Concatenation along dimension dim (other dimensions must match).
inline var concat(const std::vector<var>& xs, int dim) {
  if (xs.empty()) throw error("nothing to concatenate", "nn::concat");
  const tensor_shape& s0 = xs[0].shape();
  const int d = dim < 0 ? dim + s0.rank() : dim;
  if (d < 0 || d >= s0.rank()) throw error("dimension " + std::to_string(dim) + " of " + s0.str(), "nn::concat");
  tensor_shape out = s0;
  out[d] = 0;
  std::vector<index_t> lens;
  for (const auto& x : xs) {
    const tensor_shape& s = x.shape();
    bool ok = s.rank() == s0.rank();
    for (int i = 0; ok && i < s.rank(); ++i) ok = (i == d) || s[i] == s0[i];
    if (!ok)
      throw error("shapes " + s0.str() + " and " + s.str() + " do not concatenate along " + std::to_string(dim),
                  "nn::concat");
    lens.push_back(s[d]);
    out[d] += s[d];
  }
  const index_t outer = s0.product(0, d), inner = s0.product(d + 1, s0.rank()), total = out[d];
  auto fwd = [=](node& n) {
    float* y = n.value.data();
    index_t at = 0;
    for (std::size_t t = 0; t < lens.size(); ++t) {
      const float* xi = n.in(static_cast<int>(t)).data();
      const index_t l = lens[t];
      for (index_t o = 0; o < outer; ++o)
        std::memcpy(y + (o * total + at) * inner, xi + o * l * inner,
                    static_cast<std::size_t>(l * inner) * sizeof(float));
      at += l;
    }
  };
  auto bwd = [=](node& n) {
    const float* g = n.grad.data();
    index_t at = 0;
    for (std::size_t t = 0; t < lens.size(); ++t) {
      const index_t l = lens[t];
      if (n.needs_grad(static_cast<int>(t))) {
        float* gx = n.input_grad(static_cast<int>(t)).data();
        for (index_t o = 0; o < outer; ++o) {
          const float* src = g + (o * total + at) * inner;
          float* dst = gx + o * l * inner;
          for (index_t i = 0; i < l * inner; ++i) dst[i] += src[i];
        }
      }
      at += l;
    }
  };
  return xs[0].owner().record("concat", xs, out, fwd, bwd);
}

/// Permutes dimensions: out dimension i is input dimension perm[i] (copied).
inline var permute(const var& x, const std::vector<int>& perm) {
  const tensor_shape& s = x.shape();
  if (static_cast<int>(perm.size()) != s.rank())
    throw error("permutation of the wrong length for " + s.str(), "nn::permute");
  std::vector<bool> seen(perm.size(), false);
  tensor_shape out;
  for (int p : perm) {
    if (p < 0 || p >= s.rank() || seen[static_cast<std::size_t>(p)]) throw error("not a permutation", "nn::permute");
    seen[static_cast<std::size_t>(p)] = true;
    out.push_back(s[p]);
  }
  const int r = s.rank();
  std::vector<index_t> in_strides(static_cast<std::size_t>(r));
  index_t st = 1;
  for (int i = r - 1; i >= 0; --i) {
    in_strides[static_cast<std::size_t>(i)] = st;
    st *= s[i];
  }
  std::vector<index_t> strides(static_cast<std::size_t>(r)), dims(static_cast<std::size_t>(r));
  for (int i = 0; i < r; ++i) {
    strides[static_cast<std::size_t>(i)] = in_strides[static_cast<std::size_t>(perm[static_cast<std::size_t>(i)])];
    dims[static_cast<std::size_t>(i)] = out[i];
  }
  // Visits output elements in order with the matching input offset.
  auto walk = [strides, dims, r](index_t total, auto&& f) {
    std::vector<index_t> idx(static_cast<std::size_t>(r), 0);
    index_t off = 0;
    for (index_t o = 0; o < total; ++o) {
      f(o, off);
      for (int i = r - 1; i >= 0; --i) {
        const std::size_t ui = static_cast<std::size_t>(i);
        ++idx[ui];
        off += strides[ui];
        if (idx[ui] < dims[ui]) break;
        off -= strides[ui] * dims[ui];
        idx[ui] = 0;
      }
    }
  };
  auto fwd = [walk](node& n) {
    const float* xi = n.in(0).data();
    float* y = n.value.data();
    walk(n.value.numel(), [&](index_t o, index_t off) { y[o] = xi[off]; });
  };
  auto bwd = [walk](node& n) {
    if (!n.needs_grad(0)) return;
    const float* g = n.grad.data();
    float* gx = n.input_grad(0).data();
    walk(n.value.numel(), [&](index_t o, index_t off) { gx[off] += g[o]; });
  };
  return x.owner().record("permute", {x}, out, fwd, bwd);
}

/// Stops gradients: the value of x as a new leaf that needs none.
inline var detach(const var& x) { return x.owner().constant(x.value()); }

}  // namespace nn
}  // namespace geomhair
