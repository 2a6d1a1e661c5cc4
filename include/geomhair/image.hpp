#pragma once
/// \file image.hpp
/// The image area: thresholds and binary clean-up, edge detectors (ridge/valley, Gabor),
/// skeletonization (bit-identical to scikit-image), skeleton graphs and paths, per-pixel
/// orientations and their lifting to 3D oriented points.

#include "image/skeletonize.hpp"
