#pragma once
/// \file prior_train.hpp
/// Training the hair prior (hair_prior.hpp) on streamed latent hair maps (prior_data.hpp).
///
/// Maps are slow to make (a hairstyle of S² strands each), so each is used about `reuse` times:
/// step t makes maps [t·k, (t+1)·k) of the seed's stream (k = ⌈B/reuse⌉) and draws its B maps
/// from the last `pool` made (a window; draws from the stream rng::stream(seed, t)). The EDM
/// noise, σ and the condition dropout of step t come from their own stream of (seed, t). So the
/// run is a function of (seed, steps, settings) only: a resumed run (parameters, Adam moments,
/// step and normalisation from the checkpoint; the window's maps remade) takes exactly the steps
/// an uninterrupted one takes.
///
/// Before step 0, the per-channel normalisation is measured on `stat_maps` maps of a separate
/// stream. Loss: EDM's (edm_training_loss.hpp) with HAAR's training density (cosine-interpolated)
/// and soft-min-SNR weighting. Learning rate: linear warm-up, then cosine decay to 2 % of the peak.
///
/// Validation (`prior_validation`): on held-out maps (a stream no training seed reaches), the
/// relative denoising error mean((D(x0 + σε, σ, a) − x0)²)/σd² at fixed σ, conditional on each
/// map's attributes; 1 is what always answering the mean would score at large σ.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "../core/error.hpp"
#include "../core/math.hpp"
#include "../core/parallel.hpp"
#include "../core/random.hpp"
#include "../nn/optim.hpp"
#include "flat_adam.hpp"
#include "hair_prior.hpp"
#include "prior_data.hpp"
#include "training_checkpoint.hpp"

namespace geomhair {

struct prior_train_params {
  std::int64_t steps = 3000;
  int batch = 8;
  int reuse = 4;       ///< uses per map (on average)
  int pool = 64;       ///< window of maps drawn from
  int stat_maps = 32;  ///< maps for the normalisation
  double lr = 1e-3;
  int warmup = 200;
  double cond_dropout = 0.1;
  std::uint64_t seed = 1;
  hair_prior_config config;
};

struct prior_train_state {
  hair_prior prior;
  std::vector<float> theta;  ///< the prior's parameters, flat (what Adam updates)
  adam_state adam;
  std::int64_t step = 0;
};

inline double prior_learning_rate(const prior_train_params& p, std::int64_t step) {
  return nn::warmup_cosine_lr(p.lr, step, p.steps, double(std::max(1, p.warmup)));
}

inline edm_training_params prior_edm_params(const hair_prior_config& cfg) {
  edm_training_params e;
  e.density = cosine_interpolated_density(32, 32, 32, cfg.sigma_data, 1e-3, 1e3);
  e.weighting = loss_weighting::soft_min_snr;
  e.sigma_data = cfg.sigma_data;
  return e;
}

/// Maps by index, made on demand and kept while they are in the window.
class prior_map_cache {
 public:
  const prior_map& get(const strand_codec& codec, std::uint64_t seed, std::uint64_t index, int size) {
    auto it = maps_.find(index);
    if (it == maps_.end()) it = maps_.emplace(index, make_prior_map(codec, seed, index, size)).first;
    return it->second;
  }
  void forget_below(std::uint64_t index) { maps_.erase(maps_.begin(), maps_.lower_bound(index)); }

