#pragma once
/// \file image.hpp
/// The image area: thresholds and binary clean-up, edge detectors (ridge/valley, Gabor),
/// skeletonization (bit-identical to scikit-image), skeleton graphs and paths, per-pixel
/// orientations and their lifting to 3D oriented points.

#include "image/edge_detector.hpp"
#include "image/filters.hpp"
#include "image/gabor.hpp"
#include "image/lift.hpp"
#include "image/morphology.hpp"
#include "image/multiview_orientations.hpp"
#include "image/path_orientation.hpp"
#include "image/ridge_detector.hpp"
#include "image/skeleton_graph.hpp"
#include "image/skeleton_json.hpp"
#include "image/skeletonize.hpp"
#include "image/teed_detector.hpp"
#include "image/threshold.hpp"
