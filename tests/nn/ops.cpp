// Gradient checks of the basic ops against double-precision references.
#include "nn_test_util.hpp"

using namespace nn_test;
using nn::var;

namespace {
std::vector<double> apply1(const std::vector<double>& x, double (*f)(double)) {
  std::vector<double> y(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) y[i] = f(x[i]);
  return y;
}
double ref_sigmoid(double v) { return 1.0 / (1.0 + std::exp(-v)); }
double ref_silu(double v) { return v * ref_sigmoid(v); }
double ref_smish(double v) { return v * std::tanh(std::log1p(ref_sigmoid(v))); }
double ref_gelu(double v) { return 0.5 * v * (1.0 + std::erf(v / std::sqrt(2.0))); }
double ref_relu(double v) { return v > 0 ? v : 0; }
double ref_leaky(double v) { return v > 0 ? v : 0.01 * v; }
double ref_tanh(double v) { return std::tanh(v); }
double ref_sin(double v) { return std::sin(v); }
double ref_softplus(double v) { return std::log1p(std::exp(v)); }
double ref_exp(double v) { return std::exp(v); }
double ref_square(double v) { return v * v; }
double ref_gelu_tanh(double v) {
  return 0.5 * v * (1.0 + std::tanh(std::sqrt(2.0 / 3.14159265358979323846) * (v + 0.044715 * v * v * v)));
}
}  // namespace

TEST_CASE("activations match double references and their gradients") {
  // Values away from 0 so that relu-like kinks are not crossed by the finite differences.
  nn::tensor x = random_tensor({3, 7}, 1, 3.0);
  for (float& v : x)
    if (std::fabs(v) < 0.05f) v += 0.1f;
  struct item {
    const char* name;
    var (*op)(const var&);
    double (*ref)(double);
  };
  const item items[] = {{"sigmoid", nn::sigmoid, ref_sigmoid},
                        {"silu", nn::silu, ref_silu},
                        {"smish", nn::smish, ref_smish},
                        {"gelu", nn::gelu, ref_gelu},
                        {"gelu_tanh", nn::gelu_tanh, ref_gelu_tanh},
                        {"relu", nn::relu, ref_relu},
                        {"tanh", nn::tanh, ref_tanh},
                        {"sin", nn::sin, ref_sin},
                        {"softplus", nn::softplus, ref_softplus},
                        {"exp", nn::exp, ref_exp},
                        {"square", nn::square, ref_square}};
  for (const auto& it : items) {
    CAPTURE(it.name);
    auto r = gradcheck([&](const std::vector<var>& v) { return it.op(v[0]); }, {x},
                       [&](const std::vector<std::vector<double>>& in) { return apply1(in[0], it.ref); });
    expect_ok(r);
  }
  auto r = gradcheck([](const std::vector<var>& v) { return nn::leaky_relu(v[0]); }, {x},
                     [](const std::vector<std::vector<double>>& in) { return apply1(in[0], ref_leaky); });
  expect_ok(r);
  expect_ok(gradcheck([](const std::vector<var>& v) { return nn::sin(v[0], 30.0f); }, {x},
                      [](const std::vector<std::vector<double>>& in) {
                        return apply1(in[0], [](double v) { return std::sin(30 * v); });
                      }),
            2e-6, 5e-5);
  {
    nn::tensor y = random_tensor({2, 3, 4}, 41), m = random_tensor({2, 4}, 42);
    expect_ok(gradcheck([](const std::vector<var>& v) { return nn::modulated_sine(v[0], 3.0f, v[1]); }, {y, m},
                        [](const std::vector<std::vector<double>>& in) {
                          std::vector<double> o;
                          for (int b = 0; b < 2; ++b)
                            for (int l = 0; l < 3; ++l)
                              for (int h = 0; h < 4; ++h)
                                o.push_back(std::sin(3 * in[0][(b * 3 + l) * 4 + h]) * in[1][b * 4 + h]);
                          return o;
                        }));
  }
  expect_ok(gradcheck(
      [](const std::vector<var>& v) { return nn::abs(v[0]); }, {x},
      [](const std::vector<std::vector<double>>& in) { return apply1(in[0], [](double v) { return std::fabs(v); }); }));
  expect_ok(gradcheck(
      [](const std::vector<var>& v) { return nn::cos(v[0]); }, {x},
      [](const std::vector<std::vector<double>>& in) { return apply1(in[0], [](double v) { return std::cos(v); }); }));
  expect_ok(gradcheck([](const std::vector<var>& v) { return 2.5f * v[0] - 1.5f; }, {x},
                      [](const std::vector<std::vector<double>>& in) {
                        return apply1(in[0], [](double v) { return 2.5 * v - 1.5; });
                      }));
  expect_ok(
      gradcheck([](const std::vector<var>& v) { return -v[0]; }, {x},
                [](const std::vector<std::vector<double>>& in) { return apply1(in[0], [](double v) { return -v; }); }));
  expect_ok(gradcheck([](const std::vector<var>& v) { return nn::clamp(v[0], -1.0f, 1.5f); }, {x},
                      [](const std::vector<std::vector<double>>& in) {
                        return apply1(in[0], [](double v) { return std::min(1.5, std::max(-1.0, v)); });
                      }));
  nn::tensor pos = x.clone();
  for (float& v : pos) v = std::fabs(v) + 0.2f;
  expect_ok(gradcheck(
      [](const std::vector<var>& v) { return nn::log(v[0]); }, {pos},
      [](const std::vector<std::vector<double>>& in) { return apply1(in[0], [](double v) { return std::log(v); }); }));
  expect_ok(gradcheck(
      [](const std::vector<var>& v) { return nn::sqrt(v[0]); }, {pos},
      [](const std::vector<std::vector<double>>& in) { return apply1(in[0], [](double v) { return std::sqrt(v); }); }));
}

