#pragma once
// Shared helpers of the strands tests: small strand sets with known values.

#include <geomhair/mesh/mesh_arrays.hpp>
#include <geomhair/strands/strand_set.hpp>

#include <cmath>
#include <string>

#include "geomhair_test.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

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

/// A head unlike the built-in proxy: a bumpy ellipsoid (half-extents 0.082, 0.104, 0.11 m,
/// bumps of 4 %), tilted 20 degrees forward and 12 degrees sideways and shifted, triangulated
/// as a closed latitude-longitude sphere around its tilted up axis (metres, Y-up).
/// `scalp` gets the faces within 80 degrees of the top, with their own vertices (the same
/// positions) and a polar UV map (centre (0.5, 0.5) at the crown).
inline geomhair::mesh_arrays bumpy_head(geomhair::mesh_arrays* scalp = nullptr, int rings = 36, int sectors = 64) {
  const double pi = 3.14159265358979323846;
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(20 * pi / 180, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(12 * pi / 180, Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix();
  const Eigen::Vector3d radii(0.082, 0.104, 0.11), shift(0.012, 0.03, -0.008);
  auto point = [&](double theta, double phi) {
    const Eigen::Vector3d dir(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
    const double bump = 1 + 0.04 * std::sin(5 * phi) * std::sin(4 * theta);
    return Eigen::Vector3d(R * radii.cwiseProduct(dir) * bump + shift);
  };
  geomhair::mesh_arrays m;
  m.V.resize(2 + (rings - 1) * sectors, 3);
  m.V.row(0) = point(0, 0).transpose();
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < sectors; ++j)
      m.V.row(1 + (i - 1) * sectors + j) = point(pi * i / rings, 2 * pi * j / sectors).transpose();
  m.V.row(m.V.rows() - 1) = point(pi, 0).transpose();
  auto ring = [&](int i, int j) { return 1 + (i - 1) * sectors + (j % sectors); };
  std::vector<Eigen::Vector3i> faces;
  for (int j = 0; j < sectors; ++j) faces.push_back({0, ring(1, j + 1), ring(1, j)});  // outward: see the test of it
  for (int i = 1; i + 1 < rings; ++i)
    for (int j = 0; j < sectors; ++j) {
      faces.push_back({ring(i, j), ring(i, j + 1), ring(i + 1, j)});
      faces.push_back({ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j)});
    }
  const int south = int(m.V.rows()) - 1;
  for (int j = 0; j < sectors; ++j) faces.push_back({south, ring(rings - 1, j), ring(rings - 1, j + 1)});
  m.F.resize(Eigen::Index(faces.size()), 3);
  for (std::size_t f = 0; f < faces.size(); ++f) m.F.row(Eigen::Index(f)) = faces[f].transpose();
  if (scalp) {
    // Rings 0 .. cap of the top, with a seamless polar UV map (own vertices, same positions).
    const int cap = int(std::floor(rings * 80.0 / 180.0));
    std::vector<Eigen::Vector3d> V;
    std::vector<Eigen::Vector2d> UV;
    auto uv = [&](int i, int j) {
      const double r = 0.48 * i / cap, phi = 2 * pi * j / sectors;
      return Eigen::Vector2d(0.5 + r * std::cos(phi), 0.5 + r * std::sin(phi));
    };
    V.push_back(m.V.row(0).transpose());
    UV.push_back({0.5, 0.5});
    for (int i = 1; i <= cap; ++i)
      for (int j = 0; j < sectors; ++j) {
        V.push_back(m.V.row(ring(i, j)).transpose());
        UV.push_back(uv(i, j));
      }
    std::vector<Eigen::Vector3i> sf;
    for (int j = 0; j < sectors; ++j) sf.push_back({0, ring(1, j + 1), ring(1, j)});
    for (int i = 1; i < cap; ++i)
      for (int j = 0; j < sectors; ++j) {
        sf.push_back({ring(i, j), ring(i, j + 1), ring(i + 1, j)});
        sf.push_back({ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j)});
      }
    scalp->V.resize(Eigen::Index(V.size()), 3);
    scalp->UV.resize(Eigen::Index(V.size()), 2);
    for (std::size_t i = 0; i < V.size(); ++i) {
      scalp->V.row(Eigen::Index(i)) = V[i].transpose();
      scalp->UV.row(Eigen::Index(i)) = UV[i].transpose();
    }
    scalp->F.resize(Eigen::Index(sf.size()), 3);
    for (std::size_t f = 0; f < sf.size(); ++f) scalp->F.row(Eigen::Index(f)) = sf[f].transpose();
  }
  return m;
}

}  // namespace strands_test

#define STRANDS_REQUIRE_NUMPY()                                                       \
  do {                                                                                \
    if (!strands_test::python_has_numpy()) GEOMHAIR_SKIP("python peer lacks: numpy"); \
  } while (0)
