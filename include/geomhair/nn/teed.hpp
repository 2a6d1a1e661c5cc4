#pragma once
/// \file teed.hpp
/// TEED, the Tiny and Efficient Edge Detector (xavysp/TEED, `ted.py`, class TED): 58,910
/// parameters, smish activations, depthwise-convolution fusion.
///
/// Parameter names are those of the released PyTorch checkpoints (block_1.conv1.weight,
/// dblock_3.denselayer1.conv1.weight, up_block_3.features.2.weight, block_cat.DWconv1.weight,
/// ...), so a checkpoint converted to safetensors loads with load_safetensors(store, path).
/// Weights start as TEED initialises them: Xavier-normal weights, zero biases.
///
/// Input: [N, H, W, 3] with H and W multiples of 4 (TEED resizes to multiples of 8), BGR with
/// the mean [104.007, 116.669, 122.679] subtracted and not divided by 255 (the caller prepares
/// it). Output: four edge logit maps [N, H, W, 1] (three scales and the fused one, last).

#include <string>
#include <vector>

#include "../core/error.hpp"
#include "layers.hpp"
#include "module.hpp"

namespace geomhair {
namespace nn {

struct teed {
  struct double_conv {
    conv2d_layer conv1, conv2;
    bool use_act = true;
  };
  double_conv block_1, block_2;
  conv2d_layer dense_conv1, dense_conv2;  // dblock_3.denselayer1
  conv2d_layer side_1, pre_dense_3;
  std::vector<conv2d_layer> up_conv[3];
  std::vector<conv_transpose2d_layer> up_deconv[3];
  conv2d_layer dw_conv1, dw_conv2;

  teed() = default;
  teed(parameter_store& s, const std::string& name, rng& g) {
    auto conv = [&](const std::string& n, index_t in, index_t out, int k, conv2d_options o) {
      conv2d_layer c(s, join_name(name, n), in, out, k, g, o);
      init_xavier_normal(c.weight->value, g);
      c.bias->value.set_zero();
      return c;
    };
    block_1 = {conv("block_1.conv1", 3, 16, 3, conv2d_options::make(2, 1)),
               conv("block_1.conv2", 16, 16, 3, conv2d_options::make(1, 1)), true};
    block_2 = {conv("block_2.conv1", 16, 32, 3, conv2d_options::make(1, 1)),
               conv("block_2.conv2", 32, 32, 3, conv2d_options::make(1, 1)), false};
    dense_conv1 = conv("dblock_3.denselayer1.conv1", 32, 48, 3, conv2d_options::make(1, 2));
    dense_conv2 = conv("dblock_3.denselayer1.conv2", 48, 48, 3, conv2d_options::make(1, 0));
    side_1 = conv("side_1.conv", 16, 32, 1, conv2d_options::make(2, 0));
    pre_dense_3 = conv("pre_dense_3.conv", 32, 48, 1, conv2d_options::make(1, 0));
    const index_t up_in[3] = {16, 32, 48};
    const int up_scale[3] = {1, 1, 2};
    const int all_pads[5] = {0, 0, 1, 3, 7};
    for (int b = 0; b < 3; ++b) {
      index_t in = up_in[b];
      const int k = 1 << up_scale[b];
      for (int i = 0; i < up_scale[b]; ++i) {
        const index_t out = i == up_scale[b] - 1 ? 1 : 16;
        const std::string base = "up_block_" + std::to_string(b + 1) + ".features.";
        up_conv[b].push_back(conv(base + std::to_string(3 * i), in, out, 1, conv2d_options::make(1, 0)));
        conv_transpose2d_layer t(s, join_name(name, base + std::to_string(3 * i + 2)), out, out, k, g,
                                 conv2d_options::make(2, all_pads[up_scale[b]]));
        init_xavier_normal(t.weight->value, g);
        t.bias->value.set_zero();
        up_deconv[b].push_back(t);
        in = out;
      }
    }
    dw_conv1 = conv("block_cat.DWconv1", 3, 24, 3, conv2d_options::make(1, 1, 1, 3));
    dw_conv2 = conv("block_cat.DWconv2", 24, 24, 3, conv2d_options::make(1, 1, 1, 24));
  }

  /// The four edge maps [N, H, W, 1]: three scales, then the fused map.
  std::vector<var> operator()(const var& x) const {
    if (x.rank() != 4 || x.dim(3) != 3 || x.dim(1) % 4 || x.dim(2) % 4)
      throw error("input must be [N, H, W, 3] with H and W multiples of 4, got " + x.shape().str(), "nn::teed");
    // Intermediate results are dropped as soon as they are used, so that inference (no_grad)
    // holds only what later stages need.
    var b1 = smish(block_1.conv2(smish(block_1.conv1(x))));
    var b2 = block_2.conv2(smish(block_2.conv1(b1)));
    var b3;
    {
      const var b2_down = max_pool2d(b2, 3, 2, 1);
      const var b2_add = b2_down + side_1(b1);
      b3 = scale(dense_conv2(smish(dense_conv1(smish(b2_add)))) + pre_dense_3(b2_down), 0.5f);
    }
    std::vector<var> outs;
    var* sources[3] = {&b1, &b2, &b3};
    for (int b = 0; b < 3; ++b) {
      var h = *sources[b];
      *sources[b] = var();
      for (std::size_t i = 0; i < up_conv[b].size(); ++i) h = up_deconv[b][i](smish(up_conv[b][i](h)));
      outs.push_back(h);
    }
    // Fusion: smish(Σ_c (DWconv2(a) + a)) with a = DWconv1(smish(cat)), summed per term so that
    // no third full-resolution 24-channel map is needed.
    var a = dw_conv1(smish(concat({outs[0], outs[1], outs[2]}, -1)));
    const var sum_a = sum(a, -1, true);
    const var sum_b = sum(dw_conv2(a), -1, true);
    a = var();
    outs.push_back(smish(sum_b + sum_a));
    return outs;
  }
};

}  // namespace nn
}  // namespace geomhair
