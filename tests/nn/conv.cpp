// Convolutions, pooling, upsampling and pixel shuffle against double-precision references,
// with finite-difference gradients.
#include "nn_test_util.hpp"

using namespace nn_test;
using nn::var;

namespace {
using vec = std::vector<double>;

// Reference conv2d: x [N,H,W,Ci], w [Co, Ci/g, kh, kw], b [Co].
vec ref_conv(const vec& x, const vec& w, const vec* b, int N, int H, int W, int Ci, int Co, int kh, int kw,
             const nn::conv2d_options& o) {
  const int g = o.groups, cig = Ci / g, cog = Co / g;
  const int Ho = (H + 2 * o.pad_h - o.dilation_h * (kh - 1) - 1) / o.stride_h + 1;
  const int Wo = (W + 2 * o.pad_w - o.dilation_w * (kw - 1) - 1) / o.stride_w + 1;
  vec y(static_cast<std::size_t>(N * Ho * Wo * Co));
  for (int n = 0; n < N; ++n)
    for (int oy = 0; oy < Ho; ++oy)
      for (int ox = 0; ox < Wo; ++ox)
        for (int co = 0; co < Co; ++co) {
          double s = b ? (*b)[co] : 0.0;
          const int gi = co / cog;
          for (int c = 0; c < cig; ++c)
            for (int ky = 0; ky < kh; ++ky)
              for (int kx = 0; kx < kw; ++kx) {
                const int iy = oy * o.stride_h - o.pad_h + ky * o.dilation_h;
                const int ix = ox * o.stride_w - o.pad_w + kx * o.dilation_w;
                if (iy < 0 || iy >= H || ix < 0 || ix >= W) continue;
                s += x[((n * H + iy) * W + ix) * Ci + gi * cig + c] * w[((co * cig + c) * kh + ky) * kw + kx];
              }
          y[((n * Ho + oy) * Wo + ox) * Co + co] = s;
        }
  return y;
}

// Reference conv_transpose2d: x [N,H,W,Ci], w [Ci, Co/g, kh, kw].
vec ref_conv_t(const vec& x, const vec& w, const vec* b, int N, int H, int W, int Ci, int Co, int kh, int kw,
               const nn::conv2d_options& o, int& Ho, int& Wo) {
  const int g = o.groups, cig = Ci / g, cog = Co / g;
  Ho = (H - 1) * o.stride_h - 2 * o.pad_h + o.dilation_h * (kh - 1) + o.output_pad_h + 1;
  Wo = (W - 1) * o.stride_w - 2 * o.pad_w + o.dilation_w * (kw - 1) + o.output_pad_w + 1;
  vec y(static_cast<std::size_t>(N * Ho * Wo * Co));
  for (int n = 0; n < N; ++n)
    for (int oy = 0; oy < Ho; ++oy)
      for (int ox = 0; ox < Wo; ++ox)
        for (int co = 0; co < Co; ++co) y[((n * Ho + oy) * Wo + ox) * Co + co] = b ? (*b)[co] : 0.0;
  for (int n = 0; n < N; ++n)
    for (int iy = 0; iy < H; ++iy)
      for (int ix = 0; ix < W; ++ix)
        for (int ci = 0; ci < Ci; ++ci) {
          const int gi = ci / cig;
          for (int j = 0; j < cog; ++j)
            for (int ky = 0; ky < kh; ++ky)
              for (int kx = 0; kx < kw; ++kx) {
                const int oy = iy * o.stride_h - o.pad_h + ky * o.dilation_h;
                const int ox = ix * o.stride_w - o.pad_w + kx * o.dilation_w;
                if (oy < 0 || oy >= Ho || ox < 0 || ox >= Wo) continue;
                y[((n * Ho + oy) * Wo + ox) * Co + gi * cog + j] +=
                    x[((n * H + iy) * W + ix) * Ci + ci] * w[((ci * cog + j) * kh + ky) * kw + kx];
              }
        }
  return y;
}

struct conv_case {
  int N, H, W, Ci, Co, kh, kw, stride, pad, dil, groups;
};
}  // namespace

