#pragma once
/// \file learned_codec.hpp
/// The learned strand codec: a small VAE on the `nn` engine's batch GEMM.
///
/// Encoder: the 3(L−1) segment vectors of a root-local strand divided by `offset_scale`
/// → MLP (SiLU) → 2C values, the posterior mean μ and log-variance of a C-dimensional latent.
/// Decoder: latent → MLP (SiLU) → 3(L−1) values y; the segment vectors are y·offset_scale and
/// the points their cumulative sum, the root at the origin (as the research code's decoder).
/// Both are plain MLPs (torch.nn.Linear layout: `<net>.<i>.weight` [out, in], `<net>.<i>.bias`).
///
/// Latent scale: trained as a VAE with a standard normal prior N(0, I) (small KL weight), so the
/// latents of typical strands are about unit scale per component, like those of the PCA codec
/// v0: one Adam step size fits every component. `encode` returns the posterior mean.
///
/// The MLP decoder was chosen over a modulated SIREN because it decodes a batch as four plain
/// GEMMs (a SIREN evaluates its network once per point, 100× the rows) and trains fast enough
/// on 2 cores to finish in the time budget; see README's codec section for the measurements.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "../core/error.hpp"
#include "../core/file_io.hpp"
#include "../core/parallel.hpp"
#include "../core/random.hpp"
#include "../nn/gemm.hpp"
#include "../nn/safetensors.hpp"
#include "strand_codec.hpp"

namespace geomhair {

/// A multilayer perceptron with SiLU between layers (none after the last), its parameters in
/// one flat array (so that one Adam state and one checkpoint cover them).
class codec_mlp {
 public:
  codec_mlp() = default;
  /// \param dims  layer widths, input first (at least two)
  /// \param skip  also a linear map from the input straight to the output (no bias), added
  explicit codec_mlp(std::vector<int> dims, bool skip = false) : dims_(std::move(dims)), skip_(skip) {
    if (dims_.size() < 2) throw error("an MLP needs at least two widths", "codec_mlp");
    std::size_t n = 0;
    for (std::size_t i = 0; i + 1 < dims_.size(); ++i) {
      if (dims_[i] < 1 || dims_[i + 1] < 1) throw error("MLP widths must be positive", "codec_mlp");
      w_offset_.push_back(n);
      n += std::size_t(dims_[i]) * std::size_t(dims_[i + 1]);
      b_offset_.push_back(n);
      n += std::size_t(dims_[i + 1]);
    }
    skip_offset_ = n;
    if (skip_) n += std::size_t(dims_.front()) * std::size_t(dims_.back());
    size_ = n;
  }
  int layers() const { return int(dims_.size()) - 1; }
  int in() const { return dims_.front(); }
  int out() const { return dims_.back(); }
  const std::vector<int>& dims() const { return dims_; }
  std::size_t parameter_count() const { return size_; }
  std::size_t weight_offset(int l) const { return w_offset_[std::size_t(l)]; }
  std::size_t bias_offset(int l) const { return b_offset_[std::size_t(l)]; }
  bool has_skip() const { return skip_; }
  std::size_t skip_offset() const { return skip_offset_; }

  /// PyTorch's default Linear init (uniform ±1/√fan_in for weights and biases) into theta.
  void init(float* theta, rng& g) const {
    for (int l = 0; l < layers(); ++l) {
      const double bound = 1.0 / std::sqrt(double(dims_[std::size_t(l)]));
      float* w = theta + w_offset_[std::size_t(l)];
      for (std::size_t i = 0; i < std::size_t(dims_[std::size_t(l)]) * std::size_t(dims_[std::size_t(l) + 1]); ++i)
        w[i] = float(g.uniform(-bound, bound));
      float* b = theta + b_offset_[std::size_t(l)];
      for (int i = 0; i < dims_[std::size_t(l) + 1]; ++i) b[i] = float(g.uniform(-bound, bound));
    }
    if (skip_) {
      const double bound = 1.0 / std::sqrt(double(in()));
      float* w = theta + skip_offset_;
      for (std::size_t i = 0; i < std::size_t(in()) * std::size_t(out()); ++i) w[i] = float(g.uniform(-bound, bound));
    }
  }

  /// Activations of a forward pass (pre-activations kept for the backward pass).
  struct cache {
    std::vector<std::vector<float>> pre;   ///< layer outputs before SiLU (last: the output)
    std::vector<std::vector<float>> post;  ///< inputs of each layer (post[0] = the input)
    int rows = 0;
  };

