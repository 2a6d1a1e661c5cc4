#pragma once
/// \file codec_train.hpp
/// Training the learned strand codec (learned_codec.hpp) on streamed procedural strands
/// (strand_families.hpp), and measuring a codec's reconstruction error.
///
/// Step t trains on training strands [t·B, (t+1)·B) of the seed's stream with VAE noise from
/// the same seed, so the run is a function of (seed, steps, settings) only: a run resumed from a
/// checkpoint (parameters, Adam moments, step) takes exactly the steps an uninterrupted one takes.
/// Loss per batch (lengths in mm):
///   mean over points |p̂ − p|² + w_seg · mean over segments |ŝ − s|² + β · KL(q(z|x) ‖ N(0, I)),
/// with the KL summed over latent components and averaged over strands. Learning rate: linear
/// warm-up for 200 steps, then cosine decay to 2 % of the peak.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "../core/error.hpp"
#include "../core/math.hpp"
#include "../core/parallel.hpp"
#include "../core/random.hpp"
#include "../nn/optim.hpp"
#include "../strands/resample_strands.hpp"
#include "../strands/strand_families.hpp"
#include "../strands/strand_frames.hpp"
#include "../strands/strand_set.hpp"
#include "flat_adam.hpp"
#include "learned_codec.hpp"
#include "pca_codec_io.hpp"
#include "training_checkpoint.hpp"

