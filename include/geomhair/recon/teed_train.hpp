#pragma once
/// \file teed_train.hpp
/// Training TEED (nn/teed.hpp, image/teed_detector.hpp) on streamed head-light renders of
/// procedural hair labelled from their strands (teed_data.hpp).
///
/// Data: global view g = t·B + b of step t (batch B) is view g mod `views_per_scene` of scene
/// ⌊g / views_per_scene⌋ of the seed's stream, its camera drawn from rng::stream(seed, g). A
/// scene is made once and kept while its views are drawn (scene making dominates otherwise),
/// so the run is a function of (seed, steps, settings): a resumed run (parameters, Adam moments
/// and step from the checkpoint; the current scene remade) takes exactly the steps an
/// uninterrupted one takes.
///
/// Loss, as TEED's training (xavysp/TEED): the three side outputs get the class-balanced
/// binary cross-entropy of BDCN/DexiNed (positives weighted by the fraction of negatives,
/// negatives by 1.1 times the fraction of positives, over the batch) with weights 1.1, 0.7,
/// 1.1; the fused output gets CATS's loss: the same balanced cross-entropy, plus 0.01 times the
/// texture suppression term (−log(1 − mean 3×3 prediction) at pixels with no label within 4
/// pixels) plus 4 times the boundary tracing term (−log of the share of a label pixel's 9×9
/// prediction sum that falls on label pixels, against the non-label pixels within 4 pixels of
/// a label). Unlike upstream (per-image means for the sides, sums for the fused map), every
/// term is divided by the batch's pixel count, so that the four terms keep their weights at
/// any image size. Adam (torch's), linear warm-up then cosine decay to 2 % of the peak.
///
/// Validation (`teed_validation`): on views of held-out scenes (a stream no training seed
/// reaches), the mean fused loss and the best F1 over thresholds of the fused probability
/// against the labels with a 1-pixel tolerance (a prediction within the 3×3 neighbourhood of a
/// label pixel is a hit, and a label pixel with a prediction there is found).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "../core/math.hpp"
#include "../image/teed_detector.hpp"
#include "../nn/conv.hpp"
#include "../nn/ops.hpp"
#include "../nn/optim.hpp"
#include "../nn/safetensors.hpp"
#include "../nn/sampling.hpp"

#include "../core/error.hpp"
#include "../core/random.hpp"
#include "flat_adam.hpp"
#include "learned_codec.hpp"
#include "teed_data.hpp"
#include "training_checkpoint.hpp"

namespace geomhair {

struct teed_train_params {
  std::int64_t steps = 2000;
  int batch = 4;
  int views_per_scene = 48;
  double lr = 1e-3;
  int warmup = 50;
  std::uint64_t seed = 1;
  teed_data_params data;
};

struct teed_train_state {
  std::shared_ptr<teed_model> model = std::make_shared<teed_model>();
  std::vector<float> theta;
  adam_state adam;
  std::int64_t step = 0;
};

inline double teed_learning_rate(const teed_train_params& p, std::int64_t step) {
  return nn::warmup_cosine_lr(p.lr, step, p.steps, double(std::max(1, p.warmup)));
}

inline void teed_get_parameters(const teed_model& m, std::vector<float>& out) {
  out.clear();
  for (const nn::parameter* p : m.store.all())
    out.insert(out.end(), p->value.data(), p->value.data() + p->value.numel());
}
inline void teed_set_parameters(teed_model& m, const std::vector<float>& in) {
  std::size_t at = 0;
  for (nn::parameter* p : m.store.all()) {
    const std::size_t n = std::size_t(p->value.numel());
    if (at + n > in.size()) throw error("too few parameters", "teed_set_parameters");
    std::copy(in.begin() + std::ptrdiff_t(at), in.begin() + std::ptrdiff_t(at + n), p->value.data());
    at += n;
  }
  if (at != in.size()) throw error("too many parameters", "teed_set_parameters");
}
inline void teed_get_gradients(teed_model& m, std::vector<float>& out) {
  out.clear();
  for (nn::parameter* p : m.store.all()) {
    if (p->grad.defined() && p->grad.numel() == p->value.numel())
      out.insert(out.end(), p->grad.data(), p->grad.data() + p->grad.numel());
    else out.insert(out.end(), std::size_t(p->value.numel()), 0.0f);
  }
}

namespace detail {

/// Box sum over a (2r+1)² window, zero outside (on the tape).
inline nn::var box_sum(const nn::var& x, int r) {
  return nn::scale(nn::avg_pool2d(x, 2 * r + 1, 1, r), float((2 * r + 1) * (2 * r + 1)));
}

/// Box sum of a constant image [N, H, W, 1] (no tape).
inline std::vector<float> box_sum_values(const std::vector<float>& v, int N, int H, int W, int r) {
  std::vector<float> out(v.size(), 0.0f);
  for (int b = 0; b < N; ++b)
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        float s = 0;
        for (int dy = -r; dy <= r; ++dy)
          for (int dx = -r; dx <= r; ++dx) {
            const int yy = y + dy, xx = x + dx;
            if (yy >= 0 && xx >= 0 && yy < H && xx < W) s += v[(std::size_t(b) * H + yy) * W + xx];
          }
        out[(std::size_t(b) * H + y) * W + x] = s;
      }
  return out;
}

}  // namespace detail

