#pragma once
/// \file crest.hpp
/// The crest area: extremality coefficients and their smoothing, crest-line tracing and
/// filtering over any mesh that models the half-edge mesh concept, and the 3D orientation
/// guides the lines give.

#include "crest/crest_lines.hpp"
#include "crest/crest_lines_io.hpp"
#include "crest/crest_orientations.hpp"
#include "crest/extremality_smoothing.hpp"
#include "crest/trace_crest_lines.hpp"
