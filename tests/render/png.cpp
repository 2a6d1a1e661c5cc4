#include <geomhair/render/png.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

// GCC 12 at -O3 reports a false -Warray-bounds inside std::string when it inlines
// geomhair_test::python_has (tests/support) into this file; the code is correct.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Warray-bounds"
#endif

#include "geomhair_test.hpp"

TEST_CASE("png: encode and decode round trip for 1 to 4 channels") {
  for (int channels = 1; channels <= 4; ++channels) {
    geomhair::byte_image img(17, 9, channels);
    for (std::size_t i = 0; i < img.data.size(); ++i) img.data[i] = std::uint8_t((i * 37 + 11) % 256);
    const std::string bytes = geomhair::encode_png(img);
    CHECK(bytes.compare(1, 3, "PNG") == 0);
    const geomhair::byte_image back = geomhair::decode_image(bytes);
    CHECK(back.width == 17);
    CHECK(back.height == 9);
    CHECK(back.channels == channels);
    CHECK(back.data == img.data);
  }
}

TEST_CASE("png: float images are clamped and rounded, files are written atomically") {
  geomhair_test::temp_dir dir("render_png");
  geomhair::float_image img(3, 2, 1);
  img.data = {-1.0f, 0.0f, 0.5f, 1.0f, 2.0f, std::nanf("")};
  const std::string path = dir / "grey.png";
  geomhair::write_png(path, img);
  const auto back = geomhair::read_image(path);
  REQUIRE(back.data.size() == 6);
  CHECK(back.data == std::vector<std::uint8_t>{0, 0, 128, 255, 255, 0});
  const auto as_float = geomhair::read_image_float(path);
  CHECK(as_float.data[3] == 1.0f);
  // No temporary file is left behind.
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.str())) files += entry.is_regular_file();
  CHECK(files == 1);
  CHECK_THROWS_AS(geomhair::write_png(dir / "missing-dir/x.png", img), geomhair::error);
}

TEST_CASE("png: bad files give clear errors") {
  geomhair_test::temp_dir dir("render_png_bad");
  CHECK_THROWS_AS(geomhair::read_image(dir / "does-not-exist.png"), geomhair::error);
  geomhair_test::write_text(dir / "garbage.png", "this is not an image at all");
  CHECK_THROWS_AS(geomhair::read_image(dir / "garbage.png"), geomhair::error);
  // A valid PNG cut short.
  geomhair::byte_image img(64, 64, 3, 77);
  for (std::size_t i = 0; i < img.data.size(); ++i) img.data[i] = std::uint8_t(i * 7919 % 251);
  const std::string bytes = geomhair::encode_png(img);
  CHECK_THROWS_AS(geomhair::decode_image(bytes.substr(0, bytes.size() / 2), "cut.png"), geomhair::error);
  // A header claiming 60000 x 60000 pixels in a 100-byte file is refused before decoding.
  std::string forged = geomhair::encode_png(geomhair::byte_image(1, 1, 1, 0));
  const unsigned char size[8] = {0, 0, 0xEA, 0x60, 0, 0, 0xEA, 0x60};
  REQUIRE(forged.size() > 24);
  for (int k = 0; k < 8; ++k) forged[std::size_t(16 + k)] = char(size[k]);
  try {
    geomhair::decode_image(forged, "forged.png");
    FAIL("forged header accepted");
  } catch (const geomhair::error& e) {
    CHECK(std::string(e.what()).find("forged.png") != std::string::npos);
  }
  CHECK_THROWS_AS(geomhair::encode_png(geomhair::byte_image()), geomhair::error);
}

TEST_CASE("png: 16-bit PNGs keep their precision as floats") {
  GEOMHAIR_REQUIRE_PYTHON("numpy zlib struct");
  geomhair_test::temp_dir dir("render_png16");
  const std::string path = dir / "sixteen.png";
  // A 3 x 1 grey 16-bit PNG written with Python's zlib (no imaging library needed).
  const std::string script = dir / "write16.py";
  geomhair_test::write_text(script, R"(import struct, sys, zlib
def chunk(t, d):
    return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
raw = b'\x00' + struct.pack('>HHH', 0, 1, 65535)
png = b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', 3, 1, 16, 0, 0, 0, 0)) + \
      chunk(b'IDAT', zlib.compress(raw)) + chunk(b'IEND', b'')
open(sys.argv[1], 'wb').write(png)
)");
  std::string output;
  std::string command = "'";
  command.append(geomhair_test::python()).append("' '").append(script).append("' '").append(path).append("'");
  REQUIRE(geomhair_test::run(command, &output) == 0);
  const auto img = geomhair::read_image_float(path);
  REQUIRE(img.data.size() == 3);
  CHECK(img.data[0] == 0.0f);
  CHECK(img.data[1] == doctest::Approx(1.0 / 65535).epsilon(1e-6));
  CHECK(img.data[2] == 1.0f);
  CHECK(geomhair::read_image(path).data[2] == 255);
}

TEST_CASE("jpeg: a baseline JPEG (stb's encoder) passes the Huffman-table screen and decodes") {
  geomhair::byte_image img(24, 16, 3);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 24; ++x) {
      img.data[std::size_t(y * 24 + x) * 3 + 0] = std::uint8_t(10 * x);
      img.data[std::size_t(y * 24 + x) * 3 + 1] = std::uint8_t(15 * y);
      img.data[std::size_t(y * 24 + x) * 3 + 2] = 128;
    }
  std::string jpeg;
  auto append = [](void* context, void* data, int size) {
    static_cast<std::string*>(context)->append(static_cast<const char*>(data), std::size_t(size));
  };
  REQUIRE(geomhair::detail::stb::geomhair_stbi_write_jpg_to_func(append, &jpeg, 24, 16, 3, img.data.data(), 95) != 0);
  const geomhair::byte_image back = geomhair::decode_image(jpeg, "gradient.jpg");
  REQUIRE(back.width == 24);
  REQUIRE(back.height == 16);
  REQUIRE(back.channels == 3);
  double worst = 0;
  for (std::size_t i = 0; i < img.data.size(); ++i)
    worst = std::max(worst, std::abs(double(img.data[i]) - double(back.data[i])));
  CHECK(worst < 24);
}