TEST_CASE("sin and exp kernels are accurate over wide ranges") {
  std::vector<float> x;
  for (int i = -20000; i <= 20000; ++i) x.push_back(static_cast<float>(i) * 0.37f);
  for (nn::simd_level level : {nn::simd_level::portable, nn::simd_level::avx2, nn::simd_level::avx512}) {
    if (level > nn::cpu_simd_level()) continue;
    CAPTURE(nn::simd_level_name(level));
    std::vector<float> y(x.size());
    nn::sin_array(x.data(), y.data(), static_cast<nn::index_t>(x.size()), level);
    double worst = 0;
    for (std::size_t i = 0; i < x.size(); ++i)
      worst = std::max(worst, std::fabs(double(y[i]) - std::sin(double(x[i]))));
    CHECK(worst < 2e-6);
    std::vector<float> e(x.size()), xs(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) xs[i] = x[i] / 100.0f;
    nn::exp_array(xs.data(), e.data(), static_cast<nn::index_t>(x.size()), level);
    double worst_rel = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double r = std::exp(double(xs[i]));
      worst_rel = std::max(worst_rel, std::fabs(double(e[i]) - r) / r);
    }
    CHECK(worst_rel < 3e-7);
  }
}

TEST_CASE("broadcast arithmetic matches references") {
  const nn::tensor_shape shapes[][2] = {{{2, 3, 4}, {2, 3, 4}}, {{2, 3, 4}, {4}}, {{2, 3, 4}, {2, 1, 4}},
                                        {{2, 1, 4}, {3, 1}},    {{1}, {2, 3}},    {{2, 3, 1}, {1, 3, 5}}};
  for (const auto& sp : shapes) {
    nn::tensor a = random_tensor(sp[0], 3, 1.0), b = random_tensor(sp[1], 4, 1.0);
    for (float& v : b) v = v > 0 ? v + 0.5f : v - 0.5f;  // away from 0 for div
    // Reference broadcasting by explicit multi-index.
    auto ref = [&](int kind) {
      return [&, kind](const std::vector<std::vector<double>>& in) {
        const int r = std::max(sp[0].rank(), sp[1].rank());
        std::vector<nn::index_t> out(r), da(r), db(r);
        for (int i = 0; i < r; ++i) {
          const int ia = i - (r - sp[0].rank()), ib = i - (r - sp[1].rank());
          da[i] = ia >= 0 ? sp[0][ia] : 1;
          db[i] = ib >= 0 ? sp[1][ib] : 1;
          out[i] = std::max(da[i], db[i]);
        }
        nn::index_t total = 1;
        for (auto d : out) total *= d;
        std::vector<double> y(static_cast<std::size_t>(total));
        for (nn::index_t o = 0; o < total; ++o) {
          nn::index_t rem = o, oa = 0, ob = 0, sa = 1, sb = 1;
          for (int i = r - 1; i >= 0; --i) {
            const nn::index_t idx = rem % out[i];
            rem /= out[i];
            oa += (da[i] == 1 ? 0 : idx) * sa;
            ob += (db[i] == 1 ? 0 : idx) * sb;
            sa *= da[i];
            sb *= db[i];
          }
          const double x1 = in[0][oa], x2 = in[1][ob];
          y[o] = kind == 0 ? x1 + x2 : kind == 1 ? x1 - x2 : kind == 2 ? x1 * x2 : x1 / x2;
        }
        return y;
      };
    };
    CAPTURE(sp[0].str());
    CAPTURE(sp[1].str());
    expect_ok(gradcheck([](const std::vector<var>& v) { return v[0] + v[1]; }, {a, b}, ref(0)));
    expect_ok(gradcheck([](const std::vector<var>& v) { return v[0] - v[1]; }, {a, b}, ref(1)));
    expect_ok(gradcheck([](const std::vector<var>& v) { return v[0] * v[1]; }, {a, b}, ref(2)));
    expect_ok(gradcheck([](const std::vector<var>& v) { return v[0] / v[1]; }, {a, b}, ref(3)));
  }
  nn::tape t;
  CHECK_THROWS_AS(nn::add(t.input(nn::tensor({2, 3})), t.input(nn::tensor({4}))), geomhair::error);
}