TEST_CASE("conv2d: strides, padding, dilation, groups, depthwise, pointwise") {
  const conv_case cases[] = {
      {2, 5, 6, 3, 4, 3, 3, 1, 1, 1, 1},   // plain 3x3
      {1, 7, 7, 4, 6, 3, 3, 2, 1, 1, 1},   // stride 2
      {1, 8, 7, 2, 3, 3, 2, 1, 2, 2, 1},   // dilation 2, padding 2, rectangular kernel
      {2, 5, 5, 4, 6, 3, 3, 1, 1, 1, 2},   // grouped
      {1, 6, 6, 3, 3, 3, 3, 1, 1, 1, 3},   // depthwise
      {1, 6, 5, 3, 24, 3, 3, 1, 1, 1, 3},  // depthwise with multiplier 8 (TEED's DWconv1)
      {1, 7, 6, 3, 6, 3, 3, 2, 0, 1, 3},   // depthwise, stride 2
      {2, 4, 5, 5, 7, 1, 1, 1, 0, 1, 1},   // pointwise
      {1, 6, 6, 4, 5, 1, 1, 2, 0, 1, 1},   // 1x1 stride 2 (TEED side_1)
      {1, 5, 5, 3, 4, 3, 3, 1, 2, 1, 1},   // padding 2 (TEED dense layer conv1)
  };
  for (const auto& c : cases) {
    CAPTURE(c.Ci);
    CAPTURE(c.Co);
    CAPTURE(c.stride);
    CAPTURE(c.groups);
    nn::conv2d_options o = nn::conv2d_options::make(c.stride, c.pad, c.dil, c.groups);
    o.pad_w = c.kw == 2 ? 1 : c.pad;
    nn::tensor x = random_tensor({c.N, c.H, c.W, c.Ci}, 1);
    nn::tensor w = random_tensor({c.Co, c.Ci / c.groups, c.kh, c.kw}, 2);
    nn::tensor b = random_tensor({c.Co}, 3);
    auto r = gradcheck([o](const std::vector<var>& v) { return nn::conv2d(v[0], v[1], v[2], o); }, {x, w, b},
                       [&](const std::vector<vec>& in) {
                         return ref_conv(in[0], in[1], &in[2], c.N, c.H, c.W, c.Ci, c.Co, c.kh, c.kw, o);
                       });
    expect_ok(r);
  }
}

TEST_CASE("conv_transpose2d: TEED's up-sampling shapes, groups and output padding") {
  const conv_case cases[] = {
      {1, 4, 4, 2, 2, 2, 2, 2, 0, 1, 1},  // TEED up_block k=2 s=2
      {2, 3, 4, 3, 2, 4, 4, 2, 1, 1, 1},  // TEED up_block_3 k=4 s=2 p=1
      {1, 4, 3, 4, 6, 3, 3, 1, 1, 1, 2},  // grouped, stride 1
      {1, 3, 3, 2, 3, 3, 3, 2, 1, 1, 1},  // with output padding
  };
  for (const auto& c : cases) {
    nn::conv2d_options o = nn::conv2d_options::make(c.stride, c.pad, c.dil, c.groups);
    if (c.Ci == 2 && c.Co == 3) o.output_pad_h = o.output_pad_w = 1;
    nn::tensor x = random_tensor({c.N, c.H, c.W, c.Ci}, 4);
    nn::tensor w = random_tensor({c.Ci, c.Co / c.groups, c.kh, c.kw}, 5);
    nn::tensor b = random_tensor({c.Co}, 6);
    auto r = gradcheck([o](const std::vector<var>& v) { return nn::conv_transpose2d(v[0], v[1], v[2], o); }, {x, w, b},
                       [&](const std::vector<vec>& in) {
                         int Ho, Wo;
                         return ref_conv_t(in[0], in[1], &in[2], c.N, c.H, c.W, c.Ci, c.Co, c.kh, c.kw, o, Ho, Wo);
                       });
    expect_ok(r);
  }
}

TEST_CASE("conv2d rejects mismatched shapes") {
  nn::tape t;
  CHECK_THROWS_AS(nn::conv2d(t.input(nn::tensor({1, 4, 4, 3})), t.input(nn::tensor({2, 2, 3, 3}))), geomhair::error);
  CHECK_THROWS_AS(nn::conv2d(t.input(nn::tensor({1, 2, 2, 3})), t.input(nn::tensor({2, 3, 5, 5}))), geomhair::error);
  CHECK_THROWS_AS(nn::conv2d(t.input(nn::tensor({4, 3})), t.input(nn::tensor({2, 3, 1, 1}))), geomhair::error);
}

