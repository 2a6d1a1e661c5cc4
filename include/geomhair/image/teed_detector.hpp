#pragma once
/// \file teed_detector.hpp
/// TEED (nn/teed.hpp) as an `edge_detector`: the head-light render in, TEED's fused edge
/// probability out.
///
/// The grey render in [0, 1] becomes TEED's input as TEED prepares a photograph: the grey
/// value times 255 in all three channels, minus the BGR mean [104.007, 116.669, 122.679]. The
/// image is padded with background (0) to a multiple of 8 on the right and bottom, and the
/// output cropped back. `strength` is the sigmoid of the fused map; TEED gives no orientation
/// (the skeleton paths give it, as in the paper).
///
/// Weights: any safetensors file with TEED's parameter names (the released PyTorch checkpoints,
/// converted with python/teed_convert.py, or what `geomhair teed-train` writes).

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "../core/error.hpp"
#include "../core/random.hpp"
#include "../nn/safetensors.hpp"
#include "../nn/tape.hpp"
#include "../nn/teed.hpp"
#include "edge_detector.hpp"

namespace geomhair {

/// TEED's parameters and network (one object: the network points into its store).
struct teed_model {
  nn::parameter_store store;
  nn::teed net;
  explicit teed_model(std::uint64_t seed = 0) {
    rng g(seed);
    net = nn::teed(store, "", g);
  }
  teed_model(const teed_model&) = delete;
  teed_model& operator=(const teed_model&) = delete;
};

/// TEED with the weights in safetensors `bytes` (every TEED tensor, no other; `source` names
/// them in errors).
inline std::shared_ptr<teed_model> load_teed_model(std::string_view bytes, const std::string& source) {
  auto m = std::make_shared<teed_model>();
  nn::load_state_dict(m->store, nn::parse_safetensors(bytes, source), true, source);
  return m;
}

/// Writes TEED's input for grey image `grey` (values in [0, 1]) into dst [H, W, 3] at the top
/// left of a W by H frame (the rest is background); see the file comment.
inline void teed_prepare_input(const float_image& grey, float* dst, int W, int H) {
  const float mean[3] = {104.007f, 116.669f, 122.679f};
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float v = x < grey.width && y < grey.height ? 255.0f * grey(x, y) : 0.0f;
      float* o = dst + (std::size_t(y) * std::size_t(W) + std::size_t(x)) * 3;
      for (int c = 0; c < 3; ++c) o[c] = v - mean[c];
    }
}

/// The fused edge probabilities of same-sized grey images, in one batch.
inline std::vector<float_image> teed_edge_maps(const teed_model& model, const std::vector<const float_image*>& images) {
  if (images.empty()) return {};
  const int w = images[0]->width, h = images[0]->height;
  for (const float_image* im : images)
    if (!im || im->width != w || im->height != h || im->channels != 1 || im->empty())
      throw error("images must be single-channel, non-empty and of one size", "teed_edge_maps");
  const int W = (w + 7) / 8 * 8, H = (h + 7) / 8 * 8;
  const nn::index_t N = nn::index_t(images.size());
  nn::tensor x({N, H, W, 3});
  for (nn::index_t b = 0; b < N; ++b)
    teed_prepare_input(*images[std::size_t(b)], x.data() + std::size_t(b) * std::size_t(H) * W * 3, W, H);
  nn::tape t;
  nn::no_grad guard(t);
  const std::vector<nn::var> outs = model.net(t.input(x));
  const nn::tensor& fused = outs.back().value();
  std::vector<float_image> maps;
  for (nn::index_t b = 0; b < N; ++b) {
    float_image m(w, h, 1, 0.0f);
    const float* f = fused.data() + std::size_t(b) * std::size_t(H) * std::size_t(W);
    for (int y = 0; y < h; ++y)
      for (int xx = 0; xx < w; ++xx)
        m(xx, y) = 1.0f / (1.0f + std::exp(-f[std::size_t(y) * std::size_t(W) + std::size_t(xx)]));
    maps.push_back(std::move(m));
  }
  return maps;
}

/// The detector (strength: TEED's fused edge probability).
inline edge_detector teed_detector(std::shared_ptr<const teed_model> model) {
  if (!model) throw error("no TEED model", "teed_detector");
  return [model](const float_image& image) {
    const float_image grey = image.channels == 1 ? image : to_grey(image);
    edge_response r;
    r.strength = std::move(teed_edge_maps(*model, {&grey})[0]);
    return r;
  };
}

}  // namespace geomhair