TEST_CASE("reductions, losses and softmax") {
  nn::tensor x = random_tensor({2, 3, 4}, 5, 1.0), y = random_tensor({2, 3, 4}, 6, 1.0);
  expect_ok(gradcheck([](const std::vector<var>& v) { return nn::sum(v[0]); }, {x},
                      [](const std::vector<std::vector<double>>& in) {
                        double s = 0;
                        for (double v : in[0]) s += v;
                        return std::vector<double>{s};
                      }));
  expect_ok(gradcheck([](const std::vector<var>& v) { return nn::mean(v[0]); }, {x},
                      [](const std::vector<std::vector<double>>& in) {
                        double s = 0;
                        for (double v : in[0]) s += v;
                        return std::vector<double>{s / double(in[0].size())};
                      }));
  for (int dim = 0; dim < 3; ++dim) {
    CAPTURE(dim);
    expect_ok(gradcheck([dim](const std::vector<var>& v) { return nn::mean(v[0], dim, true); }, {x},
                        [dim](const std::vector<std::vector<double>>& in) {
                          const nn::index_t d[3] = {2, 3, 4};
                          const nn::index_t outer = dim == 0 ? 1 : (dim == 1 ? 2 : 6);
                          const nn::index_t len = d[dim];
                          const nn::index_t inner = dim == 0 ? 12 : (dim == 1 ? 4 : 1);
                          std::vector<double> out(static_cast<std::size_t>(outer * inner));
                          for (nn::index_t o = 0; o < outer; ++o)
                            for (nn::index_t l = 0; l < len; ++l)
                              for (nn::index_t i = 0; i < inner; ++i)
                                out[o * inner + i] += in[0][(o * len + l) * inner + i] / double(len);
                          return out;
                        }));
  }
  expect_ok(gradcheck([](const std::vector<var>& v) { return nn::mse_loss(v[0], v[1]); }, {x, y},
                      [](const std::vector<std::vector<double>>& in) {
                        double s = 0;
                        for (std::size_t i = 0; i < in[0].size(); ++i)
                          s += (in[0][i] - in[1][i]) * (in[0][i] - in[1][i]);
                        return std::vector<double>{s / double(in[0].size())};
                      }));
  expect_ok(gradcheck([](const std::vector<var>& v) { return nn::l1_loss(v[0], v[1]); }, {x, y},
                      [](const std::vector<std::vector<double>>& in) {
                        double s = 0;
                        for (std::size_t i = 0; i < in[0].size(); ++i) s += std::fabs(in[0][i] - in[1][i]);
                        return std::vector<double>{s / double(in[0].size())};
                      }));
  expect_ok(gradcheck([](const std::vector<var>& v) { return nn::softmax(v[0]); }, {x},
                      [](const std::vector<std::vector<double>>& in) {
                        std::vector<double> out(in[0].size());
                        for (std::size_t r = 0; r < 6; ++r) {
                          double s = 0;
                          for (std::size_t j = 0; j < 4; ++j) s += std::exp(in[0][r * 4 + j]);
                          for (std::size_t j = 0; j < 4; ++j) out[r * 4 + j] = std::exp(in[0][r * 4 + j]) / s;
                        }
                        return out;
                      }));
}

