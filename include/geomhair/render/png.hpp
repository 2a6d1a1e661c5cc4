#pragma once
/// \file png.hpp
/// Reading images (PNG, JPEG, BMP, TGA, PNM) and writing PNG, through a private copy of stb
/// (see detail/stb.hpp: it cannot clash with a user's own stb).
///
/// Files are read with `geomhair::read_file` and written atomically (`write_file_atomically`),
/// so a failed write never leaves a half-written PNG. Decoding refuses images whose pixel count
/// is larger than the file's size can justify (deflate expands at most about 1032 to 1), so a
/// tiny malicious header cannot make it allocate gigabytes.

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "../core/error.hpp"
#include "../core/file_io.hpp"
#include "../core/limits.hpp"
#include "detail/stb.hpp"
#include "image.hpp"

namespace geomhair {

namespace detail {
// Largest decoded size accepted for an encoded size: generous for real images (a blank
// 20000 x 20000 PNG is about 400 KB), small enough that a forged header cannot exhaust memory.
inline std::uint64_t max_decoded_bytes(std::size_t encoded_bytes) {
  return std::uint64_t(encoded_bytes) * 2048u + (std::uint64_t(64) << 20);
}

inline std::string printable(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  return out;
}

inline bool is_png(std::string_view bytes) {
  static const char signature[8] = {'\x89', 'P', 'N', 'G', '\r', '\n', '\x1a', '\n'};
  return bytes.size() >= 8 && std::memcmp(bytes.data(), signature, 8) == 0;
}
// The big-endian 32-bit number at `at` (the caller checks that 4 bytes are there).
inline std::uint32_t png_be32(std::string_view bytes, std::size_t at) {
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data()) + at;
  return (std::uint32_t(b[0]) << 24) | (std::uint32_t(b[1]) << 16) | (std::uint32_t(b[2]) << 8) | std::uint32_t(b[3]);
}

/// A PNG's bytes without its empty IDAT chunks (legal, but stb copies into a buffer it has not
/// allocated yet when one comes first; found by the fuzzer), or an empty string when it has none.
inline std::string png_without_empty_idat(std::string_view bytes) {
  if (!is_png(bytes)) return std::string();
  auto be32 = [&](std::size_t at) { return png_be32(bytes, at); };
  std::string out;
  std::size_t at = 8, kept = 0;
  while (at + 12 <= bytes.size()) {
    const std::uint32_t length = be32(at);
    if (length > bytes.size() - at - 12) break;  // refused by check_decodable
    if (length == 0 && bytes.substr(at + 4, 4) == "IDAT") {
      out.append(bytes.substr(kept, at - kept));
      kept = at + 12;
    }
    if (bytes.substr(at + 4, 4) == "IEND") break;
    at += 12 + std::size_t(length);
  }
  if (kept == 0) return std::string();
  out.append(bytes.substr(kept));
  return out;
}

/// Screens an encoded image before stb decodes it; returns the largest single allocation a
/// decoder of an image of this header's size may make (see stb_budget_scope).
inline std::size_t check_decodable(std::string_view bytes, const std::string& name, int& width, int& height,
                                   int& channels, bool& sixteen_bit) {
  if (bytes.size() > std::size_t(INT32_MAX)) throw error("file is too large to decode (over 2 GB)", name);
  // A PNG's dimensions are screened from its IHDR chunk before stb looks at the data at all.
  if (is_png(bytes)) {
    if (bytes.size() < 33 || bytes.substr(12, 4) != "IHDR")
      throw error("not a readable PNG image (no IHDR chunk after the signature)", name);
    auto be32 = [&](std::size_t at) { return png_be32(bytes, at); };
    const std::uint32_t w = be32(16), h = be32(20);
    if (w == 0 || h == 0 || w > 0x7fffffffu || h > 0x7fffffffu)
      throw error("bad PNG size " + std::to_string(w) + "x" + std::to_string(h), name);
    limits::check_image_pixels(w, h, name);
    // Every chunk must fit in the file: stb grows its buffer by a chunk's claimed length before
    // reading it (a 100-byte file claiming a 1.3 GB IDAT chunk; found by the fuzzer).
    // A chunk header whose CRC is cut off counts too (stb reads the 8-byte header alone).
    std::size_t at = 8;
    while (at + 8 <= bytes.size()) {
      const std::uint32_t length = be32(at);
      if (at + 12 > bytes.size() || length > bytes.size() - at - 12)
        throw error("PNG chunk '" + printable(bytes.substr(at + 4, 4)) + "' at byte " + std::to_string(at) +
                        " claims " + std::to_string(length) + " bytes, more than the file holds",
                    name);
      if (bytes.substr(at + 4, 4) == "IEND") break;
      at += 12 + std::size_t(length);
    }
  }
  // JPEG: every Huffman table (DHT segment) must hold at most 256 codes; stb writes a table's
  // code sizes into a 257-entry array unchecked (found by the fuzzer). Markers are found as stb
  // finds them, or more: 0xFF fill bytes before a marker code are skipped, bytes between segments
  // that are not 0xFF are skipped (stb's header parser does so), a segment is its 16-bit length,
  // and after a scan header (SOS) the entropy-coded data runs to the next 0xFF that is not a
  // stuffed 0xFF00 or a restart marker.
  if (bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0xFF) {
    auto byte = [&](std::size_t at) { return static_cast<unsigned>(static_cast<unsigned char>(bytes[at])); };
    std::size_t at = 0;
    while (at < bytes.size() && byte(at) == 0xFF) ++at;
    if (at < bytes.size() && byte(at) == 0xD8) {  // SOI: a JPEG to stb
      ++at;
      while (at < bytes.size()) {
        while (at < bytes.size() && byte(at) != 0xFF) ++at;  // junk between segments
        while (at < bytes.size() && byte(at) == 0xFF) ++at;  // fill bytes
        if (at >= bytes.size()) break;
        const unsigned marker = byte(at++);
        if (marker == 0xD8 || marker == 0x01 || marker == 0x00 || (marker >= 0xD0 && marker <= 0xD7)) continue;
        if (marker == 0xD9) break;  // end of image
        if (at + 2 > bytes.size()) break;
        const std::size_t length = (std::size_t(byte(at)) << 8) | byte(at + 1);
        if (marker == 0xC4) {  // stb reads a table's 16 counts even past the segment's end, as here
          std::size_t p = at + 2;
          while (p < at + length) {
            std::size_t codes = 0;
            for (std::size_t i = 0; i < 16; ++i) codes += p + 1 + i < bytes.size() ? byte(p + 1 + i) : 0;
            if (codes > 256)
              throw error("JPEG Huffman table at byte " + std::to_string(p) + " claims " + std::to_string(codes) +
                              " codes, more than 256",
                          name);
            p += 17 + codes;
          }
        }
        at += std::max<std::size_t>(length, 2);
        if (marker == 0xDA) {  // entropy-coded data up to the next real marker
          while (at + 1 < bytes.size()) {
            if (byte(at) == 0xFF) {
              const unsigned next = byte(at + 1);
              if (next != 0x00 && next != 0xFF && !(next >= 0xD0 && next <= 0xD7)) break;
            }
            ++at;
          }
        }
      }
    }
  }
  // PNM (P5, P6): the header's numbers are read here first, so that stb never parses one with
  // more digits than an int holds (its parser overflows; found by the fuzzer).
  if (bytes.size() >= 2 && bytes[0] == 'P' && (bytes[1] == '5' || bytes[1] == '6')) {
    std::size_t at = 2;
    std::uint64_t values[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k) {
      while (at < bytes.size()) {
        const char c = bytes[at];
        if (c == '#') {
          while (at < bytes.size() && bytes[at] != '\n' && bytes[at] != '\r') ++at;
        } else if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v') {
          ++at;
        } else {
          break;
        }
      }
      std::size_t digits = 0;
      while (at < bytes.size() && bytes[at] >= '0' && bytes[at] <= '9') {
        if (++digits > 9) throw error("PNM header number has more than 9 digits", name);
        values[k] = values[k] * 10 + std::uint64_t(bytes[at] - '0');
        ++at;
      }
      if (digits == 0) break;
    }
    if (values[0] > 0 && values[1] > 0) limits::check_image_pixels(values[0], values[1], name);
  }
  const auto* data = reinterpret_cast<const stb::stbi_uc*>(bytes.data());
  const int length = int(bytes.size());
  if (!stb::geomhair_stbi_info_from_memory(data, length, &width, &height, &channels))
    throw error(
        std::string("not a readable PNG, JPEG, BMP, TGA or PNM image (") + stb::geomhair_stbi_failure_reason() + ")",
        name);
  if (width <= 0 || height <= 0 || channels < 1 || channels > 4)
    throw error("bad image size " + std::to_string(width) + "x" + std::to_string(height), name);
  limits::check_image_pixels(std::uint64_t(width), std::uint64_t(height), name);
  sixteen_bit = stb::geomhair_stbi_is_16_bit_from_memory(data, length) != 0;
  const std::uint64_t decoded =
      std::uint64_t(width) * std::uint64_t(height) * std::uint64_t(channels) * (sixteen_bit ? 2u : 1u);
  if (decoded > max_decoded_bytes(bytes.size()))
    throw error("the header claims " + std::to_string(width) + "x" + std::to_string(height) +
                    " pixels, more than a file of " + std::to_string(bytes.size()) + " bytes can hold",
                name);
  // The decoded pixels (at most one channel more, a PNG's tRNS alpha, so twice the bytes), the
  // compressed rows with their filter bytes (interlaced: a filter byte per row of each of 7
  // passes), once grown by doubling; JPEG's coefficient planes are padded to 32 pixels.
  const std::uint64_t rows = std::uint64_t(height) * 8u + 64u * (std::uint64_t(width) + std::uint64_t(height));
  return std::size_t(2u * (2u * decoded + rows) + (std::uint64_t(32) << 20));
}
inline std::string decode_failure(int width, int height) {
  if (stb_budget().refused)
    return "cannot decode the image: corrupt data (decoding it needs more memory than a " + std::to_string(width) +
           "x" + std::to_string(height) + " image can)";
  const char* reason = stb::geomhair_stbi_failure_reason();
  return std::string("cannot decode the image: ") + (reason && *reason ? reason : "corrupt or truncated data");
}
// The decoded image must have the header's size; a PNG may gain one channel (tRNS alpha).
inline bool decoded_as_announced(int w, int h, int c, int width, int height, int channels) {
  return w == width && h == height && (c == channels || c == channels + 1) && c >= 1 && c <= 4;
}
}  // namespace detail

