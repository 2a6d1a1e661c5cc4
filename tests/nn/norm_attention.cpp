// Group norm, layer norm, attention and embeddings against double-precision references.
#include "nn_test_util.hpp"

using namespace nn_test;
using nn::var;
using vec = std::vector<double>;

TEST_CASE("group_norm and layer_norm with and without affine parameters") {
  nn::tensor x = random_tensor({2, 3, 2, 6}, 1, 2.0);
  for (float& v : x) v += 3.0f;  // an offset: the variance must not cancel
  nn::tensor w = random_tensor({6}, 2), b = random_tensor({6}, 3);
  auto ref_gn = [](const vec& xi, const vec* wi, const vec* bi, int groups) {
    const int N = 2, P = 6, C = 6, cg = C / groups;
    vec y(xi.size());
    for (int n = 0; n < N; ++n)
      for (int g = 0; g < groups; ++g) {
        double m = 0, v = 0;
        for (int p = 0; p < P; ++p)
          for (int c = g * cg; c < (g + 1) * cg; ++c) m += xi[(n * P + p) * C + c];
        m /= P * cg;
        for (int p = 0; p < P; ++p)
          for (int c = g * cg; c < (g + 1) * cg; ++c) v += std::pow(xi[(n * P + p) * C + c] - m, 2);
        v /= P * cg;
        for (int p = 0; p < P; ++p)
          for (int c = g * cg; c < (g + 1) * cg; ++c) {
            double o = (xi[(n * P + p) * C + c] - m) / std::sqrt(v + 1e-5);
            if (wi) o = o * (*wi)[c] + (*bi)[c];
            y[(n * P + p) * C + c] = o;
          }
      }
    return y;
  };
  for (int groups : {1, 2, 3, 6}) {
    CAPTURE(groups);
    expect_ok(gradcheck([groups](const std::vector<var>& v) { return nn::group_norm(v[0], groups, v[1], v[2]); },
                        {x, w, b}, [&](const std::vector<vec>& in) { return ref_gn(in[0], &in[1], &in[2], groups); }),
              2e-6, 5e-5);
  }
  expect_ok(gradcheck([](const std::vector<var>& v) { return nn::group_norm(v[0], 2); }, {x},
                      [&](const std::vector<vec>& in) { return ref_gn(in[0], nullptr, nullptr, 2); }),
            2e-6, 5e-5);
  auto ref_ln = [](const vec& xi, const vec* wi, const vec* bi) {
    vec y(xi.size());
    for (std::size_t r = 0; r < xi.size() / 6; ++r) {
      double m = 0, v = 0;
      for (int c = 0; c < 6; ++c) m += xi[r * 6 + c] / 6;
      for (int c = 0; c < 6; ++c) v += std::pow(xi[r * 6 + c] - m, 2) / 6;
      for (int c = 0; c < 6; ++c) {
        double o = (xi[r * 6 + c] - m) / std::sqrt(v + 1e-5);
        if (wi) o = o * (*wi)[c] + (*bi)[c];
        y[r * 6 + c] = o;
      }
    }
    return y;
  };
  expect_ok(gradcheck([](const std::vector<var>& v) { return nn::layer_norm(v[0], v[1], v[2]); }, {x, w, b},
                      [&](const std::vector<vec>& in) { return ref_ln(in[0], &in[1], &in[2]); }),
            2e-6, 5e-5);
  expect_ok(gradcheck([](const std::vector<var>& v) { return nn::layer_norm(v[0]); }, {x},
                      [&](const std::vector<vec>& in) { return ref_ln(in[0], nullptr, nullptr); }),
            2e-6, 5e-5);
}

