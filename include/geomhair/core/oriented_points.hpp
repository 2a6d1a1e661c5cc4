#pragma once
/// \file oriented_points.hpp
/// Oriented points: the common output of the 3D (crest-line) and 2D (lifted image path)
/// orientation extractors, and the input of the orientation loss.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "error.hpp"

namespace geomhair {

/// A set of surface points with a unit direction each (an undirected line direction: d and -d
/// mean the same), a confidence weight and the id of the line or path they came from.
struct oriented_points {
  Eigen::MatrixXd positions;           ///< #P by 3
  Eigen::MatrixXd directions;          ///< #P by 3, unit length
  Eigen::VectorXd weights;             ///< #P, in [0, 1]; 1 when the extractor has no confidence
  std::vector<std::int64_t> line_ids;  ///< #P, the crest line / image path each point belongs to (-1: none)

  std::size_t size() const { return static_cast<std::size_t>(positions.rows()); }
  bool empty() const { return size() == 0; }

  /// Throws unless the four arrays agree in size and the directions are finite unit vectors.
  void validate(const char* where = "oriented points") const {
    const auto n = positions.rows();
    if (positions.cols() != 3 || directions.cols() != 3 || directions.rows() != n || weights.size() != n ||
        static_cast<Eigen::Index>(line_ids.size()) != n)
      throw error("inconsistent array sizes", where);
    for (Eigen::Index i = 0; i < n; ++i) {
      const double len = directions.row(i).norm();
      if (!(len > 0.999 && len < 1.001) || !positions.row(i).allFinite())
        throw error("point " + std::to_string(i) + " has a non-unit direction or a non-finite position", where);
    }
  }

  /// Appends another set (line ids are kept as they are).
  void append(const oriented_points& other) {
    const auto n = positions.rows(), m = other.positions.rows();
    positions.conservativeResize(n + m, 3);
    directions.conservativeResize(n + m, 3);
    weights.conservativeResize(n + m);
    if (m > 0) {
      positions.bottomRows(m) = other.positions;
      directions.bottomRows(m) = other.directions;
      weights.tail(m) = other.weights;
    }
    line_ids.insert(line_ids.end(), other.line_ids.begin(), other.line_ids.end());
  }
};

}  // namespace geomhair
