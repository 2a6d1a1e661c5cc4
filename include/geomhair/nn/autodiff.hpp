#pragma once
/// \file autodiff.hpp
/// Geometry autodiff: small per-point functions written once with Eigen's AutoDiffScalar
/// (forward mode, fixed-size derivatives), and ops that feed their gradients into the tape.
///
/// A per-point function f: R^D → R^M (e.g. the orientation loss 1 − |cos(tangent, guide)| of a
/// strand segment, D = 6, M = 1) is written as a template on the scalar type:
/// \code
///   struct orientation_term {
///     template <class S> void operator()(const S* in, S* out) const {
///       // in[0..2] tangent, in[3..5] guide
///       S dot = in[0]*in[3] + in[1]*in[4] + in[2]*in[5];
///       S nt = sqrt(in[0]*in[0] + in[1]*in[1] + in[2]*in[2]);
///       S ng = sqrt(in[3]*in[3] + in[4]*in[4] + in[5]*in[5]);
///       out[0] = 1.0 - abs(dot / (nt * ng));
///     }
///   };
///   var terms = nn::pointwise<6, 1>(packed_points, orientation_term{});   // [P, 1]
/// \endcode
/// `pointwise` evaluates f with AutoDiffScalar<Matrix<double, D, 1>> for every row of x [P, D]
/// (in parallel), keeps the M×D Jacobians, and its backward pass is grad_x[p] += J[p]ᵀ·grad[p].
/// `pointwise_jacobian` takes values and Jacobians computed anywhere else (e.g. an unsigned
/// distance and its gradient from a mesh's AABB tree) and makes them part of the tape.

#include <cmath>
#include <string>

#include <unsupported/Eigen/AutoDiff>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "tape.hpp"

namespace geomhair {
namespace nn {

/// The forward-mode scalar with D derivatives.
template <int D>
using ad_scalar = Eigen::AutoDiffScalar<Eigen::Matrix<double, D, 1>>;

/// in[0..D) as independent variables (derivative i is 1 at position i).
template <int D>
void ad_seed(const double* in, ad_scalar<D>* out) {
  for (int i = 0; i < D; ++i) out[i] = ad_scalar<D>(in[i], D, i);
}

/// Row p of the result: f applied to row p of x [P, D] → [P, M], differentiable in x.
template <int D, int M, class F>
var pointwise(const var& x, F f) {
  if (x.rank() != 2 || x.dim(1) != D)
    throw error("expects [P, " + std::to_string(D) + "], got " + x.shape().str(), "nn::pointwise");
  const index_t P = x.dim(0);
  auto fwd = [f, P](node& n) {
    const float* xi = n.in(0).data();
    float* y = n.value.data();
    if (n.saved.empty()) n.saved.push_back(n.allocate({P, M, D}, false));
    float* jac = n.saved[0].data();
    parallel_for(
        0, static_cast<std::size_t>(P),
        [&](std::size_t pi) {
          const index_t p = static_cast<index_t>(pi);
          double in[D];
          for (int i = 0; i < D; ++i) in[i] = xi[p * D + i];
          ad_scalar<D> a[D], out[M];
          ad_seed<D>(in, a);
          f(static_cast<const ad_scalar<D>*>(a), out);
          for (int m = 0; m < M; ++m) {
            y[p * M + m] = static_cast<float>(out[m].value());
            const auto& d = out[m].derivatives();
            for (int i = 0; i < D; ++i) jac[(p * M + m) * D + i] = d.size() == D ? static_cast<float>(d[i]) : 0.0f;
          }
        },
        256);
  };
  auto bwd = [P](node& n) {
    if (!n.needs_grad(0)) return;
    const float* g = n.grad.data();
    const float* jac = n.saved[0].data();
    float* gx = n.input_grad(0).data();
    parallel_for(
        0, static_cast<std::size_t>(P),
        [&](std::size_t pi) {
          const index_t p = static_cast<index_t>(pi);
          for (int i = 0; i < D; ++i) {
            float s = 0.0f;
            for (int m = 0; m < M; ++m) s += jac[(p * M + m) * D + i] * g[p * M + m];
            gx[p * D + i] += s;
          }
        },
        1024);
  };
  return x.owner().record("pointwise", {x}, {P, M}, fwd, bwd);
}

/// Values computed outside the tape, made differentiable: values [P, M] with Jacobians
/// jacobians [P, M, D] = d value / d x for x [P, D]. The backward pass gives
/// grad_x[p] += jacobians[p]ᵀ·grad[p]. The tensors are referenced, not copied.
inline var pointwise_jacobian(const var& x, const tensor& values, const tensor& jacobians) {
  if (x.rank() != 2 || values.rank() != 2 || jacobians.rank() != 3 || values.dim(0) != x.dim(0) ||
      jacobians.dim(0) != x.dim(0) || jacobians.dim(1) != values.dim(1) || jacobians.dim(2) != x.dim(1))
    throw error("x " + x.shape().str() + ", values " + values.shape().str() + " and jacobians " +
                    jacobians.shape().str() + " do not match",
                "nn::pointwise_jacobian");
  const index_t P = x.dim(0), M = values.dim(1), D = x.dim(1);
  auto fwd = [values](node& n) { n.value.copy_from(values); };
  auto bwd = [jacobians, P, M, D](node& n) {
    if (!n.needs_grad(0)) return;
    const float* g = n.grad.data();
    const float* jac = jacobians.data();
    float* gx = n.input_grad(0).data();
    parallel_for(
        0, static_cast<std::size_t>(P),
        [&](std::size_t pi) {
          const index_t p = static_cast<index_t>(pi);
          for (index_t i = 0; i < D; ++i) {
            float s = 0.0f;
            for (index_t m = 0; m < M; ++m) s += jac[(p * M + m) * D + i] * g[p * M + m];
            gx[p * D + i] += s;
          }
        },
        1024);
  };
  return x.owner().record("pointwise_jacobian", {x}, values.shape(), fwd, bwd);
}

/// An op with a caller-supplied vector-Jacobian product: value is the output (referenced),
/// vjp(grad_out, grad_inputs) adds d(objective)/d(input i) into *grad_inputs[i] (null for
/// inputs that need none).
inline var custom_op(const std::vector<var>& inputs, const tensor& value,
                     std::function<void(const tensor& grad_out, const std::vector<tensor*>& grad_inputs)> vjp,
                     const char* name = "custom") {
  if (inputs.empty()) throw error("custom_op needs inputs", "nn::custom_op");
  auto fwd = [value](node& n) {
    if (!n.value.shares_storage_with(value)) n.value.copy_from(value);
  };
  auto bwd = [vjp](node& n) {
    std::vector<tensor*> grads;
    for (std::size_t i = 0; i < n.inputs.size(); ++i)
      grads.push_back(n.needs_grad(static_cast<int>(i)) ? &n.input_grad(static_cast<int>(i)) : nullptr);
    vjp(n.grad, grads);
  };
  return inputs[0].owner().record(name, inputs, value.shape(), fwd, bwd, value);
}

}  // namespace nn
}  // namespace geomhair
