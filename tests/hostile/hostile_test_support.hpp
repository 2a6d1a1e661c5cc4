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
/// A PNG whose header claims width x height grey pixels, followed by `idat` as its only data.
inline std::string png_claiming(std::uint32_t width, std::uint32_t height, const std::string& idat = std::string(16, '\0')) {
  std::string png = "\x89PNG\r\n\x1a\n";
  std::string ihdr;
  put_be32(ihdr, width);
  put_be32(ihdr, height);
  ihdr += std::string("\x08\x00\x00\x00\x00", 5);
  png_chunk(png, "IHDR", ihdr);
  png_chunk(png, "IDAT", idat);
  png_chunk(png, "IEND", "");
  return png;
}

}  // namespace hostile_test
