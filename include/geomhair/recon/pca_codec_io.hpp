#pragma once
/// \file pca_codec_io.hpp
/// PCA strand codecs as safetensors files.
///
/// File layout (float32): `mean` [L, 3], `basis` [C, L, 3] (component k = unit direction ·
/// standard deviation k, in the root frame), `stddev` [C]; metadata `format` =
/// "geomhair-pca-codec", `version`, `points_per_strand`, `components`, and whatever the fit
/// recorded (styles, strands, explained variance).
///
/// The codec v0 that ships with geomhair (117 KB of data) is opt-in: include
/// pca_codec_v0.hpp for `default_pca_codec()`.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "../nn/safetensors.hpp"

#include "../core/error.hpp"
#include "strand_codec.hpp"

namespace geomhair {

/// The bytes of a codec's safetensors file; `metadata` is added to the format's own.
inline std::string pca_codec_bytes(const pca_strand_codec& codec,
                                   const std::vector<std::pair<std::string, std::string>>& metadata = {}) {
  const int L = codec.points_per_strand(), C = codec.latent_size();
  std::vector<float> mean(codec.mean().data(), codec.mean().data() + codec.mean().size());
  std::vector<float> basis(std::size_t(C) * std::size_t(3 * L));
  for (int k = 0; k < C; ++k)
    for (int i = 0; i < 3 * L; ++i) basis[std::size_t(k) * std::size_t(3 * L) + std::size_t(i)] = codec.basis()(i, k);
  std::vector<float> stddev(codec.stddev().data(), codec.stddev().data() + C);
  std::vector<std::pair<std::string, nn::tensor>> tensors;
  tensors.emplace_back("mean", nn::tensor(nn::tensor_shape{L, 3}, mean));
  tensors.emplace_back("basis", nn::tensor(nn::tensor_shape{C, L, 3}, basis));
  tensors.emplace_back("stddev", nn::tensor(nn::tensor_shape{C}, stddev));
  std::vector<std::pair<std::string, std::string>> meta = {{"format", "geomhair-pca-codec"},
                                                           {"version", "1"},
                                                           {"name", codec.name()},
                                                           {"points_per_strand", std::to_string(L)},
                                                           {"components", std::to_string(C)}};
  for (const auto& kv : metadata)
    if (kv.first != "format" && kv.first != "version" && kv.first != "name" && kv.first != "points_per_strand" &&
        kv.first != "components")
      meta.push_back(kv);
  return nn::safetensors_bytes(tensors, meta);
}

/// Parses a codec's safetensors bytes (`source` names them in errors).
inline pca_strand_codec parse_pca_codec(std::string_view bytes, const std::string& source) {
  const nn::safetensors_content content = nn::parse_safetensors(bytes, source);
  std::string format, name = "pca";
  for (const auto& kv : content.metadata) {
    if (kv.first == "format") format = kv.second;
    if (kv.first == "name") name = kv.second;
  }
  if (format != "geomhair-pca-codec") throw error("not a geomhair PCA codec (metadata format)", source);
  const nn::tensor* mean = content.find("mean");
  const nn::tensor* basis = content.find("basis");
  const nn::tensor* stddev = content.find("stddev");
  if (!mean || !basis || !stddev) throw error("a PCA codec needs mean, basis and stddev", source);
  if (mean->rank() != 2 || mean->dim(1) != 3 || basis->rank() != 3 || basis->dim(1) != mean->dim(0) ||
      basis->dim(2) != 3 || stddev->rank() != 1 || stddev->dim(0) != basis->dim(0))
    throw error("PCA codec tensors have inconsistent shapes", source);
  const Eigen::Index D = Eigen::Index(mean->numel()), C = Eigen::Index(basis->dim(0));
  Eigen::VectorXf m = Eigen::Map<const Eigen::VectorXf>(mean->data(), D);
  Eigen::MatrixXf B(D, C);
  for (Eigen::Index k = 0; k < C; ++k) B.col(k) = Eigen::Map<const Eigen::VectorXf>(basis->data() + k * D, D);
  Eigen::VectorXf s = Eigen::Map<const Eigen::VectorXf>(stddev->data(), C);
  // Validated on load, so a damaged codec fails here and not in the middle of a reconstruction.
  if (!m.allFinite() || !B.allFinite() || !s.allFinite())
    throw error("the codec holds values that are not finite", source);
  if ((s.array() < 0).any()) throw error("the codec has a negative standard deviation", source);
  if (mean->dim(0) < 2) throw error("the codec's strands need at least 2 points", source);
  for (const auto& kv : content.metadata) {
    if (kv.first == "points_per_strand" && kv.second != std::to_string(mean->dim(0)))
      throw error(
          "metadata points_per_strand '" + kv.second + "' differs from the tensors' " + std::to_string(mean->dim(0)),
          source);
    if (kv.first == "components" && kv.second != std::to_string(C))
      throw error("metadata components '" + kv.second + "' differs from the tensors' " + std::to_string(C), source);
    if (kv.first == "version" && kv.second != "1") throw error("unsupported codec version '" + kv.second + "'", source);
  }
  if (name.empty() || name.size() > 256) throw error("the codec's name is empty or too long", source);
  try {
    return pca_strand_codec(std::move(m), std::move(B), std::move(s), name);
  } catch (const error& e) {
    throw error(e.message(), source);
  }
}

inline pca_strand_codec read_pca_codec(const std::string& path) { return parse_pca_codec(read_file(path), path); }

inline void write_pca_codec(const std::string& path, const pca_strand_codec& codec,
                            const std::vector<std::pair<std::string, std::string>>& metadata = {}) {
  write_file_atomically(path, pca_codec_bytes(codec, metadata));
}

namespace detail {

inline std::string base64_decode(std::string_view text) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::string out;
  out.reserve(text.size() / 4 * 3);
  std::uint32_t acc = 0;
  int bits = 0;
  for (char c : text) {
    if (c == '=') break;
    const int v = value(c);
    if (v < 0) throw error("invalid base64", "base64_decode");
    acc = (acc << 6) | std::uint32_t(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(char((acc >> bits) & 0xffu));
    }
  }
  return out;
}

inline std::string base64_encode(std::string_view bytes) {
  static constexpr char alphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const std::uint32_t v = (std::uint32_t(std::uint8_t(bytes[i])) << 16) |
                            (std::uint32_t(std::uint8_t(bytes[i + 1])) << 8) |
                            std::uint32_t(std::uint8_t(bytes[i + 2]));
    for (int k = 3; k >= 0; --k) out.push_back(alphabet[(v >> (6 * k)) & 63u]);
  }
  if (i < bytes.size()) {
    std::uint32_t v = std::uint32_t(std::uint8_t(bytes[i])) << 16;
    if (i + 1 < bytes.size()) v |= std::uint32_t(std::uint8_t(bytes[i + 1])) << 8;
    out.push_back(alphabet[(v >> 18) & 63u]);
    out.push_back(alphabet[(v >> 12) & 63u]);
    out.push_back(i + 1 < bytes.size() ? alphabet[(v >> 6) & 63u] : '=');
    out.push_back('=');
  }
  return out;
}

}  // namespace detail

/// The text of a header that embeds a codec file (what `geomhair codec-fit --header` writes).
inline std::string pca_codec_header_text(const std::string& safetensors, const std::string& command) {
  const std::string b64 = detail::base64_encode(safetensors);
  std::string out =
      "#pragma once\n"
      "/// \\file pca_codec_v0_data.hpp\n"
      "/// GENERATED by `" +
      command +
      "`; do not edit.\n"
      "/// The safetensors file of the PCA strand codec v0, base64, read by default_pca_codec() (pca_codec_v0.hpp).\n\n"
      "namespace geomhair {\nnamespace detail {\n\n"
      "/// Base64 lines of the embedded codec file; the last entry is null.\n"
      "inline const char* const* pca_codec_v0_base64() {\n  static const char* const lines[] = {\n";
  for (std::size_t i = 0; i < b64.size(); i += 100) out += "      \"" + b64.substr(i, 100) + "\",\n";
  out += "      nullptr};\n  return lines;\n}\n\n}  // namespace detail\n}  // namespace geomhair\n";
  return out;
}

}  // namespace geomhair
