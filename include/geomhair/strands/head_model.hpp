#pragma once
/// \file head_model.hpp
/// The head and scalp procedural hair grows on, as `generate_hairstyle` sees them: either the
/// built-in `head_proxy` with its `ellipsoid_scalp`, or a user's meshes: a head mesh to collide
/// with (closed, or an open scalp) and a scalp mesh with per-vertex UVs where roots grow.
///
/// A head model answers, for any point, the (approximate) signed distance to the head surface,
/// the outward normal there and the closest surface point; it pushes points out of the head and
/// pulls them back onto a layer over it. Its `head_frame` gives the directions hair is combed
/// along: right, up (gravity is -up) and front, and the cranium's centre and half-extents, which
/// place the parting, the fringe and the tie of a ponytail or bun the same way on any head.
///
/// Mesh heads: distances come from an `aabb_tree`; inside/outside from the angle-weighted
/// pseudo-normal of the closest feature (face, edge or vertex), which is exact for closed
/// meshes. On an open mesh (a scalp patch, a head open at the neck) a point whose closest
/// feature is on the rim counts as inside only when it is clearly behind the surface (more
/// than 60 degrees from the tangent plane), so hair hanging past the rim is free while hair
/// under the scalp is pushed out along the outward normal. Faces are reoriented outwards when
/// the mesh is wound the other way (closed meshes by their signed volume, open ones by the
/// area-weighted normals against the frame's centre).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "../core/error.hpp"
#include "../mesh/aabb_tree.hpp"
#include "head_proxy.hpp"
#include "scalp.hpp"
#include "strand_frames.hpp"

namespace geomhair {

/// The directions hair is combed along and the cranium's placement (see the file comment).
/// right, up and front are orthonormal with right = up x front.
struct head_frame {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d radii = Eigen::Vector3d(0.076, 0.095, 0.1);  ///< half-extents along right, up, front
  Eigen::Vector3d right = Eigen::Vector3d::UnitX(), up = Eigen::Vector3d::UnitY(), front = Eigen::Vector3d::UnitZ();

  /// p in frame coordinates (right, up, front) relative to the centre.
  Eigen::Vector3d to_local(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - center;
    return Eigen::Vector3d(d.dot(right), d.dot(up), d.dot(front));
  }
  /// A direction given in frame coordinates, in world coordinates.
  Eigen::Vector3d to_world(const Eigen::Vector3d& l) const { return l.x() * right + l.y() * up + l.z() * front; }
};

/// The unit vector of an axis name: "x", "y", "z", optionally signed ("+x", "-y").
inline Eigen::Vector3d axis_direction(const std::string& name) {
  const bool negative = !name.empty() && name[0] == '-';
  const std::string a = !name.empty() && (name[0] == '-' || name[0] == '+') ? name.substr(1) : name;
  Eigen::Vector3d d;
  if (a == "x") d = Eigen::Vector3d::UnitX();
  else if (a == "y") d = Eigen::Vector3d::UnitY();
  else if (a == "z") d = Eigen::Vector3d::UnitZ();
  else throw error("unknown axis '" + name + "' (known: x, y, z, -x, -y, -z)");
  return negative ? Eigen::Vector3d(-d) : d;
}

/// The axes of a head whose up and front (the way the face looks) are the given axis names;
/// an empty `front` is +z for y up (the frame of FLAME, Neural Haircut and HAAR), -y for z up
/// (the same head after `convert --up z`) and +z for x up.
inline head_frame head_frame_axes(const std::string& up, const std::string& front = "") {
  head_frame f;
  f.up = axis_direction(up);
  f.front = !front.empty()             ? axis_direction(front)
            : std::abs(f.up.z()) > 0.5 ? Eigen::Vector3d(-Eigen::Vector3d::UnitY())
                                       : Eigen::Vector3d::UnitZ();
  if (std::abs(f.up.dot(f.front)) > 1e-12) throw error("the up and front axes must differ");
  f.right = f.up.cross(f.front);
  return f;
}
inline head_frame head_frame_axes(char up_axis) { return head_frame_axes(std::string(1, up_axis)); }

/// What a head model knows about a point.
struct head_probe {
  double signed_distance = 0;                         ///< negative inside
  Eigen::Vector3d normal = Eigen::Vector3d::UnitY();  ///< outward unit normal at the closest point
  Eigen::Vector3d closest = Eigen::Vector3d::Zero();  ///< closest surface point
};

/// The head hair collides with (see the file comment). Immutable; queries are thread-safe.
class head_model {
 public:
  virtual ~head_model() = default;
  virtual head_probe probe(const Eigen::Vector3d& p) const = 0;
  /// True when p is inside the head grown by `margin`.
  virtual bool inside(const Eigen::Vector3d& p, double margin) const { return probe(p).signed_distance < margin; }
  /// p moved out of the head grown by `margin` (unchanged when outside).
  virtual Eigen::Vector3d push_outside(Eigen::Vector3d p, double margin) const {
    for (int it = 0; it < 6; ++it) {
      const head_probe h = probe(p);
      if (h.signed_distance >= margin) break;
      p = h.closest + h.normal * (margin * (1 + 1e-6) + 1e-12);
    }
    return p;
  }
  /// p pulled back onto the layer `layer` over the head when it is farther out.
  virtual Eigen::Vector3d onto_layer(const Eigen::Vector3d& p, double layer) const {
    const head_probe h = probe(p);
    if (!(h.signed_distance > layer)) return p;
    return h.closest + (p - h.closest) * (layer / h.signed_distance);
  }
  /// The surface point in the direction `local_direction` (frame coordinates, on the unit
  /// sphere scaled by the radii) from the centre.
  virtual Eigen::Vector3d surface_point(const Eigen::Vector3d& local_direction) const {
    return probe(frame_.center + frame_.to_world(frame_.radii.cwiseProduct(local_direction))).closest;
  }
  const head_frame& frame() const { return frame_; }