TEST_CASE("linear and matmul") {
  nn::tensor x = random_tensor({2, 3, 5}, 7), w = random_tensor({4, 5}, 8), b = random_tensor({4}, 9);
  expect_ok(gradcheck([](const std::vector<var>& v) { return nn::linear(v[0], v[1], v[2]); }, {x, w, b},
                      [](const std::vector<std::vector<double>>& in) {
                        std::vector<double> out(6 * 4);
                        for (int r = 0; r < 6; ++r)
                          for (int o = 0; o < 4; ++o) {
                            double s = in[2][o];
                            for (int i = 0; i < 5; ++i) s += in[0][r * 5 + i] * in[1][o * 5 + i];
                            out[r * 4 + o] = s;
                          }
                        return out;
                      }));
  for (int ta = 0; ta < 2; ++ta)
    for (int tb = 0; tb < 2; ++tb) {
      CAPTURE(ta);
      CAPTURE(tb);
      // op(a) is 3 by 5, op(b) is 5 by 4, batch 2.
      nn::tensor a = random_tensor(ta ? nn::tensor_shape{2, 5, 3} : nn::tensor_shape{2, 3, 5}, 10);
      nn::tensor bb = random_tensor(tb ? nn::tensor_shape{2, 4, 5} : nn::tensor_shape{2, 5, 4}, 11);
      expect_ok(gradcheck([ta, tb](const std::vector<var>& v) { return nn::matmul(v[0], v[1], ta, tb); }, {a, bb},
                          [ta, tb](const std::vector<std::vector<double>>& in) {
                            std::vector<double> out(2 * 3 * 4);
                            for (int n = 0; n < 2; ++n)
                              for (int i = 0; i < 3; ++i)
                                for (int j = 0; j < 4; ++j) {
                                  double s = 0;
                                  for (int k = 0; k < 5; ++k) {
                                    const double av = ta ? in[0][n * 15 + k * 3 + i] : in[0][n * 15 + i * 5 + k];
                                    const double bv = tb ? in[1][n * 20 + j * 5 + k] : in[1][n * 20 + k * 4 + j];
                                    s += av * bv;
                                  }
                                  out[n * 12 + i * 4 + j] = s;
                                }
                            return out;
                          }));
    }
}

TEST_CASE("shape ops: reshape, slice, concat, permute") {
  nn::tensor x = random_tensor({2, 3, 4}, 12), y = random_tensor({2, 2, 4}, 13);
  expect_ok(gradcheck(
      [](const std::vector<var>& v) {
        return nn::square(nn::reshape(v[0], {6, 4}));
      },
      {x},
      [](const std::vector<std::vector<double>>& in) {
        std::vector<double> o = in[0];
        for (double& d : o) d *= d;
        return o;
      }));
  expect_ok(gradcheck([](const std::vector<var>& v) { return nn::slice(v[0], 1, 1, 3); }, {x},
                      [](const std::vector<std::vector<double>>& in) {
                        std::vector<double> o;
                        for (int a = 0; a < 2; ++a)
                          for (int b = 1; b < 3; ++b)
                            for (int c = 0; c < 4; ++c) o.push_back(in[0][a * 12 + b * 4 + c]);
                        return o;
                      }));
  expect_ok(gradcheck(
      [](const std::vector<var>& v) {
        return nn::concat({v[0], v[1]}, 1);
      },
      {x, y},
      [](const std::vector<std::vector<double>>& in) {
        std::vector<double> o;
        for (int a = 0; a < 2; ++a) {
          for (int i = 0; i < 12; ++i) o.push_back(in[0][a * 12 + i]);
          for (int i = 0; i < 8; ++i) o.push_back(in[1][a * 8 + i]);
        }
        return o;
      }));
  expect_ok(gradcheck(
      [](const std::vector<var>& v) {
        return nn::permute(v[0], {2, 0, 1});
      },
      {x},
      [](const std::vector<std::vector<double>>& in) {
        std::vector<double> o;
        for (int c = 0; c < 4; ++c)
          for (int a = 0; a < 2; ++a)
            for (int b = 0; b < 3; ++b) o.push_back(in[0][a * 12 + b * 4 + c]);
        return o;
      }));
}
