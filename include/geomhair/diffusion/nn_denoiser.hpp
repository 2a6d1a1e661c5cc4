#pragma once
/// \file nn_denoiser.hpp
/// Denoisers and EDM training for networks built on the neural engine (geomhair::nn).
///
/// A network is any callable that records its forward pass on a tape:
///
///   F = network(t, input, noise, cond)
///     t      the nn::tape the ops are recorded on
///     input  [B, F] var   the preconditioned input c_in·x
///     noise  [B, 1] var   the noise-level input c_noise(σ) (ln σ / 4, or σ; see edm_preconditioning.hpp)
///     cond   [B, E] var   the conditioning rows, or an undefined var when there are none
///     F      [B, F] var   the network output
///
/// (an nn::mlp over concat({input, noise}, 1), a U-Net that reshapes input to [B, H, W, C], ...).
/// From it:
///   - `nn_edm_denoiser` gives the preconditioned denoiser D = c_skip·x + c_out·F(c_in·x, c_noise, cond)
///     as a `differentiable_denoiser<float>`: `denoise` runs without recording (nn::no_grad),
///     `vjp` runs the tape backwards from c_out·v for the input gradient only (the weights are
///     frozen meanwhile; see nn_denoiser_params::parameters),
///     so it plugs into the samplers, guidance and both prior losses;
///   - `nn_edm_training_step` evaluates the EDM training loss (edm_training_loss.hpp) on a clean
///     batch and accumulates its gradient into the network's parameters; the caller's optimizer
///     (nn::adam, ...) then steps.
///
/// Batches are float32 (the engine's type). The scaled input c_in·x is a new tensor anyway, so the
/// caller's x is read once per call and never copied besides.

#include <functional>
#include <string>
#include <vector>

#include "../core/error.hpp"
#include "../core/random.hpp"
#include "../nn/tape.hpp"
#include "../nn/tensor.hpp"
#include "denoiser.hpp"
#include "edm_preconditioning.hpp"
#include "edm_training_loss.hpp"

namespace geomhair {

/// A network on the neural engine (see the file comment).
using nn_network = std::function<nn::var(nn::tape& t, const nn::var& input, const nn::var& noise, const nn::var& cond)>;

/// Preconditioning of an nn network.
struct nn_denoiser_params {
  double sigma_data = 0.5;
  noise_conditioning noise = noise_conditioning::log_sigma_quarter;
  /// The network's parameters. The vjp marks them frozen (trainable = false) while it runs and
  /// restores them after, so it never adds to their gradients even when they are being trained
  /// elsewhere. Parameters already frozen (a pre-trained prior) need not be listed.
  std::vector<nn::parameter*> parameters;
};

namespace detail {

inline nn::tensor tensor_from_rows(const diffusion_batch_view<float>& rows) {
  nn::tensor t(nn::tensor_shape{nn::index_t(rows.rows()), nn::index_t(rows.cols())});
  t.matrix() = rows;
  return t;
}

struct nn_scaled_inputs {
  nn::tensor input;  // [B, F]: c_in·x
  nn::tensor noise;  // [B, 1]: c_noise
  diffusion_vector<float> c_skip, c_out, c_in;
};

inline nn_scaled_inputs nn_scale_inputs(const diffusion_batch_view<float>& x, const diffusion_vector_view<float>& sigma,
                                        const nn_denoiser_params& p, const char* where) {
  if (sigma.size() != x.rows()) throw error("need one noise level per batch row", where);
  nn_scaled_inputs s;
  const Eigen::Index batch = x.rows();
  s.input = nn::tensor(nn::tensor_shape{nn::index_t(batch), nn::index_t(x.cols())});
  s.noise = nn::tensor(nn::tensor_shape{nn::index_t(batch), 1});
  s.c_skip.resize(batch);
  s.c_out.resize(batch);
  s.c_in.resize(batch);
  auto in = s.input.matrix();
  for (Eigen::Index b = 0; b < batch; ++b) {
    const edm_scalings c = edm_preconditioning(double(sigma[b]), p.sigma_data, p.noise);
    s.c_skip[b] = float(c.c_skip);
    s.c_out[b] = float(c.c_out);
    s.c_in[b] = float(c.c_in);
    in.row(b) = x.row(b) * float(c.c_in);
    s.noise.data()[b] = float(c.c_noise);
  }
  return s;
}

// Freezes parameters for a scope (exception-safe), restoring their trainable flags.
class frozen_parameters {
 public:
  explicit frozen_parameters(const std::vector<nn::parameter*>& params) : params_(params) {
    for (nn::parameter* p : params_) {
      was_trainable_.push_back(p->trainable);
      p->trainable = false;
    }
  }
  ~frozen_parameters() {
    for (std::size_t i = 0; i < params_.size(); ++i) params_[i]->trainable = was_trainable_[i];
  }
  frozen_parameters(const frozen_parameters&) = delete;
  frozen_parameters& operator=(const frozen_parameters&) = delete;

