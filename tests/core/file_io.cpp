#include <geomhair/core/file_io.hpp>

#include <filesystem>

#include "geomhair_test.hpp"

TEST_CASE("byte_reader: little and big endian, bounds") {
  const unsigned char bytes[] = {0x01, 0x02, 0x03, 0x04, 0x00, 0x00, 0x80, 0x3f};
  geomhair::byte_reader r(std::string_view(reinterpret_cast<const char*>(bytes), sizeof bytes), "x.bin");
  CHECK(r.read<std::uint16_t>() == 0x0201);
  CHECK(r.read<std::uint16_t>(true) == 0x0304);
  CHECK(r.read<float>() == 1.0f);
  CHECK(r.at_end());
  try {
    r.read<std::uint32_t>();
    FAIL("expected an error");
  } catch (const geomhair::error& e) {
    CHECK(std::string(e.what()).find("x.bin (byte offset 8)") != std::string::npos);
    CHECK(std::string(e.what()).find("truncated") != std::string::npos);
  }
}

TEST_CASE("byte_reader: counts larger than the file are refused before allocating") {
  const std::string data(16, '\0');
  geomhair::byte_reader r(data, "big.bin");
  CHECK_THROWS_AS(r.require_count(1ULL << 40, 12, "vertices"), geomhair::error);
  CHECK_NOTHROW(r.require_count(4, 4, "floats"));
}

TEST_CASE("text_cursor: numbers, integers, lines, errors") {
  geomhair::text_cursor t("1.5 +2 -3e2\nnan x\n 7", "t.txt");
  CHECK(t.number() == 1.5);
  CHECK(t.number() == 2.0);
  CHECK(t.number() == -300.0);
  CHECK(t.line() == 1);
  try {
    t.number("x coordinate");
    FAIL("expected an error");
  } catch (const geomhair::error& e) {
    CHECK(std::string(e.what()) == "t.txt:2: x coordinate is not finite ('nan')");
  }
  CHECK_THROWS_AS(t.integer(), geomhair::error);
  CHECK(t.integer("count", 0, 10) == 7);
  CHECK(t.at_end());
  CHECK_THROWS_AS(t.token(), geomhair::error);
}

TEST_CASE("atomic_file: committed files appear whole, aborted ones not at all") {
  geomhair_test::temp_dir dir("atomic_file");
  const std::string path = dir / "out.txt";
  geomhair::write_file_atomically(path, "hello");
  CHECK(geomhair::read_file(path) == "hello");
  try {
    geomhair::atomic_file f(path);
    f.write("partial");
    throw std::runtime_error("crash while writing");
  } catch (const std::runtime_error&) {}
  CHECK(geomhair::read_file(path) == "hello");
  int entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.str())) entries += e.is_regular_file();
  CHECK(entries == 1);  // no temporary file left behind
  CHECK_THROWS_AS(geomhair::read_file(dir / "missing.txt"), geomhair::error);
  CHECK_THROWS_AS(geomhair::write_file_atomically(dir / "no/such/dir/x.txt", "x"), geomhair::error);
}