TEST_CASE("scaled dot-product attention, self and cross, several heads") {
  for (int heads : {1, 2}) {
    CAPTURE(heads);
    const int N = 2, Lq = 3, Lk = 4, D = 4, Dv = 6;
    nn::tensor q = random_tensor({N, Lq, D}, 4), k = random_tensor({N, Lk, D}, 5), v = random_tensor({N, Lk, Dv}, 6);
    expect_ok(gradcheck(
        [heads](const std::vector<var>& in) { return nn::scaled_dot_product_attention(in[0], in[1], in[2], heads); },
        {q, k, v},
        [heads](const std::vector<vec>& in) {
          const int dh = D / heads, dvh = Dv / heads;
          vec out(N * Lq * Dv);
          for (int n = 0; n < N; ++n)
            for (int h = 0; h < heads; ++h)
              for (int i = 0; i < Lq; ++i) {
                vec s(Lk);
                double mx = -1e300, sum = 0;
                for (int j = 0; j < Lk; ++j) {
                  double d = 0;
                  for (int c = 0; c < dh; ++c)
                    d += in[0][(n * Lq + i) * D + h * dh + c] * in[1][(n * Lk + j) * D + h * dh + c];
                  s[j] = d / std::sqrt(double(dh));
                  mx = std::max(mx, s[j]);
                }
                for (double& e : s) sum += (e = std::exp(e - mx));
                for (int c = 0; c < dvh; ++c) {
                  double o = 0;
                  for (int j = 0; j < Lk; ++j) o += s[j] / sum * in[2][(n * Lk + j) * Dv + h * dvh + c];
                  out[(n * Lq + i) * Dv + h * dvh + c] = o;
                }
              }
          return out;
        }));
  }
}

TEST_CASE("embeddings: sinusoidal, Fourier features, positional encoding, lookup") {
  nn::tensor t = nn::tensor({3}, {0.5f, 2.0f, 7.0f});
  expect_ok(gradcheck([](const std::vector<var>& v) { return nn::sinusoidal_embedding(v[0], 7, 100.0); }, {t},
                      [](const std::vector<vec>& in) {
                        vec y;
                        for (double tv : in[0]) {
                          for (int i = 0; i < 3; ++i) y.push_back(std::cos(tv * std::exp(-std::log(100.0) * i / 3)));
                          for (int i = 0; i < 3; ++i) y.push_back(std::sin(tv * std::exp(-std::log(100.0) * i / 3)));
                          y.push_back(0);
                        }
                        return y;
                      }));
  nn::tensor x = random_tensor({2, 3}, 7), B = random_tensor({3, 4}, 8);
  expect_ok(gradcheck([](const std::vector<var>& v) { return nn::fourier_features(v[0], v[1]); }, {x, B},
                      [](const std::vector<vec>& in) {
                        vec y;
                        for (int r = 0; r < 2; ++r) {
                          vec p(4);
                          for (int j = 0; j < 4; ++j)
                            for (int c = 0; c < 3; ++c) p[j] += 2 * M_PI * in[0][r * 3 + c] * in[1][c * 4 + j];
                          for (int j = 0; j < 4; ++j) y.push_back(std::sin(p[j]));
                          for (int j = 0; j < 4; ++j) y.push_back(std::cos(p[j]));
                        }
                        return y;
                      }),
            2e-6, 5e-5);
  expect_ok(gradcheck([](const std::vector<var>& v) { return nn::positional_encoding(v[0], 2); }, {x},
                      [](const std::vector<vec>& in) {
                        vec y;
                        for (int r = 0; r < 2; ++r) {
                          for (int c = 0; c < 3; ++c) y.push_back(in[0][r * 3 + c]);
                          for (int k = 0; k < 2; ++k) {
                            for (int c = 0; c < 3; ++c) y.push_back(std::sin(std::ldexp(M_PI, k) * in[0][r * 3 + c]));
                            for (int c = 0; c < 3; ++c) y.push_back(std::cos(std::ldexp(M_PI, k) * in[0][r * 3 + c]));
                          }
                        }
                        return y;
                      }));
  nn::tensor table = random_tensor({5, 3}, 9);
  expect_ok(gradcheck(
      [](const std::vector<var>& v) {
        return nn::embedding_lookup(v[0], {4, 0, 4});
      },
      {table},
      [](const std::vector<vec>& in) {
        vec y;
        for (int i : {4, 0, 4})
          for (int c = 0; c < 3; ++c) y.push_back(in[0][i * 3 + c]);
        return y;
      }));
}
