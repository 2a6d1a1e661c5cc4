// Hostile input to the readers, one test per class (issue 18): resource limits checked before
// allocating, nesting depth, directories given as files, messages that name the file, OBJ index
// overflow, stale temporaries, safetensors and codec validation. Each refusal must be a
// geomhair::error naming the file (and the limit with the variable that raises it).

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>

#include <geomhair/core/file_io.hpp>
#include <geomhair/core/json.hpp>
#include <geomhair/core/limits.hpp>
#include <geomhair/mesh/obj.hpp>
#include <geomhair/mesh/off.hpp>
#include <geomhair/mesh/read_mesh.hpp>
#include <geomhair/nn/safetensors.hpp>
#include <geomhair/recon/pca_codec_io.hpp>
#include <geomhair/render/png.hpp>
#include <geomhair/strands/npy_format.hpp>
#include <geomhair/strands/strand_io.hpp>
#include <geomhair/strands/usda_format.hpp>

#include "geomhair_test.hpp"
#include "hostile_test_support.hpp"

using hostile_test::error_of;
using hostile_test::scoped_env;

namespace {
bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

geomhair::strand_set two_strands() {
  geomhair::strand_set s;
  s.points.resize(5, 3);
  s.points << 0, 0, 0, 0, 0.01, 0, 0, 0.02, 0, 0.01, 0, 0, 0.01, 0.01, 0;
  s.counts = {3, 2};
  return s;
}
}  // namespace

TEST_CASE("limits: defaults, environment overrides and the message") {
  CHECK(geomhair::limits::max_file_bytes() == (std::uint64_t(2) << 30));
  CHECK(geomhair::limits::max_image_pixels() == 8192ull * 8192ull);
  CHECK(geomhair::limits::max_mesh_elements() == 16777216ull);
  CHECK(geomhair::limits::max_strand_points() == 50000000ull);
  CHECK(geomhair::limits::max_nesting_depth() == 256ull);
  {
    scoped_env env("GEOMHAIR_MAX_MESH_ELEMENTS", "12");
    CHECK(geomhair::limits::max_mesh_elements() == 12);
  }
  {
    scoped_env env("GEOMHAIR_MAX_MESH_ELEMENTS", "-5");  // malformed: the default stays
    CHECK(geomhair::limits::max_mesh_elements() == 16777216ull);
  }
  CHECK(error_of([] { geomhair::limits::check_mesh_elements(16777216, "vertex count", "a.ply"); }).empty());
  const std::string m = error_of([] { geomhair::limits::check_mesh_elements(16777217, "vertex count", "a.ply"); });
  CHECK(m == "a.ply: vertex count 16777217 exceeds the limit of 16777216 (set GEOMHAIR_MAX_MESH_ELEMENTS to raise it)");
}

TEST_CASE("a directory given as a file is refused by name, not read") {
  geomhair_test::temp_dir dir("hostile_directory");
  for (const std::string name : {"d.ply", "d.obj", "d.off", "d.hair", "d.usda", "d.png", "d.json", "d.safetensors"})
    std::filesystem::create_directories(dir / name);
  auto expect_dir = [&](const std::string& m, const std::string& name) {
    CHECK_MESSAGE(has(m, dir / name), m);
    CHECK_MESSAGE(has(m, "is a directory"), m);
  };
  expect_dir(error_of([&] { geomhair::read_mesh(dir / "d.ply"); }), "d.ply");
  expect_dir(error_of([&] { geomhair::read_mesh(dir / "d.obj"); }), "d.obj");
  expect_dir(error_of([&] { geomhair::read_mesh(dir / "d.off"); }), "d.off");
  expect_dir(error_of([&] { geomhair::read_strands(dir / "d.hair"); }), "d.hair");
  expect_dir(error_of([&] { geomhair::read_strands(dir / "d.usda"); }), "d.usda");
  expect_dir(error_of([&] { geomhair::read_image(dir / "d.png"); }), "d.png");
  expect_dir(error_of([&] { geomhair::json::parse_file(dir / "d.json"); }), "d.json");
  expect_dir(error_of([&] { geomhair::nn::read_safetensors(dir / "d.safetensors"); }), "d.safetensors");
  CHECK(has(error_of([&] { geomhair::read_file(dir / "missing.ply"); }), "no such file"));
}

