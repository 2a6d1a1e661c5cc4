#pragma once
// Shared helpers of the nn tests: random tensors, relative errors, and the gradient check
// against a double-precision reference of the forward function.

#include <geomhair/nn.hpp>

#include <cmath>
#include <functional>
#include <vector>

#include "geomhair_test.hpp"

namespace nn_test {

namespace nn = geomhair::nn;

inline nn::tensor random_tensor(const nn::tensor_shape& s, std::uint64_t seed, double scale = 1.0) {
  nn::tensor t(s);
  geomhair::rng g(seed);
  for (float& v : t) v = static_cast<float>(g.uniform(-scale, scale));
  return t;
}

/// The small regression problem of the training and parity tests: y = sin(2x0) + x1² on 64
/// fixed points in [-1, 1]² (x 64 by 2, y 64 by 1).
inline void regression_problem(nn::tensor& x, nn::tensor& y) {
  x = nn::tensor({64, 2});
  y = nn::tensor({64, 1});
  geomhair::rng data(7);
  for (int i = 0; i < 64; ++i) {
    const float a = static_cast<float>(data.uniform(-1, 1)), b = static_cast<float>(data.uniform(-1, 1));
    x.at({i, 0}) = a;
    x.at({i, 1}) = b;
    y.at({i, 0}) = std::sin(2 * a) + b * b;
  }
}

/// ‖a − b‖ / ‖b‖ (0 when both are zero).
inline double rel_error(const std::vector<double>& a, const std::vector<double>& b) {
  double e = 0, n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    e += (a[i] - b[i]) * (a[i] - b[i]);
    n += b[i] * b[i];
  }
  if (n == 0) return std::sqrt(e);
  return std::sqrt(e / n);
}
inline std::vector<double> to_double(const nn::tensor& t) { return std::vector<double>(t.begin(), t.end()); }

using ref_fn = std::function<std::vector<double>(const std::vector<std::vector<double>>&)>;
using build_fn = std::function<nn::var(const std::vector<nn::var>&)>;

struct check_result {
  double forward_error = 0;
  std::vector<double> grad_errors;
};

/// Checks op(inputs) against ref (double precision) and the backward pass of
/// L = Σ op(inputs)·R (R random) against central differences of ref. Inputs listed in
/// `constant` get no gradient. Returns the errors (the caller CHECKs them).
inline check_result gradcheck(const build_fn& build, const std::vector<nn::tensor>& inputs, const ref_fn& ref,
                              std::vector<bool> differentiable = {}, double eps = 1e-6) {
  if (differentiable.empty()) differentiable.assign(inputs.size(), true);
  nn::tape t;
  std::vector<nn::var> vars;
  for (std::size_t i = 0; i < inputs.size(); ++i) vars.push_back(t.input(inputs[i], differentiable[i]));
  nn::var out = build(vars);
  std::vector<std::vector<double>> x;
  for (const auto& in : inputs) x.push_back(to_double(in));
  const std::vector<double> y_ref = ref(x);
  check_result result;
  REQUIRE(y_ref.size() == static_cast<std::size_t>(out.numel()));
  result.forward_error = rel_error(to_double(out.value()), y_ref);
  nn::tensor seed = random_tensor(out.shape(), 99, 1.0);
  t.backward(out, seed);
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    if (!differentiable[i]) {
      result.grad_errors.push_back(0);
      continue;
    }
    std::vector<double> numeric(x[i].size());
    for (std::size_t k = 0; k < x[i].size(); ++k) {
      auto xp = x, xm = x;
      xp[i][k] += eps;
      xm[i][k] -= eps;
      const auto yp = ref(xp), ym = ref(xm);
      double d = 0;
      for (std::size_t j = 0; j < yp.size(); ++j) d += (yp[j] - ym[j]) * seed[static_cast<nn::index_t>(j)];
      numeric[k] = d / (2 * eps);
    }
    const nn::tensor& g = vars[i].grad();
    std::vector<double> analytic = g.defined() ? to_double(g) : std::vector<double>(x[i].size(), 0.0);
    result.grad_errors.push_back(rel_error(analytic, numeric));
  }
  return result;
}

/// CHECKs a gradcheck result against tolerances.
inline void expect_ok(const check_result& r, double forward_tol = 2e-6, double grad_tol = 2e-5) {
  CHECK(r.forward_error < forward_tol);
  for (double e : r.grad_errors) CHECK(e < grad_tol);
}

}  // namespace nn_test