 protected:
  head_frame frame_;
};

/// The built-in `head_proxy` as a head model (its analytic ellipsoid and neck; Y-up, facing +z).
class proxy_head_model : public head_model {
 public:
  explicit proxy_head_model(const head_proxy& head) : head_(head) {
    frame_.center = head.center;
    frame_.radii = head.radii;
  }
  head_probe probe(const Eigen::Vector3d& p) const override {
    head_probe h;
    h.signed_distance = head_.signed_distance(p);
    h.normal = head_.ellipsoid_normal(p);
    h.closest = p - h.signed_distance * h.normal;
    return h;
  }
  bool inside(const Eigen::Vector3d& p, double margin) const override { return head_.inside(p, margin); }
  Eigen::Vector3d push_outside(Eigen::Vector3d p, double margin) const override {
    // Repeated for the rare case where leaving the neck re-enters the cranium.
    for (int it = 0; it < 4 && head_.inside(p, margin); ++it) p = head_.push_outside(p, margin);
    return p;
  }
  Eigen::Vector3d onto_layer(const Eigen::Vector3d& p, double layer) const override {
    if (!(head_.ellipsoid_level(p) > 1)) return p;
    const Eigen::Vector3d grown = head_.radii + Eigen::Vector3d::Constant(layer * 1.01);
    const double l = (p - head_.center).cwiseQuotient(grown).norm();
    return l > 1 ? Eigen::Vector3d(head_.center + (p - head_.center) / l) : p;
  }
  Eigen::Vector3d surface_point(const Eigen::Vector3d& local_direction) const override {
    return head_.center + head_.radii.cwiseProduct(local_direction);
  }
  const head_proxy& head() const { return head_; }

 private:
  head_proxy head_;
};

namespace detail {

inline std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (std::uint64_t(std::uint32_t(a)) << 32) | std::uint32_t(b);
}

inline void check_mesh(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const char* where) {
  if (V.rows() == 0 || F.rows() == 0 || V.cols() != 3 || F.cols() != 3) throw error("the mesh is empty", where);
  if (!V.allFinite()) throw error("the mesh has non-finite vertices", where);
  if (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()) throw error("face index out of range", where);
}

// F with every face flipped when the mesh as a whole is wound inwards (see the file comment).
inline Eigen::MatrixXi outward_faces(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, bool closed,
                                     const Eigen::Vector3d& center) {
  double s = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)).transpose(), b = V.row(F(f, 1)).transpose(),
                          c = V.row(F(f, 2)).transpose();
    const Eigen::Vector3d n = (b - a).cross(c - a);
    s += closed ? a.dot(b.cross(c)) : n.dot((a + b + c) / 3 - center);
  }
  if (s >= 0) return F;
  Eigen::MatrixXi G = F;
  G.col(1) = F.col(2);
  G.col(2) = F.col(1);
  return G;
}

}  // namespace detail