TEST_CASE("file size limit: refused before reading, with the variable that raises it") {
  geomhair_test::temp_dir dir("hostile_file_size");
  geomhair_test::write_text(dir / "a.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n# padding padding padding\n");
  CHECK_NOTHROW(geomhair::read_mesh(dir / "a.obj"));
  CHECK_NOTHROW(geomhair::read_mesh(dir / "a.obj"));
  scoped_env env("GEOMHAIR_MAX_FILE_BYTES", "40");
  for (const std::string& m :
       {error_of([&] { geomhair::read_mesh(dir / "a.obj"); }), error_of([&] { geomhair::read_file(dir / "a.obj"); })}) {
    CHECK_MESSAGE(has(m, dir / "a.obj"), m);
    CHECK_MESSAGE(has(m, "exceeds the limit of 40"), m);
    CHECK_MESSAGE(has(m, "GEOMHAIR_MAX_FILE_BYTES"), m);
  }
  // The PLY reader's own buffer (huge pages) has the same check.
  geomhair_test::write_text(
      dir / "a.ply",
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "end_header\n0 0 0\n1 0 0\n0 1 0\n");
  CHECK(has(error_of([&] { geomhair::read_mesh(dir / "a.ply"); }), "GEOMHAIR_MAX_FILE_BYTES"));
}

TEST_CASE("decompression bomb: a PNG claiming 16384^2 pixels is refused from its header, fast") {
  const std::string bomb = hostile_test::png_claiming(16384, 16384);
  const auto start = std::chrono::steady_clock::now();
  const std::string m = error_of([&] { geomhair::decode_image(bomb, "bomb.png"); });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  CHECK_MESSAGE(has(m, "bomb.png: image of 16384x16384 pixels exceeds the limit of 67108864 pixels"), m);
  CHECK_MESSAGE(has(m, "GEOMHAIR_MAX_IMAGE_PIXELS"), m);
  CHECK(seconds < 0.5);
  CHECK(has(error_of([&] { geomhair::decode_image_float(bomb, "bomb.png"); }), "GEOMHAIR_MAX_IMAGE_PIXELS"));
  // A forged IHDR (zero or absurd size, or no IHDR at all) is refused before stb sees it.
  CHECK(has(error_of([&] { geomhair::decode_image(hostile_test::png_claiming(0, 5), "z.png"); }), "bad PNG size 0x5"));
  CHECK(has(error_of([&] { geomhair::decode_image(std::string("\x89PNG\r\n\x1a\n", 8) + "junk", "j.png"); }), "IHDR"));
  // A chunk header at the end with no room for its CRC is screened as well (found by the fuzzer:
  // stb grew its buffer by the 1 GB this IDAT claims before finding the file ended).
  const std::string cut(
      "\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR\0\0\0\x04\0\0\0\x04\x08\x06\0\0\0\xa9\x7e\x9e\xf1"
      "\x41\0\0\0IDAT\x89\x78\x96",
      44);
  const std::string m3 = error_of([&] { geomhair::decode_image(cut, "cut.png"); });
  CHECK_MESSAGE(has(m3, "cut.png: PNG chunk 'IDAT' at byte 33 claims 1090519040 bytes, more than the file holds"), m3);
  // A JPEG Huffman table of more than 256 codes is refused before stb overflows its table.
  const std::string dht("\xff\xd8\xff\xc4\x00\x0b\x00\xd8\xff\xee\xee\x89PNG\x0d\xf5\xe5\xff\xb2\xff\xff\xfc\x34", 24);
  const std::string m4 = error_of([&] { geomhair::decode_image(dht, "dht.jpg"); });
  CHECK_MESSAGE(has(m4, "dht.jpg: JPEG Huffman table at byte 6 claims"), m4);
  // ... also after fill bytes before the start-of-image marker, which stb skips.
  const std::string filled = "\xff" + dht;
  CHECK(has(error_of([&] { geomhair::decode_image(filled, "filled.jpg"); }),
            "filled.jpg: JPEG Huffman table at byte 7 claims"));
  // ... and after junk between segments, which stb's header parser skips.
  const std::string junk = std::string(
                               "\xff\xd8\xff\xfe\x00\x04"
                               "ab",
                               8) +
                           "junk" + dht.substr(2);
  CHECK(has(error_of([&] { geomhair::decode_image(junk, "junk.jpg"); }),
            "junk.jpg: JPEG Huffman table at byte 16 claims"));
  // A corrupt image's message says what is wrong, never an empty "cannot decode image: ".
  const std::string bad = hostile_test::png_claiming(4, 4, "not zlib data");
  const std::string m2 = error_of([&] { geomhair::decode_image(bad, "bad.png"); });
  CHECK_MESSAGE(has(m2, "bad.png: "), m2);
  CHECK(m2.back() != ' ');
  // Within the limit when raised by the variable: the header passes and the (empty) data fails.
  scoped_env env("GEOMHAIR_MAX_IMAGE_PIXELS", std::to_string(16384ull * 16384ull));
  CHECK_FALSE(has(error_of([&] { geomhair::decode_image(bomb, "bomb.png"); }), "GEOMHAIR_MAX_IMAGE_PIXELS"));
}