/// The constant images a batch's loss needs, from labels [N, H, W] (0 or 1).
struct teed_loss_inputs {
  nn::tensor label, weight;   ///< y; the balanced cross-entropy's per-pixel weight
  nn::tensor near_not_label;  ///< non-label pixels within 4 of a label (tracing term)
  nn::tensor far_from_label;  ///< pixels with no label within 4 (texture term)
  double pixels = 0;
};

inline teed_loss_inputs teed_make_loss_inputs(const std::vector<float>& labels, int N, int H, int W) {
  teed_loss_inputs in;
  const nn::tensor_shape shape{N, H, W, 1};
  in.label = nn::tensor(shape, labels);
  double pos = 0;
  for (float v : labels) pos += v > 0;
  const double total = double(labels.size());
  const float wp = float((total - pos) / total), wn = float(1.1 * pos / total);
  std::vector<float> w(labels.size()), near(labels.size()), far(labels.size());
  const std::vector<float> around = detail::box_sum_values(labels, N, H, W, 4);
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const bool y = labels[i] > 0;
    w[i] = y ? wp : wn;
    near[i] = !y && around[i] > 0 ? 1.0f : 0.0f;
    far[i] = around[i] > 0 ? 0.0f : 1.0f;
  }
  in.weight = nn::tensor(shape, w);
  in.near_not_label = nn::tensor(shape, near);
  in.far_from_label = nn::tensor(shape, far);
  in.pixels = total;
  return in;
}

/// Balanced cross-entropy of logits z (per pixel: weight·(y·softplus(−z) + (1 − y)·softplus(z))),
/// summed and divided by the pixel count.
inline nn::var teed_balanced_bce(const nn::var& z, const teed_loss_inputs& in) {
  nn::tape& t = z.owner();
  const nn::var y = t.constant(in.label), w = t.constant(in.weight);
  const nn::var one_minus_y = nn::add_scalar(nn::neg(y), 1.0f);
  const nn::var per = nn::mul(w, nn::add(nn::mul(y, nn::softplus(nn::neg(z))), nn::mul(one_minus_y, nn::softplus(z))));
  return nn::scale(nn::sum(per), float(1.0 / in.pixels));
}

/// CATS's tracing and texture terms of probabilities P (see the file comment), each summed and
/// divided by the pixel count.
inline std::pair<nn::var, nn::var> teed_cats_terms(const nn::var& P, const teed_loss_inputs& in) {
  nn::tape& t = P.owner();
  const nn::var y = t.constant(in.label), near = t.constant(in.near_not_label), far = t.constant(in.far_from_label);
  const nn::var on = detail::box_sum(nn::mul(P, y), 4);
  const nn::var off = detail::box_sum(nn::mul(P, near), 4);
  const nn::var share = nn::clamp(nn::div(on, nn::add_scalar(nn::add(on, off), 1e-10f)), 1e-10f, 1.0f - 1e-7f);
  const nn::var tracing = nn::scale(nn::sum(nn::mul(y, nn::neg(nn::log(share)))), float(1.0 / in.pixels));
  const nn::var local = nn::scale(detail::box_sum(P, 1), 1.0f / 9.0f);
  const nn::var free = nn::clamp(nn::add_scalar(nn::neg(local), 1.0f), 1e-10f, 1.0f - 1e-7f);
  const nn::var texture = nn::scale(nn::sum(nn::mul(far, nn::neg(nn::log(free)))), float(1.0 / in.pixels));
  return {tracing, texture};
}

