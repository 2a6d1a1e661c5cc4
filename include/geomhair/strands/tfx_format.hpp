#pragma once
/// \file tfx_format.hpp
/// AMD TressFX `.tfx` hair assets (the binary hair file that TressFX's Unity, Unreal and engine
/// integrations load): TressFX 4 read and written, TressFX 3 read.
///
/// TressFX 4 (little-endian): a 160-byte header — f32 version (4.0), u32 numHairStrands, u32
/// numVerticesPerStrand, then five u32 byte offsets from the start of the file (0 = absent):
/// vertex positions, strand UVs, vertex UVs, strand thicknesses, vertex colours, then 32 reserved
/// u32. Positions are float4 (x, y, z, w) per vertex, root first, w the inverse mass (0 on the
/// fixed vertices at the root); strand UVs float2 per strand, vertex UVs float2 per vertex,
/// strand thicknesses one float per strand, vertex colours float4 (RGBA) per vertex.
/// TressFX 3 (AMD's older exporter): f32 version 3.0, u32 strands, u32 vertices per strand, and
/// the positions as float3 per vertex after a 296-byte header.
///
/// Every strand of a .tfx has the same number of vertices; TressFX's simulation wants a power of
/// two from 4 to 64. Writing from a strand set resamples the strands by arc length (root and tip
/// kept) to `tfx_write_options::points_per_strand` when they are not already uniform at a valid
/// count. `tfx_asset` keeps every stored array, so asset → bytes → asset is bit-exact; a strand
/// set keeps positions, root UVs (from strand UVs), per-point thickness (from strand thickness)
/// and colour/transparency (from vertex colours, transparency = 1 − alpha), not w or vertex UVs:
/// written back, w is 0 on the first `fixed_root_vertices` of each strand and 1 elsewhere.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/file_io.hpp"
#include "resample_strands.hpp"
#include "strand_set.hpp"