namespace {
// A zlib stream of one fixed-Huffman block: a zero byte, then `copies` copies of 258 bytes at
// distance 1 (13 bits each), so 1 + 258 * copies zero bytes from a file of about 1.6 bits per byte.
std::string zlib_zero_run(std::uint32_t copies) {
  std::string out("\x78\x01", 2);
  std::uint32_t buffer = 0;
  int used = 0;
  auto bits = [&](std::uint32_t value, int count) {  // LSB first, as deflate packs fields
    for (int i = 0; i < count; ++i) {
      buffer |= ((value >> i) & 1u) << used;
      if (++used == 8) {
        out += char(buffer);
        buffer = 0;
        used = 0;
      }
    }
  };
  auto code = [&](std::uint32_t value, int count) {  // Huffman codes go most significant bit first
    for (int i = count - 1; i >= 0; --i) bits((value >> i) & 1u, 1);
  };
  bits(1, 1);     // the final block
  bits(1, 2);     // fixed Huffman codes
  code(0x30, 8);  // literal 0
  for (std::uint32_t k = 0; k < copies; ++k) {
    code(0xC5, 8);  // length 258 (symbol 285)
    code(0, 5);     // distance 1
  }
  code(0, 7);  // end of block
  if (used > 0) out += char(buffer);
  const std::uint64_t n = 1 + 258ull * copies;
  const std::uint32_t adler = std::uint32_t((n % 65521u) << 16) | 1u;
  for (int shift = 24; shift >= 0; shift -= 8) out += char((adler >> shift) & 0xffu);
  return out;
}
}  // namespace

TEST_CASE("zlib bomb: a 1x1 PNG whose data inflates to 50 MB is refused, not buffered") {
  // stb grows its output buffer by doubling, as far as the stream goes; the decoder may allocate
  // only what the header's pixels need (found by the fuzzer as a 2 GB request).
  const std::string bomb = hostile_test::png_claiming(1, 1, zlib_zero_run(200000));
  CHECK(bomb.size() < 400000);
  const auto start = std::chrono::steady_clock::now();
  const std::string m = error_of([&] { geomhair::decode_image(bomb, "zbomb.png"); });
  CHECK_MESSAGE(
      has(m, "zbomb.png: cannot decode the image: corrupt data (decoding it needs more memory than a 1x1 image can)"),
      m);
  CHECK(has(error_of([&] { geomhair::decode_image_float(bomb, "zbomb.png"); }), "more memory than a 1x1 image"));
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < 5.0);
  // The same stream, cut to what the pixels need plus a little, decodes (stb accepts trailing data).
  const geomhair::byte_image ok =
      geomhair::decode_image(hostile_test::png_claiming(1, 1, zlib_zero_run(1000)), "ok.png");
  CHECK(ok.width == 1);
  CHECK(ok.data.size() == 1);
  CHECK(ok.data[0] == 0);
}