/// TEED's training loss of the four outputs (see the file comment); `fused_loss` receives the
/// fused output's term alone.
inline nn::var teed_loss(const std::vector<nn::var>& outs, const teed_loss_inputs& in, double* fused_loss = nullptr) {
  if (outs.size() != 4) throw error("TEED has four outputs", "teed_loss");
  const float side_w[3] = {1.1f, 0.7f, 1.1f};
  nn::var total = nn::scale(teed_balanced_bce(outs[0], in), side_w[0]);
  for (int i = 1; i < 3; ++i) total = nn::add(total, nn::scale(teed_balanced_bce(outs[std::size_t(i)], in), side_w[i]));
  const auto [tracing, texture] = teed_cats_terms(nn::sigmoid(outs[3]), in);
  const nn::var fused =
      nn::add(teed_balanced_bce(outs[3], in), nn::add(nn::scale(texture, 0.01f), nn::scale(tracing, 4.0f)));
  if (fused_loss) *fused_loss = fused.item();
  return nn::add(total, fused);
}

/// A batch: TEED's inputs [N, S, S, 3] and labels [N·S·S].
struct teed_batch {
  nn::tensor input;
  std::vector<float> labels;
  int n = 0, size = 0;
};

/// The scene a run is drawing views from (any cache gives the same result).
class teed_scene_cache {
 public:
  const teed_scene& get(std::uint64_t seed, std::uint64_t index, const teed_data_params& p) {
    if (!scene_ || index != index_ || seed != seed_) {
      scene_ = std::make_unique<teed_scene>(make_teed_scene(seed, index, p));
      index_ = index;
      seed_ = seed;
    }
    return *scene_;
  }

 private:
  std::unique_ptr<teed_scene> scene_;
  std::uint64_t index_ = 0, seed_ = 0;
};

/// Views [first, first + count) of the stream `seed` (see the file comment) as a batch.
inline teed_batch teed_make_batch(std::uint64_t seed, std::uint64_t first, int count, int views_per_scene,
                                  const teed_data_params& p, teed_scene_cache& cache) {
  teed_batch b;
  b.n = count;
  b.size = p.size;
  const int S = p.size;
  b.input = nn::tensor({count, S, S, 3});
  b.labels.assign(std::size_t(count) * std::size_t(S) * std::size_t(S), 0.0f);
  for (int k = 0; k < count; ++k) {
    const std::uint64_t g = first + std::uint64_t(k);
    const teed_scene& scene = cache.get(seed, g / std::uint64_t(std::max(1, views_per_scene)), p);
    rng r = rng::stream(seed ^ 0x7669657773ULL, g);
    const teed_view v = make_teed_view(scene, r, p);
    teed_prepare_input(v.render, b.input.data() + std::size_t(k) * std::size_t(S) * std::size_t(S) * 3, S, S);
    std::copy(v.label.data.begin(), v.label.data.end(),
              b.labels.begin() + std::ptrdiff_t(std::size_t(k) * std::size_t(S) * std::size_t(S)));
  }
  return b;
}

inline teed_train_state start_teed_training(const teed_train_params& p) {
  teed_train_state s;
  s.model = std::make_shared<teed_model>(p.seed);
  teed_get_parameters(*s.model, s.theta);
  return s;
}

struct teed_step_report {
  double loss = 0, fused = 0;
};

/// One training step.
inline teed_step_report teed_train_step(teed_train_state& s, const teed_train_params& p, teed_scene_cache& cache) {
  const teed_batch b = teed_make_batch(p.seed, std::uint64_t(s.step) * std::uint64_t(p.batch), p.batch,
                                       p.views_per_scene, p.data, cache);
  const teed_loss_inputs in = teed_make_loss_inputs(b.labels, b.n, b.size, b.size);
  teed_set_parameters(*s.model, s.theta);
  s.model->store.zero_grad();
  teed_step_report rep;
  {
    nn::tape t;
    const nn::var loss = teed_loss(s.model->net(t.input(b.input)), in, &rep.fused);
    rep.loss = loss.item();
    t.backward(loss);
  }
  std::vector<float> g;
  teed_get_gradients(*s.model, g);
  adam_step(s.theta, g, s.adam, teed_learning_rate(p, s.step));
  teed_set_parameters(*s.model, s.theta);
  ++s.step;
  return rep;
}

