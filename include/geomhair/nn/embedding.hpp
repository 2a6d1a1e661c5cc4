#pragma once
/// \file embedding.hpp
/// Embeddings: sinusoidal (noise level / timestep), Fourier features, NeRF-style positional
/// encoding, and table lookup.

#include <cmath>
#include <string>
#include <vector>

#include "../core/error.hpp"
#include "../core/math.hpp"
#include "ops.hpp"
#include "tape.hpp"

namespace geomhair {
namespace nn {

/// Sinusoidal embedding of a scalar per sample (latent diffusion's timestep_embedding):
/// t [N] → [N, dim] = [cos(t·f_0..f_{h−1}), sin(t·f_0..f_{h−1})] with h = dim/2,
/// f_i = max_period^(−i/h); an odd dim gets a zero last column. Differentiable in t.
inline var sinusoidal_embedding(const var& t, index_t dim, double max_period = 10000.0) {
  if (t.rank() != 1) throw error("expects t [N], got " + t.shape().str(), "nn::sinusoidal_embedding");
  if (dim < 2) throw error("dim must be at least 2", "nn::sinusoidal_embedding");
  const index_t N = t.dim(0), half = dim / 2;
  std::vector<float> freqs(static_cast<std::size_t>(half));
  for (index_t i = 0; i < half; ++i)
    freqs[static_cast<std::size_t>(i)] = static_cast<float>(std::exp(-std::log(max_period) * double(i) / double(half)));
  auto fwd = [=](node& n) {
    const float* tv = n.in(0).data();
    float* y = n.value.data();
    for (index_t b = 0; b < N; ++b) {
      for (index_t i = 0; i < half; ++i) {
        const float a = tv[b] * freqs[static_cast<std::size_t>(i)];
        y[b * dim + i] = std::cos(a);
        y[b * dim + half + i] = std::sin(a);
      }
      if (dim % 2) y[b * dim + dim - 1] = 0.0f;
    }
  };
  auto bwd = [=](node& n) {
    if (!n.needs_grad(0)) return;
    const float* tv = n.in(0).data();
    const float* g = n.grad.data();
    float* gt = n.input_grad(0).data();
    for (index_t b = 0; b < N; ++b) {
      double s = 0;
      for (index_t i = 0; i < half; ++i) {
        const float f = freqs[static_cast<std::size_t>(i)];
        const float a = tv[b] * f;
        s += double(g[b * dim + i]) * (-std::sin(a) * f) + double(g[b * dim + half + i]) * (std::cos(a) * f);
      }
      gt[b] += static_cast<float>(s);
    }
  };
  return t.owner().record("sinusoidal_embedding", {t}, {N, dim}, fwd, bwd);
}

/// Random Fourier features: x [..., d], B [d, m] → [..., 2m] = [sin(2π·x·B), cos(2π·x·B)].
inline var fourier_features(const var& x, const var& B) {
  const var proj = scale(matmul(x.rank() == 2 ? x : reshape(x, {-1, x.dim(-1)}), B), 6.28318530717958648f);
  var out = concat({sin(proj), sin(add_scalar(proj, 1.57079632679489662f))}, -1);
  if (x.rank() != 2) {
    tensor_shape s = x.shape();
    s[-1] = 2 * B.dim(1);
    out = reshape(out, s);
  }
  return out;
}

/// NeRF positional encoding: x [..., d] → [..., d·(2L + include_input)] =
/// [x, sin(2⁰πx), cos(2⁰πx), ..., sin(2^{L−1}πx), cos(2^{L−1}πx)].
inline var positional_encoding(const var& x, int frequencies, bool include_input = true) {
  std::vector<var> parts;
  if (include_input) parts.push_back(x);
  for (int k = 0; k < frequencies; ++k) {
    const var a = scale(x, static_cast<float>(std::ldexp(pi, k)));
    parts.push_back(sin(a));
    parts.push_back(sin(add_scalar(a, 1.57079632679489662f)));
  }
  if (parts.empty()) throw error("nothing to encode", "nn::positional_encoding");
  return parts.size() == 1 ? parts[0] : concat(parts, -1);
}

/// Rows of a table: table [V, D], indices in [0, V) → [indices.size(), D] (torch.nn.Embedding).
inline var embedding_lookup(const var& table, const std::vector<index_t>& indices) {
  if (table.rank() != 2) throw error("table must be [V, D]", "nn::embedding_lookup");
  const index_t V = table.dim(0), D = table.dim(1);
  for (index_t i : indices)
    if (i < 0 || i >= V)
      throw error("index " + std::to_string(i) + " outside [0, " + std::to_string(V) + ")", "nn::embedding_lookup");
  auto fwd = [=](node& n) {
    const float* tv = n.in(0).data();
    float* y = n.value.data();
    for (std::size_t r = 0; r < indices.size(); ++r)
      std::memcpy(y + static_cast<index_t>(r) * D, tv + indices[r] * D, static_cast<std::size_t>(D) * sizeof(float));
  };
  auto bwd = [=](node& n) {
    if (!n.needs_grad(0)) return;
    const float* g = n.grad.data();
    float* gt = n.input_grad(0).data();
    for (std::size_t r = 0; r < indices.size(); ++r)
      for (index_t c = 0; c < D; ++c) gt[indices[r] * D + c] += g[static_cast<index_t>(r) * D + c];
  };
  return table.owner().record("embedding_lookup", {table}, {static_cast<index_t>(indices.size()), D}, fwd, bwd);
}

}  // namespace nn
}  // namespace geomhair
