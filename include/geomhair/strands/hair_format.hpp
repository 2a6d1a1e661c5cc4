#pragma once
/// \file hair_format.hpp
/// Cem Yuksel's HAIR format (cyCodeBase `cyHairFile.h`), read and written.
///
/// Layout, little-endian: a 128-byte header ("HAIR", u32 strands, u32 points, u32 array flags
/// (1 segments, 2 points, 4 thickness, 8 transparency, 16 colours), u32 default segments, f32
/// default thickness, f32 default transparency, f32[3] default colour, 88 bytes of info), then
/// the arrays that the flags announce: u16 segments[strands], f32 points[3 * points],
/// f32 thickness[points], f32 transparency[points], f32 colours[3 * points]. A strand has
/// segments + 1 points; without a segments array every strand has the default segment count.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/file_io.hpp"
#include "strand_set.hpp"

namespace geomhair {

/// What a HAIR header holds besides the arrays (the defaults of absent arrays and the info text).
struct hair_file_header {
  std::uint32_t arrays = 0;  ///< bit flags of the arrays present
  std::uint32_t default_segments = 0;
  float default_thickness = 1.0f;
  float default_transparency = 0.0f;
  std::array<float, 3> default_color{{1.0f, 1.0f, 1.0f}};
  std::string info;  ///< up to 88 bytes of free text
};

namespace detail {
constexpr std::uint32_t segments_bit = 1, points_bit = 2, thickness_bit = 4, transparency_bit = 8, colors_bit = 16;

inline double checked_float(byte_reader& in, const char* what) {
  const std::size_t at = in.offset();
  const float v = in.read<float>();
  if (!std::isfinite(v)) throw error(std::string(what) + " is not finite", error::at_offset(in.path(), at));
  return double(v);
}
}  // namespace detail

/// Parses HAIR bytes; `path` names the source in errors. `header` (optional) receives the
/// header fields. Absent thickness/transparency/colour arrays leave those attributes empty.
inline strand_set read_hair_bytes(std::string_view bytes, const std::string& path, hair_file_header* header = nullptr) {
  using namespace detail;
  byte_reader in(bytes, path);
  in.require(128, "the 128-byte HAIR header");
  if (in.read_bytes(4) != std::string_view("HAIR", 4)) in.fail("not a HAIR file (the signature is not \"HAIR\")");
  const std::uint32_t strands = in.read<std::uint32_t>();
  const std::uint32_t points = in.read<std::uint32_t>();
  hair_file_header h;
  h.arrays = in.read<std::uint32_t>();
  h.default_segments = in.read<std::uint32_t>();
  h.default_thickness = in.read<float>();
  h.default_transparency = in.read<float>();
  for (float& c : h.default_color) c = in.read<float>();
  const std::string_view info = in.read_bytes(88);
  h.info = std::string(info.substr(0, std::min(info.size(), info.find('\0'))));
  if (h.arrays & ~std::uint32_t(31)) in.fail("unknown array flags " + std::to_string(h.arrays));
  if (!(h.arrays & points_bit)) in.fail("the file has no points array");

  strand_set set;
  // Check the announced sizes against the file before allocating anything for them.
  std::uint64_t per_point = 12;
  if (h.arrays & thickness_bit) per_point += 4;
  if (h.arrays & transparency_bit) per_point += 4;
  if (h.arrays & colors_bit) per_point += 12;
  const std::uint64_t segment_bytes = (h.arrays & segments_bit) ? 2ull * strands : 0ull;
  if (segment_bytes > in.remaining() || std::uint64_t(points) * per_point > in.remaining() - segment_bytes)
    in.fail("the header announces " + std::to_string(strands) + " strands and " + std::to_string(points) +
            " points, more than the file holds");
  if (!(h.arrays & segments_bit) && std::uint64_t(strands) * (std::uint64_t(h.default_segments) + 1) != points)
    in.fail("the default segment count " + std::to_string(h.default_segments) + " for " + std::to_string(strands) +
            " strands does not give the " + std::to_string(points) + " points of the header");
  limits::check_strand_points(points, path);
  set.counts.resize(strands);
  std::uint64_t total = 0;
  if (h.arrays & segments_bit) {
    for (std::uint32_t s = 0; s < strands; ++s) {
      const std::uint16_t seg = in.read<std::uint16_t>();
      set.counts[s] = int(seg) + 1;
      total += std::uint64_t(seg) + 1;
    }
    if (total != points)
      throw error(
          "the segments array gives " + std::to_string(total) + " points but the header says " + std::to_string(points),
          error::at_offset(path, 128));
  } else {
    for (auto& c : set.counts) c = int(h.default_segments) + 1;
  }
  const Eigen::Index n = Eigen::Index(points);
  set.points.resize(n, 3);
  for (Eigen::Index i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) set.points(i, k) = checked_float(in, "a point coordinate");
  if (h.arrays & thickness_bit) {
    set.thickness.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) set.thickness[i] = checked_float(in, "a thickness");
  }
  if (h.arrays & transparency_bit) {
    set.transparency.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) set.transparency[i] = checked_float(in, "a transparency");
  }
  if (h.arrays & colors_bit) {
    set.colors.resize(n, 3);
    for (Eigen::Index i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) set.colors(i, k) = checked_float(in, "a colour component");
  }
  if (header) *header = h;
  return set;
}