  /// Y (rows by out) = MLP(X) for X rows by in; fills `c` for `backward`. Serial when called
  /// inside a parallel region.
  void forward(const float* theta, const float* X, int rows, cache& c) const {
    c.rows = rows;
    c.pre.resize(std::size_t(layers()));
    c.post.resize(std::size_t(layers()));
    c.post[0].assign(X, X + std::size_t(rows) * std::size_t(in()));
    for (int l = 0; l < layers(); ++l) {
      const int a = dims_[std::size_t(l)], b = dims_[std::size_t(l) + 1];
      std::vector<float>& y = c.pre[std::size_t(l)];
      y.resize(std::size_t(rows) * std::size_t(b));
      nn::gemm(false, true, rows, b, a, 1.0f, c.post[std::size_t(l)].data(), a, theta + w_offset_[std::size_t(l)], a,
               0.0f, y.data(), b);
      const float* bias = theta + b_offset_[std::size_t(l)];
      for (int r = 0; r < rows; ++r)
        for (int j = 0; j < b; ++j) y[std::size_t(r) * std::size_t(b) + std::size_t(j)] += bias[j];
      if (l + 1 < layers()) {
        std::vector<float>& z = c.post[std::size_t(l) + 1];
        z.resize(y.size());
        for (std::size_t i = 0; i < y.size(); ++i) z[i] = y[i] / (1.0f + std::exp(-y[i]));
      }
    }
    if (skip_)
      nn::gemm(false, true, rows, out(), in(), 1.0f, c.post[0].data(), in(), theta + skip_offset_, in(), 1.0f,
               c.pre.back().data(), out());
  }
  const std::vector<float>& output(const cache& c) const { return c.pre.back(); }

  /// Back-propagates dY (rows by out): dX (rows by in, resized) when wanted, and adds the
  /// parameter gradient to grad when given.
  void backward(const float* theta, const cache& c, const float* dY, std::vector<float>* dX, float* grad) const {
    const int rows = c.rows;
    std::vector<float> d(dY, dY + std::size_t(rows) * std::size_t(out())), prev;
    if (skip_ && grad)
      nn::gemm(true, false, out(), in(), rows, 1.0f, dY, out(), c.post[0].data(), in(), 1.0f, grad + skip_offset_,
               in());
    for (int l = layers() - 1; l >= 0; --l) {
      const int a = dims_[std::size_t(l)], b = dims_[std::size_t(l) + 1];
      if (grad) {
        nn::gemm(true, false, b, a, rows, 1.0f, d.data(), b, c.post[std::size_t(l)].data(), a, 1.0f,
                 grad + w_offset_[std::size_t(l)], a);
        float* gb = grad + b_offset_[std::size_t(l)];
        for (int r = 0; r < rows; ++r)
          for (int j = 0; j < b; ++j) gb[j] += d[std::size_t(r) * std::size_t(b) + std::size_t(j)];
      }
      if (l == 0 && !dX) break;
      prev.resize(std::size_t(rows) * std::size_t(a));
      nn::gemm(false, false, rows, a, b, 1.0f, d.data(), b, theta + w_offset_[std::size_t(l)], a, 0.0f, prev.data(), a);
      if (l > 0) {
        const std::vector<float>& x = c.pre[std::size_t(l) - 1];
        for (std::size_t i = 0; i < prev.size(); ++i) {
          const float s = 1.0f / (1.0f + std::exp(-x[i]));
          prev[i] *= s * (1.0f + x[i] * (1.0f - s));
        }
      }
      d.swap(prev);
    }
    if (dX) {
      if (skip_)
        nn::gemm(false, false, rows, in(), out(), 1.0f, dY, out(), theta + skip_offset_, in(), 1.0f, d.data(), in());
      *dX = std::move(d);
    }
  }

 private:
  std::vector<int> dims_;
  std::vector<std::size_t> w_offset_, b_offset_;
  bool skip_ = false;
  std::size_t skip_offset_ = 0;
  std::size_t size_ = 0;
};

/// The shape of a learned codec.
struct learned_codec_config {
  int points_per_strand = 100;
  int latent = 64;
  int hidden = 256;
  int encoder_hidden_layers = 2;
  int decoder_hidden_layers = 3;
  float offset_scale = 0.004f;  ///< metres per unit of the networks' segment values
};

/// The learned strand codec (see the file comment).
class learned_strand_codec final : public strand_codec {
 public:
  learned_strand_codec() = default;
  explicit learned_strand_codec(const learned_codec_config& config, std::string name = "learned")
      : config_(config), name_(std::move(name)) {
    const learned_codec_config& c = config_;
    if (c.points_per_strand < 2 || c.latent < 1 || c.hidden < 1 || c.encoder_hidden_layers < 0 ||
        c.decoder_hidden_layers < 0 || !(c.offset_scale > 0) || !std::isfinite(c.offset_scale))
      throw error("invalid learned codec settings", "learned_strand_codec");
    const int S = 3 * (c.points_per_strand - 1);
    std::vector<int> e{S}, d{c.latent};
    for (int i = 0; i < c.encoder_hidden_layers; ++i) e.push_back(c.hidden);
    e.push_back(2 * c.latent);
    for (int i = 0; i < c.decoder_hidden_layers; ++i) d.push_back(c.hidden);
    d.push_back(S);
    encoder_ = codec_mlp(e, true);
    decoder_ = codec_mlp(d, true);
    theta_.assign(encoder_.parameter_count() + decoder_.parameter_count(), 0.0f);
  }

