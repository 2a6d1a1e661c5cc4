#pragma once
/// \file hair_prior.hpp
/// The hair prior: a conditional U-Net (nn/unet.hpp) denoising S×S×C latent hair maps
/// (prior_data.hpp) with EDM preconditioning (diffusion/nn_denoiser.hpp), and the
/// `latent_prior` that plugs it into the reconstruction with GeomHair's two-phase schedule
/// (diffusion/prior_loss.hpp).
///
/// Latent scale: the network sees x = σd·(z − mean_c)/std_c, the codec's latents z normalised
/// per channel by statistics of the training maps (stored in the file), so that the data have
/// the standard deviation σd = 0.5 the schedule's σ range (HAAR's) was made for.
///
/// Conditioning: the attribute vector a (prior_data.hpp) and a presence flag, [a, 1]; the null
/// condition is all zeros (the FiLM layers' biases then act as a learned null embedding).
/// Training drops the condition with probability `cond_dropout`, so one network gives the
/// conditional and the unconditional denoiser that classifier-free guidance mixes.
///
/// File: safetensors with the U-Net's parameters (`unet.*`, nn/unet.hpp names), `norm.mean`,
/// `norm.std` [C], and metadata format = geomhair-hair-prior, the architecture, the codec it
/// was trained for (name, latent size, points, and `codec_check`, a number the codec's decoder
/// gives for fixed latents, compared with a tolerance when the prior is used).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "../core/error.hpp"
#include "../core/file_io.hpp"
#include "../core/random.hpp"
#include "../diffusion/nn_denoiser.hpp"
#include "../diffusion/prior_loss.hpp"
#include "../nn/safetensors.hpp"
#include "../nn/unet.hpp"
#include "latent_prior.hpp"
#include "learned_codec.hpp"
#include "prior_data.hpp"
#include "strand_codec.hpp"

namespace geomhair {

struct hair_prior_config {
  int size = 32;                               ///< S
  int channels = 64;                           ///< C, the codec's latent size
  std::vector<nn::index_t> widths = {32, 64};  ///< U-Net channels per level
  int res_blocks = 1;
  int norm_groups = 8;
  bool attention = false;  ///< self-attention at the lowest level and in the middle block
  double sigma_data = 0.5;
};

/// A number that identifies a codec's decoder: the mean absolute coordinate (mm) of the
/// decodings of 8 fixed latents.
inline double codec_check_value(const strand_codec& codec) {
  const int C = codec.latent_size();
  strand_rows Z(8, C);
  for (int r = 0; r < 8; ++r)
    for (int c = 0; c < C; ++c) Z(r, c) = float(0.5 * std::sin(0.7 * (r + 1) + 1.3 * c));
  strand_rows X;
  codec.decode(Z, X);
  double s = 0;
  for (Eigen::Index i = 0; i < X.size(); ++i) s += std::abs(double(X.data()[i]));
  return 1000.0 * s / double(X.size());
}

class hair_prior {
 public:
  hair_prior() = default;
  explicit hair_prior(const hair_prior_config& cfg, std::uint64_t init_seed = 1) : config_(cfg) {
    if (cfg.size < 4 || cfg.channels < 1 || cfg.widths.empty())
      throw error("invalid hair prior settings", "hair_prior");
    nn::unet_options o;
    o.in_channels = cfg.channels;
    o.out_channels = cfg.channels;
    o.channels = cfg.widths;
    o.res_blocks = cfg.res_blocks;
    o.norm_groups = cfg.norm_groups;
    o.heads = 1;
    if (cfg.attention) o.attention_levels = {int(cfg.widths.size()) - 1};
    else o.attention_levels = {};
    o.mid_attention = cfg.attention;
    o.cond_dim = hair_attribute_count + 1;
    o.film = true;
    o.cross_attention = false;
    rng g = rng::stream(init_seed, 0x756e6574ULL);
    store_ = std::make_unique<nn::parameter_store>();
    net_ = nn::unet(*store_, "unet", o, g);
    mean_.assign(std::size_t(cfg.channels), 0.0f);
    std_.assign(std::size_t(cfg.channels), 1.0f);
  }