/// Decodes an encoded image held in memory to 8 bits per channel, with the file's channels
/// (1 grey, 2 grey + alpha, 3 RGB, 4 RGBA); 16-bit PNGs are rounded to 8 bits.
/// `name` names the source in error messages.
inline byte_image decode_image(std::string_view bytes, const std::string& name = "image data") {
  const std::string cleaned = detail::png_without_empty_idat(bytes);
  if (!cleaned.empty()) bytes = cleaned;
  int width = 0, height = 0, channels = 0;
  bool sixteen_bit = false;
  const detail::stb_budget_scope budget(detail::check_decodable(bytes, name, width, height, channels, sixteen_bit));
  int w = 0, h = 0, c = 0;
  detail::stb::stbi_uc* pixels = detail::stb::geomhair_stbi_load_from_memory(
      reinterpret_cast<const detail::stb::stbi_uc*>(bytes.data()), int(bytes.size()), &w, &h, &c, 0);
  if (!pixels) throw error(detail::decode_failure(width, height), name);
  if (!detail::decoded_as_announced(w, h, c, width, height, channels)) {
    detail::stb::geomhair_stbi_image_free(pixels);
    throw error("decoded size differs from the header", name);
  }
  byte_image out(w, h, c);
  std::memcpy(out.data.data(), pixels, out.data.size());
  detail::stb::geomhair_stbi_image_free(pixels);
  return out;
}