  const learned_codec_config& config() const { return config_; }
  const codec_mlp& encoder_net() const { return encoder_; }
  const codec_mlp& decoder_net() const { return decoder_; }
  /// All parameters: the encoder's, then the decoder's.
  std::vector<float>& parameters() { return theta_; }
  const std::vector<float>& parameters() const { return theta_; }
  const float* encoder_parameters() const { return theta_.data(); }
  const float* decoder_parameters() const { return theta_.data() + encoder_.parameter_count(); }
  std::size_t encoder_parameter_count() const { return encoder_.parameter_count(); }

  void init(rng& g) {
    encoder_.init(theta_.data(), g);
    decoder_.init(theta_.data() + encoder_.parameter_count(), g);
  }

  int latent_size() const override { return config_.latent; }
  int points_per_strand() const override { return config_.points_per_strand; }
  std::string name() const override { return name_; }
  void set_name(std::string n) { name_ = std::move(n); }

  /// Segment values (rows by 3(L−1), in units of offset_scale) → points (rows by 3L).
  void segments_to_points(const float* y, int rows, float* X) const {
    const int L = config_.points_per_strand;
    const float s = config_.offset_scale;
    for (int r = 0; r < rows; ++r) {
      float* x = X + std::size_t(r) * std::size_t(3 * L);
      const float* yr = y + std::size_t(r) * std::size_t(3 * (L - 1));
      x[0] = x[1] = x[2] = 0.0f;
      for (int j = 1; j < L; ++j)
        for (int c = 0; c < 3; ++c) x[3 * j + c] = x[3 * (j - 1) + c] + s * yr[3 * (j - 1) + c];
    }
  }
  /// dLoss/dpoints (rows by 3L) → dLoss/dsegment values (rows by 3(L−1)): reverse cumulative sums.
  void points_grad_to_segments(const float* dX, int rows, float* dy) const {
    const int L = config_.points_per_strand;
    const float s = config_.offset_scale;
    for (int r = 0; r < rows; ++r) {
      const float* g = dX + std::size_t(r) * std::size_t(3 * L);
      float* d = dy + std::size_t(r) * std::size_t(3 * (L - 1));
      float acc[3] = {0, 0, 0};
      for (int j = L - 1; j >= 1; --j)
        for (int c = 0; c < 3; ++c) {
          acc[c] += g[3 * j + c];
          d[3 * (j - 1) + c] = s * acc[c];
        }
    }
  }
  /// Points (rows by 3L) → encoder input (rows by 3(L−1)).
  void points_to_segments(const float* X, int rows, float* y) const {
    const int L = config_.points_per_strand;
    const float inv = 1.0f / config_.offset_scale;
    for (int r = 0; r < rows; ++r) {
      const float* x = X + std::size_t(r) * std::size_t(3 * L);
      float* yr = y + std::size_t(r) * std::size_t(3 * (L - 1));
      for (int i = 0; i < 3 * (L - 1); ++i) yr[i] = (x[i + 3] - x[i]) * inv;
    }
  }

