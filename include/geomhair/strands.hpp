#pragma once
/// \file strands.hpp
/// The strands area: strand sets, file formats, resampling, root frames, statistics.

#include "strands/strand_set.hpp"
#include "strands/transform_strands.hpp"
#include "strands/resample_strands.hpp"
#include "strands/strand_statistics.hpp"
#include "strands/strand_frames.hpp"
#include "strands/hair_format.hpp"
#include "strands/usc_data_format.hpp"
#include "strands/obj_strands_format.hpp"
#include "strands/npy_format.hpp"
#include "strands/usda_format.hpp"
