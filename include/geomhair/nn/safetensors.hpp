#pragma once
/// \file safetensors.hpp
/// Reading and writing safetensors files, and loading them into a parameter_store by name.
///
/// Format (huggingface/safetensors): u64 little-endian header length N, N bytes of JSON
/// {"name": {"dtype": "F32", "shape": [...], "data_offsets": [begin, end]}, ...,
///  "__metadata__": {"key": "value"}}, then the data; offsets are relative to the data start.
/// F32, F16 and BF16 (and F64) are read into float32; files are written as F32, F16 or BF16.
/// The reader trusts nothing: a header longer than the file, malformed JSON, a bad dtype or shape,
/// offsets outside the data or not matching the shape all raise geomhair::error naming the file
/// and the tensor. Names are those of a PyTorch `state_dict`, so
/// `safetensors.torch.save_file(model.state_dict(), path)` (or an equivalent writer) gives a file
/// that `load_state_dict` reads into the matching geomhair modules.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "../core/error.hpp"
#include "../core/file_io.hpp"
#include "../core/json.hpp"
#include "module.hpp"
#include "tensor.hpp"

namespace geomhair {
namespace nn {

/// Storage type of a tensor in a file.
enum class storage_dtype { f32, f16, bf16, f64 };

inline const char* dtype_name(storage_dtype d) {
  switch (d) {
    case storage_dtype::f16:
      return "F16";
    case storage_dtype::bf16:
      return "BF16";
    case storage_dtype::f64:
      return "F64";
    default:
      return "F32";
  }
}
inline std::size_t dtype_bytes(storage_dtype d) {
  switch (d) {
    case storage_dtype::f16:
    case storage_dtype::bf16:
      return 2;
    case storage_dtype::f64:
      return 8;
    default:
      return 4;
  }
}

/// IEEE half → float (subnormals, infinities and NaN included).
inline float half_to_float(std::uint16_t h) {
  const std::uint32_t sign = std::uint32_t(h & 0x8000u) << 16;
  const std::uint32_t exponent = (h >> 10) & 0x1fu;
  std::uint32_t mantissa = h & 0x3ffu;
  std::uint32_t bits;
  if (exponent == 0) {
    if (mantissa == 0) {
      bits = sign;
    } else {
      int e = -1;
      do {
        ++e;
        mantissa <<= 1;
      } while ((mantissa & 0x400u) == 0);
      bits = sign | (std::uint32_t(127 - 15 - e) << 23) | ((mantissa & 0x3ffu) << 13);
    }
  } else if (exponent == 31) {
    bits = sign | 0x7f800000u | (mantissa << 13);
  } else {
    bits = sign | ((exponent + 127 - 15) << 23) | (mantissa << 13);
  }
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

/// float → IEEE half, rounding to nearest even (overflow gives infinity).
inline std::uint16_t float_to_half(float f) {
  std::uint32_t x;
  std::memcpy(&x, &f, 4);
  const std::uint16_t sign = static_cast<std::uint16_t>((x >> 16) & 0x8000u);
  const std::uint32_t abs = x & 0x7fffffffu;
  if (abs >= 0x7f800000u) return static_cast<std::uint16_t>(sign | 0x7c00u | (abs > 0x7f800000u ? 0x200u : 0u));
  if (abs >= 0x477ff000u) return static_cast<std::uint16_t>(sign | 0x7c00u);  // rounds above 65504
  if (abs < 0x38800000u) {
    // Subnormal half (or zero): value = abs_float / 2^-24, rounded to nearest even.
    if (abs < 0x33000000u) return sign;  // below half of the smallest subnormal
    const std::uint32_t e = abs >> 23;
    const std::uint32_t m = (abs & 0x7fffffu) | 0x800000u;
    const std::uint32_t shift = 126 - e;  // 14 - (e - 127) + 10 - 23 + 23
    std::uint32_t r = m >> shift;
    const std::uint32_t rem = m & ((1u << shift) - 1u);
    const std::uint32_t half = 1u << (shift - 1);
    if (rem > half || (rem == half && (r & 1u))) ++r;
    return static_cast<std::uint16_t>(sign | r);
  }
  std::uint32_t r = abs - 0x38000000u;  // rebias exponent 127 → 15
  const std::uint32_t rem = r & 0x1fffu;
  r >>= 13;
  if (rem > 0x1000u || (rem == 0x1000u && (r & 1u))) ++r;
  return static_cast<std::uint16_t>(sign | r);
}

/// bfloat16 → float (exact).
inline float bf16_to_float(std::uint16_t b) {
  const std::uint32_t bits = std::uint32_t(b) << 16;
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}
/// float → bfloat16, rounding to nearest even (NaN stays NaN).
inline std::uint16_t float_to_bf16(float f) {
  std::uint32_t x;
  std::memcpy(&x, &f, 4);
  if ((x & 0x7fffffffu) > 0x7f800000u) return static_cast<std::uint16_t>((x >> 16) | 0x40u);
  const std::uint32_t rounding = 0x7fffu + ((x >> 16) & 1u);
  return static_cast<std::uint16_t>((x + rounding) >> 16);
}

/// True when `text` is well-formed UTF-8 (no overlong forms, surrogates or code points above U+10FFFF).
inline bool valid_utf8(std::string_view text) {
  std::size_t i = 0;
  const std::size_t n = text.size();
  while (i < n) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    std::size_t len = 0;
    std::uint32_t cp = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xe0) == 0xc0) {
      len = 2;
      cp = c & 0x1fu;
    } else if ((c & 0xf0) == 0xe0) {
      len = 3;
      cp = c & 0x0fu;
    } else if ((c & 0xf8) == 0xf0) {
      len = 4;
      cp = c & 0x07u;
    } else {
      return false;
    }
    if (i + len > n) return false;
    for (std::size_t k = 1; k < len; ++k) {
      const unsigned char d = static_cast<unsigned char>(text[i + k]);
      if ((d & 0xc0) != 0x80) return false;
      cp = (cp << 6) | (d & 0x3fu);
    }
    if ((len == 2 && cp < 0x80) || (len == 3 && cp < 0x800) || (len == 4 && cp < 0x10000) || cp > 0x10ffff ||
        (cp >= 0xd800 && cp <= 0xdfff))
      return false;
    i += len;
  }
  return true;
}