TEST_CASE("png: empty IDAT chunks (legal) are skipped, also before the first data") {
  const std::string z = hostile_test::zlib_stored(std::string("\x00\x2a", 2));  // filter 0, grey 42
  std::string png = hostile_test::png_start(1, 1);
  hostile_test::png_chunk(png, "IDAT", "");
  hostile_test::png_chunk(png, "IDAT", z.substr(0, 5));
  hostile_test::png_chunk(png, "IDAT", "");
  hostile_test::png_chunk(png, "IDAT", z.substr(5));
  hostile_test::png_chunk(png, "IEND", "");
  const geomhair::byte_image img = geomhair::decode_image(png, "empty_idat.png");
  REQUIRE(img.data.size() == 1);
  CHECK(int(img.data[0]) == 42);
  CHECK(geomhair::decode_image_float(png, "empty_idat.png").data[0] == doctest::Approx(42.0 / 255));
}

TEST_CASE("png: a grey image with a tRNS colour decodes with its alpha channel") {
  std::string png = hostile_test::png_start(2, 1);
  hostile_test::png_chunk(png, "tRNS", std::string("\x00\x07", 2));  // grey 7 is transparent
  // The row: filter 0, grey 7, grey 200.
  const std::string z = hostile_test::zlib_stored(std::string("\x00\x07\xc8", 3));
  hostile_test::png_chunk(png, "IDAT", z);
  hostile_test::png_chunk(png, "IEND", "");
  const geomhair::byte_image img = geomhair::decode_image(png, "trns.png");
  REQUIRE(img.channels == 2);
  CHECK(int(img.data[0]) == 7);
  CHECK(int(img.data[1]) == 0);
  CHECK(int(img.data[2]) == 200);
  CHECK(int(img.data[3]) == 255);
  CHECK(geomhair::decode_image_float(png, "trns.png").channels == 2);
}

TEST_CASE("mesh element limit: OBJ, OFF and PLY refuse more vertices or faces than the limit") {
  geomhair_test::temp_dir dir("hostile_mesh_limit");
  geomhair_test::write_text(dir / "m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n");
  geomhair_test::write_text(dir / "m.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 2\n");
  geomhair_test::write_text(
      dir / "m.ply",
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n"
      "3 0 1 2\n3 1 3 2\n");
  for (const std::string name : {"m.obj", "m.off", "m.ply"}) CHECK_NOTHROW(geomhair::read_mesh(dir / name));
  scoped_env env("GEOMHAIR_MAX_MESH_ELEMENTS", "3");
  for (const std::string name : {"m.obj", "m.off", "m.ply"}) {
    const std::string m = error_of([&] { geomhair::read_mesh(dir / name); });
    CHECK_MESSAGE(has(m, dir / name), m);
    CHECK_MESSAGE(has(m, "exceeds the limit of 3 (set GEOMHAIR_MAX_MESH_ELEMENTS to raise it)"), m);
  }
}

TEST_CASE("strand point limit: every strand format refuses more points than the limit") {
  geomhair_test::temp_dir dir("hostile_strand_limit");
  const geomhair::strand_set s = two_strands();
  const std::vector<std::string> names = {"s.hair", "s.ply", "s.data", "s.bin", "s.obj", "s.usda"};
  for (const auto& name : names) {
    geomhair::write_strands(dir / name, s);
    CHECK(geomhair::read_strands(dir / name).num_points() == 5);
  }
  geomhair::strand_set uniform = two_strands();
  uniform.points.conservativeResize(6, 3);
  uniform.points.row(5) << 0.01, 0.02, 0;
  uniform.counts = {3, 3};
  geomhair::write_strands(dir / "u.npy", uniform);
  CHECK(geomhair::read_strands(dir / "u.npy").num_points() == 6);
  // A billion strands of no points each: refused from the shape, before any allocation.
  const std::string empty_strands = geomhair::npy_bytes({944444444, 0, 3}, "<f4", "");
  const std::string m0 = error_of([&] { geomhair::read_npy_strands_bytes(empty_strands, "zero.npy"); });
  CHECK_MESSAGE(has(m0, "zero.npy: strands of 0 points (shape 944444444 x 0 x 3)"), m0);
  scoped_env env("GEOMHAIR_MAX_STRAND_POINTS", "4");
  CHECK(has(error_of([&] { geomhair::read_strands(dir / "u.npy"); }), "GEOMHAIR_MAX_STRAND_POINTS"));
  for (const auto& name : names) {
    const std::string m = error_of([&] { geomhair::read_strands(dir / name); });
    CHECK_MESSAGE(has(m, dir / name), m);
    CHECK_MESSAGE(has(m, "GEOMHAIR_MAX_STRAND_POINTS"), m);
  }
}

