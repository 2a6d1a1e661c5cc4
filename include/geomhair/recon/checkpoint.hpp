#pragma once
/// \file checkpoint.hpp
/// Checkpoints of a reconstruction: the optimiser's exact state as a safetensors file
/// (`latents`, `adam_m`, `adam_v`, float32) with metadata (format, iteration, Adam's step,
/// the loss history as JSON, and a fingerprint of everything the optimisation depends on), so
/// that a run killed at any moment continues to the same bytes. Files are written atomically:
/// a kill during a save leaves the previous checkpoint.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "../nn/safetensors.hpp"

#include "../core/error.hpp"
#include "../core/file_io.hpp"
#include "../core/json.hpp"
#include "strand_optimizer.hpp"

namespace geomhair {

/// FNV-1a over bytes, chained (for fingerprints).
inline std::uint64_t fnv1a(const void* data, std::size_t bytes, std::uint64_t h = 1469598103934665603ULL) {
  const unsigned char* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}

/// A fingerprint of the optimiser's inputs and settings (not of `iterations`: a finished run
/// may be extended). Two optimisers with the same fingerprint take the same steps.
inline std::string optimizer_fingerprint(const strand_optimizer_inputs& in, const strand_optimizer_params& p) {
  std::uint64_t h = 1469598103934665603ULL;
  auto mix_rows = [&](const point_rows& m) { h = fnv1a(m.data(), std::size_t(m.size()) * sizeof(double), h); };
  auto mix = [&](double x) { h = fnv1a(&x, sizeof x, h); };
  mix_rows(*in.scan_samples);
  mix_rows(in.roots->positions);
  mix_rows(in.roots->t);
  mix_rows(in.roots->n);
  h = fnv1a(in.roots->uv.data(), in.roots->uv.size() * sizeof(double), h);
  for (const orientation_field* f : {in.field_3d, in.field_2d}) mix(f ? double(f->size()) : -1.0);
  {
    // The scan distance's answer near the first root stands for the field (exact or grid, and its step).
    Eigen::Vector3d probe = Eigen::Vector3d(0.0123, 0.0234, 0.0345) * in.length_scale;
    if (in.roots->positions.rows() > 0) probe += in.roots->positions.row(0).transpose();
    mix(in.scan_distance ? in.scan_distance->distance(probe) : -1.0);
  }
  mix(in.length_scale);
  mix(in.map_resolution);
  mix(in.codec->latent_size());
  mix(in.codec->points_per_strand());
  {
    // The codec's response to a fixed latent stands for its parameters.
    strand_rows z = strand_rows::Constant(1, in.codec->latent_size(), 0.5f), x;
    in.codec->decode(z, x);
    h = fnv1a(x.data(), std::size_t(x.size()) * sizeof(float), h);
  }
  mix(double(p.strands_per_iteration));
  mix(p.learning_rate);
  for (long long m : p.milestones) mix(double(m));
  mix(p.gamma);
  for (int s : p.latent_sizes) mix(s);
  mix(p.volume_weight);
  mix(p.chamfer_weight);
  mix(p.orientation_weight);
  mix(p.prior_weight);
  mix(p.alpha);
  mix(p.orientation_max_distance);
  mix(double(p.chamfer_samples));
  mix(double(p.seed));
  char text[32];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
  return text;
}

namespace detail {
inline json history_json(const std::vector<iteration_losses>& h) {
  json j = json::array();
  for (const auto& r : h) {
    json row = json::array();
    for (double x : {double(r.iteration), r.learning_rate, r.total, r.volume, r.chamfer, r.orientation, r.prior,
                     r.orientation_3d, r.orientation_2d, r.supervised_share})
      row.push_back(x);
    j.push_back(row);
  }
  return j;
}
inline std::vector<iteration_losses> history_from_json(const json& j) {
  std::vector<iteration_losses> h;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const json& row = j[i];
    if (!row.is_array() || row.size() != 10) throw error("bad loss history row " + std::to_string(i), "checkpoint");
    for (std::size_t k = 0; k < 10; ++k)
      if (!row[k].is_number() || !std::isfinite(row[k].as_number()))
        throw error("loss history row " + std::to_string(i) + " holds a value that is not a finite number",
                    "checkpoint");
    iteration_losses r;
    r.iteration = (long long)row[0].as_number();
    r.learning_rate = row[1].as_number();
    r.total = row[2].as_number();
    r.volume = row[3].as_number();
    r.chamfer = row[4].as_number();
    r.orientation = row[5].as_number();
    r.prior = row[6].as_number();
    r.orientation_3d = row[7].as_number();
    r.orientation_2d = row[8].as_number();
    r.supervised_share = row[9].as_number();
    h.push_back(r);
  }
  return h;
}
}  // namespace detail

