#pragma once
/// \file denoiser.hpp
/// The one concept of the diffusion area: a denoiser, and the batch type it works on.
///
/// A **denoiser** is any callable `D = model(x, sigma, cond)` (Karras et al. 2022, k-diffusion):
///
///   x      B by F  noisy inputs, one batch element per row, its features flattened along the row
///   sigma  B       noise level of each row (every function of this area gives one σ per row)
///   cond   C by E  conditioning rows (a text embedding per row, a class one-hot, ...); C is B, 1 or 0
///                  (0 columns or 0 rows: unconditional). The samplers pass it through untouched.
///   D      B by F  the denoised estimate E[x0 | x] (returned; anything assignable to the batch type)
///
/// Batches are row-major Eigen matrices of float or double (`diffusion_batch<S>`), so a contiguous
/// float32 tensor of shape [B, ...] (a neural-engine tensor, an image stack in channel-last order,
/// a latent map) is viewed as a B by F batch with `Eigen::Map<diffusion_batch<float>>` without a
/// copy, and the samplers update such a map in place. The `x` a denoiser receives is contiguous
/// (`x.outerStride() == x.cols()`) whenever the caller's array is.
///
/// Some losses (the Neural Haircut prior) also need the vector-Jacobian product of the denoiser
/// with respect to its input, `J = ∂D/∂x` (row by row: each row's D depends on that row's x only):
///
///   g = vjp(x, sigma, cond, v)   g.row(b) = v.row(b) · J_b   (B by F; `v` B by F)
///
/// A network built on the neural engine provides it by running its tape backwards from `v`
/// with the weights frozen. `gaussian_mixture_denoiser.hpp` is the reference model of both.

#include <Eigen/Core>

#include <functional>
#include <string>

#include "../core/error.hpp"

namespace geomhair {

/// A batch: one element per row, features along the row. Row-major, so rows are contiguous.
template <class Scalar>
using diffusion_batch = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
/// One value per batch element (noise levels, loss weights).
template <class Scalar>
using diffusion_vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

/// Read-only views, bound without copies to batches, maps of external memory and row blocks.
template <class Scalar>
using diffusion_batch_view = Eigen::Ref<const diffusion_batch<Scalar>>;
template <class Scalar>
using diffusion_vector_view = Eigen::Ref<const diffusion_vector<Scalar>>;

/// The denoiser concept as a type-erased callable: D = model(x, sigma, cond).
template <class Scalar>
using denoiser_function = std::function<diffusion_batch<Scalar>(const diffusion_batch_view<Scalar>& x,
                                                                const diffusion_vector_view<Scalar>& sigma,
                                                                const diffusion_batch_view<Scalar>& cond)>;

/// Vector-Jacobian product of a denoiser with respect to x: returns v·∂D/∂x row by row.
template <class Scalar>
using denoiser_vjp_function = std::function<diffusion_batch<Scalar>(
    const diffusion_batch_view<Scalar>& x, const diffusion_vector_view<Scalar>& sigma,
    const diffusion_batch_view<Scalar>& cond, const diffusion_batch_view<Scalar>& v)>;

/// A denoiser together with its input vector-Jacobian product (what gradient-through-the-network
/// losses need).
template <class Scalar>
struct differentiable_denoiser {
  denoiser_function<Scalar> denoise;
  denoiser_vjp_function<Scalar> vjp;
};

namespace detail {

/// Calls a denoiser and checks that it returned one B by F row per input row.
template <class Scalar>
diffusion_batch<Scalar> call_denoiser(const denoiser_function<Scalar>& model, const diffusion_batch_view<Scalar>& x,
                                      const diffusion_vector_view<Scalar>& sigma,
                                      const diffusion_batch_view<Scalar>& cond, const char* where) {
  if (!model) throw error("no denoiser given", where);
  diffusion_batch<Scalar> denoised = model(x, sigma, cond);
  if (denoised.rows() != x.rows() || denoised.cols() != x.cols())
    throw error("the denoiser returned " + std::to_string(denoised.rows()) + " by " + std::to_string(denoised.cols()) +
                    " values for a " + std::to_string(x.rows()) + " by " + std::to_string(x.cols()) + " batch",
                where);
  return denoised;
}

/// The empty conditioning (0 by 0) for unconditional calls.
template <class Scalar>
const diffusion_batch<Scalar>& no_condition() {
  static const diffusion_batch<Scalar> empty;
  return empty;
}

}  // namespace detail

}  // namespace geomhair
