#pragma once
// Helpers of the hostile-input tests: crafted files and an environment variable set for a scope.

#include <cstdint>
#include <cstdlib>
#include <string>

#include <geomhair/core/error.hpp>

#include "geomhair_test.hpp"

namespace hostile_test {

/// Sets an environment variable for the lifetime of the object (restores it after).
class scoped_env {
 public:
  scoped_env(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) {
      had_ = true;
      old_ = old;
    }
    setenv(name, value.c_str(), 1);
  }
  ~scoped_env() {
    if (had_) setenv(name_, old_.c_str(), 1);
    else unsetenv(name_);
  }

 private:
  const char* name_;
  bool had_ = false;
  std::string old_;
};

/// The message of the geomhair::error `f` throws ("" when it throws none).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const geomhair::error& e) {
    return e.what();
  }
  return {};
}

inline std::uint32_t crc32_of(const std::string& bytes) {
  std::uint32_t c = 0xffffffffu;
  for (unsigned char b : bytes) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return c ^ 0xffffffffu;
}
inline void put_be32(std::string& s, std::uint32_t v) {
  for (int i = 3; i >= 0; --i) s.push_back(char((v >> (8 * i)) & 0xff));
}
inline void png_chunk(std::string& png, const char* type, const std::string& data) {
  put_be32(png, std::uint32_t(data.size()));
  std::string body = std::string(type, 4) + data;
  png += body;
  put_be32(png, crc32_of(body));
}
/// The signature and the IHDR chunk of a PNG of width x height 8-bit grey pixels.
inline std::string png_start(std::uint32_t width, std::uint32_t height) {
  std::string png = "\x89PNG\r\n\x1a\n";
  std::string ihdr;
  put_be32(ihdr, width);
  put_be32(ihdr, height);
  ihdr += std::string("\x08\x00\x00\x00\x00", 5);
  png_chunk(png, "IHDR", ihdr);
  return png;
}
/// A zlib stream holding `data` in one stored (uncompressed) deflate block (at most 65535 bytes).
inline std::string zlib_stored(const std::string& data) {
  const auto n = std::uint32_t(data.size());
  std::string z("\x78\x01\x01", 3);
  for (std::uint32_t v : {n, n ^ 0xffffu}) {
    z += char(v & 0xffu);
    z += char((v >> 8) & 0xffu);
  }
  z += data;
  std::uint32_t a = 1, b = 0;
  for (unsigned char c : data) {
    a = (a + c) % 65521u;
    b = (b + a) % 65521u;
  }
  put_be32(z, (b << 16) | a);
  return z;
}
/// A PNG whose header claims width x height grey pixels, followed by `idat` as its only data.
inline std::string png_claiming(std::uint32_t width, std::uint32_t height,
                                const std::string& idat = std::string(16, '\0')) {
  std::string png = png_start(width, height);
  png_chunk(png, "IDAT", idat);
  png_chunk(png, "IEND", "");
  return png;
}

}  // namespace hostile_test
