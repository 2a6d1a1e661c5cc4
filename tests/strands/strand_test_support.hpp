#pragma once
// Shared helpers of the strands tests: small strand sets with known values.

#include <geomhair/strands/strand_set.hpp>

#include <cmath>
#include <string>

#include "geomhair_test.hpp"

#include <Eigen/Core>

namespace strands_test {

/// A few strands of float-representable coordinates (so every float32 format holds them
/// exactly), with varying point counts.
inline geomhair::strand_set small_set(bool attributes = true) {
  geomhair::strand_set s;
  s.counts = {3, 1, 5, 2};
  s.points.resize(11, 3);
  for (int i = 0; i < 11; ++i)
    for (int k = 0; k < 3; ++k) s.points(i, k) = double(float(0.125 * i - 0.3 * k + 0.001 * i * k));
  if (attributes) {
    s.thickness.resize(11);
    s.transparency.resize(11);
    s.colors.resize(11, 3);
    for (int i = 0; i < 11; ++i) {
      s.thickness[i] = double(float(0.01 + 0.001 * i));
      s.transparency[i] = double(float(0.05 * i));
      for (int k = 0; k < 3; ++k) s.colors(i, k) = double(float((i + k) / 16.0));
    }
  }
  return s;
}

/// Uniform strands (every strand has L points).
inline geomhair::strand_set uniform_set(int strands = 4, int L = 6) {
  geomhair::strand_set s;
  s.counts.assign(std::size_t(strands), L);
  s.points.resize(strands * L, 3);
  for (int i = 0; i < strands * L; ++i)
    for (int k = 0; k < 3; ++k) s.points(i, k) = double(float(std::sin(0.3 * i + k) * 0.1));
  return s;
}

inline bool same_points(const geomhair::strand_set& a, const geomhair::strand_set& b) {
  return a.counts == b.counts && a.points.rows() == b.points.rows() && (a.points.rows() == 0 || a.points == b.points);
}

/// True when the Python peer imports every module of the space-separated list.
/// (geomhair_test::python_has trips a GCC 12 -Warray-bounds false positive inside std::string's
/// operator+ when inlined into these files, so the command is built with appends.)
inline bool python_has_modules(const std::string& modules) {
  std::string command;
  command += '\'';
  command += geomhair_test::python();
  command += "' -c '";
  std::size_t start = 0;
  while (start < modules.size()) {
    std::size_t end = modules.find(' ', start);
    if (end == std::string::npos) end = modules.size();
    if (end > start) {
      command += "import ";
      command.append(modules, start, end - start);
      command += ';';
    }
    start = end + 1;
  }
  command += '\'';
  return geomhair_test::run(command) == 0;
}
inline bool python_has_numpy() { return python_has_modules("numpy"); }

/// Runs `python -c "<code>"` (code must not contain double quotes); returns the exit status.
inline int run_python(const std::string& code, std::string* output) {
  std::string command;
  command += '\'';
  command += geomhair_test::python();
  command += "' -c \"";
  command += code;
  command += '"';
  return geomhair_test::run(command, output);
}

}  // namespace strands_test

#define STRANDS_REQUIRE_NUMPY()                                                        \
  do {                                                                                 \
    if (!strands_test::python_has_numpy()) GEOMHAIR_SKIP("python peer lacks: numpy"); \
  } while (0)