/// The tensors of a safetensors file, converted to float32, in file order.
struct safetensors_content {
  std::vector<std::pair<std::string, tensor>> tensors;
  std::vector<std::pair<std::string, std::string>> metadata;
  std::map<std::string, storage_dtype> dtypes;

  const tensor* find(const std::string& name) const {
    for (const auto& t : tensors)
      if (t.first == name) return &t.second;
    return nullptr;
  }
};

/// Parses safetensors bytes; `path` names the source in errors.
inline safetensors_content parse_safetensors(std::string_view bytes, const std::string& path) {
  byte_reader reader(bytes, path);
  const std::uint64_t header_len = reader.read<std::uint64_t>();
  if (header_len > reader.remaining())
    reader.fail("header length " + std::to_string(header_len) + " is beyond the end of the file (" +
                std::to_string(reader.remaining()) + " bytes follow)");
  // The format's own limit: a header over 100 MB is refused before it is parsed.
  if (header_len > (std::uint64_t(100) << 20))
    reader.fail("header length " + std::to_string(header_len) + " is above the safetensors limit of 100 MB");
  const std::string_view header_text = reader.read_bytes(static_cast<std::size_t>(header_len));
  if (!valid_utf8(header_text)) throw error("the safetensors header is not valid UTF-8", path);
  const std::size_t data_start = reader.offset();
  const std::size_t data_size = bytes.size() - data_start;
  const json header = json::parse(header_text, path + " (safetensors header)");
  if (!header.is_object()) throw error("safetensors header is not a JSON object", path);
  safetensors_content out;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> ranges;  // [begin, end) of every tensor, to refuse overlaps
  std::vector<std::string> range_names;
  for (const auto& member : header.as_object()) {
    const std::string& name = member.first;
    const json& entry = member.second;
    const std::string where = path + ": tensor '" + name + "'";
    if (name == "__metadata__") {
      if (!entry.is_object()) throw error("__metadata__ is not an object", path);
      for (const auto& kv : entry.as_object()) {
        if (!kv.second.is_string()) throw error("metadata value of '" + kv.first + "' is not a string", path);
        if (kv.first.empty() || kv.first.size() > 256)
          throw error("a metadata key is empty or longer than 256 bytes", path);
        for (char ch : kv.first)
          if (static_cast<unsigned char>(ch) < 0x20) throw error("a metadata key holds a control character", path);
        out.metadata.emplace_back(kv.first, kv.second.as_string());
      }
      continue;
    }
    if (!entry.is_object()) throw error("entry is not an object", where);
    if (out.dtypes.count(name)) throw error("appears twice in the header", where);
    const json* dtype = entry.find("dtype");
    const json* shape = entry.find("shape");
    const json* offsets = entry.find("data_offsets");
    if (!dtype || !dtype->is_string() || !shape || !shape->is_array() || !offsets || !offsets->is_array() ||
        offsets->size() != 2)
      throw error("needs a string dtype, a shape array and two data_offsets", where);
    storage_dtype dt;
    const std::string& dname = dtype->as_string();
    if (dname == "F32") dt = storage_dtype::f32;
    else if (dname == "F16") dt = storage_dtype::f16;
    else if (dname == "BF16") dt = storage_dtype::bf16;
    else if (dname == "F64") dt = storage_dtype::f64;
    else throw error("dtype " + dname + " is not supported (F32, F16, BF16, F64 are)", where);
    tensor_shape s;
    std::uint64_t count = 1;
    if (shape->size() > static_cast<std::size_t>(tensor_shape::max_rank))
      throw error("rank " + std::to_string(shape->size()) + " is above " + std::to_string(tensor_shape::max_rank),
                  where);
    for (std::size_t i = 0; i < shape->size(); ++i) {
      const json& d = (*shape)[i];
      if (!d.is_number() || d.as_number() < 0 || d.as_number() != std::floor(d.as_number()) || d.as_number() > 9.0e15)
        throw error("shape entries must be non-negative integers", where);
      const std::uint64_t v = static_cast<std::uint64_t>(d.as_number());
      if (v != 0 && count > (std::uint64_t(1) << 50) / v) throw error("shape is too large", where);
      count *= v;
      s.push_back(static_cast<index_t>(v));
    }
    std::uint64_t range[2];
    for (std::size_t i = 0; i < 2; ++i) {
      const json& o = (*offsets)[i];
      if (!o.is_number() || o.as_number() < 0 || o.as_number() != std::floor(o.as_number()) || o.as_number() > 9.0e15)
        throw error("data_offsets must be non-negative integers", where);
      range[i] = static_cast<std::uint64_t>(o.as_number());
    }
    if (range[0] > range[1] || range[1] > data_size)
      throw error("data_offsets [" + std::to_string(range[0]) + ", " + std::to_string(range[1]) +
                      ") are outside the data (" + std::to_string(data_size) + " bytes)",
                  where);
    if (range[1] - range[0] != count * dtype_bytes(dt))
      throw error("data_offsets cover " + std::to_string(range[1] - range[0]) + " bytes but shape " + s.str() + " of " +
                      dname + " needs " + std::to_string(count * dtype_bytes(dt)),
                  where);
    if (range[1] > range[0]) {
      ranges.emplace_back(range[0], range[1]);
      range_names.push_back(name);
    }
    tensor t(s);
    const unsigned char* src = reinterpret_cast<const unsigned char*>(bytes.data()) + data_start + range[0];
    float* dst = t.data();
    for (std::uint64_t i = 0; i < count; ++i) {
      switch (dt) {
        case storage_dtype::f32: {
          std::uint32_t u = std::uint32_t(src[4 * i]) | std::uint32_t(src[4 * i + 1]) << 8 |
                            std::uint32_t(src[4 * i + 2]) << 16 | std::uint32_t(src[4 * i + 3]) << 24;
          std::memcpy(&dst[i], &u, 4);
          break;
        }
        case storage_dtype::f16:
          dst[i] = half_to_float(static_cast<std::uint16_t>(src[2 * i] | src[2 * i + 1] << 8));
          break;
        case storage_dtype::bf16:
          dst[i] = bf16_to_float(static_cast<std::uint16_t>(src[2 * i] | src[2 * i + 1] << 8));
          break;
        case storage_dtype::f64: {
          std::uint64_t u = 0;
          for (int b = 7; b >= 0; --b) u = (u << 8) | src[8 * i + static_cast<std::uint64_t>(b)];
          double d;
          std::memcpy(&d, &u, 8);
          dst[i] = static_cast<float>(d);
          break;
        }
      }
    }
    out.dtypes[name] = dt;
    out.tensors.emplace_back(name, std::move(t));
  }
  // Tensors must not share bytes (a forged header could alias one tensor's data as another's).
  std::vector<std::size_t> order(ranges.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return ranges[a] < ranges[b]; });
  for (std::size_t i = 1; i < order.size(); ++i)
    if (ranges[order[i]].first < ranges[order[i - 1]].second)
      throw error("the data of tensors '" + range_names[order[i - 1]] + "' and '" + range_names[order[i]] + "' overlap",
                  path);
  return out;
}

