#pragma once
/// \file strands.hpp
/// The strands area: strand sets and their file formats, resampling, root frames and
/// statistics, the head proxy, scalp and hair map, procedural hairstyles, scan-like meshes
/// (marching cubes), evaluation metrics and preview pictures.

#include "strands/densify_strands.hpp"
#include "strands/hair_format.hpp"
#include "strands/hair_map.hpp"
#include "strands/hairstyle.hpp"
#include "strands/head_model.hpp"
#include "strands/head_proxy.hpp"
#include "strands/marching_cubes.hpp"
#include "strands/npy_format.hpp"
#include "strands/obj_strands_format.hpp"
#include "strands/ply_strands_format.hpp"
#include "strands/resample_strands.hpp"
#include "strands/scalp.hpp"
#include "strands/scan_mesh.hpp"
#include "strands/strand_families.hpp"
#include "strands/strand_frames.hpp"
#include "strands/strand_io.hpp"
#include "strands/strand_metrics.hpp"
#include "strands/strand_preview.hpp"
#include "strands/strand_set.hpp"
#include "strands/strand_statistics.hpp"
#include "strands/transform_strands.hpp"
#include "strands/usc_data_format.hpp"
#include "strands/usda_format.hpp"
