#pragma once
/// \file diffusion.hpp
/// The diffusion area: EDM (Karras et al. 2022) preconditioning, noise schedules and training
/// densities, samplers, classifier-free guidance, the denoiser training loss and the GeomHair and
/// Neural Haircut prior losses, all on any denoiser callable (x, sigma, cond) -> denoised, and
/// adapters for networks built on the neural engine (nn_denoiser.hpp).

#include "diffusion/classifier_free_guidance.hpp"
#include "diffusion/denoiser.hpp"
#include "diffusion/edm_preconditioning.hpp"
#include "diffusion/edm_training_loss.hpp"
#include "diffusion/gaussian_mixture_denoiser.hpp"
#include "diffusion/karras_sigmas.hpp"
#include "diffusion/latent_subsample.hpp"
#include "diffusion/nn_denoiser.hpp"
#include "diffusion/prior_loss.hpp"
#include "diffusion/samplers.hpp"
#include "diffusion/sigma_density.hpp"
