#pragma once
/// \file monge_jet.hpp
/// Local cubic (jet) fitting of a surface sampled by points, and its Monge form: principal
/// curvatures, principal directions and the cubic coefficients whose extreme terms are the
/// extremality coefficients e_max = dk_max/dt_max and e_min = dk_min/dt_min.
///
/// The fit is a weighted least-squares height function over the tangent plane of a given
/// (possibly inexact) normal:
///   w(u, v) = a0 + a1 u + a2 v + 1/2 (a3 u² + 2 a4 uv + a5 v²)
///                 + 1/6 (a6 u³ + 3 a7 u²v + 3 a8 uv² + a9 v³).
/// With `fit_linear_terms` the constant and linear terms are fitted too, and the result is then
/// changed to the Monge basis of the fitted surface at (0, 0, a0) (its own normal and principal
/// directions) by implicit differentiation, the way CGAL's `Monge_via_jet_fitting` does: the
/// curvature derivatives stay exact even when the given normal is off by a few degrees.
/// Without it the surface is forced through the centre with the given normal (7 unknowns).
///
/// Sign convention (the one of crest-line papers): curvatures are positive where the surface
/// bends away from its normal, so with outward normals a sphere of radius R has k = 1/R. In the
/// Monge basis (t_max, t_min, -normal) the surface is the height function
///   h(x, y) = 1/2 (k_max x² + k_min y²) + 1/6 (e_max x³ + 3 b1 x²y + 3 b2 xy² + e_min y³) + O(4).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Dense>

#include "../core/error.hpp"