TEST_CASE("deep nesting: USDA prims, JSON and safetensors headers stop at the depth limit") {
  std::string usda = "#usda 1.0\n";
  for (int i = 0; i < 20000; ++i) usda += "def \"p\" {\n";
  for (int i = 0; i < 20000; ++i) usda += "}\n";
  const std::string m = error_of([&] { geomhair::read_usda_strands_text(usda, "deep.usda"); });
  CHECK_MESSAGE(has(m, "deep.usda:"), m);
  CHECK_MESSAGE(has(m, "nested deeper than the limit of 256"), m);
  CHECK_MESSAGE(has(m, "GEOMHAIR_MAX_NESTING_DEPTH"), m);
  // 200 levels are fine.
  std::string ok = "#usda 1.0\n";
  for (int i = 0; i < 200; ++i) ok += "def \"p\" {\n";
  for (int i = 0; i < 200; ++i) ok += "}\n";
  CHECK_FALSE(has(error_of([&] { geomhair::read_usda_strands_text(ok, "ok.usda"); }), "nested"));

  const std::string deep_json = std::string(100000, '[') + std::string(100000, ']');
  const std::string j = error_of([&] { geomhair::json::parse(deep_json, "deep.json"); });
  CHECK_MESSAGE(has(j, "deep.json"), j);
  CHECK_MESSAGE(has(j, "deeper than the limit of 256"), j);
  CHECK_NOTHROW(geomhair::json::parse(std::string(200, '[') + std::string(200, ']'), "ok.json"));

  std::string header = "{\"a\":" + std::string(5000, '[') + std::string(5000, ']') + "}";
  std::string st(8, '\0');
  for (int i = 0; i < 8; ++i) st[std::size_t(i)] = char((header.size() >> (8 * i)) & 0xff);
  st += header;
  CHECK(has(error_of([&] { geomhair::nn::parse_safetensors(st, "deep.safetensors"); }), "deeper than the limit"));
}

TEST_CASE("OBJ: a negative index of -2^63 is refused, not wrapped around") {
  const std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -9223372036854775808\n";
  const std::string m = error_of([&] { geomhair::parse_obj(obj, "wrap.obj"); });
  CHECK_MESSAGE(has(m, "wrap.obj:4"), m);
  CHECK_MESSAGE(has(m, "refers before the first"), m);
  CHECK(has(error_of([&] { geomhair::parse_obj("v 0 0 0\nf 1 1 -4\n", "a.obj"); }), "refers before the first"));
  CHECK(geomhair::parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n", "ok.obj").F.rows() == 1);
}

TEST_CASE("stale temporaries of a killed run are removed but a live process's are kept") {
  geomhair_test::temp_dir dir("hostile_stale");
  const std::string out = dir / "g.hair";
  // PIDs of 8 digits are above Linux's pid_max (4194304): certainly no running process.
  geomhair_test::write_text(out + ".tmp-99999999", "half a file");
  geomhair_test::write_text(out + ".tmp-" + std::to_string(getppid()), "a live writer's");
  geomhair_test::write_text(dir / "other.hair.tmp-99999998", "not ours");
  geomhair::write_strands(out, two_strands());
  CHECK_FALSE(std::filesystem::exists(out + ".tmp-99999999"));
  CHECK(std::filesystem::exists(out + ".tmp-" + std::to_string(getppid())));
  CHECK(std::filesystem::exists(dir / "other.hair.tmp-99999998"));
  CHECK(geomhair::remove_stale_temporaries_in(dir.str()) == 1);
  CHECK_FALSE(std::filesystem::exists(dir / "other.hair.tmp-99999998"));
}

namespace {
std::string safetensors_with_header(const std::string& header, std::size_t data_bytes) {
  std::string st(8, '\0');
  for (int i = 0; i < 8; ++i) st[std::size_t(i)] = char((header.size() >> (8 * i)) & 0xff);
  return st + header + std::string(data_bytes, '\0');
}
}  // namespace

TEST_CASE("safetensors: overlapping offsets, invalid UTF-8, huge headers and bad metadata are refused") {
  const std::string good = safetensors_with_header(
      R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},"b":{"dtype":"F32","shape":[2],"data_offsets":[8,16]}})",
      16);
  CHECK(geomhair::nn::parse_safetensors(good, "good.safetensors").tensors.size() == 2);
  const std::string overlap = safetensors_with_header(
      R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},"b":{"dtype":"F32","shape":[2],"data_offsets":[4,12]}})",
      16);
  const std::string m = error_of([&] { geomhair::nn::parse_safetensors(overlap, "o.safetensors"); });
  CHECK_MESSAGE(has(m, "o.safetensors: the data of tensors 'a' and 'b' overlap"), m);
  const std::string utf8 = safetensors_with_header("{\"__metadata__\":{\"k\":\"\xc3\x28\"}}", 0);
  CHECK(has(error_of([&] { geomhair::nn::parse_safetensors(utf8, "u.safetensors"); }), "not valid UTF-8"));
  const std::string overlong = safetensors_with_header("{\"__metadata__\":{\"k\":\"\xc0\xaf\"}}", 0);
  CHECK(has(error_of([&] { geomhair::nn::parse_safetensors(overlong, "u.safetensors"); }), "not valid UTF-8"));
  CHECK(geomhair::nn::valid_utf8("caf\xc3\xa9 \xf0\x9f\x98\x80"));
  CHECK_FALSE(geomhair::nn::valid_utf8("\xed\xa0\x80"));  // a surrogate
  std::string huge(8, '\0');
  huge[4] = 1;  // header length 2^32
  CHECK(has(error_of([&] { geomhair::nn::parse_safetensors(huge, "h.safetensors"); }), "h.safetensors"));
  const std::string badkey = safetensors_with_header("{\"__metadata__\":{\"\":\"x\"}}", 0);
  CHECK(has(error_of([&] { geomhair::nn::parse_safetensors(badkey, "k.safetensors"); }), "metadata key"));
}

