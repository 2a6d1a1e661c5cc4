#pragma once
/// \file classifier_free_guidance.hpp
/// Classifier-free guidance (Ho & Salimans 2022), as k-diffusion's CFGDenoiser:
///   D_guided = D_uncond + (D_cond − D_uncond)·scale,
/// with both branches in ONE batched call: the model sees x stacked twice (2B rows), σ twice and
/// the conditioning rows [uncond; cond]. scale = 1 is the conditional model alone (then the
/// unconditional half is not evaluated); GeomHair uses 4.0 with a zero context as uncond.
/// The model always receives one conditioning row per batch row (a single row is repeated).

#include <string>
#include <utility>

#include "../core/error.hpp"
#include "denoiser.hpp"

namespace geomhair {

namespace detail {

// Writes B conditioning rows from `rows` (B rows, or 1 row repeated) at out.row(first_row); an
// empty `rows` (0 by 0) writes the zero context.
template <class Scalar>
void put_condition_rows(const diffusion_batch_view<Scalar>& rows, Eigen::Index batch, Eigen::Index first_row,
                        diffusion_batch<Scalar>& out, const char* what) {
  const Eigen::Index width = out.cols();
  if (rows.rows() == 0 && rows.cols() == 0) {
    out.middleRows(first_row, batch).setZero();
    return;
  }
  if (rows.cols() != width)
    throw error(
        std::string(what) + " has " + std::to_string(rows.cols()) + " columns, expected " + std::to_string(width),
        "classifier_free_guidance");
  if (rows.rows() == batch) {
    out.middleRows(first_row, batch) = rows;
  } else if (rows.rows() == 1) {
    for (Eigen::Index b = 0; b < batch; ++b) out.row(first_row + b) = rows.row(0);
  } else {
    throw error(std::string(what) + " has " + std::to_string(rows.rows()) + " rows for a batch of " +
                    std::to_string(batch) + " (need the batch size or 1)",
                "classifier_free_guidance");
  }
}

template <class Scalar>
Eigen::Index condition_width(const diffusion_batch_view<Scalar>& cond, const diffusion_batch_view<Scalar>& uncond) {
  return cond.rows() > 0 || cond.cols() > 0 ? cond.cols() : uncond.cols();
}

template <class Scalar>
void stack_guidance_inputs(const diffusion_batch_view<Scalar>& x, const diffusion_vector_view<Scalar>& sigma,
                           const diffusion_batch_view<Scalar>& cond, const diffusion_batch_view<Scalar>& uncond,
                           diffusion_batch<Scalar>& x2, diffusion_vector<Scalar>& sigma2,
                           diffusion_batch<Scalar>& cond2) {
  const Eigen::Index batch = x.rows();
  if (sigma.size() != batch) throw error("need one noise level per batch row", "classifier_free_guidance");
  x2.resize(2 * batch, x.cols());
  x2.topRows(batch) = x;
  x2.bottomRows(batch) = x;
  sigma2.resize(2 * batch);
  sigma2.head(batch) = sigma;
  sigma2.tail(batch) = sigma;
  cond2.resize(2 * batch, condition_width<Scalar>(cond, uncond));
  put_condition_rows<Scalar>(uncond, batch, 0, cond2, "uncond");
  put_condition_rows<Scalar>(cond, batch, batch, cond2, "cond");
}

}  // namespace detail

/// The guided denoiser output at (x, σ) (B by F).
///
/// \param cond    conditioning rows (B or 1 rows)
/// \param uncond  unconditional rows (B or 1 rows, same columns), or empty for a zero context
/// \param scale   guidance scale; 1 evaluates the conditional branch alone
template <class Scalar>
diffusion_batch<Scalar> guided_denoise(const denoiser_function<Scalar>& model, const diffusion_batch_view<Scalar>& x,
                                       const diffusion_vector_view<Scalar>& sigma,
                                       const diffusion_batch_view<Scalar>& cond,
                                       const diffusion_batch_view<Scalar>& uncond, double scale) {
  const char* where = "classifier_free_guidance";
  if (scale == 1.0) {
    // The conditional branch alone, with the conditioning broadcast as in the guided call.
    diffusion_batch<Scalar> rows(x.rows(), detail::condition_width<Scalar>(cond, uncond));
    detail::put_condition_rows<Scalar>(cond, x.rows(), 0, rows, "cond");
    return detail::call_denoiser<Scalar>(model, x, sigma, rows, where);
  }
  diffusion_batch<Scalar> x2, cond2;
  diffusion_vector<Scalar> sigma2;
  detail::stack_guidance_inputs<Scalar>(x, sigma, cond, uncond, x2, sigma2, cond2);
  const diffusion_batch<Scalar> both = detail::call_denoiser<Scalar>(model, x2, sigma2, cond2, where);
  const Eigen::Index batch = x.rows();
  return both.topRows(batch) + (both.bottomRows(batch) - both.topRows(batch)) * Scalar(scale);
}

/// A denoiser that applies guidance: model'(x, σ, cond) = guided_denoise(model, x, σ, cond, uncond, scale).
template <class Scalar>
denoiser_function<Scalar> classifier_free_guidance(denoiser_function<Scalar> model, diffusion_batch<Scalar> uncond,
                                                   double scale) {
  if (!model) throw error("no denoiser given", "classifier_free_guidance");
  return [model = std::move(model), uncond = std::move(uncond), scale](const diffusion_batch_view<Scalar>& x,
                                                                       const diffusion_vector_view<Scalar>& sigma,
                                                                       const diffusion_batch_view<Scalar>& cond) {
    return guided_denoise<Scalar>(model, x, sigma, cond, uncond, scale);
  };
}

/// Guidance for a denoiser with its vector-Jacobian product: the guided vjp is
/// (1 − scale)·vjp_uncond + scale·vjp_cond, also one batched call.
template <class Scalar>
differentiable_denoiser<Scalar> classifier_free_guidance(differentiable_denoiser<Scalar> model,
                                                         diffusion_batch<Scalar> uncond, double scale) {
  if (!model.denoise || !model.vjp) throw error("need both the denoiser and its vjp", "classifier_free_guidance");
  differentiable_denoiser<Scalar> out;
  out.denoise = classifier_free_guidance<Scalar>(model.denoise, uncond, scale);
  out.vjp = [vjp = std::move(model.vjp), uncond = std::move(uncond), scale](
                const diffusion_batch_view<Scalar>& x, const diffusion_vector_view<Scalar>& sigma,
                const diffusion_batch_view<Scalar>& cond, const diffusion_batch_view<Scalar>& v) {
    if (scale == 1.0) {
      diffusion_batch<Scalar> rows(x.rows(), detail::condition_width<Scalar>(cond, uncond));
      detail::put_condition_rows<Scalar>(cond, x.rows(), 0, rows, "cond");
      return diffusion_batch<Scalar>(vjp(x, sigma, rows, v));
    }
    diffusion_batch<Scalar> x2, cond2;
    diffusion_vector<Scalar> sigma2;
    detail::stack_guidance_inputs<Scalar>(x, sigma, cond, uncond, x2, sigma2, cond2);
    const Eigen::Index batch = x.rows();
    diffusion_batch<Scalar> v2(2 * batch, v.cols());
    v2.topRows(batch) = v * Scalar(1.0 - scale);
    v2.bottomRows(batch) = v * Scalar(scale);
    const diffusion_batch<Scalar> both = vjp(x2, sigma2, cond2, v2);
    if (both.rows() != 2 * batch || both.cols() != v.cols())
      throw error("the vjp returned a batch of the wrong shape", "classifier_free_guidance");
    return diffusion_batch<Scalar>(both.topRows(batch) + both.bottomRows(batch));
  };
  return out;
}

}  // namespace geomhair