  const hair_prior_config& config() const { return config_; }
  nn::parameter_store& store() { return *store_; }
  const nn::parameter_store& store() const { return *store_; }
  std::size_t features() const {
    return std::size_t(config_.size) * std::size_t(config_.size) * std::size_t(config_.channels);
  }
  std::vector<float>& channel_mean() { return mean_; }
  std::vector<float>& channel_std() { return std_; }
  const std::vector<float>& channel_mean() const { return mean_; }
  const std::vector<float>& channel_std() const { return std_; }
  std::string codec_name, codec_check;  ///< the codec it was trained for (metadata)

  /// The network as nn_denoiser.hpp wants it (input [B, F] → output [B, F]).
  nn_network network() const {
    const nn::unet* net = &net_;
    const int S = config_.size, C = config_.channels;
    return [net, S, C](nn::tape&, const nn::var& input, const nn::var& noise, const nn::var& cond) {
      const nn::index_t B = input.dim(0);
      const nn::var x = nn::reshape(input, {B, S, S, C});
      const nn::var t = nn::reshape(noise, {B});
      const nn::var y = (*net)(x, t, cond);
      return nn::reshape(y, {B, nn::index_t(S) * S * C});
    };
  }
  nn_denoiser_params denoiser_params() const {
    nn_denoiser_params p;
    p.sigma_data = config_.sigma_data;
    return p;
  }
  /// The preconditioned denoiser (inputs normalised, see the file comment).
  differentiable_denoiser<float> denoiser() const { return nn_edm_denoiser(network(), denoiser_params()); }

  /// z (channel-last, any number of cells) → x, in place.
  void normalise(float* v, std::size_t cells) const {
    const std::size_t C = std::size_t(config_.channels);
    for (std::size_t i = 0; i < cells; ++i)
      for (std::size_t c = 0; c < C; ++c)
        v[i * C + c] = float(config_.sigma_data * (v[i * C + c] - mean_[c]) / std_[c]);
  }
  void denormalise(float* v, std::size_t cells) const {
    const std::size_t C = std::size_t(config_.channels);
    for (std::size_t i = 0; i < cells; ++i)
      for (std::size_t c = 0; c < C; ++c) v[i * C + c] = float(v[i * C + c] * std_[c] / config_.sigma_data + mean_[c]);
  }

  /// All parameters in one flat array (store order) and back; the gradients likewise.
  std::size_t parameter_count() const { return std::size_t(store_->numel()); }
  void get_parameters(std::vector<float>& out) const { gather(out, false); }
  void get_gradients(std::vector<float>& out) const { gather(out, true); }
  void set_parameters(const std::vector<float>& in) {
    if (in.size() != parameter_count()) throw error("parameter array of the wrong size", "hair_prior");
    std::size_t k = 0;
    for (nn::parameter* p : store_->all()) {
      std::copy(in.begin() + std::ptrdiff_t(k), in.begin() + std::ptrdiff_t(k + std::size_t(p->value.numel())),
                p->value.data());
      k += std::size_t(p->value.numel());
    }
  }

  /// Tensors and metadata of the file (see the file comment).
  std::vector<std::pair<std::string, nn::tensor>> tensors() const {
    auto t = nn::state_dict(*store_);
    const nn::index_t C = config_.channels;
    t.emplace_back("norm.mean", nn::tensor(nn::tensor_shape{C}, mean_));
    t.emplace_back("norm.std", nn::tensor(nn::tensor_shape{C}, std_));
    return t;
  }
  std::vector<std::pair<std::string, std::string>> metadata() const {
    std::string w;
    for (std::size_t i = 0; i < config_.widths.size(); ++i) w += (i ? "," : "") + std::to_string(config_.widths[i]);
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.9g", config_.sigma_data);
    std::string names;
    for (std::size_t i = 0; i < hair_attribute_names().size(); ++i) names += (i ? "," : "") + hair_attribute_names()[i];
    return {{"format", "geomhair-hair-prior"},
            {"size", std::to_string(config_.size)},
            {"channels", std::to_string(config_.channels)},
            {"widths", w},
            {"res_blocks", std::to_string(config_.res_blocks)},
            {"norm_groups", std::to_string(config_.norm_groups)},
            {"attention", config_.attention ? "1" : "0"},
            {"sigma_data", buf},
            {"attributes", names},
            {"codec", codec_name},
            {"codec_check", codec_check}};
  }

