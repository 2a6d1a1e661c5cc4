#pragma once
/// \file training_checkpoint.hpp
/// What the checkpoint of every trainer (codec-train, prior-train, teed-train) holds beside its
/// model: Adam's moments ("adam.m", "adam.v", padded to the parameter count), Adam's step
/// ("adam_step"), the training step ("checkpoint_step"), and the run's settings, which a resumed
/// run must match exactly.

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "../core/error.hpp"
#include "../nn/safetensors.hpp"
#include "flat_adam.hpp"
#include "learned_codec.hpp"

namespace geomhair {

/// Key-value settings of a training run, as its metadata records them.
using training_settings = std::vector<std::pair<std::string, std::string>>;

/// Appends Adam's state and the training step to a checkpoint's tensors and metadata.
inline void add_training_state(std::vector<std::pair<std::string, nn::tensor>>& tensors, training_settings& meta,
                               const adam_state& adam, std::size_t parameters, std::int64_t step) {
  const nn::index_t n = nn::index_t(parameters);
  std::vector<float> m = adam.m, v = adam.v;
  m.resize(parameters, 0.0f);
  v.resize(parameters, 0.0f);
  tensors.emplace_back("adam.m", nn::tensor(nn::tensor_shape{n}, m));
  tensors.emplace_back("adam.v", nn::tensor(nn::tensor_shape{n}, v));
  meta.emplace_back("checkpoint_step", std::to_string(step));
  meta.emplace_back("adam_step", std::to_string(adam.step));
}

/// Throws (naming `source` and the first setting that differs) unless the checkpoint was
/// written with `settings`.
inline void check_training_settings(const nn::safetensors_content& content, const training_settings& settings,
                                    const std::string& source) {
  for (const auto& kv : settings)
    if (safetensors_meta(content, kv.first) != kv.second)
      throw error("checkpoint was written with " + kv.first + "=" + safetensors_meta(content, kv.first) +
                      ", this run has " + kv.second,
                  source);
}

/// Adam's state and the step of a checkpoint.
struct training_state {
  adam_state adam;
  std::int64_t step = 0;
};

/// Takes Adam's state out of `content` (its tensors are removed, so that the model's remain) and
/// reads the steps; throws naming `source` when they are missing or the step is not in [0, max_step].
inline training_state take_training_state(nn::safetensors_content& content, std::int64_t max_step,
                                          const std::string& source) {
  const nn::tensor* m = content.find("adam.m");
  const nn::tensor* v = content.find("adam.v");
  if (!m || !v) throw error("checkpoint lacks Adam state", source);
  training_state out;
  out.adam.m.assign(m->data(), m->data() + m->numel());
  out.adam.v.assign(v->data(), v->data() + v->numel());
  content.tensors.erase(std::remove_if(content.tensors.begin(), content.tensors.end(),
                                       [](const auto& t) { return t.first == "adam.m" || t.first == "adam.v"; }),
                        content.tensors.end());
  try {
    out.step = std::stoll(safetensors_meta(content, "checkpoint_step"));
    out.adam.step = std::stoll(safetensors_meta(content, "adam_step"));
  } catch (...) {
    throw error("checkpoint step is missing", source);
  }
  if (out.step < 0 || out.step > max_step) throw error("checkpoint step is out of range", source);
  return out;
}

/// Throws unless Adam's state fits a model of `parameters` parameters.
inline void check_adam_size(const adam_state& adam, std::size_t parameters, const std::string& source) {
  if (adam.m.size() != parameters || adam.v.size() != adam.m.size())
    throw error("Adam state has the wrong size", source);
}

}  // namespace geomhair
