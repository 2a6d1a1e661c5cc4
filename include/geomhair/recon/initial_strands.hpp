#pragma once
/// \file initial_strands.hpp
/// A starting point for the optimisation: strands traced from each root along the orientation
/// guides, encoded by the codec into the finest level of the latent pyramid.
///
/// A strand leaves its root along the scalp normal until it meets the scan (sphere tracing; on a
/// closed hair shell, whose inner side lies on the scalp, it goes on to the outer side when that
/// is met within `layer` further on), then walks over the scan: each step goes `step` along the nearest guide direction
/// (signed to continue the previous step; the first one downwards, or away from the scalp's centre when the guide is
/// level), and is projected back onto the surface. The walk ends at `max_length`, where no guide lies within
/// `guide_radius` (the guides stop, so does the hair), or where the walk turns back upwards after having gone down (it
/// went round a tip). Without guides the strands are left at the codec's mean. The traced polyline is resampled to the
/// codec's L points, expressed in the root frame and encoded.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "../core/progress.hpp"
#include "../core/stopwatch.hpp"
#include "distance_field.hpp"
#include "mesh_distance_field.hpp"
#include "orientation_loss.hpp"
#include "strand_codec.hpp"
#include "strand_optimizer.hpp"

namespace geomhair {

/// Settings of the trace (lengths are fractions of the scan's bounding-box diagonal).
struct initial_strand_params {
  double step = 0.004;         ///< walk step
  double max_length = 0.7;     ///< longest strand
  double guide_radius = 0.03;  ///< stop where the nearest guide is farther than this
  double turn_back = 0.6;      ///< stop where the smoothed walk direction rises this much (dot with up)
  double ray_max = 0.15;       ///< the scan must be met within this distance along the root normal
  double layer = 0.08;         ///< a second meeting this soon after the first is the hair's outer side
  double smoothing = 0.95;     ///< of the walk direction that the turn-back test looks at
  /// The 3D guides are signed root to tip (the UV flow of hair cards): where the nearest guide
  /// is one of them, the walk goes its way, and the turn-back test is off (the flow knows where
  /// the tip is).
  bool directed_3d = false;
};

/// What the fields and the scan are (non-owning).
struct initial_strand_context {
  const distance_field* distance = nullptr;
  const orientation_field* field_3d = nullptr;
  const orientation_field* field_2d = nullptr;
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  double diagonal = 1;
};

struct initial_strand_report {
  std::size_t traced = 0;  ///< strands that reached the scan and walked on it
  double mean_length = 0;  ///< of the traced strands (scan units)
  double encode_rms = 0;   ///< rms point distance between traced strands and their encoding
  double seconds = 0;
};

namespace detail {

// The direction of the nearest guide of either field (the nearer one wins), with its distance.
inline bool nearest_guide(const initial_strand_context& c, const Eigen::Vector3d& p, Eigen::Vector3d& dir, double& dist,
                          bool* from_3d = nullptr) {
  bool found = false;
  dist = 1e300;
  for (const orientation_field* f : {c.field_3d, c.field_2d}) {
    if (!f || f->empty()) continue;
    double d2 = 0;
    const Eigen::Vector3d d = f->nearest(p, &d2);
    if (d2 < dist * dist) {
      dist = std::sqrt(d2);
      dir = d;
      found = true;
      if (from_3d) *from_3d = f == c.field_3d;
    }
  }
  return found;
}

// The distance to the scan at q and its gradient. On the exact mesh field the tree search is
// bounded by the distance to the walk's previous closest point `near` (a point of the surface:
// the bound is safe and the answer the same, as in mesh_distance_field's batches).
inline double walk_distance(const distance_field& field, const mesh_distance_field* mesh, const Eigen::Vector3d& q,
                            Eigen::Vector3d& gradient, Eigen::Vector3d& near, bool& have_near) {
  if (!mesh) return field.distance(q, &gradient);
  closest_point_result hit;
  if (have_near) hit = mesh->tree().closest_point(q, (q - near).squaredNorm() * (1 + 1e-9) + 1e-300);
  if (hit.face < 0) hit = mesh->tree().closest_point(q);
  const double d = hit.distance();
  gradient = d > 0 && std::isfinite(d) ? Eigen::Vector3d((q - hit.point) / d) : Eigen::Vector3d::Zero();
  near = hit.point;
  have_near = hit.face >= 0;
  return d;
}

inline std::vector<Eigen::Vector3d> resample(const std::vector<Eigen::Vector3d>& line, int L) {
  std::vector<double> arc(line.size(), 0.0);
  for (std::size_t i = 1; i < line.size(); ++i) arc[i] = arc[i - 1] + (line[i] - line[i - 1]).norm();
  std::vector<Eigen::Vector3d> out(std::size_t(L), line.front());
  if (line.size() < 2 || !(arc.back() > 0)) return out;
  std::size_t j = 0;
  for (int k = 0; k < L; ++k) {
    const double s = arc.back() * k / (L - 1);
    while (j + 2 < line.size() && arc[j + 1] < s) ++j;
    const double span = arc[j + 1] - arc[j];
    const double t = span > 0 ? std::clamp((s - arc[j]) / span, 0.0, 1.0) : 0.0;
    out[std::size_t(k)] = (1 - t) * line[j] + t * line[j + 1];
  }
  return out;
}

}  // namespace detail

/// Traces one strand from a root (see the file comment); empty when it never meets the scan.
inline std::vector<Eigen::Vector3d> trace_initial_strand(const initial_strand_context& c, const Eigen::Vector3d& root,
                                                         const Eigen::Vector3d& normal,
                                                         const Eigen::Vector3d& scalp_centre,
                                                         const initial_strand_params& p) {
  std::vector<Eigen::Vector3d> line;
  const double D = c.diagonal, step = p.step * D;
  ray_hit hit = sphere_trace(*c.distance, root, normal, 0.0, p.ray_max * D, 0.05 * step);
  if (!hit.hit) return line;
  const ray_hit outer = sphere_trace_next(*c.distance, root, normal, hit.t, hit.t + p.layer * D, 0.05 * step);
  if (outer.hit) hit = outer;
  line.push_back(root);
  const int rise = std::max(1, int(hit.t / step));
  for (int i = 1; i <= rise; ++i) line.push_back(root + normal * (hit.t * i / rise));
  Eigen::Vector3d x = line.back(), previous = Eigen::Vector3d::Zero(), smooth = Eigen::Vector3d::Zero();
  double length = hit.t;
  bool went_down = false;
  const Eigen::Vector3d up = c.up.normalized();
  const auto* mesh = dynamic_cast<const mesh_distance_field*>(c.distance);
  Eigen::Vector3d near = Eigen::Vector3d::Zero();
  bool have_near = false;
  while (length < p.max_length * D) {
    Eigen::Vector3d beta = Eigen::Vector3d::Zero();
    double dist = 0;
    bool from_3d = false;
    if (!detail::nearest_guide(c, x, beta, dist, &from_3d) || dist > p.guide_radius * D) break;
    const bool directed = p.directed_3d && from_3d;
    double sign;
    if (directed) {
      sign = 1;
    } else if (previous.squaredNorm() > 0) {
      sign = beta.dot(previous) >= 0 ? 1.0 : -1.0;
    } else if (std::abs(beta.dot(up)) > 0.3) {
      sign = beta.dot(up) <= 0 ? 1.0 : -1.0;
    } else {
      sign = beta.dot(x - scalp_centre) >= 0 ? 1.0 : -1.0;
    }
    Eigen::Vector3d next = x + sign * step * beta;
    // Back onto the surface: one step along the distance gradient.
    Eigen::Vector3d g;
    const double d = detail::walk_distance(*c.distance, mesh, next, g, near, have_near);
    next -= d * g;
    const Eigen::Vector3d moved = next - x;
    const double m = moved.norm();
    if (!(m > 0.05 * step)) break;
    previous = moved / m;
    smooth = p.smoothing * smooth + (1 - p.smoothing) * previous;
    if (smooth.dot(up) < -0.3 * smooth.norm()) went_down = true;
    if (!directed && went_down && smooth.dot(up) > p.turn_back * smooth.norm()) break;
    line.push_back(next);
    length += m;
    x = next;
  }
  return line;
}

/// Traces every root, encodes the strands and sets the optimiser's finest latent level to
/// them (see the file comment). Roots whose trace fails keep the codec's encoding of the
/// straight rise they made, or the mean strand.
inline initial_strand_report initialize_latents(strand_optimizer& optimizer, const strand_roots& roots,
                                                const strand_codec& codec, const initial_strand_context& c,
                                                const initial_strand_params& p = {},
                                                const progress_callback& progress = {}) {
  initial_strand_report report;
  stopwatch clock;
  if (!c.distance) throw error("initial strands need the scan's distance field", "initialize_latents");
  const bool guided = (c.field_3d && !c.field_3d->empty()) || (c.field_2d && !c.field_2d->empty());
  if (!guided) return report;
  const std::size_t N = roots.size();
  const int L = codec.points_per_strand();
  const Eigen::Vector3d centre = roots.positions.colwise().mean().transpose();
  strand_rows X = strand_rows::Zero(Eigen::Index(N), 3 * L);
  std::vector<unsigned char> ok(N, 0);
  std::vector<double> lengths(N, 0.0);
  const std::size_t chunk = 1024;
  for (std::size_t lo = 0; lo < N; lo += chunk) {
    const std::size_t hi = std::min(N, lo + chunk);
    parallel_for(
        lo, hi,
        [&](std::size_t r) {
          const auto i = Eigen::Index(r);
          const Eigen::Vector3d o = roots.positions.row(i).transpose(), n = roots.n.row(i).transpose();
          const std::vector<Eigen::Vector3d> line = trace_initial_strand(c, o, n, centre, p);
          if (line.size() < 2) return;
          double len = 0;
          for (std::size_t k = 1; k < line.size(); ++k) len += (line[k] - line[k - 1]).norm();
          lengths[r] = len;
          const std::vector<Eigen::Vector3d> pts = detail::resample(line, L);
          Eigen::Matrix3d B;
          B.col(0) = roots.t.row(i).transpose();
          B.col(1) = roots.b.row(i).transpose();
          B.col(2) = roots.n.row(i).transpose();
          for (int j = 0; j < L; ++j) {
            const Eigen::Vector3d q = B.transpose() * (pts[std::size_t(j)] - o);
            for (int k = 0; k < 3; ++k) X(i, 3 * j + k) = float(q[k]);
          }
          ok[r] = 1;
        },
        16);
    report_progress(progress, "initial strands", hi, N);
  }
  // Roots without a trace get the mean strand (latent 0): encode only the traced ones.
  strand_rows Z, Y;
  codec.encode(X, Z);
  codec.decode(Z, Y);
  double sq = 0, total = 0;
  std::vector<double> uv;
  std::vector<float> used;
  for (std::size_t r = 0; r < N; ++r) {
    if (!ok[r]) continue;
    ++report.traced;
    total += lengths[r];
    sq += double((Y.row(Eigen::Index(r)) - X.row(Eigen::Index(r))).squaredNorm());
    uv.push_back(roots.uv[2 * r]);
    uv.push_back(roots.uv[2 * r + 1]);
    used.insert(used.end(), Z.row(Eigen::Index(r)).data(), Z.row(Eigen::Index(r)).data() + codec.latent_size());
  }
  if (report.traced > 0) {
    optimizer.latents().set_finest(uv, used);
    report.mean_length = total / double(report.traced);
    report.encode_rms = std::sqrt(sq / double(report.traced * std::size_t(L)));
  }
  report.seconds = clock.seconds();
  return report;
}

}  // namespace geomhair
