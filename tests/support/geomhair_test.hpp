#pragma once
// Helpers shared by the test suites: where the test data and peers are, skipping, temp dirs,
// running the driver and Python peers.

#include <doctest/doctest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace geomhair_test {

/// pi, for tests (one definition, so that test files of an area can share a unity build).
inline constexpr double pi = 3.14159265358979323846;

/// The ../shared folder (GEOMHAIR_SHARED_DIR in the environment overrides the built-in path).
inline std::string shared_dir() {
  if (const char* env = std::getenv("GEOMHAIR_SHARED_DIR")) return env;
  return GEOMHAIR_SHARED_DIR;
}
/// ../shared/data/<relative>
inline std::string shared_data(const std::string& relative) { return shared_dir() + "/data/" + relative; }
inline bool has_shared_data() { return std::filesystem::is_directory(shared_dir() + "/data/hairutil"); }

/// The repository root.
inline std::string source_dir() { return GEOMHAIR_SOURCE_DIR; }

/// The Python interpreter used for peers (numpy, scikit-image, torch).
inline std::string python() {
  if (const char* env = std::getenv("GEOMHAIR_PYTHON")) return env;
  return GEOMHAIR_PYTHON;
}

/// Runs a shell command, returns its exit status; stdout+stderr go to `output` when given.
inline int run(const std::string& command, std::string* output = nullptr) {
  const std::string full = command + " 2>&1";
  FILE* pipe = popen(full.c_str(), "r");
  if (!pipe) return -1;
  std::string text;
  char buffer[4096];
  std::size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) text.append(buffer, n);
  const int status = pclose(pipe);
  if (output) *output = text;
  if (status == -1) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

/// The comma-separated items of `s` ("a,b,c"), as benchmarks take --styles and --runs.
inline std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  return out;
}

/// True when `python()` can import every module in the space-separated list.
inline bool python_has(const std::string& modules) {
  std::string imports;
  std::istringstream in(modules);
  std::string m;
  while (in >> m) imports += "import " + m + ";";
  return run("'" + python() + "' -c '" + imports + "'") == 0;
}

/// A fresh empty directory under the build tree, removed when the object goes.
class temp_dir {
 public:
  explicit temp_dir(const std::string& name) {
    path_ = std::filesystem::path(GEOMHAIR_BINARY_DIR) / "test-tmp" / name;
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~temp_dir() {
    std::error_code ignored;
    if (!std::getenv("GEOMHAIR_KEEP_TEST_FILES")) std::filesystem::remove_all(path_, ignored);
  }
  std::string operator/(const std::string& file) const { return (path_ / file).string(); }
  std::string str() const { return path_.string(); }

 private:
  std::filesystem::path path_;
};

inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}
inline std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace geomhair_test

/// Ends the current test case and marks it skipped in CTest (never counted as passed).
#define GEOMHAIR_SKIP(reason)                                           \
  do {                                                                  \
    std::printf("GEOMHAIR_SKIPPED: %s\n", std::string(reason).c_str()); \
    std::fflush(stdout);                                                \
    return;                                                             \
  } while (0)

/// Skips unless ../shared/data is present.
#define GEOMHAIR_REQUIRE_SHARED_DATA()                                                                                \
  do {                                                                                                                \
    if (!geomhair_test::has_shared_data()) GEOMHAIR_SKIP("../shared/data is absent: " + geomhair_test::shared_dir()); \
  } while (0)

/// Skips unless the Python peer has these modules (space-separated).
#define GEOMHAIR_REQUIRE_PYTHON(modules)                                                                    \
  do {                                                                                                      \
    if (!geomhair_test::python_has(modules)) GEOMHAIR_SKIP(std::string("python peer lacks: ") + (modules)); \
  } while (0)