namespace geomhair {

/// The second- and third-order differential quantities of a surface at a point.
struct monge_form {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  ///< the point of the fitted surface above the centre
  Eigen::Vector3d normal =
      Eigen::Vector3d::UnitZ();  ///< unit normal of the fitted surface, on the side of the given one
  Eigen::Vector3d t_max = Eigen::Vector3d::UnitX();  ///< unit direction of maximal curvature
  Eigen::Vector3d t_min =
      Eigen::Vector3d::UnitY();  ///< unit direction of minimal curvature; (t_max, t_min, normal) is direct
  double k_max = 0;              ///< maximal principal curvature (k_max >= k_min)
  double k_min = 0;              ///< minimal principal curvature
  double e_max = 0;              ///< dk_max/dt_max: the cubic form C(t_max, t_max, t_max)
  double b1 = 0;                 ///< C(t_max, t_max, t_min)
  double b2 = 0;                 ///< C(t_max, t_min, t_min)
  double e_min = 0;              ///< dk_min/dt_min: the cubic form C(t_min, t_min, t_min)
  /// Root mean square of the fit's height residuals, corrected for the fitted degrees of
  /// freedom (world units): an estimate of the noise of the points (plus what a cubic misses).
  double residual = 0;
  /// How strongly noise in the heights reaches the curvatures: a noise of standard deviation σ
  /// gives the fitted second derivatives a standard deviation of about σ · curvature_noise_gain
  /// (from the diagonal of the inverse normal matrix; 1/length² units).
  double curvature_noise_gain = 0;
  /// False when the neighbourhood could not support a cubic fit (too few or degenerate
  /// points); then the curvatures come from a quadratic fit when one was possible, the cubic
  /// terms are zero, and crest tracing ignores the point.
  bool reliable = false;
};

/// How points are weighted and which terms are fitted.
struct jet_fit_params {
  /// Fit the constant and linear terms and change to the Monge basis of the fitted surface
  /// (robust to inexact normals). Off: the surface goes through the centre with the given normal.
  bool fit_linear_terms = true;
  /// Gaussian weights exp(-d²/(2 s²)) with s = weight_scale times the root-mean-square distance
  /// of the points to the centre; 0 gives every point the same weight (plain least squares).
  double weight_scale = 1.0;
  /// The fit is rejected (unreliable) when the normal matrix's smallest pivot, relative to its
  /// largest, falls below this (points nearly on a line or a conic).
  double min_relative_pivot = 1e-9;
};

namespace detail {

/// Orthonormal (e1, e2) with (e1, e2, n) direct; a fixed function of n alone.
inline void tangent_basis(const Eigen::Vector3d& n, Eigen::Vector3d& e1, Eigen::Vector3d& e2) {
  const Eigen::Vector3d a = n.cwiseAbs();
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  if (a.x() <= a.y() && a.x() <= a.z()) axis.x() = 1;
  else if (a.y() <= a.z()) axis.y() = 1;
  else axis.z() = 1;
  e1 = (axis - axis.dot(n) * n).normalized();
  e2 = n.cross(e1);
}

/// Symmetric 2×2 [[a, b], [b, c]]: eigenvalues l0 >= l1 and the unit eigenvector (x, y) of l0.
inline void symmetric_eigen_2x2(double a, double b, double c, double& l0, double& l1, double& x, double& y) {
  const double mean = 0.5 * (a + c);
  const double half_diff = 0.5 * (a - c);
  const double radius = std::hypot(half_diff, b);
  l0 = mean + radius;
  l1 = mean - radius;
  if (radius == 0) {
    x = 1;
    y = 0;
    return;
  }
  // The eigenvector of l0 is the direction of angle θ/2 with (cos θ, sin θ) ∝ (half_diff, b);
  // the half-angle form stays accurate whatever the sign of half_diff.
  if (half_diff >= 0) {
    x = half_diff + radius;
    y = b;
  } else {
    x = b;
    y = radius - half_diff;
  }
  const double len = std::hypot(x, y);
  x /= len;
  y /= len;
}

/// Solves the Size×Size block of the normal equations starting at `first`; false when it is
/// not clearly positive definite. Writes the solution into coefficients[first..first+Size).
template <int Size>
bool solve_jet_block(const Eigen::Matrix<double, 10, 10>& A, const Eigen::Matrix<double, 10, 1>& b, int first,
                     double min_relative_pivot, double* coefficients, double* inverse_uu_vv = nullptr) {
  // Cholesky without pivoting: the normal matrix is positive semi-definite, and a pivot that
  // is tiny relative to the largest one means a degenerate neighbourhood.
  Eigen::Matrix<double, Size, Size> L = A.template block<Size, Size>(first, first);
  double largest = 0, smallest = std::numeric_limits<double>::infinity();
  for (int k = 0; k < Size; ++k) {
    double d = L(k, k);
    for (int m = 0; m < k; ++m) d -= L(k, m) * L(k, m);
    if (!(d > 0)) return false;
    largest = std::max(largest, d);
    smallest = std::min(smallest, d);
    const double lkk = std::sqrt(d);
    L(k, k) = lkk;
    const double inv = 1.0 / lkk;
    for (int r = k + 1; r < Size; ++r) {
      double x = L(r, k);
      for (int m = 0; m < k; ++m) x -= L(r, m) * L(k, m);
      L(r, k) = x * inv;
    }
  }
  if (!(smallest > min_relative_pivot * largest)) return false;
  double y[Size];
  for (int r = 0; r < Size; ++r) {
    double x = b[first + r];
    for (int m = 0; m < r; ++m) x -= L(r, m) * y[m];
    y[r] = x / L(r, r);
  }
  for (int r = Size - 1; r >= 0; --r) {
    double x = y[r];
    for (int m = r + 1; m < Size; ++m) x -= L(m, r) * coefficients[first + m];
    coefficients[first + r] = x / L(r, r);
    if (!std::isfinite(coefficients[first + r])) return false;
  }
  if (inverse_uu_vv) {
    // [A^-1]_kk = |L^-1 e_k|² for the coefficients of u²/2 and v²/2 (unknowns 3 and 5).
    for (int q = 0; q < 2; ++q) {
      const int k = (q == 0 ? 3 : 5) - first;
      double z[Size];
      double sum = 0;
      for (int r = 0; r < Size; ++r) {
        double x = r == k ? 1.0 : 0.0;
        for (int m = 0; m < r; ++m) x -= L(r, m) * z[m];
        z[r] = x / L(r, r);
        sum += z[r] * z[r];
      }
      inverse_uu_vv[q] = sum;
    }
  }
  return true;
}

/// The quantities of the jet `a` (derivative coefficients a0..a9 in the frame (e1, e2, n) at
/// `center`) in the Monge basis of the fitted surface at (0, 0, a0).
inline monge_form monge_from_jet(const double* a, bool cubic, const Eigen::Vector3d& center, const Eigen::Vector3d& e1,
                                 const Eigen::Vector3d& e2, const Eigen::Vector3d& n) {
  monge_form m;
  // Implicit surface F(u, v, w) = J(u, v) - w; its gradient at the origin of the Monge basis.
  const Eigen::Vector3d grad(a[1], a[2], -1.0);
  const double grad_norm = grad.norm();
  const Eigen::Vector3d N = -grad / grad_norm;  // fitted normal, on the +w side
  const Eigen::Vector3d T1 = Eigen::Vector3d(1.0, 0.0, a[1]).normalized();
  const Eigen::Vector3d T2 = N.cross(T1);
  // Height along N: g(x, y) with F(q + x T1 + y T2 + g N) = 0; g_ab = -G_ab / G_z, G_z = -|grad|.
  // F's second and third derivatives involve u and v only.
  auto hess = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
    return a[3] * p.x() * q.x() + a[4] * (p.x() * q.y() + p.y() * q.x()) + a[5] * p.y() * q.y();
  };
  const double g11 = hess(T1, T1) / grad_norm, g12 = hess(T1, T2) / grad_norm, g22 = hess(T2, T2) / grad_norm;
  // Curvature k = -g (positive where the surface bends away from N).
  double k0, k1, cx, cy;
  symmetric_eigen_2x2(-g11, -g12, -g22, k0, k1, cx, cy);
  const Eigen::Vector3d X = cx * T1 + cy * T2;  // t_max in the frame
  const Eigen::Vector3d Y = N.cross(X);         // t_min, (X, Y, N) direct
  m.k_max = k0;
  m.k_min = k1;
  if (cubic) {
    auto cube = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& r) {
      // Symmetric trilinear form of 1/6 (a6 u³ + 3 a7 u²v + 3 a8 uv² + a9 v³) * 6.
      const double pu = p.x(), pv = p.y(), qu = q.x(), qv = q.y(), ru = r.x(), rv = r.y();
      return a[6] * pu * qu * ru + a[7] * (pu * qu * rv + pu * qv * ru + pv * qu * ru) +
             a[8] * (pu * qv * rv + pv * qu * rv + pv * qv * ru) + a[9] * pv * qv * rv;
    };
    // Third derivatives of g at the origin (g_a = 0, g_12 = 0 in the principal basis):
    // g_abc = -(G_abc + G_az g_bc + G_bz g_ac + G_cz g_ab) / G_z.
    const double gx = -k0, gy = -k1;  // g_XX, g_YY
    const double Gxz = hess(X, N), Gyz = hess(Y, N);
    const double Gz = -grad_norm;
    const double gxxx = -(cube(X, X, X) + 3 * Gxz * gx) / Gz;
    const double gxxy = -(cube(X, X, Y) + Gyz * gx) / Gz;
    const double gxyy = -(cube(X, Y, Y) + Gxz * gy) / Gz;
    const double gyyy = -(cube(Y, Y, Y) + 3 * Gyz * gy) / Gz;
    m.e_max = -gxxx;
    m.b1 = -gxxy;
    m.b2 = -gxyy;
    m.e_min = -gyyy;
  }
  auto to_world = [&](const Eigen::Vector3d& p) { return Eigen::Vector3d(p.x() * e1 + p.y() * e2 + p.z() * n); };
  m.origin = center + a[0] * n;
  m.normal = to_world(N).normalized();
  m.t_max = to_world(X).normalized();
  m.t_min = m.normal.cross(m.t_max);
  return m;
}

}  // namespace detail

