#pragma once
/// \file limits.hpp
/// The resource policy: the largest inputs every reader accepts, checked before allocating.
///
/// | limit                 | default          | environment variable          |
/// |-----------------------|------------------|-------------------------------|
/// | file size             | 2 GiB            | GEOMHAIR_MAX_FILE_BYTES       |
/// | image pixels          | 8192 x 8192      | GEOMHAIR_MAX_IMAGE_PIXELS     |
/// | mesh vertices / faces | 16,777,216 each  | GEOMHAIR_MAX_MESH_ELEMENTS    |
/// | strand points         | 50,000,000       | GEOMHAIR_MAX_STRAND_POINTS    |
/// | nesting depth         | 256              | GEOMHAIR_MAX_NESTING_DEPTH    |
///
/// A variable holds a positive integer (e.g. `GEOMHAIR_MAX_IMAGE_PIXELS=268435456`); an unset,
/// empty or malformed variable leaves the default. A refused input raises `geomhair::error`
/// naming the file, the size it claims, the limit and the variable that raises it.

#include <cstdint>
#include <cstdlib>
#include <string>

#include "error.hpp"

namespace geomhair {
namespace limits {

namespace detail {
inline std::uint64_t from_environment(const char* name, std::uint64_t fallback) {
  const char* text = std::getenv(name);
  if (!text || !*text) return fallback;
  char* end = nullptr;
  const unsigned long long v = std::strtoull(text, &end, 10);
  if (!end || *end != '\0' || v == 0 || text[0] == '-') return fallback;
  return std::uint64_t(v);
}
}  // namespace detail

constexpr std::uint64_t default_max_file_bytes = std::uint64_t(2) << 30;
constexpr std::uint64_t default_max_image_pixels = std::uint64_t(8192) * 8192;
constexpr std::uint64_t default_max_mesh_elements = std::uint64_t(1) << 24;
constexpr std::uint64_t default_max_strand_points = 50000000;
constexpr std::uint64_t default_max_nesting_depth = 256;

/// Largest file any reader loads (bytes).
inline std::uint64_t max_file_bytes() {
  return detail::from_environment("GEOMHAIR_MAX_FILE_BYTES", default_max_file_bytes);
}
/// Largest image (width x height) decoded.
inline std::uint64_t max_image_pixels() {
  return detail::from_environment("GEOMHAIR_MAX_IMAGE_PIXELS", default_max_image_pixels);
}
/// Largest vertex or face count of a mesh.
inline std::uint64_t max_mesh_elements() {
  return detail::from_environment("GEOMHAIR_MAX_MESH_ELEMENTS", default_max_mesh_elements);
}
/// Largest total point count of a strand file.
inline std::uint64_t max_strand_points() {
  return detail::from_environment("GEOMHAIR_MAX_STRAND_POINTS", default_max_strand_points);
}
/// Deepest nesting of a text format (JSON, USDA prims).
inline std::uint64_t max_nesting_depth() {
  return detail::from_environment("GEOMHAIR_MAX_NESTING_DEPTH", default_max_nesting_depth);
}

/// Throws unless `value` <= `limit`: "<what> <value> exceeds the limit of <limit> (set <variable> to raise it)".
inline void check(std::uint64_t value, std::uint64_t limit, const char* what, const char* variable,
                  const std::string& where) {
  if (value > limit)
    throw error(std::string(what) + " " + std::to_string(value) + " exceeds the limit of " + std::to_string(limit) +
                    " (set " + variable + " to raise it)",
                where);
}
inline void check_file_bytes(std::uint64_t bytes, const std::string& where) {
  check(bytes, max_file_bytes(), "file size", "GEOMHAIR_MAX_FILE_BYTES", where);
}
inline void check_image_pixels(std::uint64_t width, std::uint64_t height, const std::string& where) {
  const std::uint64_t limit = max_image_pixels();
  if (width > limit || height > limit || width * height > limit)
    throw error("image of " + std::to_string(width) + "x" + std::to_string(height) + " pixels exceeds the limit of " +
                    std::to_string(limit) + " pixels (set GEOMHAIR_MAX_IMAGE_PIXELS to raise it)",
                where);
}
inline void check_mesh_elements(std::uint64_t count, const char* what, const std::string& where) {
  check(count, max_mesh_elements(), what, "GEOMHAIR_MAX_MESH_ELEMENTS", where);
}
inline void check_strand_points(std::uint64_t count, const std::string& where) {
  check(count, max_strand_points(), "strand point count", "GEOMHAIR_MAX_STRAND_POINTS", where);
}
inline void check_nesting_depth(std::uint64_t depth, const std::string& where) {
  const std::uint64_t limit = max_nesting_depth();
  if (depth > limit)
    throw error("nesting is deeper than the limit of " + std::to_string(limit) +
                    " levels (set GEOMHAIR_MAX_NESTING_DEPTH to raise it)",
                where);
}

}  // namespace limits
}  // namespace geomhair