 private:
  void gather(std::vector<float>& out, bool grad) const {
    out.resize(parameter_count());
    std::size_t k = 0;
    for (const nn::parameter* p : store_->all()) {
      const nn::tensor& t = grad ? p->grad : p->value;
      if (grad && !t.defined())
        std::fill(out.begin() + std::ptrdiff_t(k), out.begin() + std::ptrdiff_t(k + std::size_t(p->value.numel())),
                  0.0f);
      else std::copy(t.data(), t.data() + t.numel(), out.begin() + std::ptrdiff_t(k));
      k += std::size_t(p->value.numel());
    }
  }

  hair_prior_config config_;
  std::unique_ptr<nn::parameter_store> store_;
  nn::unet net_;
  std::vector<float> mean_, std_;
};

/// A prior from parsed safetensors content (`source` names it in errors).
inline hair_prior hair_prior_from_content(const nn::safetensors_content& content, const std::string& source) {
  if (safetensors_meta(content, "format") != "geomhair-hair-prior")
    throw error("not a geomhair hair prior (metadata format '" + safetensors_meta(content, "format") + "')", source);
  hair_prior_config cfg;
  try {
    cfg.size = std::stoi(safetensors_meta(content, "size"));
    cfg.channels = std::stoi(safetensors_meta(content, "channels"));
    cfg.res_blocks = std::stoi(safetensors_meta(content, "res_blocks"));
    cfg.norm_groups = std::stoi(safetensors_meta(content, "norm_groups"));
    cfg.attention = safetensors_meta(content, "attention") == "1";
    cfg.sigma_data = std::stod(safetensors_meta(content, "sigma_data"));
    cfg.widths.clear();
    std::stringstream ss(safetensors_meta(content, "widths"));
    std::string item;
    while (std::getline(ss, item, ',')) cfg.widths.push_back(nn::index_t(std::stoll(item)));
  } catch (const std::exception&) {
    throw error("hair prior metadata is missing or malformed", source);
  }
  hair_prior p(cfg);
  nn::safetensors_content net;
  net.metadata = content.metadata;
  for (const auto& t : content.tensors)
    if (t.first.rfind("unet.", 0) == 0) net.tensors.push_back(t);
  nn::load_state_dict(p.store(), net, true, source);
  const nn::tensor* m = content.find("norm.mean");
  const nn::tensor* s = content.find("norm.std");
  if (!m || !s || m->numel() != cfg.channels || s->numel() != cfg.channels)
    throw error("hair prior lacks its normalisation", source);
  p.channel_mean().assign(m->data(), m->data() + m->numel());
  p.channel_std().assign(s->data(), s->data() + s->numel());
  for (float v : p.channel_std())
    if (!(v > 0)) throw error("hair prior normalisation has a non-positive deviation", source);
  p.codec_name = safetensors_meta(content, "codec");
  p.codec_check = safetensors_meta(content, "codec_check");
  return p;
}

inline hair_prior parse_hair_prior(std::string_view bytes, const std::string& source) {
  return hair_prior_from_content(nn::parse_safetensors(bytes, source), source);
}
inline hair_prior read_hair_prior(const std::string& path) { return parse_hair_prior(read_file(path), path); }

/// The codec_check string of a codec (as written to the prior file).
inline std::string codec_check_string(const strand_codec& codec) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", codec_check_value(codec));
  return buf;
}

/// Throws (naming `source`) unless the prior was trained for this codec.
inline void check_prior_codec(const hair_prior& prior, const strand_codec& codec, const std::string& source) {
  if (prior.config().channels != codec.latent_size())
    throw error("the prior is for " + std::to_string(prior.config().channels) + "-d latents, the codec has " +
                    std::to_string(codec.latent_size()) + " (train a prior for this codec with prior-train --codec)",
                source);
  const double want = std::atof(prior.codec_check.c_str()), have = codec_check_value(codec);
  if (!(std::abs(want - have) <= 1e-3 * std::max(1.0, std::abs(want))))
    throw error("the prior was trained for codec '" + prior.codec_name + "', not this " + codec.name() +
                    " codec (train a prior for this codec with prior-train --codec)",
                source);
}

/// Settings of the prior in a reconstruction.
struct hair_prior_usage {
  geomhair_prior_params schedule;              ///< warmup_iterations is set from the run's iteration count
  double warmup_fraction = 10000.0 / 75000.0;  ///< the research code's 10k of 75k iterations
  std::vector<float> attributes;               ///< empty: unconditional (the null condition)
};