/// Reads a safetensors file (see the file comment).
inline safetensors_content read_safetensors(const std::string& path) {
  return parse_safetensors(read_file(path), path);
}

/// The bytes of a safetensors file holding `tensors` (in this order) stored as `dtype`.
inline std::string safetensors_bytes(const std::vector<std::pair<std::string, tensor>>& tensors,
                                     const std::vector<std::pair<std::string, std::string>>& metadata = {},
                                     storage_dtype dtype = storage_dtype::f32) {
  json header = json::object();
  if (!metadata.empty()) {
    json meta = json::object();
    for (const auto& kv : metadata) meta[kv.first] = kv.second;
    header["__metadata__"] = meta;
  }
  std::uint64_t offset = 0;
  for (const auto& t : tensors) {
    if (t.first == "__metadata__" || header.contains(t.first))
      throw error("duplicate or reserved tensor name '" + t.first + "'", "safetensors writer");
    json entry = json::object();
    entry["dtype"] = dtype_name(dtype);
    json shape = json::array();
    for (int i = 0; i < t.second.rank(); ++i) shape.push_back(t.second.dim(i));
    entry["shape"] = shape;
    const std::uint64_t bytes = static_cast<std::uint64_t>(t.second.numel()) * dtype_bytes(dtype);
    json offs = json::array();
    offs.push_back(offset);
    offs.push_back(offset + bytes);
    entry["data_offsets"] = offs;
    header[t.first] = entry;
    offset += bytes;
  }
  std::string text = header.dump(-1);
  while ((8 + text.size()) % 8 != 0) text += ' ';
  std::string out;
  out.reserve(8 + text.size() + offset);
  const std::uint64_t n = text.size();
  for (int b = 0; b < 8; ++b) out.push_back(static_cast<char>((n >> (8 * b)) & 0xffu));
  out += text;
  for (const auto& t : tensors) {
    const float* src = t.second.data();
    for (index_t i = 0; i < t.second.numel(); ++i) {
      if (dtype == storage_dtype::f32 || dtype == storage_dtype::f64) {
        if (dtype == storage_dtype::f64) {
          const double d = src[i];
          std::uint64_t u;
          std::memcpy(&u, &d, 8);
          for (int b = 0; b < 8; ++b) out.push_back(static_cast<char>((u >> (8 * b)) & 0xffu));
        } else {
          std::uint32_t u;
          std::memcpy(&u, &src[i], 4);
          for (int b = 0; b < 4; ++b) out.push_back(static_cast<char>((u >> (8 * b)) & 0xffu));
        }
      } else {
        const std::uint16_t h = dtype == storage_dtype::f16 ? float_to_half(src[i]) : float_to_bf16(src[i]);
        out.push_back(static_cast<char>(h & 0xffu));
        out.push_back(static_cast<char>(h >> 8));
      }
    }
  }
  return out;
}