namespace geomhair {

struct codec_train_params {
  std::int64_t steps = 12000;
  int batch = 512;
  double lr = 1e-3;
  double kl_weight = 3e-4;
  double segment_weight = 30;
  std::uint64_t seed = 1;
  bool pca_init = false;  ///< start at the PCA codec v0's solution (init_codec_from_pca)
  learned_codec_config config;
};

struct codec_train_state {
  learned_strand_codec codec;
  adam_state adam;
  std::int64_t step = 0;  ///< steps taken
};

struct codec_step_report {
  double loss = 0;
  double mean_mm = 0;  ///< mean point distance on the batch (with the VAE's noise)
  double kl = 0;
};

inline double codec_learning_rate(const codec_train_params& p, std::int64_t step) {
  return nn::warmup_cosine_lr(p.lr, step, p.steps, double(200));
}

/// Starts a codec at a PCA codec's solution: the decoder's and encoder's linear skip maps are
/// the PCA basis and its least-squares encoder (in segment space), the MLPs' last layers are
/// zero (so the MLPs start as no-ops and learn a non-linear correction), the log-variance
/// starts at `logvar0`. The latents then start with the PCA codec's (unit-variance) scale.
inline void init_codec_from_pca(learned_strand_codec& codec, const pca_strand_codec& pca, float logvar0 = -8.0f) {
  const int L = codec.points_per_strand(), C = codec.latent_size(), S = 3 * (L - 1);
  if (pca.points_per_strand() != L || pca.latent_size() != C)
    throw error("PCA codec of another shape", "init_codec_from_pca");
  const double s = codec.config().offset_scale;
  const Eigen::MatrixXd B = pca.basis().cast<double>();  // 3L by C
  const Eigen::VectorXd mean = pca.mean().cast<double>();
  const Eigen::MatrixXd E = (B.transpose() * B).ldlt().solve(B.transpose());  // C by 3L
  float* theta = codec.parameters().data();
  const codec_mlp& dec = codec.decoder_net();
  const codec_mlp& enc = codec.encoder_net();
  float* td = theta + codec.encoder_parameter_count();
  {
    const int l = dec.layers() - 1, in = dec.dims()[std::size_t(l)];
    std::fill(td + dec.weight_offset(l), td + dec.weight_offset(l) + std::size_t(in) * std::size_t(S), 0.0f);
    float* b = td + dec.bias_offset(l);
    float* w = td + dec.skip_offset();  // S by C
    for (int i = 0; i < S; ++i) {
      b[i] = float((mean[i + 3] - mean[i]) / s);
      for (int k = 0; k < C; ++k)
        w[std::size_t(i) * std::size_t(C) + std::size_t(k)] = float((B(i + 3, k) - B(i, k)) / s);
    }
  }
  {
    const int l = enc.layers() - 1, in = enc.dims()[std::size_t(l)];
    std::fill(theta + enc.weight_offset(l), theta + enc.weight_offset(l) + std::size_t(in) * std::size_t(2 * C), 0.0f);
    float* b = theta + enc.bias_offset(l);
    float* w = theta + enc.skip_offset();  // 2C by S
    const Eigen::VectorXd Em = E * mean;
    for (int k = 0; k < C; ++k) {
      b[k] = float(-Em[k]);
      b[C + k] = logvar0;
      // z_k = Σ_p E(k, p) X_p − E·mean, X_{3j+c} = s Σ_{m<=j} u_{3(m−1)+c}: the coefficient of
      // u_i (i = 3(m−1)+c) is s Σ_{j>=m} E(k, 3j+c), a reverse cumulative sum.
      double acc[3] = {0, 0, 0};
      for (int j = L - 1; j >= 1; --j)
        for (int c = 0; c < 3; ++c) {
          acc[c] += E(k, 3 * j + c);
          w[std::size_t(k) * std::size_t(S) + std::size_t(3 * (j - 1) + c)] = float(s * acc[c]);
        }
      for (int i = 0; i < S; ++i) w[std::size_t(C + k) * std::size_t(S) + std::size_t(i)] = 0.0f;
    }
  }
}

/// A fresh state: the codec initialised from the seed, its linear part from `pca` when
/// p.pca_init (the PCA codec v0, default_pca_codec() of pca_codec_v0.hpp).
inline codec_train_state start_codec_training(const codec_train_params& p, const pca_strand_codec* pca = nullptr) {
  if (p.pca_init && !pca)
    throw error("the codec starts from a PCA codec (pca_init) but none was given", "codec training");
  codec_train_state s;
  s.codec = learned_strand_codec(p.config, "learned-v1");
  rng g = rng::stream(p.seed, 0xc0dec1417ULL);
  s.codec.init(g);
  if (p.pca_init) init_codec_from_pca(s.codec, *pca);
  return s;
}

/// Loss and parameter gradient (grad, resized and overwritten) on the local strands X (K by
/// 3L, metres) with VAE noise eps (K by C; all zero: the posterior mean).
inline codec_step_report codec_loss_and_gradient(const learned_strand_codec& codec, const codec_train_params& p,
                                                 const strand_rows& X, const strand_rows& eps,
                                                 std::vector<float>& grad) {
  const int K = int(X.rows()), L = codec.points_per_strand(), C = codec.latent_size(), S = 3 * (L - 1);
  if (X.cols() != 3 * L || eps.rows() != K || eps.cols() != C)
    throw error("batch has the wrong shape", "codec_loss_and_gradient");
  grad.assign(codec.parameters().size(), 0.0f);
  const float* theta = codec.parameters().data();
  float* genc = grad.data();
  float* gdec = grad.data() + codec.encoder_parameter_count();
  const float* tdec = theta + codec.encoder_parameter_count();
  std::vector<float> seg(std::size_t(K) * std::size_t(S));
  codec.points_to_segments(X.data(), K, seg.data());
  codec_mlp::cache ce, cd;
  codec.encoder_net().forward(theta, seg.data(), K, ce);
  const std::vector<float>& out = codec.encoder_net().output(ce);
  std::vector<float> z(std::size_t(K) * std::size_t(C)), sigma(z.size());
  double kl = 0;
  const double lv_lo = -20, lv_hi = 8;
  for (int r = 0; r < K; ++r)
    for (int k = 0; k < C; ++k) {
      const float mu = out[std::size_t(r) * std::size_t(2 * C) + std::size_t(k)];
      const float lv =
          float(std::clamp(double(out[std::size_t(r) * std::size_t(2 * C) + std::size_t(C + k)]), lv_lo, lv_hi));
      const float sg = std::exp(0.5f * lv);
      sigma[std::size_t(r) * std::size_t(C) + std::size_t(k)] = sg;
      z[std::size_t(r) * std::size_t(C) + std::size_t(k)] = mu + sg * eps(r, k);
      kl += 0.5 * (double(mu) * mu + double(sg) * sg - 1.0 - lv);
    }
  kl /= K;
  codec.decoder_net().forward(tdec, z.data(), K, cd);
  const std::vector<float>& y = codec.decoder_net().output(cd);
  std::vector<float> P(std::size_t(K) * std::size_t(3 * L));
  codec.segments_to_points(y.data(), K, P.data());
  // Point term (mm²) and its gradient w.r.t. the points.
  const double mm2 = 1e6;
  std::vector<float> dP(P.size());
  double point_sq = 0, point_dist = 0;
  const double wp = 2.0 * mm2 / double(K * L);
  for (int r = 0; r < K; ++r)
    for (int j = 0; j < L; ++j) {
      double d2 = 0;
      for (int c = 0; c < 3; ++c) {
        const std::size_t i = std::size_t(r) * std::size_t(3 * L) + std::size_t(3 * j + c);
        const double e = double(P[i]) - double(X(r, 3 * j + c));
        d2 += e * e;
        dP[i] = float(wp * e);
      }
      point_sq += d2;
      point_dist += std::sqrt(d2);
    }
  std::vector<float> dy(std::size_t(K) * std::size_t(S));
  codec.points_grad_to_segments(dP.data(), K, dy.data());
  // Segment term: values are in units of offset_scale.
  const double s_mm = double(codec.config().offset_scale) * 1000.0;
  const double ws = p.segment_weight * 2.0 * s_mm * s_mm / double(K * (L - 1));
  double seg_sq = 0;
  for (std::size_t i = 0; i < dy.size(); ++i) {
    const double e = double(y[i]) - double(seg[i]);
    seg_sq += e * e * s_mm * s_mm;
    dy[i] += float(ws * e);
  }
  std::vector<float> dz;
  codec.decoder_net().backward(tdec, cd, dy.data(), &dz, gdec);
  // Through the reparameterisation and the KL term.
  std::vector<float> dout(std::size_t(K) * std::size_t(2 * C));
  const double b = p.kl_weight / K;
  for (int r = 0; r < K; ++r)
    for (int k = 0; k < C; ++k) {
      const std::size_t i = std::size_t(r) * std::size_t(C) + std::size_t(k);
      const float mu = out[std::size_t(r) * std::size_t(2 * C) + std::size_t(k)];
      const double lv_raw = out[std::size_t(r) * std::size_t(2 * C) + std::size_t(C + k)];
      const double sg = sigma[i];
      dout[std::size_t(r) * std::size_t(2 * C) + std::size_t(k)] = float(dz[i] + b * mu);
      const bool inside = lv_raw > lv_lo && lv_raw < lv_hi;
      dout[std::size_t(r) * std::size_t(2 * C) + std::size_t(C + k)] =
          inside ? float(dz[i] * eps(r, k) * 0.5 * sg + b * 0.5 * (sg * sg - 1.0)) : 0.0f;
    }
  codec.encoder_net().backward(theta, ce, dout.data(), nullptr, genc);
  codec_step_report rep;
  rep.kl = kl;
  rep.loss = point_sq * mm2 / double(K * L) + p.segment_weight * seg_sq / double(K * (L - 1)) + p.kl_weight * kl;
  rep.mean_mm = point_dist * 1000.0 / double(K * L);
  return rep;
}

/// The batch and noise of step t (see the file comment).
inline void codec_training_batch(const codec_train_params& p, std::int64_t step, strand_rows& X, strand_rows& eps) {
  const int L = p.config.points_per_strand, C = p.config.latent;
  training_strands(p.seed, std::uint64_t(step) * std::uint64_t(p.batch), p.batch, L, X);
  eps.resize(p.batch, C);
  rng g = rng::stream(p.seed ^ 0x9015e5ULL, std::uint64_t(step));
  for (int r = 0; r < p.batch; ++r)
    for (int k = 0; k < C; ++k) eps(r, k) = float(g.normal());
}

/// One training step.
inline codec_step_report codec_train_step(codec_train_state& s, const codec_train_params& p) {
  strand_rows X, eps;
  codec_training_batch(p, s.step, X, eps);
  std::vector<float> grad;
  const codec_step_report rep = codec_loss_and_gradient(s.codec, p, X, eps, grad);
  adam_step(s.codec.parameters(), grad, s.adam, codec_learning_rate(p, s.step));
  ++s.step;
  return rep;
}

/// The training settings as metadata (checked on resume).
inline std::vector<std::pair<std::string, std::string>> codec_train_metadata(const codec_train_params& p) {
  char buf[64];
  auto num = [&](double v) {
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return std::string(buf);
  };
  return {{"train_steps", std::to_string(p.steps)},
          {"train_batch", std::to_string(p.batch)},
          {"train_lr", num(p.lr)},
          {"train_kl_weight", num(p.kl_weight)},
          {"train_segment_weight", num(p.segment_weight)},
          {"train_seed", std::to_string(p.seed)},
          {"train_init", p.pca_init ? "pca-v0" : "random"}};
}

/// A checkpoint: the codec, Adam's moments and step count, the settings.
inline std::string codec_checkpoint_bytes(const codec_train_state& s, const codec_train_params& p) {
  auto tensors = learned_codec_tensors(s.codec, s.codec.parameters());
  auto meta = learned_codec_metadata(s.codec);
  for (const auto& kv : codec_train_metadata(p)) meta.push_back(kv);
  add_training_state(tensors, meta, s.adam, s.codec.parameters().size(), s.step);
  return nn::safetensors_bytes(tensors, meta);
}

/// Restores a checkpoint written with the same settings (else one-line error naming `source`).
inline codec_train_state load_codec_checkpoint(std::string_view bytes, const codec_train_params& p,
                                               const std::string& source) {
  nn::safetensors_content content = nn::parse_safetensors(bytes, source);
  check_training_settings(content, codec_train_metadata(p), source);
  const training_state t = take_training_state(content, p.steps, source);
  codec_train_state out;
  out.codec = learned_codec_from_content(content, source);
  check_adam_size(t.adam, out.codec.parameters().size(), source);
  out.adam = t.adam;
  out.step = t.step;
  return out;
}

/// Reconstruction error of a codec on local strands (encode then decode).
struct codec_error {
  std::size_t strands = 0;
  double mean_mm = 0, median_mm = 0, p90_mm = 0, max_mm = 0;  ///< over all non-root points
  double median_angle_deg = 0;  ///< angle between true and decoded segment directions, median over segments
};

/// Encodes and decodes X (K by 3L, in units where mm_per_unit mm is one unit) and measures the
/// point distances (roots excluded: both are at the origin) and segment angles.
inline codec_error measure_codec(const strand_codec& codec, const strand_rows& X, double mm_per_unit = 1000.0) {
  const int L = codec.points_per_strand();
  if (X.cols() != 3 * L) throw error("strands have the wrong width", "measure_codec");
  strand_rows Z, Y;
  codec.encode(X, Z);
  codec.decode(Z, Y);
  const std::size_t K = std::size_t(X.rows());
  std::vector<float> dist, ang;
  dist.reserve(K * std::size_t(L - 1));
  ang.reserve(K * std::size_t(L - 1));
  double sum = 0;
  for (std::size_t r = 0; r < K; ++r)
    for (int j = 1; j < L; ++j) {
      Eigen::Vector3d a, b, da, db;
      for (int c = 0; c < 3; ++c) {
        a[c] = X(Eigen::Index(r), 3 * j + c);
        b[c] = Y(Eigen::Index(r), 3 * j + c);
        da[c] = a[c] - X(Eigen::Index(r), 3 * (j - 1) + c);
        db[c] = b[c] - Y(Eigen::Index(r), 3 * (j - 1) + c);
      }
      const double d = (a - b).norm() * mm_per_unit;
      dist.push_back(float(d));
      sum += d;
      const double na = da.norm(), nb = db.norm();
      if (na > 0 && nb > 0) ang.push_back(float(std::acos(std::clamp(da.dot(db) / (na * nb), -1.0, 1.0)) * 180.0 / pi));
    }
  codec_error e;
  e.strands = K;
  if (dist.empty()) return e;
  auto quantile = [](std::vector<float>& v, double q) {
    const std::size_t i = std::min(v.size() - 1, std::size_t(q * double(v.size() - 1) + 0.5));
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(i), v.end());
    return double(v[i]);
  };
  e.mean_mm = sum / double(dist.size());
  e.max_mm = *std::max_element(dist.begin(), dist.end());
  e.median_mm = quantile(dist, 0.5);
  e.p90_mm = quantile(dist, 0.9);
  e.median_angle_deg = ang.empty() ? 0.0 : quantile(ang, 0.5);
  return e;
}