  void decode(const strand_rows& Z, strand_rows& X) const override {
    check(Z.cols() == config_.latent, "latents have the wrong width", "learned_strand_codec::decode");
    const int K = int(Z.rows()), L = config_.points_per_strand;
    X.resize(K, 3 * L);
    for_blocks(K, [&](int lo, int hi) {
      codec_mlp::cache c;
      decoder_.forward(decoder_parameters(), Z.data() + std::size_t(lo) * std::size_t(config_.latent), hi - lo, c);
      segments_to_points(decoder_.output(c).data(), hi - lo, X.data() + std::size_t(lo) * std::size_t(3 * L));
    });
  }
  void decode_backward(const strand_rows& Z, const strand_rows& dX, strand_rows& dZ) const override {
    const int K = int(Z.rows()), L = config_.points_per_strand, C = config_.latent;
    check(Z.cols() == C, "latents have the wrong width", "learned_strand_codec::decode_backward");
    check(dX.rows() == K && dX.cols() == 3 * L, "dX has the wrong shape", "learned_strand_codec::decode_backward");
    dZ.resize(K, C);
    for_blocks(K, [&](int lo, int hi) {
      codec_mlp::cache c;
      decoder_.forward(decoder_parameters(), Z.data() + std::size_t(lo) * std::size_t(C), hi - lo, c);
      std::vector<float> dy(std::size_t(hi - lo) * std::size_t(3 * (L - 1))), dz;
      points_grad_to_segments(dX.data() + std::size_t(lo) * std::size_t(3 * L), hi - lo, dy.data());
      decoder_.backward(decoder_parameters(), c, dy.data(), &dz, nullptr);
      std::copy(dz.begin(), dz.end(), dZ.data() + std::size_t(lo) * std::size_t(C));
    });
  }
  void encode(const strand_rows& X, strand_rows& Z) const override {
    const int K = int(X.rows()), L = config_.points_per_strand, C = config_.latent;
    check(X.cols() == 3 * L, "X has the wrong width", "learned_strand_codec::encode");
    Z.resize(K, C);
    for_blocks(K, [&](int lo, int hi) {
      std::vector<float> seg(std::size_t(hi - lo) * std::size_t(3 * (L - 1)));
      points_to_segments(X.data() + std::size_t(lo) * std::size_t(3 * L), hi - lo, seg.data());
      codec_mlp::cache c;
      encoder_.forward(encoder_parameters(), seg.data(), hi - lo, c);
      const std::vector<float>& out = encoder_.output(c);
      for (int r = 0; r < hi - lo; ++r)
        for (int k = 0; k < C; ++k) Z(lo + r, k) = out[std::size_t(r) * std::size_t(2 * C) + std::size_t(k)];
    });
  }

 private:
  static void check(bool ok, const char* what, const char* where) {
    if (!ok) throw error(what, where);
  }
  /// Runs body(lo, hi) on blocks of rows, in parallel over blocks (each block's GEMMs serial);
  /// a block's result does not depend on the thread count.
  template <class Body>
  static void for_blocks(int K, Body&& body) {
    const int block = 256;
    const int blocks = (K + block - 1) / block;
    parallel_for(0, std::size_t(blocks), [&](std::size_t b) {
      const int lo = int(b) * block;
      body(lo, std::min(K, lo + block));
    });
  }

