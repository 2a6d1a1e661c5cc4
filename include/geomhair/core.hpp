#pragma once
/// \file core.hpp
/// The core area: errors, progress, random numbers, parallel loops, file IO, JSON, timing.

#include "core/error.hpp"
#include "core/file_io.hpp"
#include "core/json.hpp"
#include "core/limits.hpp"
#include "core/math.hpp"
#include "core/oriented_points.hpp"
#include "core/parallel.hpp"
#include "core/progress.hpp"
#include "core/progress_bar.hpp"
#include "core/random.hpp"
#include "core/stopwatch.hpp"
#include "core/union_find.hpp"
#include "core/version.hpp"
