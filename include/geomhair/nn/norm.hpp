#pragma once
/// \file norm.hpp
/// Group normalisation and layer normalisation on channel-last tensors.
///
/// group_norm: x [N, ..., C] (e.g. [N, H, W, C]); mean and variance per sample and group of
/// C/groups channels over all positions (torch.nn.GroupNorm); weight and bias [C].
/// layer_norm: normalises over the last dimension (torch.nn.LayerNorm(C)); weight and bias [C].
/// Statistics are summed in double over fixed chunks, combined in order.

#include <cmath>
#include <string>
#include <vector>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "ops.hpp"
#include "tape.hpp"

namespace geomhair {
namespace nn {

/// Group normalisation; weight/bias may be undefined (no affine).
inline var group_norm(const var& x, int groups, const var& weight = var(), const var& bias = var(), float eps = 1e-5f) {
  if (x.rank() < 2) throw error("expects [N, ..., C], got " + x.shape().str(), "nn::group_norm");
  const index_t N = x.dim(0), C = x.dim(-1);
  const index_t P = x.numel() / std::max<index_t>(1, N * C);  // positions per sample
  if (groups < 1 || C % groups)
    throw error(std::to_string(C) + " channels in " + std::to_string(groups) + " groups", "nn::group_norm");
  if ((weight.defined() && weight.numel() != C) || (bias.defined() && bias.numel() != C))
    throw error("weight and bias need " + std::to_string(C) + " values", "nn::group_norm");
  const index_t G = groups, cg = C / G;
  const bool affine = weight.defined();
  const bool has_bias = bias.defined();
  const index_t chunk = 1024;  // positions per partial sum
  const index_t chunks = (P + chunk - 1) / chunk;
  // Per-channel sums of f(pos, c) over positions, per sample: out[n*C + c], chunked and ordered.
  auto channel_sums = [=](auto&& f, std::vector<double>& out) {
    std::vector<double> partial(static_cast<std::size_t>(N * chunks * C), 0.0);
    parallel_for(0, static_cast<std::size_t>(N * chunks), [&](std::size_t task) {
      const index_t b = static_cast<index_t>(task) / chunks, k = static_cast<index_t>(task) % chunks;
      double* acc = partial.data() + task * static_cast<std::size_t>(C);
      const index_t p1 = std::min(P, (k + 1) * chunk);
      for (index_t p = k * chunk; p < p1; ++p) f(b, p, acc);
    });
    out.assign(static_cast<std::size_t>(N * C), 0.0);
    for (index_t b = 0; b < N; ++b)
      for (index_t k = 0; k < chunks; ++k)
        for (index_t c = 0; c < C; ++c)
          out[static_cast<std::size_t>(b * C + c)] += partial[static_cast<std::size_t>((b * chunks + k) * C + c)];
  };
  auto fwd = [=](node& n) {
    const float* xi = n.in(0).data();
    float* y = n.value.data();
    std::vector<double> s1, s2;
    channel_sums(
        [&](index_t b, index_t p, double* acc) {
          const float* row = xi + (b * P + p) * C;
          for (index_t c = 0; c < C; ++c) acc[c] += row[c];
        },
        s1);
    std::vector<double> mean(static_cast<std::size_t>(N * G));
    for (index_t b = 0; b < N; ++b)
      for (index_t g = 0; g < G; ++g) {
        double s = 0;
        for (index_t c = g * cg; c < (g + 1) * cg; ++c) s += s1[static_cast<std::size_t>(b * C + c)];
        mean[static_cast<std::size_t>(b * G + g)] = s / double(P * cg);
      }
    // Second pass around the mean: no cancellation for inputs with a large offset.
    std::vector<double> mean_c(static_cast<std::size_t>(N * C));
    for (index_t b = 0; b < N; ++b)
      for (index_t c = 0; c < C; ++c)
        mean_c[static_cast<std::size_t>(b * C + c)] = mean[static_cast<std::size_t>(b * G + c / cg)];
    channel_sums(
        [&](index_t b, index_t p, double* acc) {
          const float* row = xi + (b * P + p) * C;
          const double* mc = mean_c.data() + b * C;
          for (index_t c = 0; c < C; ++c) {
            const double d = row[c] - mc[c];
            acc[c] += d * d;
          }
        },
        s2);
    if (n.saved.empty()) n.saved.push_back(n.allocate({N, G, 2}, false));
    float* stats = n.saved[0].data();  // mean, rstd
    for (index_t b = 0; b < N; ++b)
      for (index_t g = 0; g < G; ++g) {
        double v = 0;
        for (index_t c = g * cg; c < (g + 1) * cg; ++c) v += s2[static_cast<std::size_t>(b * C + c)];
        v /= double(P * cg);
        stats[(b * G + g) * 2] = static_cast<float>(mean[static_cast<std::size_t>(b * G + g)]);
        stats[(b * G + g) * 2 + 1] = static_cast<float>(1.0 / std::sqrt(v + double(eps)));
      }
    const float* w = affine ? n.in(1).data() : nullptr;
    const float* bb = has_bias ? n.in(affine ? 2 : 1).data() : nullptr;
    // Per channel: y = (x − μ)·(rstd·w) + b.
    std::vector<float> mu_c(static_cast<std::size_t>(N * C)), scale_c(static_cast<std::size_t>(N * C)),
        shift_c(static_cast<std::size_t>(N * C));
    for (index_t b = 0; b < N; ++b)
      for (index_t c = 0; c < C; ++c) {
        const std::size_t i = static_cast<std::size_t>(b * C + c);
        mu_c[i] = stats[(b * G + c / cg) * 2];
        scale_c[i] = stats[(b * G + c / cg) * 2 + 1] * (w ? w[c] : 1.0f);
        shift_c[i] = bb ? bb[c] : 0.0f;
      }
    detail::for_chunks(
        N * P,
        [&](index_t lo, index_t hi) {
          for (index_t q = lo; q < hi; ++q) {
            const index_t b = q / P;
            const float* row = xi + q * C;
            float* out = y + q * C;
            const float* mu = mu_c.data() + b * C;
            const float* sc = scale_c.data() + b * C;
            const float* sh = shift_c.data() + b * C;
            for (index_t c = 0; c < C; ++c) out[c] = (row[c] - mu[c]) * sc[c] + sh[c];
          }
        },
        std::max<index_t>(1, 16384 / std::max<index_t>(C, 1)));
  };
  auto bwd = [=](node& n) {
    const float* xi = n.in(0).data();
    const float* g = n.grad.data();
    const float* stats = n.saved[0].data();
    const float* w = affine ? n.in(1).data() : nullptr;
    std::vector<float> mu_c(static_cast<std::size_t>(N * C)), rs_c(static_cast<std::size_t>(N * C));
    for (index_t b = 0; b < N; ++b)
      for (index_t c = 0; c < C; ++c) {
        mu_c[static_cast<std::size_t>(b * C + c)] = stats[(b * G + c / cg) * 2];
        rs_c[static_cast<std::size_t>(b * C + c)] = stats[(b * G + c / cg) * 2 + 1];
      }
    // Per-channel sums of dy and dy·x̂ (per sample), for the parameter and input gradients.
    std::vector<double> sg, sgx;
    channel_sums(
        [&](index_t b, index_t p, double* acc) {
          const float* gr = g + (b * P + p) * C;
          for (index_t c = 0; c < C; ++c) acc[c] += gr[c];
        },
        sg);
    channel_sums(
        [&](index_t b, index_t p, double* acc) {
          const float* gr = g + (b * P + p) * C;
          const float* row = xi + (b * P + p) * C;
          const float* mu = mu_c.data() + b * C;
          const float* rs = rs_c.data() + b * C;
          for (index_t c = 0; c < C; ++c) acc[c] += double(gr[c]) * double((row[c] - mu[c]) * rs[c]);
        },
        sgx);
    if (affine && n.needs_grad(1)) {
      float* gw = n.input_grad(1).data();
      for (index_t c = 0; c < C; ++c) {
        double s = 0;
        for (index_t b = 0; b < N; ++b) s += sgx[static_cast<std::size_t>(b * C + c)];
        gw[c] += static_cast<float>(s);
      }
    }
    if (has_bias && n.needs_grad(affine ? 2 : 1)) {
      float* gb = n.input_grad(affine ? 2 : 1).data();
      for (index_t c = 0; c < C; ++c) {
        double s = 0;
        for (index_t b = 0; b < N; ++b) s += sg[static_cast<std::size_t>(b * C + c)];
        gb[c] += static_cast<float>(s);
      }
    }
    if (!n.needs_grad(0)) return;
    // dx = rstd·(dx̂ − mean(dx̂) − x̂·mean(dx̂·x̂)) with dx̂ = dy·w, means over the group.
    std::vector<float> m1(static_cast<std::size_t>(N * G)), m2(static_cast<std::size_t>(N * G));
    for (index_t b = 0; b < N; ++b)
      for (index_t gr = 0; gr < G; ++gr) {
        double a = 0, c2 = 0;
        for (index_t c = gr * cg; c < (gr + 1) * cg; ++c) {
          const double wc = w ? w[c] : 1.0;
          a += wc * sg[static_cast<std::size_t>(b * C + c)];
          c2 += wc * sgx[static_cast<std::size_t>(b * C + c)];
        }
        m1[static_cast<std::size_t>(b * G + gr)] = static_cast<float>(a / double(P * cg));
        m2[static_cast<std::size_t>(b * G + gr)] = static_cast<float>(c2 / double(P * cg));
      }
    float* gx = n.input_grad(0).data();
    std::vector<float> m1_c(static_cast<std::size_t>(N * C)), m2_c(static_cast<std::size_t>(N * C)),
        w_c(static_cast<std::size_t>(C));
    for (index_t b = 0; b < N; ++b)
      for (index_t c = 0; c < C; ++c) {
        m1_c[static_cast<std::size_t>(b * C + c)] = m1[static_cast<std::size_t>(b * G + c / cg)];
        m2_c[static_cast<std::size_t>(b * C + c)] = m2[static_cast<std::size_t>(b * G + c / cg)];
      }
    for (index_t c = 0; c < C; ++c) w_c[static_cast<std::size_t>(c)] = w ? w[c] : 1.0f;
    detail::for_chunks(
        N * P,
        [&](index_t lo, index_t hi) {
          for (index_t q = lo; q < hi; ++q) {
            const index_t b = q / P;
            const float* row = xi + q * C;
            const float* gr = g + q * C;
            float* out = gx + q * C;
            const float *mu = mu_c.data() + b * C, *rs = rs_c.data() + b * C;
            const float *a1 = m1_c.data() + b * C, *a2 = m2_c.data() + b * C;
            for (index_t c = 0; c < C; ++c) {
              const float xh = (row[c] - mu[c]) * rs[c];
              out[c] += rs[c] * (gr[c] * w_c[static_cast<std::size_t>(c)] - a1[c] - xh * a2[c]);
            }
          }
        },
        std::max<index_t>(1, 16384 / std::max<index_t>(C, 1)));
  };
  std::vector<var> inputs = {x};
  if (affine) inputs.push_back(weight);
  if (has_bias) inputs.push_back(bias);
  return x.owner().record("group_norm", std::move(inputs), x.shape(), fwd, bwd);
}

/// Layer normalisation over the last dimension; weight/bias [C] may be undefined.
inline var layer_norm(const var& x, const var& weight = var(), const var& bias = var(), float eps = 1e-5f) {
  if (x.rank() < 1) throw error("expects [..., C]", "nn::layer_norm");
  const index_t C = x.dim(-1), R = x.numel() / std::max<index_t>(C, 1);
  if ((weight.defined() && weight.numel() != C) || (bias.defined() && bias.numel() != C))
    throw error("weight and bias need " + std::to_string(C) + " values", "nn::layer_norm");
  const bool affine = weight.defined(), has_bias = bias.defined();
  const index_t grain = std::max<index_t>(1, 16384 / std::max<index_t>(C, 1));
  auto fwd = [=](node& n) {
    const float* xi = n.in(0).data();
    float* y = n.value.data();
    if (n.saved.empty()) n.saved.push_back(n.allocate({R, 2}, false));
    float* stats = n.saved[0].data();
    const float* w = affine ? n.in(1).data() : nullptr;
    const float* bb = has_bias ? n.in(affine ? 2 : 1).data() : nullptr;
    detail::for_chunks(
        R,
        [&](index_t lo, index_t hi) {
          for (index_t r = lo; r < hi; ++r) {
            const float* row = xi + r * C;
            double s = 0;
            for (index_t c = 0; c < C; ++c) s += row[c];
            const double mu = s / double(C);
            double v = 0;
            for (index_t c = 0; c < C; ++c) v += (row[c] - mu) * (row[c] - mu);
            const float rs = static_cast<float>(1.0 / std::sqrt(v / double(C) + double(eps)));
            const float m = static_cast<float>(mu);
            stats[2 * r] = m;
            stats[2 * r + 1] = rs;
            for (index_t c = 0; c < C; ++c) {
              float o = (row[c] - m) * rs;
              if (w) o *= w[c];
              if (bb) o += bb[c];
              y[r * C + c] = o;
            }
          }
        },
        grain);
  };
  auto bwd = [=](node& n) {
    const float* xi = n.in(0).data();
    const float* g = n.grad.data();
    const float* stats = n.saved[0].data();
    const float* w = affine ? n.in(1).data() : nullptr;
    const int bias_index = affine ? 2 : 1;
    if ((affine && n.needs_grad(1)) || (has_bias && n.needs_grad(bias_index))) {
      // Column sums over rows in fixed chunks of 256 rows, combined in order.
      const index_t chunk = 256, chunks = (R + chunk - 1) / chunk;
      std::vector<double> part(static_cast<std::size_t>(chunks * 2 * C), 0.0);
      parallel_for(0, static_cast<std::size_t>(chunks), [&](std::size_t k) {
        double* pw = part.data() + k * 2 * static_cast<std::size_t>(C);
        double* pb = pw + C;
        const index_t r1 = std::min(R, (static_cast<index_t>(k) + 1) * chunk);
        for (index_t r = static_cast<index_t>(k) * chunk; r < r1; ++r)
          for (index_t c = 0; c < C; ++c) {
            const float xh = (xi[r * C + c] - stats[2 * r]) * stats[2 * r + 1];
            pw[c] += double(g[r * C + c]) * xh;
            pb[c] += g[r * C + c];
          }
      });
      std::vector<double> sw(static_cast<std::size_t>(C), 0.0), sb(static_cast<std::size_t>(C), 0.0);
      for (index_t k = 0; k < chunks; ++k)
        for (index_t c = 0; c < C; ++c) {
          sw[static_cast<std::size_t>(c)] += part[static_cast<std::size_t>(k * 2 * C + c)];
          sb[static_cast<std::size_t>(c)] += part[static_cast<std::size_t>(k * 2 * C + C + c)];
        }
      if (affine && n.needs_grad(1)) {
        float* gw = n.input_grad(1).data();
        for (index_t c = 0; c < C; ++c) gw[c] += static_cast<float>(sw[static_cast<std::size_t>(c)]);
      }
      if (has_bias && n.needs_grad(bias_index)) {
        float* gb = n.input_grad(bias_index).data();
        for (index_t c = 0; c < C; ++c) gb[c] += static_cast<float>(sb[static_cast<std::size_t>(c)]);
      }
    }
    if (!n.needs_grad(0)) return;
    float* gx = n.input_grad(0).data();
    detail::for_chunks(
        R,
        [&](index_t lo, index_t hi) {
          for (index_t r = lo; r < hi; ++r) {
            const float m = stats[2 * r], rs = stats[2 * r + 1];
            double a = 0, b2 = 0;
            for (index_t c = 0; c < C; ++c) {
              const double d = double(g[r * C + c]) * (w ? w[c] : 1.0f);
              a += d;
              b2 += d * double((xi[r * C + c] - m) * rs);
            }
            const float ma = static_cast<float>(a / double(C)), mb = static_cast<float>(b2 / double(C));
            for (index_t c = 0; c < C; ++c) {
              const float d = g[r * C + c] * (w ? w[c] : 1.0f);
              gx[r * C + c] += rs * (d - ma - (xi[r * C + c] - m) * rs * mb);
            }
          }
        },
        grain);
  };
  std::vector<var> inputs = {x};
  if (affine) inputs.push_back(weight);
  if (has_bias) inputs.push_back(bias);
  return x.owner().record("layer_norm", std::move(inputs), x.shape(), fwd, bwd);
}

}  // namespace nn
}  // namespace geomhair