namespace {
std::string tiny_codec(float stddev1, float mean_value, const std::string& components = "2") {
  const int L = 4, C = 2;
  std::vector<float> mean(3 * L, 0.0f), basis(std::size_t(C * L * 3), 0.0f), stddev = {1.0f, stddev1};
  for (int i = 1; i < L; ++i) mean[std::size_t(3 * i + 1)] = 0.01f * float(i);
  mean[4] = mean_value;
  for (int k = 0; k < C; ++k)
    for (int i = 1; i < L; ++i) basis[std::size_t(k * L * 3 + 3 * i + k)] = 0.001f;
  std::vector<std::pair<std::string, geomhair::nn::tensor>> t;
  t.emplace_back("mean", geomhair::nn::tensor(geomhair::nn::tensor_shape{L, 3}, mean));
  t.emplace_back("basis", geomhair::nn::tensor(geomhair::nn::tensor_shape{C, L, 3}, basis));
  t.emplace_back("stddev", geomhair::nn::tensor(geomhair::nn::tensor_shape{C}, stddev));
  return geomhair::nn::safetensors_bytes(t, {{"format", "geomhair-pca-codec"},
                                             {"version", "1"},
                                             {"name", "tiny"},
                                             {"points_per_strand", "4"},
                                             {"components", components}});
}
}  // namespace

TEST_CASE("codec files are validated on load: finite values, stddev >= 0, metadata matching the tensors") {
  CHECK(geomhair::parse_pca_codec(tiny_codec(0.5f, 0.01f), "ok.safetensors").latent_size() == 2);
  const std::string nan =
      error_of([] { geomhair::parse_pca_codec(tiny_codec(0.5f, std::nanf("")), "nan.safetensors"); });
  CHECK_MESSAGE(has(nan, "nan.safetensors: the codec holds values that are not finite"), nan);
  CHECK(has(error_of([] { geomhair::parse_pca_codec(tiny_codec(-0.5f, 0.01f), "neg.safetensors"); }),
            "neg.safetensors: the codec has a negative standard deviation"));
  CHECK(has(error_of([] { geomhair::parse_pca_codec(tiny_codec(0.5f, 0.01f, "7"), "meta.safetensors"); }),
            "meta.safetensors: metadata components '7' differs"));
  // No message names an internal function.
  for (const std::string& m : {nan}) CHECK_FALSE(has(m, "pca_strand_codec"));
}