TEST_CASE("pooling, upsampling and pixel shuffle") {
  nn::tensor x = random_tensor({2, 5, 6, 3}, 7);
  // Max pooling 3x3 stride 2 pad 1 (TEED's maxpool); distinct values make the maximum unique.
  for (nn::index_t i = 0; i < x.numel(); ++i) x[i] += 0.01f * static_cast<float>(i % 17);
  expect_ok(gradcheck([](const std::vector<var>& v) { return nn::max_pool2d(v[0], 3, 2, 1); }, {x},
                      [](const std::vector<vec>& in) {
                        vec y;
                        for (int n = 0; n < 2; ++n)
                          for (int oy = 0; oy < 3; ++oy)
                            for (int ox = 0; ox < 3; ++ox)
                              for (int c = 0; c < 3; ++c) {
                                double m = -1e300;
                                for (int ky = 0; ky < 3; ++ky)
                                  for (int kx = 0; kx < 3; ++kx) {
                                    const int iy = oy * 2 - 1 + ky, ix = ox * 2 - 1 + kx;
                                    if (iy < 0 || iy >= 5 || ix < 0 || ix >= 6) continue;
                                    m = std::max(m, in[0][((n * 5 + iy) * 6 + ix) * 3 + c]);
                                  }
                                y.push_back(m);
                              }
                        return y;
                      }));
  expect_ok(gradcheck([](const std::vector<var>& v) { return nn::avg_pool2d(v[0], 2); }, {x},
                      [](const std::vector<vec>& in) {
                        vec y;
                        for (int n = 0; n < 2; ++n)
                          for (int oy = 0; oy < 2; ++oy)
                            for (int ox = 0; ox < 3; ++ox)
                              for (int c = 0; c < 3; ++c) {
                                double s = 0;
                                for (int ky = 0; ky < 2; ++ky)
                                  for (int kx = 0; kx < 2; ++kx)
                                    s += in[0][((n * 5 + oy * 2 + ky) * 6 + ox * 2 + kx) * 3 + c];
                                y.push_back(s / 4);
                              }
                        return y;
                      }));
  expect_ok(gradcheck([](const std::vector<var>& v) { return nn::upsample_nearest(v[0], 10, 12); }, {x},
                      [](const std::vector<vec>& in) {
                        vec y;
                        for (int n = 0; n < 2; ++n)
                          for (int oy = 0; oy < 10; ++oy)
                            for (int ox = 0; ox < 12; ++ox)
                              for (int c = 0; c < 3; ++c) y.push_back(in[0][((n * 5 + oy / 2) * 6 + ox / 2) * 3 + c]);
                        return y;
                      }));
  for (bool align : {false, true}) {
    expect_ok(gradcheck([align](const std::vector<var>& v) { return nn::upsample_bilinear(v[0], 9, 13, align); }, {x},
                        [align](const std::vector<vec>& in) {
                          vec y;
                          auto src = [align](int d, int n_in, int n_out) {
                            double s = align ? (n_out > 1 ? double(d) * (n_in - 1) / (n_out - 1) : 0.0)
                                             : std::max(0.0, (d + 0.5) * double(n_in) / n_out - 0.5);
                            return s;
                          };
                          for (int n = 0; n < 2; ++n)
                            for (int oy = 0; oy < 9; ++oy)
                              for (int ox = 0; ox < 13; ++ox)
                                for (int c = 0; c < 3; ++c) {
                                  const double sy = src(oy, 5, 9), sx = src(ox, 6, 13);
                                  const int y0 = std::min(4, int(std::floor(sy))),
                                            x0 = std::min(5, int(std::floor(sx)));
                                  const int y1 = std::min(4, y0 + 1), x1 = std::min(5, x0 + 1);
                                  const double wy = sy - y0, wx = sx - x0;
                                  auto at = [&](int yy, int xx) { return in[0][((n * 5 + yy) * 6 + xx) * 3 + c]; };
                                  y.push_back((1 - wy) * ((1 - wx) * at(y0, x0) + wx * at(y0, x1)) +
                                              wy * ((1 - wx) * at(y1, x0) + wx * at(y1, x1)));
                                }
                          return y;
                        }));
  }
  nn::tensor p = random_tensor({1, 2, 3, 8}, 8);
  expect_ok(gradcheck([](const std::vector<var>& v) { return nn::pixel_shuffle(v[0], 2); }, {p},
                      [](const std::vector<vec>& in) {
                        vec y;
                        for (int oy = 0; oy < 4; ++oy)
                          for (int ox = 0; ox < 6; ++ox)
                            for (int c = 0; c < 2; ++c)
                              y.push_back(in[0][((oy / 2) * 3 + ox / 2) * 8 + c * 4 + (oy % 2) * 2 + (ox % 2)]);
                        return y;
                      }));
}

TEST_CASE("grid_sample: bilinear, zero padding, both corner conventions, gradients in map and grid") {
  nn::tensor map = random_tensor({2, 4, 5, 3}, 31);
  nn::tensor grid = random_tensor({2, 6, 2}, 32, 1.15);  // some positions fall outside the map
  for (bool align : {false, true}) {
    CAPTURE(align);
    expect_ok(gradcheck([align](const std::vector<var>& v) { return nn::grid_sample(v[0], v[1], align); }, {map, grid},
                        [align](const std::vector<vec>& in) {
                          vec y;
                          const int H = 4, W = 5, C = 3;
                          for (int b = 0; b < 2; ++b)
                            for (int p = 0; p < 6; ++p) {
                              const double gx = in[1][(b * 6 + p) * 2], gy = in[1][(b * 6 + p) * 2 + 1];
                              const double ix = align ? (gx + 1) / 2 * (W - 1) : ((gx + 1) * W - 1) / 2;
                              const double iy = align ? (gy + 1) / 2 * (H - 1) : ((gy + 1) * H - 1) / 2;
                              const int x0 = int(std::floor(ix)), y0 = int(std::floor(iy));
                              const double wx = ix - x0, wy = iy - y0;
                              for (int c = 0; c < C; ++c) {
                                double s = 0;
                                for (int t = 0; t < 4; ++t) {
                                  const int yy = y0 + t / 2, xx = x0 + t % 2;
                                  if (yy < 0 || yy >= H || xx < 0 || xx >= W) continue;
                                  const double w = (t / 2 ? wy : 1 - wy) * (t % 2 ? wx : 1 - wx);
                                  s += w * in[0][((b * H + yy) * W + xx) * C + c];
                                }
                                y.push_back(s);
                              }
                            }
                          return y;
                        }));
  }
}