/// Saves the optimiser's state to `path` (atomically).
inline void save_checkpoint(const std::string& path, const strand_optimizer& opt, const std::string& fingerprint) {
  const std::vector<float>& x = opt.latents().values();
  const adam_state& a = opt.optimizer_state();
  const auto n = nn::index_t(x.size());
  std::vector<std::pair<std::string, nn::tensor>> tensors;
  tensors.emplace_back("latents", nn::tensor(nn::tensor_shape{n}, x));
  tensors.emplace_back("adam_m",
                       nn::tensor(nn::tensor_shape{n}, a.m.empty() ? std::vector<float>(x.size(), 0.0f) : a.m));
  tensors.emplace_back("adam_v",
                       nn::tensor(nn::tensor_shape{n}, a.v.empty() ? std::vector<float>(x.size(), 0.0f) : a.v));
  const std::vector<std::pair<std::string, std::string>> meta = {
      {"format", "geomhair-recon-checkpoint"},
      {"iteration", std::to_string(opt.iteration())},
      {"adam_step", std::to_string(a.step)},
      {"fingerprint", fingerprint},
      {"history", detail::history_json(opt.history()).dump(-1)}};
  nn::write_safetensors(path, tensors, meta);
}

/// Restores the optimiser from `path`; throws when the file is not a checkpoint of an
/// optimiser with this fingerprint.
inline void load_checkpoint(const std::string& path, strand_optimizer& opt, const std::string& fingerprint) {
  const nn::safetensors_content c = nn::read_safetensors(path);
  std::string format, iteration, step, fp, history;
  for (const auto& kv : c.metadata) {
    if (kv.first == "format") format = kv.second;
    if (kv.first == "iteration") iteration = kv.second;
    if (kv.first == "adam_step") step = kv.second;
    if (kv.first == "fingerprint") fp = kv.second;
    if (kv.first == "history") history = kv.second;
  }
  if (format != "geomhair-recon-checkpoint") throw error("not a reconstruction checkpoint", path);
  if (fp != fingerprint)
    throw error("the checkpoint belongs to another scan or other settings (fingerprint " + fp + ", expected " +
                    fingerprint + ")",
                path);
  const nn::tensor* x = c.find("latents");
  const nn::tensor* m = c.find("adam_m");
  const nn::tensor* v = c.find("adam_v");
  if (!x || !m || !v || x->numel() != m->numel() || x->numel() != v->numel())
    throw error("incomplete checkpoint", path);
  // Validated on load: a damaged checkpoint fails here, not later in the optimisation.
  if (x->numel() != nn::index_t(opt.latents().values().size()))
    throw error("the checkpoint holds " + std::to_string(x->numel()) + " latent values, this reconstruction has " +
                    std::to_string(opt.latents().values().size()),
                path);
  for (nn::index_t i = 0; i < x->numel(); ++i) {
    if (!std::isfinite(x->data()[i])) throw error("latent value " + std::to_string(i) + " is not finite", path);
    if (!std::isfinite(m->data()[i])) throw error("Adam first moment " + std::to_string(i) + " is not finite", path);
    if (!std::isfinite(v->data()[i]) || v->data()[i] < 0)
      throw error("Adam second moment " + std::to_string(i) + " is negative or not finite", path);
  }
  adam_state a;
  a.m.assign(m->data(), m->data() + m->numel());
  a.v.assign(v->data(), v->data() + v->numel());
  long long it = 0, st = 0;
  try {
    it = std::stoll(iteration);
    st = std::stoll(step);
  } catch (...) {
    throw error("bad iteration count in the checkpoint", path);
  }
  if (it < 0 || st < 0 || st > it + 1 || it > (1LL << 40))
    throw error("iteration " + iteration + " and Adam step " + step + " are not a consistent pair", path);
  a.step = st;
  if (st == 0) a.m.clear(), a.v.clear();
  std::vector<iteration_losses> losses;
  try {
    const json h = json::parse(history, path + " (loss history)");
    if (!h.is_array()) throw error("the loss history is not an array", path);
    losses = detail::history_from_json(h);
  } catch (const error& e) {
    throw error(e.message(), path);
  }
  try {
    opt.load_state(it, std::vector<float>(x->data(), x->data() + x->numel()), std::move(a), std::move(losses));
  } catch (const error& e) {
    throw error(e.message(), path);
  }
}

}  // namespace geomhair