/// The frame of a head given as a mesh: axes from the up axis (`head_frame_axes`), the centre and
/// half-extents from `scalp_vertices` (the region hair grows on: its box sets the width and
/// depth, its top the crown; the cranium is taken as tall as it is half wide and deep on average).
inline head_frame mesh_head_frame(const Eigen::MatrixXd& scalp_vertices, const head_frame& axes) {
  head_frame f = axes;
  if (scalp_vertices.rows() == 0) throw error("the scalp mesh is empty", "mesh_head_frame");
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (Eigen::Index i = 0; i < scalp_vertices.rows(); ++i) {
    const Eigen::Vector3d p = scalp_vertices.row(i).transpose();
    const Eigen::Vector3d l(p.dot(f.right), p.dot(f.up), p.dot(f.front));
    lo = lo.cwiseMin(l);
    hi = hi.cwiseMax(l);
  }
  const Eigen::Vector3d half = 0.5 * (hi - lo);
  if (!(half.x() > 0 && half.z() > 0)) throw error("the scalp mesh is flat", "mesh_head_frame");
  f.radii = Eigen::Vector3d(half.x(), 0.5 * (half.x() + half.z()), half.z());
  const Eigen::Vector3d c(0.5 * (lo.x() + hi.x()), hi.y() - f.radii.y(), 0.5 * (lo.z() + hi.z()));
  f.center = Eigen::Vector3d::Zero();
  f.center = f.to_world(c);  // (frame coordinates about the world origin, turned back)
  return f;
}
inline head_frame mesh_head_frame(const Eigen::MatrixXd& scalp_vertices, char up_axis) {
  return mesh_head_frame(scalp_vertices, head_frame_axes(up_axis));
}

/// A triangle mesh as a head model (see the file comment).
class mesh_head_model : public head_model {
 public:
  /// \param V  #V by 3 vertex positions (finite), in the units hair is grown in
  /// \param F  #F by 3 triangles (either winding; reoriented outwards)
  /// \param frame  the head's frame (`mesh_head_frame`)
  mesh_head_model(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const head_frame& frame) {
    using namespace detail;
    check_mesh(V, F, "mesh_head_model");
    frame_ = frame;
    std::unordered_map<std::uint64_t, int> uses;
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      for (int k = 0; k < 3; ++k) ++uses[edge_key(F(f, k), F(f, (k + 1) % 3))];
    closed_ = true;
    for (const auto& [key, n] : uses) closed_ = closed_ && n == 2;
    F_ = outward_faces(V, F, closed_, frame.center);
    tree_ = std::make_shared<aabb_tree>(V, F_);
    face_n_.resize(F_.rows(), 3);
    vertex_n_ = Eigen::MatrixXd::Zero(V.rows(), 3);
    rim_vertex_.assign(std::size_t(V.rows()), 0);
    for (Eigen::Index f = 0; f < F_.rows(); ++f) {
      const Eigen::Vector3d p[3] = {V.row(F_(f, 0)).transpose(), V.row(F_(f, 1)).transpose(),
                                    V.row(F_(f, 2)).transpose()};
      Eigen::Vector3d n = (p[1] - p[0]).cross(p[2] - p[0]);
      n = n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::Zero();
      face_n_.row(f) = n.transpose();
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d a = p[(k + 1) % 3] - p[k], b = p[(k + 2) % 3] - p[k];
        vertex_n_.row(F_(f, k)) += std::atan2(a.cross(b).norm(), a.dot(b)) * n.transpose();
        const std::uint64_t key = edge_key(F_(f, k), F_(f, (k + 1) % 3));
        edge_n_.try_emplace(key, Eigen::Vector3d::Zero()).first->second += n;
        if (uses[key] == 1) rim_vertex_[std::size_t(F_(f, k))] = rim_vertex_[std::size_t(F_(f, (k + 1) % 3))] = 1;
      }
    }
    rim_edge_.clear();
    for (const auto& [key, n] : uses)
      if (n == 1) rim_edge_.push_back(key);
    std::sort(rim_edge_.begin(), rim_edge_.end());
  }

  head_probe probe(const Eigen::Vector3d& p) const override {
    using namespace detail;
    const closest_point_result hit = tree_->closest_point(p);
    head_probe h;
    h.closest = hit.point;
    const Eigen::Vector3d w = hit.barycentric;
    const double eps = 1e-9;
    const int zeros = int(w[0] < eps) + int(w[1] < eps) + int(w[2] < eps);
    Eigen::Vector3d n;
    bool rim = false;
    if (zeros >= 2) {
      int k = 0;
      w.maxCoeff(&k);
      const int v = F_(hit.face, k);
      n = vertex_n_.row(v).transpose();
      rim = rim_vertex_[std::size_t(v)] != 0;
    } else if (zeros == 1) {
      const int k = w[0] < eps ? 0 : w[1] < eps ? 1 : 2;
      const std::uint64_t key = edge_key(F_(hit.face, (k + 1) % 3), F_(hit.face, (k + 2) % 3));
      n = edge_n_.at(key);
      rim = std::binary_search(rim_edge_.begin(), rim_edge_.end(), key);
    } else {
      n = face_n_.row(hit.face).transpose();
    }
    n = n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d(face_n_.row(hit.face).transpose());
    const Eigen::Vector3d d = p - hit.point;
    const double dist = d.norm();
    const bool in = rim ? d.dot(n) < -0.5 * dist : d.dot(n) < 0;
    h.signed_distance = in ? -dist : dist;
    // The direction to the point (continuous outside) where it is clearly off the surface;
    // the pseudo-normal on it.
    const bool off = dist > 1e-9 * frame_.radii.maxCoeff();
    h.normal = in ? (off ? Eigen::Vector3d(-d / dist) : n) : (off && !rim ? Eigen::Vector3d(d / dist) : n);
    return h;
  }
  bool closed() const { return closed_; }
  const Eigen::MatrixXi& faces() const { return F_; }

 private:
  std::shared_ptr<aabb_tree> tree_;
  Eigen::MatrixXi F_;
  Eigen::MatrixXd face_n_, vertex_n_;
  std::unordered_map<std::uint64_t, Eigen::Vector3d> edge_n_;
  std::vector<std::uint64_t> rim_edge_;
  std::vector<unsigned char> rim_vertex_;
  bool closed_ = true;
};