/// Writes a safetensors file atomically.
inline void write_safetensors(const std::string& path, const std::vector<std::pair<std::string, tensor>>& tensors,
                              const std::vector<std::pair<std::string, std::string>>& metadata = {},
                              storage_dtype dtype = storage_dtype::f32) {
  write_file_atomically(path, safetensors_bytes(tensors, metadata, dtype));
}

/// The store's parameters as (name, value) pairs, like a PyTorch state_dict.
inline std::vector<std::pair<std::string, tensor>> state_dict(const parameter_store& store) {
  std::vector<std::pair<std::string, tensor>> out;
  for (const parameter* p : store.all()) out.emplace_back(p->name, p->value);
  return out;
}

/// Copies tensors into the store's parameters by name. Every parameter must be present with its
/// shape (else an error names the tensor and both shapes); with `strict`, the file may not hold
/// tensors the store lacks. `source` names the file in errors.
inline void load_state_dict(parameter_store& store, const safetensors_content& content, bool strict = true,
                            const std::string& source = "state dict") {
  std::map<std::string, const tensor*> by_name;
  for (const auto& t : content.tensors) by_name[t.first] = &t.second;
  for (parameter* p : store.all()) {
    auto it = by_name.find(p->name);
    if (it == by_name.end())
      throw error("missing tensor '" + p->name + "' (the model expects shape " + p->value.shape().str() + ")", source);
    if (it->second->shape() != p->value.shape())
      throw error("tensor '" + p->name + "' has shape " + it->second->shape().str() + " but the model expects " +
                      p->value.shape().str(),
                  source);
  }
  if (strict) {
    for (const auto& t : content.tensors)
      if (!store.find(t.first))
        throw error("unexpected tensor '" + t.first + "' (shape " + t.second.shape().str() + ")", source);
  }
  for (parameter* p : store.all()) p->value.copy_from(*by_name[p->name]);
}

/// Reads a safetensors file into the store (see load_state_dict).
inline void load_safetensors(parameter_store& store, const std::string& path, bool strict = true) {
  load_state_dict(store, read_safetensors(path), strict, path);
}
/// Writes the store's parameters to a safetensors file.
inline void save_safetensors(const parameter_store& store, const std::string& path,
                             const std::vector<std::pair<std::string, std::string>>& metadata = {},
                             storage_dtype dtype = storage_dtype::f32) {
  write_safetensors(path, state_dict(store), metadata, dtype);
}

}  // namespace nn
}  // namespace geomhair
