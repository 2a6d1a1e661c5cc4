#pragma once
/// \file geomhair.hpp
/// Everything in geomhair. Include this, or the area headers `geomhair/<area>.hpp`, or single
/// headers `geomhair/<area>/<name>.hpp`.
///
/// Dependencies point downwards: core ← mesh ← geometry ← crest; mesh ← render ← image;
/// core ← nn ← diffusion (through a denoiser concept only); mesh, nn ← strands; all ← recon.

#include "core.hpp"
#include "crest.hpp"
#include "diffusion.hpp"
#include "geometry.hpp"
#include "image.hpp"
#include "mesh.hpp"
#include "nn.hpp"
#include "recon.hpp"
#include "render.hpp"
#include "strands.hpp"