/// Fits the cubic jet to `count` points around `center` with the tangent plane of `normal`
/// (unit or not; it only has to point to the side the curvature signs refer to).
/// \param points  pointer to `count` points (the centre may be among them)
/// \return the Monge form; `reliable` is false when fewer than 10 (7 without linear terms)
///         points are given or they are degenerate. Never throws on degenerate input.
inline monge_form fit_monge_jet(const Eigen::Vector3d* points, std::size_t count, const Eigen::Vector3d& center,
                                const Eigen::Vector3d& normal, const jet_fit_params& params = {}) {
  monge_form result;
  const double normal_length = normal.norm();
  if (!(normal_length > 0) || !std::isfinite(normal_length) || !center.allFinite()) return result;
  const Eigen::Vector3d n = normal / normal_length;
  Eigen::Vector3d e1, e2;
  detail::tangent_basis(n, e1, e2);
  result.origin = center;
  result.normal = n;
  result.t_max = e1;
  result.t_min = e2;

  // Precondition: lengths in units of the rms distance, so the normal matrix is well scaled.
  double sum_d2 = 0;
  for (std::size_t j = 0; j < count; ++j) sum_d2 += (points[j] - center).squaredNorm();
  if (count == 0 || !(sum_d2 > 0) || !std::isfinite(sum_d2)) return result;
  const double scale = std::sqrt(sum_d2 / double(count));
  const double inv_scale = 1.0 / scale;
  const double inv_two_s2 = params.weight_scale > 0 ? 0.5 / (params.weight_scale * params.weight_scale) : 0.0;

  // Unknowns, in order: a0 a1 a2 (only with linear terms), a3..a9, for the basis functions
  // c_k u^p_k v^q_k below. The normal matrix holds only the 28 moments sum w u^i v^j
  // (i + j <= 6) and the right-hand side the 10 moments sum w h u^i v^j (i + j <= 3), so those
  // are all that is accumulated per point. Without linear terms only the trailing block is solved.
  static constexpr int p_exp[10] = {0, 1, 0, 2, 1, 0, 3, 2, 1, 0};
  static constexpr int q_exp[10] = {0, 0, 1, 0, 1, 2, 0, 1, 2, 3};
  static constexpr double factor[10] = {1.0, 1.0, 1.0, 0.5, 1.0, 0.5, 1.0 / 6.0, 0.5, 0.5, 1.0 / 6.0};
  double moment[7][7] = {};         // moment[i][j] = sum w u^i v^j, i + j <= 6
  double height_moment[4][4] = {};  // sum w h u^i v^j, i + j <= 3
  double height_squares = 0;        // sum w h²
  double weight_squares = 0;        // sum w²
  for (std::size_t j = 0; j < count; ++j) {
    const Eigen::Vector3d d = (points[j] - center) * inv_scale;
    const double u = d.dot(e1), v = d.dot(e2), h = d.dot(n);
    const double weight = inv_two_s2 > 0 ? std::exp(-d.squaredNorm() * inv_two_s2) : 1.0;
    double up[7], vp[7];
    up[0] = weight;
    vp[0] = 1.0;
    for (int k = 1; k < 7; ++k) {
      up[k] = up[k - 1] * u;
      vp[k] = vp[k - 1] * v;
    }
    for (int a = 0; a < 7; ++a)
      for (int c = 0; a + c < 7; ++c) moment[a][c] += up[a] * vp[c];
    for (int a = 0; a < 4; ++a)
      for (int c = 0; a + c < 4; ++c) height_moment[a][c] += h * up[a] * vp[c];
    height_squares += weight * h * h;
    weight_squares += weight * weight;
  }
  using Mat = Eigen::Matrix<double, 10, 10>;
  using Vec = Eigen::Matrix<double, 10, 1>;
  Mat A;
  Vec b;
  for (int r = 0; r < 10; ++r) {
    for (int c = 0; c < 10; ++c) A(r, c) = factor[r] * factor[c] * moment[p_exp[r] + p_exp[c]][q_exp[r] + q_exp[c]];
    b[r] = factor[r] * height_moment[p_exp[r]][q_exp[r]];
  }

  // Solve the cubic system, or fall back to the quadratic one (curvatures only).
  double coefficients[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  double inverse[2] = {0, 0};
  bool cubic = false, solved = false;
  const double pivot = params.min_relative_pivot;
  if (params.fit_linear_terms) {
    cubic = count >= 10 && detail::solve_jet_block<10>(A, b, 0, pivot, coefficients, inverse);
    solved = cubic || (count >= 6 && detail::solve_jet_block<6>(A, b, 0, pivot, coefficients, inverse));
  } else {
    cubic = count >= 7 && detail::solve_jet_block<7>(A, b, 3, pivot, coefficients, inverse);
    solved = cubic || (count >= 3 && detail::solve_jet_block<3>(A, b, 3, pivot, coefficients, inverse));
  }
  if (!solved) return result;
  // Residual sum of squares at the least-squares solution: sum w h² - x·b (scaled units).
  const int unknowns = (params.fit_linear_terms ? 10 : 7) - (cubic ? 0 : 4);
  double explained = 0;
  for (int i = 0; i < 10; ++i) explained += coefficients[i] * b[i];
  const double rss = std::max(0.0, height_squares - explained);
  const double total_weight = moment[0][0];
  const double dof = (double(count) - unknowns) * (total_weight / double(count));
  const double residual = dof > 0 ? std::sqrt(rss / dof) * scale : 0.0;
  // Weighted least squares: cov = σ² A^-1 (Σ w² φφᵀ) A^-1 ≈ σ² A^-1 · (Σ w² / Σ w); the second
  // derivatives are in units of 1/scale (heights in scale units), hence the 1/scale².
  const double gain =
      std::sqrt(0.5 * (inverse[0] + inverse[1]) * (weight_squares / total_weight)) * inv_scale * inv_scale;
  // Back to world units: the k-th derivative scales by scale^(1-k).
  coefficients[0] *= scale;
  for (int i = 3; i < 6; ++i) coefficients[i] *= inv_scale;
  for (int i = 6; i < 10; ++i) coefficients[i] *= inv_scale * inv_scale;
  result = detail::monge_from_jet(coefficients, cubic, center, e1, e2, n);
  result.reliable = cubic;
  result.residual = residual;
  result.curvature_noise_gain = std::isfinite(gain) ? gain : 0.0;
  return result;
}

/// The same for points given as rows of a matrix.
/// \param P  #P by 3 point positions
inline monge_form fit_monge_jet(const Eigen::MatrixXd& P, const Eigen::Vector3d& center, const Eigen::Vector3d& normal,
                                const jet_fit_params& params = {}) {
  if (P.cols() != 3) throw error("points must be #P by 3", "fit_monge_jet");
  std::vector<Eigen::Vector3d> points(static_cast<std::size_t>(P.rows()));
  for (Eigen::Index i = 0; i < P.rows(); ++i) points[std::size_t(i)] = P.row(i).transpose();
  return fit_monge_jet(points.data(), points.size(), center, normal, params);
}

}  // namespace geomhair