/// GeomHair's prior (prior_loss.hpp) on the hair prior's denoiser, as a `latent_prior`.
/// The grid is normalised like the training maps; the gradient is chained back through the
/// normalisation. With attributes, phase 1 and 2 guide towards them with the schedule's scales;
/// without, the unconditional denoiser alone is used.
class diffusion_latent_prior final : public latent_prior {
 public:
  diffusion_latent_prior(std::shared_ptr<const hair_prior> prior, hair_prior_usage usage, long long iterations)
      : prior_(std::move(prior)), usage_(std::move(usage)) {
    if (!prior_) throw error("no hair prior", "diffusion_latent_prior");
    usage_.schedule.warmup_iterations =
        std::max<long long>(0, (long long)std::llround(usage_.warmup_fraction * double(iterations)));
    model_ = prior_->denoiser().denoise;
    const int E = hair_attribute_count + 1;
    uncond_ = diffusion_batch<float>::Zero(1, E);
    if (!usage_.attributes.empty()) {
      if (int(usage_.attributes.size()) != hair_attribute_count)
        throw error("attribute vector of the wrong size", "diffusion_latent_prior");
      cond_.resize(1, E);
      for (int k = 0; k < hair_attribute_count; ++k) cond_(0, k) = usage_.attributes[std::size_t(k)];
      cond_(0, hair_attribute_count) = 1.0f;
    }
  }
  int resolution() const override { return prior_->config().size; }
  std::string name() const override { return name_; }
  void set_name(std::string n) { name_ = std::move(n); }
  const geomhair_prior_params& schedule() const { return usage_.schedule; }

  double loss_and_gradient(const latent_grid& map, long long iteration, std::uint64_t seed,
                           std::vector<float>& gradient) override {
    const hair_prior_config& cfg = prior_->config();
    if (map.width != cfg.size || map.height != cfg.size || map.channels != cfg.channels)
      throw error("the prior wants " + std::to_string(cfg.size) + "x" + std::to_string(cfg.size) + "x" +
                      std::to_string(cfg.channels) + " maps, got " + std::to_string(map.width) + "x" +
                      std::to_string(map.height) + "x" + std::to_string(map.channels),
                  "diffusion_latent_prior");
    const std::size_t cells = std::size_t(cfg.size) * std::size_t(cfg.size), C = std::size_t(cfg.channels);
    diffusion_batch<float> x(1, Eigen::Index(cells * C));
    std::copy(map.values.begin(), map.values.end(), x.data());
    prior_->normalise(x.data(), cells);
    diffusion_batch<float> mask;
    if (!map.mask.empty()) {
      mask.resize(1, x.cols());
      for (std::size_t i = 0; i < cells; ++i)
        for (std::size_t c = 0; c < C; ++c) mask(0, Eigen::Index(i * C + c)) = map.mask[i] ? 1.0f : 0.0f;
    }
    rng r(seed);
    geomhair_prior_params sp = usage_.schedule;
    const diffusion_batch<float>& cond = cond_.size() ? cond_ : uncond_;
    if (!cond_.size()) sp.guidance = sp.warmup_guidance = 1.0;  // unconditional: the null branch alone
    const prior_loss_result<float> res = geomhair_prior_loss(model_, x, iteration, r, cond, uncond_, mask, sp);
    gradient.assign(map.values.size(), 0.0f);
    for (std::size_t i = 0; i < cells; ++i)
      for (std::size_t c = 0; c < C; ++c)
        gradient[i * C + c] =
            float(res.gradient(0, Eigen::Index(i * C + c)) * cfg.sigma_data / prior_->channel_std()[c]);
    last_phase_ = res.phase;
    return res.loss;
  }
  int last_phase() const { return last_phase_; }

 private:
  std::shared_ptr<const hair_prior> prior_;
  hair_prior_usage usage_;
  denoiser_function<float> model_;
  diffusion_batch<float> cond_, uncond_;
  std::string name_ = "hair-prior";
  int last_phase_ = 0;
};