/// Reads a HAIR file (see the file comment); throws `error` naming the file and byte offset.
inline strand_set read_hair(const std::string& path, hair_file_header* header = nullptr) {
  return read_hair_bytes(read_file(path), path, header);
}

/// HAIR bytes of `set`: the segments and points arrays always, thickness, transparency and
/// colours when present. Header defaults are cyHairFile's (thickness 1, transparency 0, white),
/// `info` goes into the 88-byte info field (truncated). Points are stored as float32.
inline std::string hair_bytes(const strand_set& set, const std::string& info = {}) {
  using namespace detail;
  set.validate("write_hair");
  std::uint32_t arrays = segments_bit | points_bit;
  if (set.thickness.size()) arrays |= thickness_bit;
  if (set.transparency.size()) arrays |= transparency_bit;
  if (set.colors.size()) arrays |= colors_bit;
  for (std::size_t s = 0; s < set.counts.size(); ++s)
    if (set.counts[s] < 1 || set.counts[s] > 65536)
      throw error("strand " + std::to_string(s) + " has " + std::to_string(set.counts[s]) +
                      " points; HAIR files hold 1 to 65536 points per strand",
                  "write_hair");
  if (set.num_points() > 0xffffffffull) throw error("too many points for a HAIR file", "write_hair");
  std::string out;
  out.reserve(128 + 2 * set.counts.size() + 28 * set.num_points());
  out.append("HAIR", 4);
  put_u32(out, std::uint32_t(set.counts.size()));
  put_u32(out, std::uint32_t(set.num_points()));
  put_u32(out, arrays);
  put_u32(out, 0);
  put_f32(out, 1.0f);
  put_f32(out, 0.0f);
  for (int k = 0; k < 3; ++k) put_f32(out, 1.0f);
  std::string info_field = info.substr(0, 88);
  info_field.resize(88, '\0');
  out += info_field;
  for (int c : set.counts) put_u16(out, std::uint16_t(c - 1));
  const Eigen::Index n = set.points.rows();
  for (Eigen::Index i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) put_f32(out, float(set.points(i, k)));
  for (Eigen::Index i = 0; i < set.thickness.size(); ++i) put_f32(out, float(set.thickness[i]));
  for (Eigen::Index i = 0; i < set.transparency.size(); ++i) put_f32(out, float(set.transparency[i]));
  for (Eigen::Index i = 0; i < set.colors.rows(); ++i)
    for (int k = 0; k < 3; ++k) put_f32(out, float(set.colors(i, k)));
  return out;
}

/// Writes `set` as a HAIR file (atomically; see `hair_bytes`).
inline void write_hair(const std::string& path, const strand_set& set, const std::string& info = {}) {
  write_file_atomically(path, hair_bytes(set, info));
}

}  // namespace geomhair