/// Where roots grow, as `generate_hairstyle` sees it: (u, v) in [0, 1]^2, equal-area on the
/// head, mapped to points with frames and to the texture UV a hair map uses.
class scalp_model {
 public:
  virtual ~scalp_model() = default;
  virtual scalp_point at(double u, double v) const = 0;
  /// The texture UV of (u, v) (what `strand_set::root_uv` and hair maps hold).
  virtual Eigen::Vector2d texture_uv(double u, double v) const = 0;
  virtual double area() const = 0;
  /// True when the fringe of the bangs style is placed by (u, v) (the ellipsoid's map, whose v
  /// starts at the forehead) rather than by the head frame.
  virtual bool fringe_by_uv() const { return false; }
  root_frame frame(double u, double v) const {
    const scalp_point s = at(u, v);
    return make_root_frame(s.position, s.normal, s.u_direction);
  }
};

/// The `ellipsoid_scalp` as a scalp model ((u, v) is its texture UV).
class ellipsoid_scalp_model : public scalp_model {
 public:
  explicit ellipsoid_scalp_model(const ellipsoid_scalp& scalp) : scalp_(scalp) {}
  scalp_point at(double u, double v) const override { return scalp_.at(u, v); }
  Eigen::Vector2d texture_uv(double u, double v) const override { return Eigen::Vector2d(u, v); }
  double area() const override { return scalp_.area(); }
  bool fringe_by_uv() const override { return true; }

 private:
  const ellipsoid_scalp& scalp_;
};

