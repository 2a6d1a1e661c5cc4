#pragma once
/// \file version.hpp
/// Version macros of geomhair (semantic versioning).

#define GEOMHAIR_VERSION_MAJOR 0
#define GEOMHAIR_VERSION_MINOR 1
#define GEOMHAIR_VERSION_PATCH 0
#define GEOMHAIR_VERSION_STRING "0.1.0"

namespace geomhair {
/// The library version as "major.minor.patch".
inline constexpr const char* version_string = GEOMHAIR_VERSION_STRING;
}  // namespace geomhair
