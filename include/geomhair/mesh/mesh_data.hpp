#pragma once
/// \file mesh_data.hpp
/// Per-element data: `vertex_data<T>`, `face_data<T>`, `halfedge_data<T>`.
///
/// A container of one T per vertex (face, halfedge) of a mesh, indexed by the dense index or by
/// a `HalfedgeMesh` handle, convertible to and from Eigen: a scalar T gives an #n vector, a
/// fixed-size Eigen vector T (e.g. Eigen::Vector3d) an #n by k matrix.
///
/// \code
///   geomhair::vertex_data<double> curvature(mesh);      // one value per vertex, 0
///   curvature[v] = 1.5;                                 // v: HalfedgeMesh::vertex_handle
///   Eigen::VectorXd k = curvature.to_eigen();
///   geomhair::vertex_data<Eigen::Vector3d> normals = geomhair::vertex_data<Eigen::Vector3d>::from_eigen(N);
/// \endcode

#include <algorithm>
#include <cstddef>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "halfedge_mesh.hpp"
#include "halfedge_mesh_concept.hpp"

namespace geomhair {

/// One T per element of kind Tag (detail::vertex_tag, face_tag or halfedge_tag).
template <class T, class Tag>
class mesh_element_data {
 public:
  using value_type = T;
  using handle = detail::mesh_index<Tag>;

  mesh_element_data() = default;
  explicit mesh_element_data(std::size_t n, const T& value = zero()) : values_(n, value) {}
  /// Sized for `mesh` (any model of the half-edge mesh concept).
  template <class Mesh, class = std::enable_if_t<is_halfedge_mesh_v<Mesh>>>
  explicit mesh_element_data(const Mesh& mesh, const T& value = zero()) : values_(count(mesh), value) {}

  /// The default value: zero for numbers and Eigen types (whose default constructor leaves
  /// them uninitialized), T{} otherwise.
  static T zero() {
    if constexpr (std::is_base_of_v<Eigen::EigenBase<T>, T>) return T::Zero();
    else return T{};
  }

  std::size_t size() const { return values_.size(); }
  bool empty() const { return values_.empty(); }
  T& operator[](std::size_t i) { return values_[i]; }
  const T& operator[](std::size_t i) const { return values_[i]; }
  T& operator[](handle h) { return values_[static_cast<std::size_t>(h.idx())]; }
  const T& operator[](handle h) const { return values_[static_cast<std::size_t>(h.idx())]; }
  void fill(const T& value) { std::fill(values_.begin(), values_.end(), value); }
  T* data() { return values_.data(); }
  const T* data() const { return values_.data(); }
  auto begin() { return values_.begin(); }
  auto end() { return values_.end(); }
  auto begin() const { return values_.begin(); }
  auto end() const { return values_.end(); }
  std::vector<T>& values() { return values_; }
  const std::vector<T>& values() const { return values_; }

  /// The number of elements of this kind in `mesh`.
  template <class Mesh>
  static std::size_t count(const Mesh& mesh) {
    using traits = halfedge_mesh_traits<Mesh>;
    if constexpr (std::is_same_v<Tag, detail::vertex_tag>) return traits::num_vertices(mesh);
    else if constexpr (std::is_same_v<Tag, detail::face_tag>) return traits::num_faces(mesh);
    else return traits::num_halfedges(mesh);
  }

  /// As Eigen: #n vector for arithmetic T, #n by k matrix for a fixed-size Eigen vector T.
  auto to_eigen() const {
    if constexpr (std::is_arithmetic_v<T>) {
      Eigen::Matrix<T, Eigen::Dynamic, 1> out(static_cast<Eigen::Index>(values_.size()));
      for (std::size_t i = 0; i < values_.size(); ++i) out[static_cast<Eigen::Index>(i)] = values_[i];
      return out;
    } else {
      static_assert(T::ColsAtCompileTime == 1 && T::RowsAtCompileTime > 0,
                    "to_eigen needs an arithmetic T or a fixed-size Eigen column vector T");
      Eigen::Matrix<typename T::Scalar, Eigen::Dynamic, Eigen::Dynamic> out(static_cast<Eigen::Index>(values_.size()),
                                                                            T::RowsAtCompileTime);
      for (std::size_t i = 0; i < values_.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = values_[i].transpose();
      return out;
    }
  }

  /// From an #n vector (arithmetic T) or an #n by k matrix (fixed-size Eigen vector T).
  template <class Derived>
  static mesh_element_data from_eigen(const Eigen::MatrixBase<Derived>& M) {
    mesh_element_data d(static_cast<std::size_t>(M.rows()));
    if constexpr (std::is_arithmetic_v<T>) {
      if (M.cols() != 1) throw error("from_eigen needs a column vector", "mesh data");
      for (Eigen::Index i = 0; i < M.rows(); ++i) d.values_[static_cast<std::size_t>(i)] = static_cast<T>(M(i, 0));
    } else {
      if (M.cols() != T::RowsAtCompileTime)
        throw error("from_eigen needs " + std::to_string(T::RowsAtCompileTime) + " columns", "mesh data");
      for (Eigen::Index i = 0; i < M.rows(); ++i)
        d.values_[static_cast<std::size_t>(i)] = M.row(i).transpose().template cast<typename T::Scalar>();
    }
    return d;
  }

 private:
  std::vector<T> values_;
};

template <class T>
using vertex_data = mesh_element_data<T, detail::vertex_tag>;
template <class T>
using face_data = mesh_element_data<T, detail::face_tag>;
template <class T>
using halfedge_data = mesh_element_data<T, detail::halfedge_tag>;

}  // namespace geomhair
