#pragma once
/// \file attention.hpp
/// Scaled dot-product attention (multi-head, self and cross) as one op, and the attention
/// module of latent-diffusion U-Nets.
///
/// q [N, Lq, D], k [N, Lk, D], v [N, Lk, Dv]; heads split D and Dv into equal parts;
/// out [N, Lq, Dv] = concat over heads of softmax(q_h·k_hᵀ/√(D/heads))·v_h.
/// The attention weights are kept for the backward pass (N·heads·Lq·Lk floats).

#include <cmath>
#include <string>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "gemm.hpp"
#include "module.hpp"
#include "ops.hpp"
#include "tape.hpp"
#include "vmath.hpp"

namespace geomhair {
namespace nn {

/// softmax(q·kᵀ·scale)·v per head; scale 0 means 1/√(D/heads).
inline var scaled_dot_product_attention(const var& q, const var& k, const var& v, int heads = 1, float scale = 0.0f) {
  if (q.rank() != 3 || k.rank() != 3 || v.rank() != 3 || q.dim(0) != k.dim(0) || k.dim(0) != v.dim(0) ||
      q.dim(2) != k.dim(2) || k.dim(1) != v.dim(1))
    throw error("q " + q.shape().str() + ", k " + k.shape().str() + ", v " + v.shape().str() + " do not match",
                "nn::scaled_dot_product_attention");
  const index_t N = q.dim(0), Lq = q.dim(1), Lk = k.dim(1), D = q.dim(2), Dv = v.dim(2);
  if (heads < 1 || D % heads || Dv % heads)
    throw error(std::to_string(heads) + " heads do not divide " + std::to_string(D) + " and " + std::to_string(Dv),
                "nn::scaled_dot_product_attention");
  const index_t H = heads, dh = D / H, dvh = Dv / H;
  const float s = scale > 0.0f ? scale : 1.0f / std::sqrt(static_cast<float>(dh));
  auto fwd = [=](node& n) {
    const float* Q = n.in(0).data();
    const float* K = n.in(1).data();
    const float* V = n.in(2).data();
    float* O = n.value.data();
    if (n.saved.empty()) n.saved.push_back(n.allocate({N, H, Lq, Lk}, false));
    float* P = n.saved[0].data();
    const simd_level level = cpu_simd_level();
    memory_pool* pool = n.owner->pool().get();
    parallel_for(0, static_cast<std::size_t>(N * H), [&](std::size_t task) {
      const index_t b = static_cast<index_t>(task) / H, h = static_cast<index_t>(task) % H;
      float* p = P + static_cast<index_t>(task) * Lq * Lk;
      gemm(false, true, Lq, Lk, dh, s, Q + b * Lq * D + h * dh, D, K + b * Lk * D + h * dh, D, 0.0f, p, Lk, level,
           pool);
      for (index_t i = 0; i < Lq; ++i) {
        float* row = p + i * Lk;
        float mx = -INFINITY;
        for (index_t j = 0; j < Lk; ++j) mx = std::max(mx, row[j]);
        for (index_t j = 0; j < Lk; ++j) row[j] -= mx;
        exp_array(row, row, Lk, level);
        double sum = 0;
        for (index_t j = 0; j < Lk; ++j) sum += row[j];
        const float inv = static_cast<float>(1.0 / sum);
        for (index_t j = 0; j < Lk; ++j) row[j] *= inv;
      }
      gemm(false, false, Lq, dvh, Lk, 1.0f, p, Lk, V + b * Lk * Dv + h * dvh, Dv, 0.0f, O + b * Lq * Dv + h * dvh, Dv,
           level, pool);
    });
  };
  auto bwd = [=](node& n) {
    const float* Q = n.in(0).data();
    const float* K = n.in(1).data();
    const float* V = n.in(2).data();
    const float* G = n.grad.data();
    const float* P = n.saved[0].data();
    float* gq = n.needs_grad(0) ? n.input_grad(0).data() : nullptr;
    float* gk = n.needs_grad(1) ? n.input_grad(1).data() : nullptr;
    float* gv = n.needs_grad(2) ? n.input_grad(2).data() : nullptr;
    const simd_level level = cpu_simd_level();
    memory_pool* pool = n.owner->pool().get();
    parallel_for(0, static_cast<std::size_t>(N * H), [&](std::size_t task) {
      const index_t b = static_cast<index_t>(task) / H, h = static_cast<index_t>(task) % H;
      const float* p = P + static_cast<index_t>(task) * Lq * Lk;
      const float* g = G + b * Lq * Dv + h * dvh;
      if (gv) gemm(true, false, Lk, dvh, Lq, 1.0f, p, Lk, g, Dv, 1.0f, gv + b * Lk * Dv + h * dvh, Dv, level, pool);
      if (!gq && !gk) return;
      float_buffer ds(pool, static_cast<std::size_t>(Lq * Lk));
      gemm(false, true, Lq, Lk, dvh, 1.0f, g, Dv, V + b * Lk * Dv + h * dvh, Dv, 0.0f, ds.data(), Lk, level, pool);
      for (index_t i = 0; i < Lq; ++i) {
        float* row = ds.data() + i * Lk;
        const float* pr = p + i * Lk;
        double dot = 0;
        for (index_t j = 0; j < Lk; ++j) dot += double(row[j]) * pr[j];
        const float d = static_cast<float>(dot);
        for (index_t j = 0; j < Lk; ++j) row[j] = pr[j] * (row[j] - d) * s;
      }
      if (gq)
        gemm(false, false, Lq, dh, Lk, 1.0f, ds.data(), Lk, K + b * Lk * D + h * dh, D, 1.0f, gq + b * Lq * D + h * dh,
             D, level, pool);
      if (gk)
        gemm(true, false, Lk, dh, Lq, 1.0f, ds.data(), Lk, Q + b * Lq * D + h * dh, D, 1.0f, gk + b * Lk * D + h * dh,
             D, level, pool);
    });
  };
  return q.owner().record("attention", {q, k, v}, {N, Lq, Dv}, fwd, bwd);
}

/// Multi-head attention as in latent-diffusion U-Nets (CrossAttention): "<name>.to_q",
/// "<name>.to_k", "<name>.to_v" (no bias) and "<name>.to_out.0" (with bias).
/// x [N, L, dim]; context [N, Lc, context_dim] (self-attention when undefined).
struct attention_layer {
  linear_layer to_q, to_k, to_v, to_out;
  int heads = 1;

  attention_layer() = default;
  attention_layer(parameter_store& store, const std::string& name, index_t dim, index_t context_dim, int heads_,
                  index_t head_dim, rng& g)
      : heads(heads_) {
    const index_t inner = head_dim * heads_;
    if (context_dim <= 0) context_dim = dim;
    to_q = linear_layer(store, join_name(name, "to_q"), dim, inner, g, false);
    to_k = linear_layer(store, join_name(name, "to_k"), context_dim, inner, g, false);
    to_v = linear_layer(store, join_name(name, "to_v"), context_dim, inner, g, false);
    to_out = linear_layer(store, join_name(name, "to_out.0"), inner, dim, g, true);
  }
  var operator()(const var& x, const var& context = var()) const {
    const var& c = context.defined() ? context : x;
    return to_out(scaled_dot_product_attention(to_q(x), to_k(c), to_v(c), heads));
  }
};

}  // namespace nn
}  // namespace geomhair