  learned_codec_config config_;
  std::string name_ = "learned";
  codec_mlp encoder_, decoder_;
  std::vector<float> theta_;
};

/// The tensors of a codec's parameters, named like a PyTorch state_dict.
inline std::vector<std::pair<std::string, nn::tensor>> learned_codec_tensors(const learned_strand_codec& codec,
                                                                             const std::vector<float>& theta) {
  std::vector<std::pair<std::string, nn::tensor>> t;
  auto add = [&](const codec_mlp& net, const float* p, const std::string& prefix) {
    for (int l = 0; l < net.layers(); ++l) {
      const int a = net.dims()[std::size_t(l)], b = net.dims()[std::size_t(l) + 1];
      const float* w = p + net.weight_offset(l);
      const float* bias = p + net.bias_offset(l);
      t.emplace_back(prefix + "." + std::to_string(l) + ".weight",
                     nn::tensor(nn::tensor_shape{b, a}, std::vector<float>(w, w + std::size_t(a) * std::size_t(b))));
      t.emplace_back(prefix + "." + std::to_string(l) + ".bias",
                     nn::tensor(nn::tensor_shape{b}, std::vector<float>(bias, bias + b)));
    }
    if (net.has_skip()) {
      const float* w = p + net.skip_offset();
      t.emplace_back(prefix + ".skip.weight",
                     nn::tensor(nn::tensor_shape{net.out(), net.in()},
                                std::vector<float>(w, w + std::size_t(net.in()) * std::size_t(net.out()))));
    }
  };
  add(codec.encoder_net(), theta.data(), "encoder");
  add(codec.decoder_net(), theta.data() + codec.encoder_parameter_count(), "decoder");
  return t;
}

inline std::vector<std::pair<std::string, std::string>> learned_codec_metadata(const learned_strand_codec& codec) {
  const learned_codec_config& c = codec.config();
  char scale[32];
  std::snprintf(scale, sizeof scale, "%.9g", double(c.offset_scale));
  return {{"format", "geomhair-learned-strand-codec"},
          {"version", "1"},
          {"name", codec.name()},
          {"points_per_strand", std::to_string(c.points_per_strand)},
          {"latent", std::to_string(c.latent)},
          {"hidden", std::to_string(c.hidden)},
          {"encoder_hidden_layers", std::to_string(c.encoder_hidden_layers)},
          {"decoder_hidden_layers", std::to_string(c.decoder_hidden_layers)},
          {"offset_scale", scale},
          {"activation", "silu"},
          {"units", "metres"}};
}

/// The bytes of a codec's safetensors file; `extra` metadata is appended.
inline std::string learned_codec_bytes(const learned_strand_codec& codec,
                                       const std::vector<std::pair<std::string, std::string>>& extra = {}) {
  auto meta = learned_codec_metadata(codec);
  for (const auto& kv : extra) meta.push_back(kv);
  return nn::safetensors_bytes(learned_codec_tensors(codec, codec.parameters()), meta);
}

/// The value of metadata `key` ("" when absent).
inline std::string safetensors_meta(const nn::safetensors_content& content, const std::string& key) {
  for (const auto& kv : content.metadata)
    if (kv.first == key) return kv.second;
  return {};
}

/// True when the safetensors content is a learned codec.
inline bool is_learned_codec(const nn::safetensors_content& content) {
  return safetensors_meta(content, "format") == "geomhair-learned-strand-codec";
}

/// A learned codec from parsed safetensors, validated (metadata, shapes, finite values);
/// `source` names the file in errors.
inline learned_strand_codec learned_codec_from_content(const nn::safetensors_content& content,
                                                       const std::string& source) {
  if (!is_learned_codec(content)) throw error("not a geomhair learned strand codec (metadata format)", source);
  auto integer = [&](const char* key) {
    const std::string v = safetensors_meta(content, key);
    try {
      std::size_t used = 0;
      const long x = std::stol(v, &used);
      if (used != v.size() || x < 0 || x > 100000) throw 0;
      return int(x);
    } catch (...) {
      throw error(std::string("metadata ") + key + " is missing or not a small integer ('" + v + "')", source);
    }
  };
  learned_codec_config c;
  c.points_per_strand = integer("points_per_strand");
  c.latent = integer("latent");
  c.hidden = integer("hidden");
  c.encoder_hidden_layers = integer("encoder_hidden_layers");
  c.decoder_hidden_layers = integer("decoder_hidden_layers");
  try {
    c.offset_scale = std::stof(safetensors_meta(content, "offset_scale"));
  } catch (...) {
    throw error("metadata offset_scale is missing or not a number", source);
  }
  if (safetensors_meta(content, "activation") != "silu") throw error("unsupported activation (need silu)", source);
  std::string name = safetensors_meta(content, "name");
  learned_strand_codec codec = [&] {
    try {
      return learned_strand_codec(c, name.empty() ? "learned" : name);
    } catch (const error& e) {
      throw error(e.message(), source);
    }
  }();
  // Every expected tensor present with its shape, finite; nothing else.
  const auto expected = learned_codec_tensors(codec, codec.parameters());
  if (content.tensors.size() != expected.size())
    throw error(
        "expected " + std::to_string(expected.size()) + " tensors, found " + std::to_string(content.tensors.size()),
        source);
  std::vector<float>& theta = codec.parameters();
  std::size_t at = 0;
  for (const auto& e : expected) {
    const nn::tensor* t = content.find(e.first);
    if (!t) throw error("missing tensor " + e.first, source);
    if (!(t->shape() == e.second.shape()))
      throw error("tensor " + e.first + " has shape " + t->shape().str() + ", expected " + e.second.shape().str(),
                  source);
    for (nn::index_t i = 0; i < t->numel(); ++i)
      if (!std::isfinite(t->data()[i])) throw error("tensor " + e.first + " has a non-finite value", source);
    // learned_codec_tensors lists each net's layers in parameter order (weight, bias, ...).
    std::copy(t->data(), t->data() + t->numel(), theta.begin() + std::ptrdiff_t(at));
    at += std::size_t(t->numel());
  }
  return codec;
}

inline learned_strand_codec parse_learned_codec(std::string_view bytes, const std::string& source) {
  return learned_codec_from_content(nn::parse_safetensors(bytes, source), source);
}
inline learned_strand_codec read_learned_codec(const std::string& path) {
  return parse_learned_codec(read_file(path), path);
}
inline void write_learned_codec(const std::string& path, const learned_strand_codec& codec,
                                const std::vector<std::pair<std::string, std::string>>& extra = {}) {
  write_file_atomically(path, learned_codec_bytes(codec, extra));
}

}  // namespace geomhair
