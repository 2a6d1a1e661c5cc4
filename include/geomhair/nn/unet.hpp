#pragma once
/// \file unet.hpp
/// A conditional U-Net for diffusion priors on latent maps (the latent-diffusion layout, small).
///
/// x [N, H, W, in_channels] → [N, H, W, out_channels]. Per level l (channels[l]): res_blocks
/// residual blocks (group norm, SiLU, 3×3 convs), each followed by an attention block when l is
/// in attention_levels; a stride-2 conv between levels. A middle block (residual, attention,
/// residual), then the decoder mirrors the encoder with skip connections (res_blocks + 1 blocks
/// per level, nearest ×2 upsampling + 3×3 conv between levels).
///
/// Conditioning: a noise-level embedding (sinusoidal of the given scalar per sample, then
/// Linear–SiLU–Linear) is projected and added inside every residual block; a conditioning
/// vector c [N, cond_dim] modulates every residual block by FiLM (h·(1 + γ(c)) + β(c) after the
/// second group norm) and is attended to by cross-attention in every attention block (as one
/// token; c [N, Lc, cond_dim] gives Lc tokens, and FiLM uses their mean).
///
/// Parameter names: conv_in, time_embed.{0,2}, down.<l>.res.<i>.{norm1,conv1,emb_proj,norm2,
/// film,conv2,skip}, down.<l>.attn.<i>.{norm,norm1,attn1,norm2,attn2,proj_out},
/// down.<l>.downsample, mid.{res1,attn,res2}, up.<l>.res.<i>, up.<l>.attn.<i>, up.<l>.upsample,
/// norm_out, conv_out (tests/nn/torch_peer.py builds the same tree in PyTorch).

#include <algorithm>
#include <string>
#include <vector>

#include "../core/error.hpp"
#include "attention.hpp"
#include "embedding.hpp"
#include "layers.hpp"
#include "module.hpp"

namespace geomhair {
namespace nn {

struct unet_options {
  index_t in_channels = 64;
  index_t out_channels = 64;
  std::vector<index_t> channels = {64, 128};  ///< per level
  int res_blocks = 2;
  std::vector<int> attention_levels = {1};  ///< levels (indices into channels) with attention
  bool mid_attention = true;
  int heads = 4;
  int norm_groups = 32;
  index_t embed_dim = 0;        ///< noise embedding width; 0 = 4·channels[0]
  index_t cond_dim = 0;         ///< conditioning vector size; 0 = unconditional
  bool film = true;             ///< FiLM from the conditioning vector in residual blocks
  bool cross_attention = true;  ///< attention blocks attend to the conditioning tokens
};

namespace detail {

struct unet_res_block {
  group_norm_layer norm1, norm2;
  conv2d_layer conv1, conv2, skip;
  linear_layer emb_proj, film;
  index_t out = 0;
  bool has_skip = false, has_film = false;

  unet_res_block() = default;
  unet_res_block(parameter_store& s, const std::string& name, index_t in, index_t out_, const unet_options& o,
                 index_t emb, rng& g)
      : out(out_) {
    norm1 = group_norm_layer(s, join_name(name, "norm1"), norm_groups_for(in, o.norm_groups), in);
    conv1 = conv2d_layer(s, join_name(name, "conv1"), in, out, 3, g, conv2d_options::make(1, 1));
    emb_proj = linear_layer(s, join_name(name, "emb_proj"), emb, out, g);
    norm2 = group_norm_layer(s, join_name(name, "norm2"), norm_groups_for(out, o.norm_groups), out);
    has_film = o.film && o.cond_dim > 0;
    if (has_film) film = linear_layer(s, join_name(name, "film"), o.cond_dim, 2 * out, g);
    conv2 = conv2d_layer(s, join_name(name, "conv2"), out, out, 3, g, conv2d_options::make(1, 1));
    has_skip = in != out;
    if (has_skip) skip = conv2d_layer(s, join_name(name, "skip"), in, out, 1, g);
  }
  var operator()(const var& x, const var& emb_act, const var& cond_vec) const {
    const index_t N = x.dim(0);
    var h = conv1(silu(norm1(x)));
    h = h + reshape(emb_proj(emb_act), {N, 1, 1, out});
    h = norm2(h);
    if (has_film && cond_vec.defined()) {
      const var f = film(cond_vec);
      h = h + h * reshape(slice(f, 1, 0, out), {N, 1, 1, out}) + reshape(slice(f, 1, out, 2 * out), {N, 1, 1, out});
    }
    h = conv2(silu(h));
    return (has_skip ? skip(x) : x) + h;
  }
};

struct unet_attn_block {
  group_norm_layer norm;
  layer_norm_layer norm1, norm2;
  attention_layer attn1, attn2;
  linear_layer proj_out;
  bool cross = false;

