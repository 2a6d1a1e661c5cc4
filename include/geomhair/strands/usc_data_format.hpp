#pragma once
/// \file usc_data_format.hpp
/// The USC-HairSalon `.data` layout and CT2Hair's `.bin` layout, read and written.
///
/// Both are little-endian: i32 strand count, then per strand an i32 point count followed by that
/// many points. A USC point is 3 float32 (x y z); a CT2Hair point is 7 float32 (x y z and four
/// values geomhair does not interpret; they are written as zeros).

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/file_io.hpp"
#include "strand_set.hpp"

namespace geomhair {

namespace detail {
inline strand_set read_counted_strands(std::string_view bytes, const std::string& path, int floats_per_point) {
  byte_reader in(bytes, path);
  const std::size_t header_at = in.offset();
  const std::int32_t strands = in.read<std::int32_t>();
  if (strands < 0) throw error("negative strand count " + std::to_string(strands), error::at_offset(path, header_at));
  // Every strand needs at least its 4-byte count.
  in.require_count(std::uint64_t(strands), 4, "strands");
  const std::uint64_t point_bytes = 4ull * std::uint64_t(floats_per_point);
  strand_set set;
  set.counts.reserve(std::size_t(strands));
  std::vector<double> coords;
  for (std::int32_t s = 0; s < strands; ++s) {
    const std::size_t at = in.offset();
    const std::int32_t n = in.read<std::int32_t>();
    if (n < 0)
      throw error("strand " + std::to_string(s) + " has a negative point count " + std::to_string(n),
                  error::at_offset(path, at));
    // The strands still to come need 4 bytes each for their counts.
    if (std::uint64_t(n) * point_bytes + 4ull * std::uint64_t(strands - 1 - s) > in.remaining())
      throw error(
          "strand " + std::to_string(s) + " announces " + std::to_string(n) + " points, more than the file holds",
          error::at_offset(path, at));
    set.counts.push_back(n);
    limits::check_strand_points(coords.size() / 3 + std::uint64_t(n), path);
    for (std::int32_t i = 0; i < n; ++i) {
      for (int k = 0; k < floats_per_point; ++k) {
        const std::size_t value_at = in.offset();
        const float v = in.read<float>();
        if (k < 3) {
          if (!std::isfinite(v))
            throw error("a point coordinate of strand " + std::to_string(s) + " is not finite",
                        error::at_offset(path, value_at));
          coords.push_back(double(v));
        }
      }
    }
  }
  if (!in.at_end())
    in.fail(std::to_string(in.remaining()) + " bytes after the last strand (is this the right format?)");
  set.points = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(
      coords.data(), Eigen::Index(coords.size() / 3), 3);
  return set;
}

inline std::string counted_strand_bytes(const strand_set& set, int floats_per_point, const char* who) {
  set.validate(who);
  if (set.counts.size() > 0x7fffffffull) throw error("too many strands", who);
  std::string out;
  out.reserve(4 + 4 * set.counts.size() + 4 * std::size_t(floats_per_point) * set.num_points());
  auto put_u32 = [&out](std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  };
  auto put_i32 = [&](std::int32_t v) { put_u32(static_cast<std::uint32_t>(v)); };
  auto put_f32 = [&](float f) {
    std::uint32_t bits;
    std::memcpy(&bits, &f, 4);
    put_u32(bits);
  };
  put_i32(std::int32_t(set.counts.size()));
  Eigen::Index row = 0;
  for (int c : set.counts) {
    put_i32(c);
    for (int i = 0; i < c; ++i, ++row) {
      for (int k = 0; k < 3; ++k) put_f32(float(set.points(row, k)));
      for (int k = 3; k < floats_per_point; ++k) put_f32(0.0f);
    }
  }
  return out;
}
}  // namespace detail

/// Parses USC-HairSalon `.data` bytes (see the file comment).
inline strand_set read_usc_data_bytes(std::string_view bytes, const std::string& path) {
  return detail::read_counted_strands(bytes, path, 3);
}
/// Reads a USC-HairSalon `.data` file; throws `error` naming the file and byte offset.
inline strand_set read_usc_data(const std::string& path) { return read_usc_data_bytes(read_file(path), path); }
/// USC-HairSalon `.data` bytes of `set` (points as float32).
inline std::string usc_data_bytes(const strand_set& set) {
  return detail::counted_strand_bytes(set, 3, "write_usc_data");
}
/// Writes `set` as a USC-HairSalon `.data` file (atomically).
inline void write_usc_data(const std::string& path, const strand_set& set) {
  write_file_atomically(path, usc_data_bytes(set));
}

/// Parses CT2Hair `.bin` bytes (see the file comment); the four extra values are ignored.
inline strand_set read_ct2hair_bytes(std::string_view bytes, const std::string& path) {
  return detail::read_counted_strands(bytes, path, 7);
}
/// Reads a CT2Hair `.bin` file; throws `error` naming the file and byte offset.
inline strand_set read_ct2hair(const std::string& path) { return read_ct2hair_bytes(read_file(path), path); }
/// CT2Hair `.bin` bytes of `set` (extra values zero).
inline std::string ct2hair_bytes(const strand_set& set) {
  return detail::counted_strand_bytes(set, 7, "write_ct2hair");
}
/// Writes `set` as a CT2Hair `.bin` file (atomically).
inline void write_ct2hair(const std::string& path, const strand_set& set) {
  write_file_atomically(path, ct2hair_bytes(set));
}

}  // namespace geomhair