/// A latent hair map sampled from the prior: `steps` Euler-ancestral steps along Karras
/// noise levels (σ 80 → 0.002) with classifier-free guidance `guidance` towards `attributes`
/// (empty: unconditional). Returns the S×S×C map in the codec's latent units.
inline std::vector<float> sample_hair_map(const hair_prior& prior, const std::vector<float>& attributes,
                                          std::uint64_t seed, int steps = 40, double guidance = 4.0) {
  const int E = hair_attribute_count + 1;
  const hair_prior_config& cfg = prior.config();
  diffusion_batch<float> cond = diffusion_batch<float>::Zero(1, E), uncond = diffusion_batch<float>::Zero(1, E);
  if (!attributes.empty()) {
    if (int(attributes.size()) != hair_attribute_count)
      throw error("attribute vector of the wrong size", "sample_hair_map");
    for (int k = 0; k < hair_attribute_count; ++k) cond(0, k) = attributes[std::size_t(k)];
    cond(0, hair_attribute_count) = 1.0f;
  }
  const std::vector<double> sigmas = karras_sigmas(std::max(1, steps), 0.002, 80.0, 7.0);
  rng r = rng::stream(seed, 0x73616d70ULL);
  diffusion_batch<float> x(1, Eigen::Index(prior.features()));
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = float(sigmas.front() * r.normal());
  const denoiser_function<float> D = prior.denoiser().denoise;
  const denoiser_function<float> guided = attributes.empty() ? D : classifier_free_guidance<float>(D, uncond, guidance);
  sample_euler_ancestral(guided, x, sigmas, noise_source(r), attributes.empty() ? uncond : cond);
  std::vector<float> out(x.data(), x.data() + x.size());
  prior.denormalise(out.data(), std::size_t(cfg.size) * std::size_t(cfg.size));
  return out;
}

/// Strands of a latent hair map on the default head proxy (prior_data_scalp): the map is
/// looked up bilinearly at the centres of a `resolution`² grid and every texel decoded in its
/// root frame (metres, Y-up).
inline strand_set decode_hair_map(const strand_codec& codec, const std::vector<float>& map, int size, int resolution) {
  const int C = codec.latent_size(), L = codec.points_per_strand();
  if (map.size() != std::size_t(size) * std::size_t(size) * std::size_t(C))
    throw error("map of the wrong size", "decode_hair_map");
  const ellipsoid_scalp& scalp = prior_data_scalp();
  const std::size_t T = std::size_t(resolution) * std::size_t(resolution);
  strand_rows Z(Eigen::Index(T), C), X;
  std::vector<root_frame> frames(T);
  Eigen::MatrixXd uv(Eigen::Index(T), 2);
  for (std::size_t t = 0; t < T; ++t) {
    const double u = (double(t % std::size_t(resolution)) + 0.5) / resolution,
                 v = (double(t / std::size_t(resolution)) + 0.5) / resolution;
    uv(Eigen::Index(t), 0) = u;
    uv(Eigen::Index(t), 1) = v;
    frames[t] = scalp.frame(u, v);
    const double fx = std::clamp(u * size - 0.5, 0.0, double(size - 1)),
                 fy = std::clamp(v * size - 0.5, 0.0, double(size - 1));
    const int x0 = int(fx), y0 = int(fy), x1 = std::min(size - 1, x0 + 1), y1 = std::min(size - 1, y0 + 1);
    const double ax = fx - x0, ay = fy - y0;
    for (int c = 0; c < C; ++c) {
      auto at = [&](int x, int y) {
        return double(map[(std::size_t(y) * std::size_t(size) + std::size_t(x)) * std::size_t(C) + std::size_t(c)]);
      };
      Z(Eigen::Index(t), c) =
          float((1 - ay) * ((1 - ax) * at(x0, y0) + ax * at(x1, y0)) + ay * ((1 - ax) * at(x0, y1) + ax * at(x1, y1)));
    }
  }
  codec.decode(Z, X);
  strand_set local;
  local.counts.assign(T, L);
  local.points.resize(Eigen::Index(T) * L, 3);
  for (std::size_t t = 0; t < T; ++t)
    for (int j = 0; j < L; ++j)
      for (int k = 0; k < 3; ++k) local.points(Eigen::Index(t) * L + j, k) = X(Eigen::Index(t), 3 * j + k);
  strand_set out = strands_to_world(local, frames);
  out.root_uv = uv;
  out.up_axis = 'y';
  out.meters_per_unit = 1.0;
  return out;
}

}  // namespace geomhair