/// Decodes an encoded image held in memory to floats in [0, 1] (16-bit PNGs keep their
/// precision), with the file's channels.
inline float_image decode_image_float(std::string_view bytes, const std::string& name = "image data") {
  const std::string cleaned = detail::png_without_empty_idat(bytes);
  if (!cleaned.empty()) bytes = cleaned;
  int width = 0, height = 0, channels = 0;
  bool sixteen_bit = false;
  const std::size_t limit = detail::check_decodable(bytes, name, width, height, channels, sixteen_bit);
  if (!sixteen_bit) return to_float_image(decode_image(bytes, name));
  const detail::stb_budget_scope budget(limit);
  int w = 0, h = 0, c = 0;
  std::uint16_t* pixels = detail::stb::geomhair_stbi_load_16_from_memory(
      reinterpret_cast<const detail::stb::stbi_uc*>(bytes.data()), int(bytes.size()), &w, &h, &c, 0);
  if (!pixels) throw error(detail::decode_failure(width, height), name);
  if (!detail::decoded_as_announced(w, h, c, width, height, channels)) {
    detail::stb::geomhair_stbi_image_free(pixels);
    throw error("decoded size differs from the header", name);
  }
  float_image out(w, h, c);
  for (std::size_t i = 0; i < out.data.size(); ++i) out.data[i] = float(pixels[i]) * (1.0f / 65535.0f);
  detail::stb::geomhair_stbi_image_free(pixels);
  return out;
}

