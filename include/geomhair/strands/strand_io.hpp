#pragma once
/// \file strand_io.hpp
/// Reading and writing strands in any supported format, chosen by the file's contents or name.
///
/// | extension | format | read | write |
/// |---|---|---|---|
/// | .hair | Cem Yuksel's HAIR | yes | yes |
/// | .ply  | hairutil PLY (vertex + strand nsegs), or a vertex-only point cloud of fixed-length strands (Neural
/// Haircut, HAAR) | yes | yes | | .data | USC-HairSalon | yes | yes | | .bin  | CT2Hair | yes | yes | | .obj  | OBJ
/// polylines (`v` + `l`) | yes | yes | | .npy  | N x L x 3 float32 | yes | yes (uniform strands) | | .usda | USD
/// BasisCurves | yes | yes | | .tfx  | AMD TressFX 4 (3 read) | yes | yes (resampled to a fixed count, see
/// tfx_format.hpp) |

#include <algorithm>
#include <cctype>
#include <string>
#include <string_view>

#include "../core/error.hpp"
#include "../core/file_io.hpp"
#include "hair_format.hpp"
#include "npy_format.hpp"
#include "obj_strands_format.hpp"
#include "ply_strands_format.hpp"
#include "strand_set.hpp"
#include "tfx_format.hpp"
#include "usc_data_format.hpp"
#include "usda_format.hpp"

namespace geomhair {

enum class strand_format { hair, ply, usc_data, ct2hair, obj, npy, usda, tfx };

/// The name of a format, as in the table above ("hair", "ply", "data", "bin", "obj", "npy", "usda", "tfx").
inline const char* strand_format_name(strand_format f) {
  switch (f) {
    case strand_format::hair:
      return "hair";
    case strand_format::ply:
      return "ply";
    case strand_format::usc_data:
      return "data";
    case strand_format::ct2hair:
      return "bin";
    case strand_format::obj:
      return "obj";
    case strand_format::npy:
      return "npy";
    case strand_format::usda:
      return "usda";
    case strand_format::tfx:
      return "tfx";
  }
  return "?";
}

/// The format a file name's extension names; throws `error` for an unknown extension.
inline strand_format strand_format_from_path(const std::string& path) {
  const auto dot = path.find_last_of('.');
  const auto slash = path.find_last_of("/\\");
  std::string ext = dot == std::string::npos || (slash != std::string::npos && dot < slash) ? "" : path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext == "hair") return strand_format::hair;
  if (ext == "ply") return strand_format::ply;
  if (ext == "data") return strand_format::usc_data;
  if (ext == "bin") return strand_format::ct2hair;
  if (ext == "obj") return strand_format::obj;
  if (ext == "npy") return strand_format::npy;
  if (ext == "usda" || ext == "usd") return strand_format::usda;
  if (ext == "tfx") return strand_format::tfx;
  throw error("unknown strand file extension '." + ext + "' (known: .hair .ply .data .bin .obj .npy .usda .tfx)", path);
}

/// Options of `read_strands`.
struct strand_read_options {
  /// Points per strand of files that do not store strand boundaries (vertex-only PLY point
  /// clouds, N*L by 3 .npy arrays). Neural Haircut and HAAR write 100.
  int points_per_strand = 100;
};

/// Reads strands from `path`. Files that announce themselves ("HAIR", "ply", the NumPy magic,
/// "#usda") are parsed as what they are whatever their name; others by extension.
inline strand_set read_strands(const std::string& path, const strand_read_options& options = {}) {
  const std::string bytes = read_file(path);
  const std::string_view b(bytes);
  if (b.substr(0, 4) == "HAIR") return read_hair_bytes(b, path);
  if (b.substr(0, 4) == "ply\n" || b.substr(0, 5) == "ply\r\n")
    return read_ply_strands_bytes(b, path, options.points_per_strand);
  if (b.substr(0, 6) == std::string_view("\x93NUMPY", 6))
    return read_npy_strands_bytes(b, path, options.points_per_strand);
  if (b.substr(0, 5) == "#usda") return read_usda_strands_text(b, path);
  switch (strand_format_from_path(path)) {
    case strand_format::usc_data:
      return read_usc_data_bytes(b, path);
    case strand_format::ct2hair:
      return read_ct2hair_bytes(b, path);
    case strand_format::obj:
      return read_obj_strands_text(b, path);
    case strand_format::tfx:
      return read_tfx_bytes(b, path);
    case strand_format::hair:
      throw error("not a HAIR file (the signature is not \"HAIR\")", error::at_offset(path, 0));
    case strand_format::ply:
      throw error("not a PLY file (no \"ply\" magic line)", error::at_offset(path, 0));
    case strand_format::npy:
      throw error("not a .npy file (bad magic)", error::at_offset(path, 0));
    case strand_format::usda:
      throw error("not a text USD layer (no \"#usda\" header)", error::at_line(path, 1));
  }
  throw error("unknown strand format", path);
}

/// Options of `write_strands`.
struct strand_write_options {
  bool ply_binary = true;        ///< binary little-endian PLY (else ASCII)
  bool ply_point_cloud = false;  ///< vertex-only PLY (uniform strands) instead of hairutil's layout
};

/// `write_strands` without the renaming of errors.
inline void write_strands_as(const std::string& path, const strand_set& set, const strand_write_options& options) {
  switch (strand_format_from_path(path)) {
    case strand_format::hair:
      write_hair(path, set);
      return;
    case strand_format::ply: {
      ply_strands_options o;
      o.binary = options.ply_binary;
      o.point_cloud = options.ply_point_cloud;
      write_ply_strands(path, set, o);
      return;
    }
    case strand_format::usc_data:
      write_usc_data(path, set);
      return;
    case strand_format::ct2hair:
      write_ct2hair(path, set);
      return;
    case strand_format::obj:
      write_obj_strands(path, set);
      return;
    case strand_format::npy:
      write_npy_strands(path, set);
      return;
    case strand_format::usda:
      write_usda_strands(path, set);
      return;
    case strand_format::tfx:
      write_tfx(path, set);
      return;
  }
}

/// Writes `set` to `path` in the format its extension names (atomically).
inline void write_strands(const std::string& path, const strand_set& set, const strand_write_options& options = {}) {
  try {
    write_strands_as(path, set, options);
  } catch (const error& e) {
    // A writer's refusal (too many points for the format, non-uniform strands for .npy, ...)
    // names the file, not the writer function.
    if (e.where().empty() || e.where().find_first_of("/.") == std::string::npos) throw error(e.message(), path);
    throw;
  }
}

}  // namespace geomhair