/// The training settings as metadata (checked on resume).
inline std::vector<std::pair<std::string, std::string>> teed_train_metadata(const teed_train_params& p) {
  char buf[64];
  auto num = [&](double v) {
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return std::string(buf);
  };
  return {{"train_steps", std::to_string(p.steps)},
          {"train_batch", std::to_string(p.batch)},
          {"train_views_per_scene", std::to_string(p.views_per_scene)},
          {"train_lr", num(p.lr)},
          {"train_warmup", std::to_string(p.warmup)},
          {"train_seed", std::to_string(p.seed)},
          {"train_size", std::to_string(p.data.size)},
          {"train_strands", std::to_string(p.data.strands)},
          {"train_voxel", num(p.data.voxel)}};
}

inline std::string teed_checkpoint_bytes(const teed_train_state& s, const teed_train_params& p) {
  auto tensors = nn::state_dict(s.model->store);
  auto meta = teed_train_metadata(p);
  add_training_state(tensors, meta, s.adam, s.theta.size(), s.step);
  return nn::safetensors_bytes(tensors, meta);
}

/// Restores a checkpoint written with the same settings (else a one-line error naming `source`).
inline teed_train_state load_teed_checkpoint(std::string_view bytes, const teed_train_params& p,
                                             const std::string& source) {
  nn::safetensors_content content = nn::parse_safetensors(bytes, source);
  check_training_settings(content, teed_train_metadata(p), source);
  const training_state t = take_training_state(content, p.steps, source);
  teed_train_state out;
  nn::load_state_dict(out.model->store, content, true, source);
  teed_get_parameters(*out.model, out.theta);
  check_adam_size(t.adam, out.theta.size(), source);
  out.adam = t.adam;
  out.step = t.step;
  return out;
}

/// Held-out validation figures (see the file comment).
struct teed_validation_result {
  double fused_loss = 0;  ///< mean fused loss
  double best_f1 = 0;     ///< best F1 over thresholds 0.05, 0.10, ..., 0.95 (1-pixel tolerance)
  double threshold = 0;   ///< where it is reached
};

/// `views` views of held-out scenes (`views_per_scene` each) at the data settings `p`.
inline teed_validation_result teed_validation(const teed_model& model, int views, int views_per_scene,
                                              const teed_data_params& p) {
  const std::uint64_t seed = 0x7a11da7eULL;
  teed_scene_cache cache;
  teed_validation_result res;
  const int S = p.size;
  std::vector<double> tp_pred(19, 0), n_pred(19, 0), tp_label(19, 0);
  double n_label = 0;
  for (int k = 0; k < views; ++k) {
    const teed_batch b = teed_make_batch(seed, std::uint64_t(k), 1, views_per_scene, p, cache);
    const teed_loss_inputs in = teed_make_loss_inputs(b.labels, 1, S, S);
    nn::tape t;
    nn::no_grad guard(t);
    const std::vector<nn::var> outs = model.net(t.input(b.input));
    double fused = 0;
    (void)teed_loss(outs, in, &fused);
    res.fused_loss += fused / views;
    const float* z = outs[3].value().data();
    auto near = [&](const std::vector<char>& m, int x, int y) {
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx >= 0 && yy >= 0 && xx < S && yy < S && m[std::size_t(yy) * S + xx]) return true;
        }
      return false;
    };
    std::vector<char> lab(std::size_t(S) * S);
    for (std::size_t i = 0; i < lab.size(); ++i) {
      lab[i] = b.labels[i] > 0;
      n_label += lab[i];
    }
    for (int j = 0; j < 19; ++j) {
      const float th = 0.05f * float(j + 1);
      std::vector<char> pred(lab.size());
      for (std::size_t i = 0; i < lab.size(); ++i) pred[i] = 1.0f / (1.0f + std::exp(-z[i])) > th;
      for (int y = 0; y < S; ++y)
        for (int x = 0; x < S; ++x) {
          const std::size_t i = std::size_t(y) * S + x;
          if (pred[i]) {
            n_pred[std::size_t(j)] += 1;
            tp_pred[std::size_t(j)] += near(lab, x, y);
          }
          if (lab[i]) tp_label[std::size_t(j)] += near(pred, x, y);
        }
    }
  }
  for (int j = 0; j < 19; ++j) {
    const double prec = n_pred[std::size_t(j)] > 0 ? tp_pred[std::size_t(j)] / n_pred[std::size_t(j)] : 0;
    const double rec = n_label > 0 ? tp_label[std::size_t(j)] / n_label : 0;
    const double f1 = prec + rec > 0 ? 2 * prec * rec / (prec + rec) : 0;
    if (f1 > res.best_f1) {
      res.best_f1 = f1;
      res.threshold = 0.05 * (j + 1);
    }
  }
  return res;
}

}  // namespace geomhair
