#pragma once
// GCC 12 at -O3 reports a false -Warray-bounds inside std::string when it inlines
// geomhair_test::python_has (tests/support) into a test; the code is correct.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Warray-bounds"
#endif

// Shared by the image tests and bench_skeleton: the GHSK image-list files exchanged with
// skeleton_peer.py, and running that peer.

#include <geomhair/core/file_io.hpp>
#include <geomhair/render/image.hpp>

#include <string>
#include <utility>
#include <vector>

#include "geomhair_test.hpp"

namespace image_test {

struct named_images {
  std::string name;
  std::vector<geomhair::byte_image> images;
};

/// Reads a GHSK file holding `per_entry` images per entry.
inline std::vector<named_images> read_ghsk(const std::string& path, int per_entry) {
  const std::string data = geomhair::read_file(path);
  geomhair::byte_reader in(data, path);
  if (in.read_bytes(4) != "GHSK") in.fail("not a GHSK file");
  const std::uint32_t count = in.read<std::uint32_t>();
  std::vector<named_images> out;
  for (std::uint32_t k = 0; k < count; ++k) {
    named_images entry;
    const std::uint32_t n = in.read<std::uint32_t>();
    entry.name = std::string(in.read_bytes(n));
    const std::uint32_t h = in.read<std::uint32_t>(), w = in.read<std::uint32_t>();
    for (int j = 0; j < per_entry; ++j) {
      geomhair::byte_image img(int(w), int(h), 1);
      in.read_array(img.data.data(), img.data.size());
      entry.images.push_back(std::move(img));
    }
    out.push_back(std::move(entry));
  }
  return out;
}

/// Writes one image per entry.
inline std::string ghsk_bytes(const std::vector<std::pair<std::string, geomhair::byte_image>>& images) {
  std::string out = "GHSK";
  auto u32 = [&](std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(char((v >> (8 * i)) & 0xff));
  };
  u32(std::uint32_t(images.size()));
  for (const auto& [name, img] : images) {
    u32(std::uint32_t(name.size()));
    out += name;
    u32(std::uint32_t(img.height));
    u32(std::uint32_t(img.width));
    out.append(reinterpret_cast<const char*>(img.data.data()), img.data.size());
  }
  return out;
}

/// Runs tests/image/skeleton_peer.py with the given arguments; returns its exit status.
inline int run_skeleton_peer(const std::string& arguments, std::string* output) {
  std::string command = "'";
  command.append(geomhair_test::python()).append("' '").append(geomhair_test::source_dir());
  command.append("/tests/image/skeleton_peer.py' ").append(arguments);
  return geomhair_test::run(command, output);
}

}  // namespace image_test