/// The pixels whose first channel is not zero, as a single-channel image of 1 (foreground) and 0:
/// how edge and mask images are read. 16-bit images are tested at full precision (a value of 1
/// out of 65535 counts), 8-bit ones without a float copy.
inline byte_image decode_image_mask(std::string_view bytes, const std::string& name = "image data") {
  const std::string cleaned = detail::png_without_empty_idat(bytes);
  if (!cleaned.empty()) bytes = cleaned;
  int width = 0, height = 0, channels = 0;
  bool sixteen_bit = false;
  (void)detail::check_decodable(bytes, name, width, height, channels, sixteen_bit);
  byte_image mask;
  if (sixteen_bit) {
    const float_image full = decode_image_float(bytes, name);
    mask = byte_image(full.width, full.height, 1, 0);
    for (std::size_t i = 0; i < mask.data.size(); ++i) mask.data[i] = full.at_index(i, 0) != 0.0f;
    return mask;
  }
  byte_image full = decode_image(bytes, name);
  if (full.channels == 1) {
    for (auto& v : full.data) v = v != 0;
    return full;
  }
  mask = byte_image(full.width, full.height, 1, 0);
  for (std::size_t i = 0; i < mask.data.size(); ++i) mask.data[i] = full.at_index(i, 0) != 0;
  return mask;
}

/// Reads an image file (PNG, JPEG, BMP, TGA, PNM) to 8 bits per channel.
inline byte_image read_image(const std::string& path) { return decode_image(read_file(path), path); }

/// Reads an image file to floats in [0, 1].
inline float_image read_image_float(const std::string& path) { return decode_image_float(read_file(path), path); }

/// Reads an image file as the 0/1 mask of its first channel's non-zero pixels (decode_image_mask).
inline byte_image read_image_mask(const std::string& path) { return decode_image_mask(read_file(path), path); }

/// Encodes an 8-bit image (1 to 4 channels) as PNG bytes.
inline std::string encode_png(const byte_image& img) {
  if (img.empty()) throw error("cannot encode an empty image", "encode_png");
  if (img.channels < 1 || img.channels > 4) throw error("PNG needs 1 to 4 channels", "encode_png");
  if (img.data.size() != img.pixel_count() * std::size_t(img.channels))
    throw error("image data size does not match its width, height and channels", "encode_png");
  std::string out;
  auto append = [](void* context, void* data, int size) {
    static_cast<std::string*>(context)->append(static_cast<const char*>(data), std::size_t(size));
  };
  const int ok = detail::stb::geomhair_stbi_write_png_to_func(append, &out, img.width, img.height, img.channels,
                                                              img.data.data(), img.width * img.channels);
  if (!ok) throw error("PNG encoding failed", "encode_png");
  return out;
}

/// Writes an 8-bit image as PNG (atomically).
inline void write_png(const std::string& path, const byte_image& img) {
  std::string bytes;
  try {
    bytes = encode_png(img);
  } catch (const error& e) {
    throw error(e.message(), path);
  }
  write_file_atomically(path, bytes);
}

/// Writes a float image as 8-bit PNG: values clamped to [0, 1] and scaled by 255 (no gamma).
inline void write_png(const std::string& path, const float_image& img) { write_png(path, to_byte_image(img)); }

}  // namespace geomhair