namespace geomhair {

/// The arrays of a .tfx file, as stored (see the file comment). Optional arrays are empty when absent.
struct tfx_asset {
  float version = 4.0f;
  std::uint32_t strands = 0;
  std::uint32_t points_per_strand = 0;
  std::vector<float> positions;         ///< 4 × strands × points_per_strand: x, y, z, w
  std::vector<float> strand_uv;         ///< 2 × strands, or empty
  std::vector<float> vertex_uv;         ///< 2 × vertices, or empty
  std::vector<float> strand_thickness;  ///< strands, or empty
  std::vector<float> vertex_color;      ///< 4 × vertices (RGBA), or empty
};

namespace detail {
constexpr std::size_t v4_header_bytes = 160, v3_header_bytes = 296;
constexpr std::uint32_t max_points_per_strand = 4096;

inline void read_floats(byte_reader& in, std::size_t offset, std::size_t count, std::vector<float>& out,
                        const char* what) {
  in.seek(offset);
  in.require_count(count, 4, what);
  out.resize(count);
  in.read_array(out.data(), count);
  for (std::size_t i = 0; i < count; ++i)
    if (!std::isfinite(out[i]))
      throw error(std::string("a value of the ") + what + " is not finite",
                  error::at_offset(in.path(), offset + 4 * i));
}
}  // namespace detail

/// Parses .tfx bytes (TressFX 4 or 3); throws `error` naming `path` and the byte offset.
inline tfx_asset read_tfx_asset_bytes(std::string_view bytes, const std::string& path) {
  using namespace detail;
  byte_reader in(bytes, path);
  tfx_asset a;
  in.require(12, "the .tfx header");
  a.version = in.read<float>();
  a.strands = in.read<std::uint32_t>();
  a.points_per_strand = in.read<std::uint32_t>();
  const bool v3 = a.version == 3.0f;
  if (!v3 && !(a.version >= 4.0f && a.version < 5.0f))
    throw error("unsupported TressFX version " + std::to_string(a.version) + " (geomhair reads 3 and 4)",
                error::at_offset(path, 0));
  if (a.points_per_strand < 1 || a.points_per_strand > max_points_per_strand)
    throw error("vertices per strand " + std::to_string(a.points_per_strand) + " outside 1.." +
                    std::to_string(max_points_per_strand),
                error::at_offset(path, 8));
  const std::uint64_t vertices = std::uint64_t(a.strands) * a.points_per_strand;
  if (v3) {
    if (bytes.size() < v3_header_bytes) in.fail("shorter than the 296-byte TressFX 3 header");
    in.seek(v3_header_bytes);
    in.require_count(vertices, 12, "vertex positions");
    if (in.remaining() != vertices * 12)
      in.fail(std::to_string(in.remaining() - vertices * 12) +
              " bytes after the vertex positions (is this a TressFX 3 file?)");
    std::vector<float> xyz;
    read_floats(in, v3_header_bytes, std::size_t(3 * vertices), xyz, "vertex positions");
    a.positions.resize(std::size_t(4 * vertices));
    for (std::size_t i = 0; i < vertices; ++i) {
      for (int k = 0; k < 3; ++k) a.positions[4 * i + std::size_t(k)] = xyz[3 * i + std::size_t(k)];
      a.positions[4 * i + 3] = i % a.points_per_strand == 0 ? 0.0f : 1.0f;
    }
    return a;
  }
  if (bytes.size() < v4_header_bytes) in.fail("shorter than the 160-byte TressFX 4 header");
  std::uint32_t offsets[5];
  for (auto& o : offsets) o = in.read<std::uint32_t>();
  if (offsets[0] == 0) throw error("the file has no vertex positions (offset 0)", error::at_offset(path, 12));
  const char* what[5] = {"vertex positions", "strand UVs", "vertex UVs", "strand thicknesses", "vertex colours"};
  const std::uint64_t floats[5] = {4 * vertices, 2ull * a.strands, 2 * vertices, a.strands, 4 * vertices};
  std::vector<float>* arrays[5] = {&a.positions, &a.strand_uv, &a.vertex_uv, &a.strand_thickness, &a.vertex_color};
  for (int k = 0; k < 5; ++k) {
    if (offsets[k] == 0) continue;
    if (offsets[k] < v4_header_bytes)
      throw error(
          std::string("the ") + what[k] + " start inside the header (offset " + std::to_string(offsets[k]) + ")",
          error::at_offset(path, 12 + 4 * std::size_t(k)));
    for (int j = 0; j < k; ++j) {
      if (offsets[j] == 0) continue;
      const std::uint64_t a0 = offsets[k], a1 = a0 + 4 * floats[k], b0 = offsets[j], b1 = b0 + 4 * floats[j];
      if (a0 < b1 && b0 < a1)
        throw error(std::string("the ") + what[k] + " overlap the " + what[j],
                    error::at_offset(path, 12 + 4 * std::size_t(k)));
    }
    detail::read_floats(in, offsets[k], std::size_t(floats[k]), *arrays[k], what[k]);
  }
  return a;
}

/// Reads a .tfx file (see read_tfx_asset_bytes).
inline tfx_asset read_tfx_asset(const std::string& path) { return read_tfx_asset_bytes(read_file(path), path); }

/// TressFX 4 bytes of `a`: the header, then positions, strand UVs, vertex UVs, strand thicknesses
/// and vertex colours back to back (as AMD's exporter lays them out).
inline std::string tfx_asset_bytes(const tfx_asset& a) {
  const std::uint64_t vertices = std::uint64_t(a.strands) * a.points_per_strand;
  const std::vector<float>* arrays[5] = {&a.positions, &a.strand_uv, &a.vertex_uv, &a.strand_thickness,
                                         &a.vertex_color};
  const std::uint64_t expected[5] = {4 * vertices, 2ull * a.strands, 2 * vertices, a.strands, 4 * vertices};
  const char* what[5] = {"positions", "strand UVs", "vertex UVs", "strand thicknesses", "vertex colours"};
  std::uint64_t total = detail::v4_header_bytes;
  for (int k = 0; k < 5; ++k) {
    if (k > 0 && arrays[k]->empty()) continue;
    if (arrays[k]->size() != expected[k])
      throw error(std::string("the ") + what[k] + " hold " + std::to_string(arrays[k]->size()) + " floats, " +
                      std::to_string(expected[k]) + " expected",
                  "write_tfx");
    total += 4 * expected[k];
  }
  if (a.points_per_strand < 1 || total > 0xffffffffull) throw error("too many vertices for a .tfx file", "write_tfx");
  std::string out;
  out.reserve(std::size_t(total));
  auto put_u32 = [&out](std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  };
  auto put_f32 = [&](float f) {
    std::uint32_t bits;
    std::memcpy(&bits, &f, 4);
    put_u32(bits);
  };
  put_f32(4.0f);
  put_u32(a.strands);
  put_u32(a.points_per_strand);
  std::uint64_t at = detail::v4_header_bytes;
  for (int k = 0; k < 5; ++k) {
    if (k > 0 && arrays[k]->empty()) {
      put_u32(0);
      continue;
    }
    put_u32(std::uint32_t(at));
    at += 4 * arrays[k]->size();
  }
  while (out.size() < detail::v4_header_bytes) put_u32(0);
  for (const auto* array : arrays)
    for (float f : *array) put_f32(f);
  return out;
}

/// The strands of a .tfx asset (see the file comment for what is kept). TressFX files are y-up;
/// their unit is not stored (AMD's samples are in centimetres, Sintel's export in metres).
inline strand_set tfx_to_strands(const tfx_asset& a) {
  const std::size_t S = a.strands, L = a.points_per_strand, P = S * L;
  strand_set set;
  set.up_axis = 'y';
  set.counts.assign(S, int(L));
  set.points.resize(Eigen::Index(P), 3);
  for (std::size_t i = 0; i < P; ++i)
    for (int k = 0; k < 3; ++k) set.points(Eigen::Index(i), k) = double(a.positions[4 * i + std::size_t(k)]);
  if (!a.strand_uv.empty()) {
    set.root_uv.resize(Eigen::Index(S), 2);
    for (std::size_t s = 0; s < S; ++s)
      for (int k = 0; k < 2; ++k) set.root_uv(Eigen::Index(s), k) = double(a.strand_uv[2 * s + std::size_t(k)]);
  }
  if (!a.strand_thickness.empty()) {
    set.thickness.resize(Eigen::Index(P));
    for (std::size_t i = 0; i < P; ++i) set.thickness[Eigen::Index(i)] = double(a.strand_thickness[i / L]);
  }
  if (!a.vertex_color.empty()) {
    set.colors.resize(Eigen::Index(P), 3);
    set.transparency.resize(Eigen::Index(P));
    for (std::size_t i = 0; i < P; ++i) {
      for (int k = 0; k < 3; ++k) set.colors(Eigen::Index(i), k) = double(a.vertex_color[4 * i + std::size_t(k)]);
      set.transparency[Eigen::Index(i)] = 1.0 - double(a.vertex_color[4 * i + 3]);
    }
  }
  return set;
}

/// Options of strands_to_tfx / write_tfx.
struct tfx_write_options {
  /// Vertices per strand: a power of two from 4 to 64, or 0 to keep the strands' count when they
  /// are uniform at such a count and resample to 32 otherwise.
  int points_per_strand = 0;
  /// Vertices at each root written with inverse mass 0 (fixed by the simulation): 2 as AMD's
  /// samples (Ratboy), 1 as Sintel's export.
  int fixed_root_vertices = 2;
};

/// A .tfx asset of `set`, resampled as the options say. Strands need at least one point.
inline tfx_asset strands_to_tfx(const strand_set& set, const tfx_write_options& options = {}) {
  set.validate("write_tfx");
  auto valid = [](int n) { return n >= 4 && n <= 64 && (n & (n - 1)) == 0; };
  if (options.points_per_strand != 0 && !valid(options.points_per_strand))
    throw error(
        "TressFX needs 4, 8, 16, 32 or 64 vertices per strand, not " + std::to_string(options.points_per_strand),
        "write_tfx");
  int uniform = 0;
  const bool is_uniform = set.is_uniform(&uniform);
  int L = options.points_per_strand;
  if (L == 0) L = is_uniform && valid(uniform) ? uniform : 32;
  for (std::size_t s = 0; s < set.counts.size(); ++s)
    if (set.counts[s] < 1)
      throw error("strand " + std::to_string(s) + " has no points; TressFX cannot store it", "write_tfx");
  const strand_set resampled = is_uniform && uniform == L ? strand_set() : resample_strands(set, L);
  const strand_set& src = is_uniform && uniform == L ? set : resampled;
  tfx_asset a;
  a.strands = std::uint32_t(src.num_strands());
  a.points_per_strand = std::uint32_t(L);
  const std::size_t P = src.num_points();
  a.positions.resize(4 * P);
  for (std::size_t i = 0; i < P; ++i) {
    for (int k = 0; k < 3; ++k) a.positions[4 * i + std::size_t(k)] = float(src.points(Eigen::Index(i), k));
    a.positions[4 * i + 3] = int(i % std::size_t(L)) < options.fixed_root_vertices ? 0.0f : 1.0f;
  }
  if (src.root_uv.size() != 0) {
    a.strand_uv.resize(2 * src.num_strands());
    for (std::size_t s = 0; s < src.num_strands(); ++s)
      for (int k = 0; k < 2; ++k) a.strand_uv[2 * s + std::size_t(k)] = float(src.root_uv(Eigen::Index(s), k));
  }
  if (src.thickness.size() != 0) {
    a.strand_thickness.resize(src.num_strands());
    for (std::size_t s = 0; s < src.num_strands(); ++s)
      a.strand_thickness[s] = float(src.thickness[Eigen::Index(s * std::size_t(L))]);
  }
  if (src.colors.size() != 0) {
    a.vertex_color.resize(4 * P);
    for (std::size_t i = 0; i < P; ++i) {
      for (int k = 0; k < 3; ++k) a.vertex_color[4 * i + std::size_t(k)] = float(src.colors(Eigen::Index(i), k));
      a.vertex_color[4 * i + 3] = src.transparency.size() != 0 ? float(1.0 - src.transparency[Eigen::Index(i)]) : 1.0f;
    }
  }
  return a;
}

/// Parses .tfx bytes into strands (see tfx_to_strands).
inline strand_set read_tfx_bytes(std::string_view bytes, const std::string& path) {
  return tfx_to_strands(read_tfx_asset_bytes(bytes, path));
}
/// Reads a .tfx file's strands; throws `error` naming the file and byte offset.
inline strand_set read_tfx(const std::string& path) { return read_tfx_bytes(read_file(path), path); }
/// Writes `set` as a TressFX 4 .tfx file (atomically), resampled as the options say.
inline void write_tfx(const std::string& path, const strand_set& set, const tfx_write_options& options = {}) {
  write_file_atomically(path, tfx_asset_bytes(strands_to_tfx(set, options)));
}

}  // namespace geomhair