 private:
  std::map<std::uint64_t, prior_map> maps_;
};

/// Per-channel mean and standard deviation of the codec's latents over `n` statistics maps.
inline void measure_prior_normalisation(const strand_codec& codec, const prior_train_params& p,
                                        std::vector<float>& mean, std::vector<float>& stddev) {
  const int C = codec.latent_size();
  std::vector<double> s(std::size_t(C), 0.0), q(std::size_t(C), 0.0);
  double n = 0;
  for (int i = 0; i < std::max(1, p.stat_maps); ++i) {
    const prior_map m = make_prior_map(codec, p.seed ^ 0x5747415453ULL, std::uint64_t(i), p.config.size);
    for (std::size_t k = 0; k < m.values.size(); ++k) {
      const double v = m.values[k];
      s[k % std::size_t(C)] += v;
      q[k % std::size_t(C)] += v * v;
    }
    n += double(m.values.size() / std::size_t(C));
  }
  mean.resize(std::size_t(C));
  stddev.resize(std::size_t(C));
  for (int c = 0; c < C; ++c) {
    const double mu = s[std::size_t(c)] / n;
    mean[std::size_t(c)] = float(mu);
    stddev[std::size_t(c)] = float(std::sqrt(std::max(1e-12, q[std::size_t(c)] / n - mu * mu)));
  }
}

/// A fresh state: the prior initialised from the seed, the normalisation measured.
inline prior_train_state start_prior_training(const strand_codec& codec, const prior_train_params& p) {
  prior_train_state s;
  hair_prior_config cfg = p.config;
  cfg.channels = codec.latent_size();
  s.prior = hair_prior(cfg, p.seed);
  s.prior.codec_name = codec.name();
  s.prior.codec_check = codec_check_string(codec);
  measure_prior_normalisation(codec, p, s.prior.channel_mean(), s.prior.channel_std());
  s.prior.get_parameters(s.theta);
  return s;
}

/// The map indices of step t's batch (see the file comment).
inline std::vector<std::uint64_t> prior_batch_indices(const prior_train_params& p, std::int64_t step) {
  const std::uint64_t k = std::uint64_t(std::max(1, (p.batch + std::max(1, p.reuse) - 1) / std::max(1, p.reuse)));
  const std::uint64_t hi = (std::uint64_t(step) + 1) * k;
  const std::uint64_t lo = hi > std::uint64_t(std::max(1, p.pool)) ? hi - std::uint64_t(std::max(1, p.pool)) : 0;
  rng r = rng::stream(p.seed ^ 0x706f6f6cULL, std::uint64_t(step));
  std::vector<std::uint64_t> out(std::size_t(p.batch));
  // The maps made at this step are always used once; the rest of the batch is drawn.
  for (std::size_t b = 0; b < out.size(); ++b) out[b] = b < k ? hi - k + b : lo + r.below(hi - lo);
  return out;
}

struct prior_step_report {
  double loss = 0;
};

/// One training step (the cache keeps maps between steps; any cache gives the same result).
inline prior_step_report prior_train_step(prior_train_state& s, const prior_train_params& p, const strand_codec& codec,
                                          prior_map_cache& cache) {
  const hair_prior_config& cfg = s.prior.config();
  const std::vector<std::uint64_t> idx = prior_batch_indices(p, s.step);
  const Eigen::Index F = Eigen::Index(s.prior.features()), E = hair_attribute_count + 1;
  diffusion_batch<float> x0(Eigen::Index(idx.size()), F), cond(Eigen::Index(idx.size()), E);
  rng r = rng::stream(p.seed ^ 0x65646d6eULL, std::uint64_t(s.step));
  for (std::size_t b = 0; b < idx.size(); ++b) {
    const prior_map& m = cache.get(codec, p.seed, idx[b], cfg.size);
    std::copy(m.values.begin(), m.values.end(), x0.row(Eigen::Index(b)).data());
    s.prior.normalise(x0.row(Eigen::Index(b)).data(), std::size_t(cfg.size) * std::size_t(cfg.size));
    const bool drop = r.uniform() < p.cond_dropout;
    for (int k = 0; k < hair_attribute_count; ++k)
      cond(Eigen::Index(b), k) = drop ? 0.0f : m.attributes[std::size_t(k)];
    cond(Eigen::Index(b), hair_attribute_count) = drop ? 0.0f : 1.0f;
  }
  const std::uint64_t k = std::uint64_t(std::max(1, (p.batch + std::max(1, p.reuse) - 1) / std::max(1, p.reuse)));
  const std::uint64_t hi = (std::uint64_t(s.step) + 1) * k;
  if (hi > std::uint64_t(p.pool)) cache.forget_below(hi - std::uint64_t(p.pool));
  s.prior.set_parameters(s.theta);
  s.prior.store().zero_grad();
  prior_step_report rep;
  rep.loss = nn_edm_training_step(s.prior.network(), x0, r, prior_edm_params(cfg), cond);
  std::vector<float> g;
  s.prior.get_gradients(g);
  adam_step(s.theta, g, s.adam, prior_learning_rate(p, s.step));
  s.prior.set_parameters(s.theta);
  ++s.step;
  return rep;
}

/// The training settings as metadata (checked on resume).
inline std::vector<std::pair<std::string, std::string>> prior_train_metadata(const prior_train_params& p) {
  char buf[64];
  auto num = [&](double v) {
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return std::string(buf);
  };
  return {{"train_steps", std::to_string(p.steps)},
          {"train_batch", std::to_string(p.batch)},
          {"train_reuse", std::to_string(p.reuse)},
          {"train_pool", std::to_string(p.pool)},
          {"train_stat_maps", std::to_string(p.stat_maps)},
          {"train_lr", num(p.lr)},
          {"train_warmup", std::to_string(p.warmup)},
          {"train_cond_dropout", num(p.cond_dropout)},
          {"train_seed", std::to_string(p.seed)}};
}

inline std::string prior_checkpoint_bytes(const prior_train_state& s, const prior_train_params& p) {
  auto tensors = s.prior.tensors();
  auto meta = s.prior.metadata();
  for (const auto& kv : prior_train_metadata(p)) meta.push_back(kv);
  add_training_state(tensors, meta, s.adam, s.theta.size(), s.step);
  return nn::safetensors_bytes(tensors, meta);
}

/// Restores a checkpoint written with the same settings and codec (else one-line error naming `source`).
inline prior_train_state load_prior_checkpoint(std::string_view bytes, const prior_train_params& p,
                                               const strand_codec& codec, const std::string& source) {
  nn::safetensors_content content = nn::parse_safetensors(bytes, source);
  check_training_settings(content, prior_train_metadata(p), source);
  const training_state t = take_training_state(content, p.steps, source);
  prior_train_state out;
  out.prior = hair_prior_from_content(content, source);
  check_prior_codec(out.prior, codec, source);
  const hair_prior_config& c = out.prior.config();
  if (c.size != p.config.size || c.widths != p.config.widths || c.res_blocks != p.config.res_blocks ||
      c.norm_groups != p.config.norm_groups || c.attention != p.config.attention)
    throw error("checkpoint has another architecture than this run", source);
  out.prior.get_parameters(out.theta);
  check_adam_size(t.adam, out.theta.size(), source);
  out.adam = t.adam;
  out.step = t.step;
  return out;
}

/// Held-out validation (see the file comment): the relative denoising error at each σ.
inline std::vector<double> prior_validation(const hair_prior& prior, const strand_codec& codec, int maps,
                                            const std::vector<double>& sigmas) {
  const hair_prior_config& cfg = prior.config();
  const Eigen::Index F = Eigen::Index(prior.features()), E = hair_attribute_count + 1;
  diffusion_batch<float> x0(maps, F), cond(maps, E);
  for (int i = 0; i < maps; ++i) {
    const prior_map m = make_prior_map(codec, 0x7a11da7eULL, std::uint64_t(i), cfg.size);
    std::copy(m.values.begin(), m.values.end(), x0.row(i).data());
    prior.normalise(x0.row(i).data(), std::size_t(cfg.size) * std::size_t(cfg.size));
    for (int k = 0; k < hair_attribute_count; ++k) cond(i, k) = m.attributes[std::size_t(k)];
    cond(i, hair_attribute_count) = 1.0f;
  }
  const denoiser_function<float> D = prior.denoiser().denoise;
  std::vector<double> out;
  for (std::size_t j = 0; j < sigmas.size(); ++j) {
    rng r = rng::stream(0x7a11da7eULL, j);
    diffusion_batch<float> xn(maps, F);
    for (Eigen::Index i = 0; i < xn.size(); ++i) xn.data()[i] = x0.data()[i] + float(sigmas[j] * r.normal());
    double err = 0;
    for (int i = 0; i < maps; ++i) {  // one map at a time (memory)
      const diffusion_vector<float> sg = diffusion_vector<float>::Constant(1, float(sigmas[j]));
      const diffusion_batch<float> d = D(xn.row(i), sg, cond.row(i));
      err += double((d - x0.row(i)).squaredNorm());
    }
    out.push_back(err / double(xn.size()) / (cfg.sigma_data * cfg.sigma_data));
  }
  return out;
}

}  // namespace geomhair