/// The frame of a strand from the strand alone (no scalp): normal = the direction of its first
/// segment, t = world +x made tangent (+y when +x is nearly along the normal).
inline root_frame strand_only_frame(const Eigen::Vector3d& root, const Eigen::Vector3d& second_point) {
  Eigen::Vector3d first = second_point - root;
  if (!(first.norm() > 0)) first = Eigen::Vector3d::UnitZ();
  return make_root_frame(root, first, Eigen::Vector3d::UnitX());
}

/// Codec rows (#S by 3L, metres, root frames) of strands: resampled to L points, in the given
/// frames (one per strand) or, when frames is null, in `strand_only_frame`s.
/// \param mm_per_unit  millimetres per unit of the strands' coordinates
inline strand_rows codec_rows_from_strands(const strand_set& strands, int L, double mm_per_unit,
                                           const std::vector<root_frame>* frames = nullptr) {
  for (std::size_t s = 0; s < strands.num_strands(); ++s)
    if (strands.counts[s] < 2)
      throw error("strand " + std::to_string(s) + " has fewer than 2 points", "codec_rows_from_strands");
  const strand_set set = resample_strands(strands, L);
  const std::size_t S = set.num_strands();
  std::vector<root_frame> own;
  if (!frames) {
    own.resize(S);
    for (std::size_t s = 0; s < S; ++s)
      own[s] = strand_only_frame(set.points.row(Eigen::Index(s) * L).transpose(),
                                 set.points.row(Eigen::Index(s) * L + 1).transpose());
    frames = &own;
  }
  if (frames->size() != S) throw error("one frame per strand is needed", "codec_rows_from_strands");
  const strand_set local = strands_to_local(set, *frames);
  const double to_m = mm_per_unit / 1000.0;
  strand_rows X(Eigen::Index(S), 3 * L);
  for (std::size_t s = 0; s < S; ++s)
    for (int j = 0; j < L; ++j)
      for (int c = 0; c < 3; ++c)
        X(Eigen::Index(s), 3 * j + c) = float(local.points(Eigen::Index(s) * L + j, c) * to_m);
  return X;
}

}  // namespace geomhair