/// A scalp mesh with per-vertex UVs as a scalp model. Its (u, v) is made equal-area the way
/// `ellipsoid_scalp` does it: a table of the area each UV texel covers on the mesh (0 where no
/// triangle's UV image covers the texel centre), inverted by rows, then along each row; so
/// roots are uniform on the mesh and never where the UV map is empty. Root normals are the
/// (outward) face normals, tangents the faces' +u directions, as in `make_hair_map`.
class mesh_scalp_model : public scalp_model {
 public:
  /// \param V  #V by 3 positions; \param F  #F by 3 triangles (either winding)
  /// \param UV  #V by 2 texture coordinates (the part in [0, 1]^2 is used)
  /// \param center  a point inside the head (to orient open scalps outwards)
  mesh_scalp_model(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixXd& UV,
                   const Eigen::Vector3d& center, int table_size = 256)
      : V_(V), UV_(UV), n_(table_size) {
    detail::check_mesh(V, F, "mesh_scalp_model");
    if (UV.rows() != V.rows() || UV.cols() != 2 || !UV.allFinite())
      throw error("the scalp mesh needs finite UVs per vertex", "mesh_scalp_model");
    if (table_size < 8 || table_size > 4096) throw error("invalid table size", "mesh_scalp_model");
    F_ = detail::outward_faces(V, F, false, center);
    const int n = n_;
    cells_.assign(std::size_t(n) * std::size_t(n), {});
    face_density_.assign(std::size_t(F_.rows()), 0.0);
    for (Eigen::Index f = 0; f < F_.rows(); ++f) {
      const Eigen::Vector2d q0 = UV_.row(F_(f, 0)).transpose(), q1 = UV_.row(F_(f, 1)).transpose(),
                            q2 = UV_.row(F_(f, 2)).transpose();
      const double uv_area = 0.5 * std::abs((q1 - q0).x() * (q2 - q0).y() - (q2 - q0).x() * (q1 - q0).y());
      const Eigen::Vector3d p0 = V_.row(F_(f, 0)).transpose();
      const double area = 0.5 * (Eigen::Vector3d(V_.row(F_(f, 1)).transpose()) - p0)
                                    .cross(Eigen::Vector3d(V_.row(F_(f, 2)).transpose()) - p0)
                                    .norm();
      if (!(uv_area > 1e-300) || !(area > 0)) continue;
      face_density_[std::size_t(f)] = area / uv_area;
      const double umin = std::min({q0.x(), q1.x(), q2.x()}), umax = std::max({q0.x(), q1.x(), q2.x()});
      const double vmin = std::min({q0.y(), q1.y(), q2.y()}), vmax = std::max({q0.y(), q1.y(), q2.y()});
      if (umax < 0 || vmax < 0 || umin > 1 || vmin > 1) continue;
      const int c0 = std::clamp(int(std::floor(umin * n)), 0, n - 1),
                c1 = std::clamp(int(std::floor(umax * n)), 0, n - 1);
      const int r0 = std::clamp(int(std::floor(vmin * n)), 0, n - 1),
                r1 = std::clamp(int(std::floor(vmax * n)), 0, n - 1);
      for (int r = r0; r <= r1; ++r)
        for (int c = c0; c <= c1; ++c) cells_[std::size_t(r) * std::size_t(n) + std::size_t(c)].push_back(int(f));
    }
    // Texel densities (area per UV area at the texel centre) and their cumulative tables.
    row_cdf_.assign(std::size_t(n) + 1, 0.0);
    col_cdf_.assign(std::size_t(n) * (std::size_t(n) + 1), 0.0);
    for (int j = 0; j < n; ++j) {
      double row = 0;
      double* c = &col_cdf_[std::size_t(j) * (std::size_t(n) + 1)];
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector2d uv((i + 0.5) / n, (j + 0.5) / n);
        double w[3];
        const int f = locate(uv, w);
        if (f >= 0 && std::min({w[0], w[1], w[2]}) >= -1e-12) row += face_density_[std::size_t(f)];
        c[i + 1] = row;
      }
      for (int i = 0; i <= n; ++i) c[i] = row > 0 ? c[i] / row : double(i) / n;
      row_cdf_[std::size_t(j) + 1] = row_cdf_[std::size_t(j)] + row;
    }
    if (!(row_cdf_.back() > 0)) throw error("no scalp triangle's UVs cover a texel of [0, 1]^2", "mesh_scalp_model");
    area_ = row_cdf_.back() / (double(n) * double(n));
    for (double& x : row_cdf_) x /= row_cdf_.back();
  }

  scalp_point at(double u, double v) const override {
    const Eigen::Vector2d uv = texture_uv(u, v);
    double w[3];
    int f = locate(uv, w);
    if (f < 0) throw error("internal: no scalp triangle near a sampled UV", "mesh_scalp_model");
    // Clamp to the triangle (texels only partly covered by it).
    for (double& x : w) x = std::max(0.0, x);
    const double s = w[0] + w[1] + w[2];
    scalp_point p;
    const Eigen::Vector3d p0 = V_.row(F_(f, 0)).transpose(), p1 = V_.row(F_(f, 1)).transpose(),
                          p2 = V_.row(F_(f, 2)).transpose();
    p.position = (w[0] * p0 + w[1] * p1 + w[2] * p2) / s;
    p.normal = (p1 - p0).cross(p2 - p0).normalized();
    const Eigen::Vector2d q0 = UV_.row(F_(f, 0)).transpose(), q1 = UV_.row(F_(f, 1)).transpose(),
                          q2 = UV_.row(F_(f, 2)).transpose();
    const double du1 = q1.x() - q0.x(), dv1 = q1.y() - q0.y(), du2 = q2.x() - q0.x(), dv2 = q2.y() - q0.y();
    const double det = du1 * dv2 - du2 * dv1;
    Eigen::Vector3d dpdu = ((p1 - p0) * dv2 - (p2 - p0) * dv1) / det;
    dpdu -= dpdu.dot(p.normal) * p.normal;
    p.u_direction = dpdu.norm() > 0 ? Eigen::Vector3d(dpdu.normalized()) : Eigen::Vector3d(p1 - p0).normalized();
    return p;
  }
  Eigen::Vector2d texture_uv(double u, double v) const override {
    const int n = n_;
    const double b = invert(row_cdf_.data(), n, std::clamp(v, 0.0, 1.0));
    // No blending between rows (a neighbouring row may be empty): the row b falls in.
    const int j = std::clamp(int(std::floor(b * n)), 0, n - 1);
    const double a = invert(&col_cdf_[std::size_t(j) * (std::size_t(n) + 1)], n, std::clamp(u, 0.0, 1.0));
    return Eigen::Vector2d(a, b);
  }
  double area() const override { return area_; }
  const Eigen::MatrixXi& faces() const { return F_; }

 private:
  static double invert(const double* cdf, int n, double y) {
    const double* hit = std::upper_bound(cdf, cdf + n + 1, y);
    const int k = std::clamp(int(hit - cdf) - 1, 0, n - 1);
    const double span = cdf[k + 1] - cdf[k];
    const double t = span > 0 ? (y - cdf[k]) / span : 0.0;
    return (k + std::clamp(t, 0.0, 1.0)) / n;
  }
  // The triangle whose UV image contains uv best (largest smallest barycentric weight) among
  // those of its cell and, when the cell is empty, of the cells around it; -1 when none is near.
  int locate(const Eigen::Vector2d& uv, double* best_w) const {
    const int n = n_;
    const int ci = std::clamp(int(std::floor(uv.x() * n)), 0, n - 1),
              ri = std::clamp(int(std::floor(uv.y() * n)), 0, n - 1);
    int best = -1;
    double best_min = -1e300;
    for (int ring = 0; ring <= 2 && best < 0; ++ring)
      for (int r = std::max(0, ri - ring); r <= std::min(n - 1, ri + ring); ++r)
        for (int c = std::max(0, ci - ring); c <= std::min(n - 1, ci + ring); ++c)
          for (int f : cells_[std::size_t(r) * std::size_t(n) + std::size_t(c)]) {
            const Eigen::Vector2d q0 = UV_.row(F_(f, 0)).transpose(), q1 = UV_.row(F_(f, 1)).transpose(),
                                  q2 = UV_.row(F_(f, 2)).transpose();
            const double du1 = q1.x() - q0.x(), dv1 = q1.y() - q0.y(), du2 = q2.x() - q0.x(), dv2 = q2.y() - q0.y();
            const double det = du1 * dv2 - du2 * dv1;
            const double w1 = ((uv.x() - q0.x()) * dv2 - du2 * (uv.y() - q0.y())) / det;
            const double w2 = (du1 * (uv.y() - q0.y()) - (uv.x() - q0.x()) * dv1) / det;
            const double w0 = 1 - w1 - w2;
            const double m = std::min({w0, w1, w2});
            if (m > best_min || (m == best_min && f < best)) {
              best_min = m;
              best = f;
              best_w[0] = w0;
              best_w[1] = w1;
              best_w[2] = w2;
            }
          }
    return best;
  }

  Eigen::MatrixXd V_, UV_;
  Eigen::MatrixXi F_;
  int n_;
  double area_ = 0;
  std::vector<std::vector<int>> cells_;
  std::vector<double> face_density_;
  std::vector<double> row_cdf_, col_cdf_;
};

}  // namespace geomhair