 private:
  std::vector<nn::parameter*> params_;
  std::vector<bool> was_trainable_;
};

inline nn::var nn_condition(nn::tape& t, const diffusion_batch_view<float>& cond, Eigen::Index batch,
                            const char* where) {
  if (cond.rows() == 0 || cond.cols() == 0) return nn::var();
  if (cond.rows() != batch)
    throw error("the network needs one conditioning row per batch row, got " + std::to_string(cond.rows()) + " for " +
                    std::to_string(batch),
                where);
  return t.constant(tensor_from_rows(cond));
}

inline const nn::tensor& nn_check_output(const nn::var& f, Eigen::Index batch, Eigen::Index features,
                                         const char* where) {
  if (!f.defined() || f.value().numel() != nn::index_t(batch * features) || f.shape().rank() < 1 ||
      f.shape()[0] != nn::index_t(batch))
    throw error("the network returned " + (f.defined() ? f.shape().str() : std::string("nothing")) +
                    " for a batch of " + std::to_string(batch) + " by " + std::to_string(features),
                where);
  return f.value();
}

}  // namespace detail

/// The preconditioned denoiser of an nn network, with its input vector-Jacobian product.
inline differentiable_denoiser<float> nn_edm_denoiser(nn_network network, const nn_denoiser_params& params = {}) {
  if (!network) throw error("no network given", "nn_edm_denoiser");
  differentiable_denoiser<float> out;
  out.denoise = [network, params](const diffusion_batch_view<float>& x, const diffusion_vector_view<float>& sigma,
                                  const diffusion_batch_view<float>& cond) {
    const char* where = "nn_edm_denoiser";
    detail::nn_scaled_inputs s = detail::nn_scale_inputs(x, sigma, params, where);
    nn::tape t;
    nn::no_grad inference(t);
    const nn::var f =
        network(t, t.constant(s.input), t.constant(s.noise), detail::nn_condition(t, cond, x.rows(), where));
    const auto fm = detail::nn_check_output(f, x.rows(), x.cols(), where).matrix();
    diffusion_batch<float> d(x.rows(), x.cols());
    for (Eigen::Index b = 0; b < x.rows(); ++b) d.row(b) = s.c_skip[b] * x.row(b) + s.c_out[b] * fm.row(b);
    return d;
  };
  out.vjp = [network, params](const diffusion_batch_view<float>& x, const diffusion_vector_view<float>& sigma,
                              const diffusion_batch_view<float>& cond, const diffusion_batch_view<float>& v) {
    const char* where = "nn_edm_denoiser (vjp)";
    if (v.rows() != x.rows() || v.cols() != x.cols()) throw error("v must have the shape of x", where);
    detail::nn_scaled_inputs s = detail::nn_scale_inputs(x, sigma, params, where);
    const detail::frozen_parameters frozen(params.parameters);
    nn::tape t;
    const nn::var input = t.input(s.input, true);
    const nn::var f = network(t, input, t.constant(s.noise), detail::nn_condition(t, cond, x.rows(), where));
    const nn::tensor& fv = detail::nn_check_output(f, x.rows(), x.cols(), where);
    // D = c_skip·x + c_out·F(c_in·x): vᵀ∂D/∂x = c_skip·v + c_in·(c_out·v)ᵀ∂F/∂input.
    nn::tensor seed = t.allocate(fv.shape(), false);
    auto sm = seed.matrix();
    for (Eigen::Index b = 0; b < x.rows(); ++b) sm.row(b) = s.c_out[b] * v.row(b);
    t.backward(f, seed);
    diffusion_batch<float> g(x.rows(), x.cols());
    if (!input.grad().defined()) {
      // The output does not depend on the input: only the skip connection remains.
      for (Eigen::Index b = 0; b < x.rows(); ++b) g.row(b) = s.c_skip[b] * v.row(b);
      return g;
    }
    const auto gi = input.grad().matrix();
    for (Eigen::Index b = 0; b < x.rows(); ++b) g.row(b) = s.c_skip[b] * v.row(b) + s.c_in[b] * gi.row(b);
    return g;
  };
  return out;
}

/// One EDM training evaluation of an nn network on the clean batch x0 (B by F): draws σ and ε
/// (edm_training_params), records the forward pass, and runs the tape backwards from ∂L/∂F so the
/// gradients of L = mean_b w_b·mean_f (F − F_target)² accumulate into the network's parameters.
/// Returns L. The preconditioning (σd, noise conditioning) comes from `params`.
inline double nn_edm_training_step(const nn_network& network, const diffusion_batch_view<float>& x0, rng& random,
                                   const edm_training_params& params = {},
                                   const diffusion_batch_view<float>& cond = detail::no_condition<float>()) {
  const char* where = "nn_edm_training_step";
  if (!network) throw error("no network given", where);
  const edm_training_batch<float> batch = make_edm_training_batch(x0, random, params);
  nn::tape t;
  nn::tensor noise(nn::tensor_shape{nn::index_t(x0.rows()), 1});
  for (Eigen::Index b = 0; b < x0.rows(); ++b) noise.data()[b] = batch.noise_input[b];
  const nn::var f = network(t, t.constant(detail::tensor_from_rows(batch.network_input)), t.constant(noise),
                            detail::nn_condition(t, cond, x0.rows(), where));
  const nn::tensor& fv = detail::nn_check_output(f, x0.rows(), x0.cols(), where);
  diffusion_batch<float> gradient;
  const double loss = edm_training_loss(batch, fv.matrix(), &gradient);
  nn::tensor seed = t.allocate(fv.shape(), false);
  seed.matrix() = gradient;
  t.backward(f, seed);
  return loss;
}

}  // namespace geomhair