  unet_attn_block() = default;
  unet_attn_block(parameter_store& s, const std::string& name, index_t c, const unet_options& o, rng& g) {
    norm = group_norm_layer(s, join_name(name, "norm"), norm_groups_for(c, o.norm_groups), c);
    norm1 = layer_norm_layer(s, join_name(name, "norm1"), c);
    attn1 = attention_layer(s, join_name(name, "attn1"), c, c, o.heads, c / o.heads, g);
    cross = o.cross_attention && o.cond_dim > 0;
    if (cross) {
      norm2 = layer_norm_layer(s, join_name(name, "norm2"), c);
      attn2 = attention_layer(s, join_name(name, "attn2"), c, o.cond_dim, o.heads, c / o.heads, g);
    }
    proj_out = linear_layer(s, join_name(name, "proj_out"), c, c, g);
  }
  var operator()(const var& x, const var& context) const {
    const index_t N = x.dim(0), H = x.dim(1), W = x.dim(2), C = x.dim(3);
    var t = reshape(norm(x), {N, H * W, C});
    t = t + attn1(norm1(t));
    if (cross && context.defined()) t = t + attn2(norm2(t), context);
    return x + reshape(proj_out(t), {N, H, W, C});
  }
};

}  // namespace detail

/// The conditional U-Net (see the file comment).
struct unet {
  unet_options options;
  conv2d_layer conv_in, conv_out;
  linear_layer time_embed0, time_embed2;
  struct level {
    std::vector<detail::unet_res_block> res;
    std::vector<detail::unet_attn_block> attn;  // empty or one per res block
    conv2d_layer resample;                      // downsample (encoder) or upsample conv (decoder)
    bool has_resample = false;
  };
  std::vector<level> down, up;  // up[l] is the decoder level of channels[l]
  detail::unet_res_block mid_res1, mid_res2;
  detail::unet_attn_block mid_attn;
  group_norm_layer norm_out;

  unet() = default;
  unet(parameter_store& s, const std::string& name, const unet_options& o, rng& g) : options(o) {
    if (o.channels.empty() || o.res_blocks < 1 || o.heads < 1) throw error("bad U-Net options", "nn::unet");
    for (index_t c : o.channels)
      if (c % o.heads) throw error("heads must divide every level's channels", "nn::unet");
    const index_t emb = o.embed_dim > 0 ? o.embed_dim : 4 * o.channels[0];
    options.embed_dim = emb;
    const std::size_t L = o.channels.size();
    auto has_attn = [&](std::size_t l) {
      return std::find(o.attention_levels.begin(), o.attention_levels.end(), static_cast<int>(l)) !=
             o.attention_levels.end();
    };
    conv_in =
        conv2d_layer(s, join_name(name, "conv_in"), o.in_channels, o.channels[0], 3, g, conv2d_options::make(1, 1));
    time_embed0 = linear_layer(s, join_name(name, "time_embed.0"), o.channels[0], emb, g);
    time_embed2 = linear_layer(s, join_name(name, "time_embed.2"), emb, emb, g);
    std::vector<index_t> skips = {o.channels[0]};
    index_t ch = o.channels[0];
    down.resize(L);
    for (std::size_t l = 0; l < L; ++l) {
      const std::string base = join_name(name, "down." + std::to_string(l));
      for (int i = 0; i < o.res_blocks; ++i) {
        down[l].res.emplace_back(s, base + ".res." + std::to_string(i), ch, o.channels[l], o, emb, g);
        ch = o.channels[l];
        if (has_attn(l)) down[l].attn.emplace_back(s, base + ".attn." + std::to_string(i), ch, o, g);
        skips.push_back(ch);
      }
      if (l + 1 < L) {
        down[l].resample = conv2d_layer(s, base + ".downsample", ch, ch, 3, g, conv2d_options::make(2, 1));
        down[l].has_resample = true;
        skips.push_back(ch);
      }
    }
    mid_res1 = detail::unet_res_block(s, join_name(name, "mid.res1"), ch, ch, o, emb, g);
    if (o.mid_attention) mid_attn = detail::unet_attn_block(s, join_name(name, "mid.attn"), ch, o, g);
    mid_res2 = detail::unet_res_block(s, join_name(name, "mid.res2"), ch, ch, o, emb, g);
    up.resize(L);
    for (std::size_t li = L; li-- > 0;) {
      const std::string base = join_name(name, "up." + std::to_string(li));
      for (int i = 0; i <= o.res_blocks; ++i) {
        const index_t skip_ch = skips.back();
        skips.pop_back();
        up[li].res.emplace_back(s, base + ".res." + std::to_string(i), ch + skip_ch, o.channels[li], o, emb, g);
        ch = o.channels[li];
        if (has_attn(li)) up[li].attn.emplace_back(s, base + ".attn." + std::to_string(i), ch, o, g);
      }
      if (li > 0) {
        up[li].resample = conv2d_layer(s, base + ".upsample", ch, ch, 3, g, conv2d_options::make(1, 1));
        up[li].has_resample = true;
      }
    }
    norm_out = group_norm_layer(s, join_name(name, "norm_out"), norm_groups_for(ch, o.norm_groups), ch);
    conv_out = conv2d_layer(s, join_name(name, "conv_out"), ch, o.out_channels, 3, g, conv2d_options::make(1, 1));
  }

