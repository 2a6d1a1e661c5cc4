#pragma once
/// \file codec_io.hpp
/// Any strand codec file: the PCA codec (pca_codec_io.hpp) or the learned codec
/// (learned_codec.hpp), told apart by the safetensors metadata `format`.

#include <memory>
#include <string>
#include <string_view>

#include "../core/error.hpp"
#include "../core/file_io.hpp"
#include "../nn/safetensors.hpp"
#include "learned_codec.hpp"
#include "pca_codec_io.hpp"

namespace geomhair {

/// A codec from safetensors bytes (`source` names them in errors).
inline std::unique_ptr<strand_codec> parse_strand_codec(std::string_view bytes, const std::string& source) {
  const nn::safetensors_content content = nn::parse_safetensors(bytes, source);
  const std::string format = safetensors_meta(content, "format");
  if (format == "geomhair-learned-strand-codec")
    return std::make_unique<learned_strand_codec>(learned_codec_from_content(content, source));
  if (format == "geomhair-pca-codec") return std::make_unique<pca_strand_codec>(parse_pca_codec(bytes, source));
  throw error("not a geomhair strand codec (metadata format '" + format + "')", source);
}

inline std::unique_ptr<strand_codec> read_strand_codec(const std::string& path) {
  return parse_strand_codec(read_file(path), path);
}

}  // namespace geomhair
