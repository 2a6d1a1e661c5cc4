#pragma once
/// \file recon.hpp
/// The recon area: the reconstruction of strands from a scan — strand codecs, the latent
/// pyramid, the loss components (volume, coverage, orientation, prior interface), Adam and the
/// optimisation loop.

#include "recon/chamfer_loss.hpp"
#include "recon/checkpoint.hpp"
#include "recon/distance_field.hpp"
#include "recon/flat_adam.hpp"
#include "recon/latent_prior.hpp"
#include "recon/latent_pyramid.hpp"
#include "recon/mesh_distance_field.hpp"
#include "recon/orientation_loss.hpp"
#include "recon/pca_codec_io.hpp"
#include "recon/point_index.hpp"
#include "recon/strand_codec.hpp"
#include "recon/strand_optimizer.hpp"
#include "recon/volume_loss.hpp"
