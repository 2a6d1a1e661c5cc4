#pragma once
/// \file recon.hpp
/// The recon area: the reconstruction of strands from a scan — strand codecs, the latent
/// pyramid, the loss components (volume, coverage, orientation, prior interface), Adam, the
/// optimisation loop, the scalp map and the whole reconstruction (reconstruct_run.hpp).

#include "recon/chamfer_loss.hpp"
#include "recon/checkpoint.hpp"
#include "recon/cluster_decimate.hpp"
#include "recon/codec_fit.hpp"
#include "recon/distance_field.hpp"
#include "recon/flat_adam.hpp"
#include "recon/guides_2d.hpp"
#include "recon/hair_region.hpp"
#include "recon/initial_strands.hpp"
#include "recon/latent_map_model.hpp"
#include "recon/latent_prior.hpp"
#include "recon/latent_pyramid.hpp"
#include "recon/mesh_distance_field.hpp"
#include "recon/orientation_loss.hpp"
#include "recon/pca_codec_io.hpp"
#include "recon/pca_codec_v0_data.hpp"
#include "recon/point_index.hpp"
#include "recon/reconstruct.hpp"
#include "recon/reconstruct_run.hpp"
#include "recon/scalp_map.hpp"
#include "recon/strand_codec.hpp"
#include "recon/strand_optimizer.hpp"
#include "recon/stray_pruning.hpp"
#include "recon/synthetic_scan.hpp"
#include "recon/unet_latent_map.hpp"
#include "recon/volume_loss.hpp"