  /// x [N, H, W, in], noise [N] (the scalar embedded, e.g. EDM's c_noise), cond [N, cond_dim]
  /// or [N, Lc, cond_dim] (may be undefined: no FiLM, no cross-attention). H and W must be
  /// divisible by 2^(levels − 1).
  var operator()(const var& x, const var& noise, const var& cond = var()) const {
    if (x.rank() != 4 || x.dim(3) != options.in_channels)
      throw error("input must be [N, H, W, " + std::to_string(options.in_channels) + "], got " + x.shape().str(),
                  "nn::unet");
    const index_t N = x.dim(0);
    const index_t factor = index_t(1) << (options.channels.size() - 1);
    if (x.dim(1) % factor || x.dim(2) % factor)
      throw error("H and W must be multiples of " + std::to_string(factor), "nn::unet");
    const var emb = time_embed2(silu(time_embed0(sinusoidal_embedding(noise, options.channels[0]))));
    const var emb_act = silu(emb);
    var cond_vec, context;
    if (cond.defined() && options.cond_dim > 0) {
      if (cond.rank() == 2) {
        cond_vec = cond;
        context = reshape(cond, {N, 1, options.cond_dim});
      } else {
        context = cond;
        cond_vec = mean(cond, 1);
      }
    }
    std::vector<var> hs;
    var h = conv_in(x);
    hs.push_back(h);
    for (const level& lv : down) {
      for (std::size_t i = 0; i < lv.res.size(); ++i) {
        h = lv.res[i](h, emb_act, cond_vec);
        if (!lv.attn.empty()) h = lv.attn[i](h, context);
        hs.push_back(h);
      }
      if (lv.has_resample) {
        h = lv.resample(h);
        hs.push_back(h);
      }
    }
    h = mid_res1(h, emb_act, cond_vec);
    if (options.mid_attention) h = mid_attn(h, context);
    h = mid_res2(h, emb_act, cond_vec);
    for (std::size_t li = up.size(); li-- > 0;) {
      const level& lv = up[li];
      for (std::size_t i = 0; i < lv.res.size(); ++i) {
        h = concat({h, hs.back()}, -1);
        hs.pop_back();
        h = lv.res[i](h, emb_act, cond_vec);
        if (!lv.attn.empty()) h = lv.attn[i](h, context);
      }
      if (lv.has_resample) h = lv.resample(upsample_nearest(h, 2 * h.dim(1), 2 * h.dim(2)));
    }
    return conv_out(silu(norm_out(h)));
  }
};

}  // namespace nn
}  // namespace geomhair
