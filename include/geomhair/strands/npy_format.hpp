#pragma once
/// \file npy_format.hpp
/// NumPy `.npy` arrays (read and write), uncompressed `.npz` archives (write), and strands as
/// an N by L by 3 float32 array (uniform strands: every strand has L points).
///
/// The `.npy` reader accepts format versions 1 to 3, C or Fortran order, and little- or
/// big-endian float32/float64, int32/int64/uint8 data; it checks that the header's shape matches
/// the bytes that follow. `.npz` archives are ZIP files with one stored `.npy` member per array,
/// what `numpy.savez` writes and `numpy.load` reads.

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/file_io.hpp"
#include "strand_set.hpp"

namespace geomhair {

/// An n-dimensional array as stored in a `.npy` file.
struct npy_array {
  std::vector<std::uint64_t> shape;  ///< dimensions, outermost first
  std::string descr;                 ///< NumPy type string, e.g. "<f4"
  bool fortran_order = false;
  std::string_view data;        ///< the raw element bytes (a view into the parsed bytes)
  std::size_t data_offset = 0;  ///< where `data` starts in the file

  std::uint64_t size() const {
    std::uint64_t n = 1;
    for (auto d : shape) n *= d;
    return n;
  }
};

namespace detail {
inline std::size_t item_size(const std::string& descr) {
  if (descr.size() < 3) return 0;
  const std::string t = descr.substr(1);
  if (t == "f4" || t == "i4" || t == "u4") return 4;
  if (t == "f8" || t == "i8" || t == "u8") return 8;
  if (t == "u1" || t == "i1" || t == "b1") return 1;
  if (t == "f2" || t == "i2" || t == "u2") return 2;
  return 0;
}

// Finds the value text of 'key' in the header dictionary.
inline std::string_view dict_value(std::string_view header, std::string_view key, const std::string& path) {
  // Built with appends: GCC 12 warns falsely (-Warray-bounds) on `"'" + std::string(key)`.
  std::string quoted1(1, '\''), quoted2(1, '"');
  quoted1.append(key).push_back('\'');
  quoted2.append(key).push_back('"');
  std::size_t at = header.find(quoted1);
  std::size_t len = quoted1.size();
  if (at == std::string_view::npos) {
    at = header.find(quoted2);
    len = quoted2.size();
  }
  if (at == std::string_view::npos) throw error("the .npy header has no '" + std::string(key) + "'", path);
  std::size_t p = header.find(':', at + len);
  if (p == std::string_view::npos) throw error("malformed .npy header", path);
  ++p;
  while (p < header.size() && header[p] == ' ') ++p;
  std::size_t q = p;
  if (q < header.size() && header[q] == '(') {
    q = header.find(')', q);
    if (q == std::string_view::npos) throw error("malformed shape in the .npy header", path);
    return header.substr(p, q + 1 - p);
  }
  if (q < header.size() && (header[q] == '\'' || header[q] == '"')) {
    const char quote = header[q];
    q = header.find(quote, q + 1);
    if (q == std::string_view::npos) throw error("malformed string in the .npy header", path);
    return header.substr(p + 1, q - p - 1);
  }
  while (q < header.size() && header[q] != ',' && header[q] != '}') ++q;
  std::string_view v = header.substr(p, q - p);
  while (!v.empty() && v.back() == ' ') v.remove_suffix(1);
  return v;
}

inline std::uint32_t crc32(std::string_view bytes, std::uint32_t crc = 0) {
  // Bitwise CRC-32 (IEEE 802.3, as ZIP uses), table built on the fly: no global state.
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xedb88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  crc = ~crc;
  for (unsigned char b : bytes) crc = table[(crc ^ b) & 0xff] ^ (crc >> 8);
  return ~crc;
}
}  // namespace detail

/// Parses `.npy` bytes; the returned `data` views into `bytes` (keep them alive).
inline npy_array parse_npy(std::string_view bytes, const std::string& path) {
  byte_reader in(bytes, path);
  in.require(10, "the .npy preamble");
  if (in.read_bytes(6) != std::string_view("\x93NUMPY", 6)) in.fail("not a .npy file (bad magic)");
  const std::uint8_t major = in.read<std::uint8_t>();
  in.read<std::uint8_t>();
  std::uint64_t header_len = 0;
  if (major == 1) {
    header_len = in.read<std::uint16_t>();
  } else if (major == 2 || major == 3) {
    header_len = in.read<std::uint32_t>();
  } else {
    in.fail("unsupported .npy format version " + std::to_string(major));
  }
  const std::string_view header = in.read_bytes(std::size_t(header_len));
  npy_array a;
  a.descr = std::string(detail::dict_value(header, "descr", path));
  const std::string_view fortran = detail::dict_value(header, "fortran_order", path);
  if (fortran == "True") a.fortran_order = true;
  else if (fortran != "False") throw error("bad fortran_order in the .npy header", path);
  std::string_view shape = detail::dict_value(header, "shape", path);
  if (shape.size() < 2 || shape.front() != '(') throw error("bad shape in the .npy header", path);
  shape = shape.substr(1, shape.size() - 2);
  text_cursor cur(shape, path);
  while (!cur.at_end()) {
    std::string_view t = cur.token("a dimension");
    while (!t.empty() && t.back() == ',') t.remove_suffix(1);
    if (t.empty()) continue;
    if (t.back() == 'L') t.remove_suffix(1);  // Python 2 longs
    text_cursor one(t, path);
    a.shape.push_back(std::uint64_t(one.integer("a dimension", 0, (1LL << 62))));
  }
  const std::size_t item = detail::item_size(a.descr);
  if (item == 0) throw error("unsupported .npy dtype '" + a.descr + "'", path);
  std::uint64_t n = 1;
  for (auto d : a.shape) {
    if (d != 0 && n > (std::uint64_t(1) << 62) / d) in.fail("the .npy shape is too large");
    n *= d;
  }
  in.require_count(n, item, "array elements");
  a.data_offset = in.offset();
  a.data = in.read_bytes(std::size_t(n * item));
  return a;
}

/// Element `i` (in storage order) of a numeric array as a double.
inline double npy_value(const npy_array& a, std::uint64_t i) {
  const std::size_t item = detail::item_size(a.descr);
  const bool swap = (a.descr[0] == '>') == host_is_little_endian() && item > 1;
  unsigned char b[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  std::memcpy(b, a.data.data() + std::size_t(i) * item, item);
  if (swap)
    for (std::size_t k = 0; k < item / 2; ++k) std::swap(b[k], b[item - 1 - k]);
  const char kind = a.descr[1];
  auto as = [&b](auto zero) {
    decltype(zero) v;
    std::memcpy(&v, b, sizeof v);
    return double(v);
  };
  switch (item) {
    case 1:
      return kind == 'i' ? as(std::int8_t()) : kind == 'b' ? double(b[0] != 0) : as(std::uint8_t());
    case 2:
      return kind == 'i'   ? as(std::int16_t())
             : kind == 'u' ? as(std::uint16_t())
                           : throw error("unsupported .npy dtype '" + a.descr + "'");
    case 4:
      return kind == 'f' ? as(float()) : kind == 'i' ? as(std::int32_t()) : as(std::uint32_t());
    default:
      return kind == 'f' ? as(double()) : kind == 'i' ? as(std::int64_t()) : as(std::uint64_t());
  }
}

/// `.npy` bytes (format 1.0, C order) of an array with `shape` whose raw little-endian element
/// bytes are `raw` (`descr` e.g. "<f4", "|u1"). The header is padded to a multiple of 64 bytes.
inline std::string npy_bytes(const std::vector<std::uint64_t>& shape, const std::string& descr, std::string_view raw) {
  std::string dims;
  for (std::size_t i = 0; i < shape.size(); ++i) {
    dims += std::to_string(shape[i]);
    if (shape.size() == 1 || i + 1 < shape.size()) dims += ", ";
  }
  if (shape.size() == 1) dims.pop_back();
  std::string header = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': (" + dims + "), }";
  const std::size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header += '\n';
  if (header.size() > 0xffff) throw error("npy header too long");
  std::string out("\x93NUMPY\x01\x00", 8);
  detail::put_u16(out, std::uint16_t(header.size()));
  out += header;
  out.append(raw.data(), raw.size());
  return out;
}

/// Raw little-endian float32 bytes of `values`.
inline std::string float32_bytes(const float* values, std::size_t count) {
  std::string out(count * 4, '\0');
  for (std::size_t i = 0; i < count; ++i) {
    std::uint32_t bits;
    std::memcpy(&bits, values + i, 4);
    for (int k = 0; k < 4; ++k) out[4 * i + std::size_t(k)] = static_cast<char>((bits >> (8 * k)) & 0xff);
  }
  return out;
}

/// Bytes of an uncompressed `.npz` archive holding `members` (name without ".npy", npy bytes).
inline std::string npz_bytes(const std::vector<std::pair<std::string, std::string>>& members) {
  using namespace detail;
  std::string out, directory;
  for (const auto& [stem, data] : members) {
    const std::string name = stem + ".npy";
    if (data.size() >= 0xffffffffull || out.size() >= 0xffffffffull)
      throw error("npz member '" + name + "' is too large for a ZIP archive without ZIP64");
    const std::uint32_t crc = crc32(data);
    const auto offset = std::uint32_t(out.size());
    // Local file header: version 2.0, no flags, stored, DOS time/date of 1980-01-01.
    put_u32(out, 0x04034b50);
    put_u16(out, 20);
    put_u16(out, 0);
    put_u16(out, 0);
    put_u16(out, 0);
    put_u16(out, 0x21);
    put_u32(out, crc);
    put_u32(out, std::uint32_t(data.size()));
    put_u32(out, std::uint32_t(data.size()));
    put_u16(out, std::uint32_t(name.size()));
    put_u16(out, 0);
    out += name;
    out += data;
    put_u32(directory, 0x02014b50);
    put_u16(directory, 20);
    put_u16(directory, 20);
    put_u16(directory, 0);
    put_u16(directory, 0);
    put_u16(directory, 0);
    put_u16(directory, 0x21);
    put_u32(directory, crc);
    put_u32(directory, std::uint32_t(data.size()));
    put_u32(directory, std::uint32_t(data.size()));
    put_u16(directory, std::uint32_t(name.size()));
    put_u16(directory, 0);
    put_u16(directory, 0);
    put_u16(directory, 0);
    put_u16(directory, 0);
    put_u32(directory, 0);
    put_u32(directory, offset);
    directory += name;
  }
  const auto directory_offset = std::uint32_t(out.size());
  out += directory;
  put_u32(out, 0x06054b50);
  put_u16(out, 0);
  put_u16(out, 0);
  put_u16(out, std::uint32_t(members.size()));
  put_u16(out, std::uint32_t(members.size()));
  put_u32(out, std::uint32_t(directory.size()));
  put_u32(out, directory_offset);
  put_u16(out, 0);
  return out;
}

/// Parses `.npy` bytes holding N by L by 3 strands (float32 or float64); an N*L by 3 array is
/// accepted when `points_per_strand` > 0 gives L.
inline strand_set read_npy_strands_bytes(std::string_view bytes, const std::string& path, int points_per_strand = 0) {
  const npy_array a = parse_npy(bytes, path);
  if (a.descr != "<f4" && a.descr != ">f4" && a.descr != "<f8" && a.descr != ">f8")
    throw error("strands must be float32 or float64, the file holds '" + a.descr + "'", path);
  std::uint64_t strands = 0, length = 0;
  if (a.shape.size() == 3 && a.shape[2] == 3) {
    strands = a.shape[0];
    length = a.shape[1];
  } else if (a.shape.size() == 2 && a.shape[1] == 3 && points_per_strand > 0) {
    length = std::uint64_t(points_per_strand);
    if (a.shape[0] % length != 0)
      throw error(std::to_string(a.shape[0]) + " points are not a whole number of strands of " +
                      std::to_string(points_per_strand) + " points",
                  path);
    strands = a.shape[0] / length;
  } else {
    throw error("strands must be an N x L x 3 array (or N*L x 3 with a points-per-strand count)", path);
  }
  if (length > 0x7fffffff || strands > 0x7fffffff) throw error("too many strands or points per strand", path);
  const std::size_t item = detail::item_size(a.descr);
  // Strands of no points would make the strand count unbounded by the data (found by the
  // fuzzer: a shape of (944444444, 0, 3) asked for 3.8 GB of counts).
  if (length == 0 && strands > 0)
    throw error("strands of 0 points (shape " + std::to_string(strands) + " x 0 x 3)", path);
  const std::uint64_t rows = strands * length;
  limits::check_strand_points(rows, path);
  strand_set set;
  set.counts.assign(std::size_t(strands), int(length));
  set.points.resize(Eigen::Index(rows), 3);
  for (std::uint64_t r = 0; r < rows; ++r)
    for (std::uint64_t k = 0; k < 3; ++k) {
      // Fortran order: the first index varies fastest.
      std::uint64_t storage = r * 3 + k;
      if (a.fortran_order)
        storage = a.shape.size() == 3 ? (r / length) + strands * (r % length) + strands * length * k : r + rows * k;
      const double v = npy_value(a, storage);
      if (!std::isfinite(v))
        throw error("a point coordinate is not finite", error::at_offset(path, a.data_offset + storage * item));
      set.points(Eigen::Index(r), Eigen::Index(k)) = v;
    }
  return set;
}

/// Reads strands from a `.npy` file (see `read_npy_strands_bytes`).
inline strand_set read_npy_strands(const std::string& path, int points_per_strand = 0) {
  return read_npy_strands_bytes(read_file(path), path, points_per_strand);
}

/// `.npy` bytes of uniform strands as an N by L by 3 float32 array.
inline std::string npy_strands_bytes(const strand_set& set) {
  set.validate("write_npy_strands");
  int length = 0;
  if (!set.is_uniform(&length))
    throw error("a .npy file holds strands with one common point count; resample the strands first",
                "write_npy_strands");
  std::vector<float> values(set.num_points() * 3);
  for (Eigen::Index i = 0; i < set.points.rows(); ++i)
    for (int k = 0; k < 3; ++k) values[std::size_t(i) * 3 + std::size_t(k)] = float(set.points(i, k));
  return npy_bytes({set.num_strands(), std::uint64_t(length), 3}, "<f4", float32_bytes(values.data(), values.size()));
}

/// Writes uniform strands as an N by L by 3 float32 `.npy` file (atomically).
inline void write_npy_strands(const std::string& path, const strand_set& set) {
  write_file_atomically(path, npy_strands_bytes(set));
}

}  // namespace geomhair
