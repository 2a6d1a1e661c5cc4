#pragma once
/// \file hairstyle.hpp
/// Procedural hairstyles on the head proxy or a user's head and scalp meshes (head_model.hpp): straight, wavy and curly
/// hair with a side or centre parting, bangs, a ponytail and a bun, in short, medium and long lengths; gravity drape
/// that never enters the head, clumping into wisps and per-strand noise. Seeded and deterministic (the same options
/// give the same bytes with any thread count).
///
/// How a strand is made:
///  1. its root is a stratified random (u, v) of the scalp (uniform on the head, since the
///     scalp map is equal-area), with the root frame there;
///  2. a centreline grows from the root in small steps: it leaves the scalp towards the
///     style's flow (away from the parting, back over the crown, forward for bangs, towards
///     the tie of a ponytail or bun), bends under gravity and slides over the head where it
///     would enter it (collision against the head grown by the strand's layer height, so the
///     hair has volume); ponytails and buns continue into a shared tail or a coil;
///  3. it is resampled to L points and pulled towards its wisp's guide strand (a strand grown
///     the same way from the wisp's root), more towards the tip: clumps with gaps between
///     them, which become grooves and ridges of the scan-like mesh;
///  4. waves (planar) or curls (helical) are added around it with the wisp's phase, and a
///     little per-strand frizz;
///  5. every point still closer to the head than the margin is pushed out, and so are both ends
///     of a segment whose midpoint is closer than half the margin.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "../core/error.hpp"
#include "../core/math.hpp"
#include "../core/parallel.hpp"
#include "../core/progress.hpp"
#include "../core/random.hpp"
#include "head_model.hpp"
#include "head_proxy.hpp"
#include "resample_strands.hpp"
#include "scalp.hpp"
#include "strand_set.hpp"

namespace geomhair {

enum class hairstyle { straight, wavy, curly, ponytail, bun, bangs };
enum class hair_length { short_hair, medium, long_hair };
enum class hair_parting { automatic, none, center, side };

/// Style names as the driver takes them: straight, wavy, curly, ponytail, bun, bangs.
inline const char* hairstyle_name(hairstyle s) {
  switch (s) {
    case hairstyle::straight:
      return "straight";
    case hairstyle::wavy:
      return "wavy";
    case hairstyle::curly:
      return "curly";
    case hairstyle::ponytail:
      return "ponytail";
    case hairstyle::bun:
      return "bun";
    case hairstyle::bangs:
      return "bangs";
  }
  return "?";
}
inline std::vector<hairstyle> all_hairstyles() {
  return {hairstyle::straight, hairstyle::wavy, hairstyle::curly,
          hairstyle::ponytail, hairstyle::bun,  hairstyle::bangs};
}
inline hairstyle hairstyle_from_name(const std::string& name) {
  for (hairstyle s : all_hairstyles())
    if (name == hairstyle_name(s)) return s;
  throw error("unknown hairstyle '" + name + "' (known: straight, wavy, curly, ponytail, bun, bangs)");
}
inline const char* hair_length_name(hair_length l) {
  return l == hair_length::short_hair ? "short" : l == hair_length::medium ? "medium" : "long";
}
inline hair_length hair_length_from_name(const std::string& name) {
  if (name == "short") return hair_length::short_hair;
  if (name == "medium") return hair_length::medium;
  if (name == "long") return hair_length::long_hair;
  throw error("unknown hair length '" + name + "' (known: short, medium, long)");
}

/// Options of `generate_hairstyle`. Distances are in metres (the head proxy's units).
struct hairstyle_options {
  hairstyle style = hairstyle::straight;
  hair_length length = hair_length::medium;
  /// Parting: `automatic` is a side parting for straight, wavy, curly and bangs, none
  /// (combed back) for ponytail and bun.
  hair_parting parting = hair_parting::automatic;
  std::uint64_t seed = 0;
  int strands = 10000;
  int points_per_strand = default_points_per_strand;
  /// Spacing of wisp roots on the scalp: wisps, and the grooves between them on a scan, are
  /// about this wide. Hair clumps in wisps of about 0.5 mm to 1 cm. (With fewer than three
  /// strands per wisp of this size, wisps are made wider.)
  double clump_size = 0.01;
  /// How far a wisp's strands are pulled towards its guide at the tip (0: no clumping).
  double clump_strength = 0.8;
  /// Scale of the per-strand noise (direction wander and frizz); 0 for none.
  double noise = 1.0;
  /// Thickness of the hair layer over the head; 0 picks the style's (8 mm straight, 1.2 cm wavy,
  /// 2 cm curly, 4 mm ponytail and bun).
  double volume = 0;
  /// The closest any strand point comes to the head surface (roots excepted: they are on it).
  double margin = 0.0015;
};

namespace detail {

inline double base_length(const hairstyle_options& o) {
  switch (o.length) {
    case hair_length::short_hair:
      return 0.07;
    case hair_length::medium:
      return 0.2;
    case hair_length::long_hair:
      return 0.38;
  }
  return 0.2;
}
inline double style_volume(const hairstyle_options& o) {
  if (o.volume > 0) return o.volume;
  switch (o.style) {
    case hairstyle::wavy:
      return 0.012;
    case hairstyle::curly:
      return 0.02;
    case hairstyle::ponytail:
    case hairstyle::bun:
      return 0.004;
    default:
      return 0.008;
  }
}
inline hair_parting parting_of(const hairstyle_options& o) {
  if (o.parting != hair_parting::automatic) return o.parting;
  return (o.style == hairstyle::ponytail || o.style == hairstyle::bun) ? hair_parting::none : hair_parting::side;
}

/// Everything strands of one hairstyle share.
struct shared {
  const head_model* head = nullptr;
  const scalp_model* scalp = nullptr;
  head_frame frame;
  hairstyle_options options;
  hair_parting parting = hair_parting::side;
  double length = 0.2, volume = 0.008;
  // Ponytail / bun: the tie on the scalp, its outward normal, and the tail's centreline.
  Eigen::Vector3d tie = Eigen::Vector3d::Zero(), tie_normal = Eigen::Vector3d::UnitZ();
  double tie_radius = 0.012;
  std::vector<Eigen::Vector3d> tail, tail_e1, tail_e2;  // fine points and a transported frame
  double tail_step = 0.001;
  // Bun coil.
  Eigen::Vector3d bun_center = Eigen::Vector3d::Zero(), bun_axis = Eigen::Vector3d::UnitZ(),
                  bun_e1 = Eigen::Vector3d::UnitX(), bun_e2 = Eigen::Vector3d::UnitY();
  double bun_major = 0.022, bun_minor = 0.012;
};

/// Per-strand parameters.
struct strand_seed {
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  double layer = 0;         // in [0, 1]: against the head .. outermost
  double length_scale = 1;  // multiplies the style length
  std::uint64_t stream = 0;
};

// Pushes p outside the head grown by `margin`.
inline Eigen::Vector3d outside(const head_model& head, const Eigen::Vector3d& p, double margin) {
  return head.push_outside(p, margin);
}

// The combed flow at p on (or near) the head, tangent to the head: away from the parting over
// the top, backwards over the front half, down the sides and back; forward and down over the
// forehead for a fringe.
// (Computed in the head frame: right, up, front; n is the outward normal at p.)
inline Eigen::Vector3d flow_field(const shared& sh, const Eigen::Vector3d& p, const Eigen::Vector3d& n, bool fringe) {
  const Eigen::Vector3d q = sh.frame.to_local(p).cwiseQuotient(sh.frame.radii);  // about the unit sphere
  Eigen::Vector3d f;
  if (fringe) {
    f = Eigen::Vector3d(0, -0.6, 1.0);
  } else {
    double side = 0, part = 0;
    if (sh.parting == hair_parting::side || sh.parting == hair_parting::center) {
      part = sh.parting == hair_parting::side ? 0.32 : 0.0;
      side = (q.x() < part ? -1.0 : 1.0) * (0.35 + 0.9 * std::exp(-std::abs(q.x() - part) / 0.25));
    } else {
      side = 0.35 * q.x();
    }
    const double top = std::clamp(q.y() + 0.3, 0.0, 1.0);    // sideways only over the top
    const double front = std::clamp(q.z() + 0.4, 0.0, 1.4);  // backwards over the front half
    const double down = 0.35 + std::clamp(0.5 - q.y(), 0.0, 1.5);
    f = Eigen::Vector3d(side * top, -down, -0.9 * front * top);
  }
  f = sh.frame.to_world(f);
  f -= f.dot(n) * n;
  const double len = f.norm();
  return len > 1e-9 ? Eigen::Vector3d(f / len) : Eigen::Vector3d(-sh.frame.up);
}

// True for strands of the fringe (front of the scalp) of the bangs style: on the ellipsoid by
// the scalp's (u, v) (v starts at the forehead); on other scalps by the root's place in the head
// frame (in front, at most 64 degrees above the front horizontal, within 0.6 of the half width
// of the middle: the same band).
inline bool fringe_root(const shared& sh, const Eigen::Vector2d& uv, const Eigen::Vector3d& root) {
  if (sh.options.style != hairstyle::bangs) return false;
  if (sh.scalp->fringe_by_uv()) return uv.y() < 0.17 && std::abs(uv.x() - 0.5) < 0.34;
  const Eigen::Vector3d q = sh.frame.to_local(root).cwiseQuotient(sh.frame.radii);
  return q.z() > 0.2 && q.y() < 2.05 * q.z() && std::abs(q.x()) < 0.61;
}

// Strands of different classes (sides of the parting, fringe or not) never share a wisp.
inline int flow_class(const shared& sh, const Eigen::Vector2d& uv, const Eigen::Vector3d& p) {
  int c = fringe_root(sh, uv, p) ? 2 : 0;
  if (sh.parting == hair_parting::side || sh.parting == hair_parting::center) {
    const double part = sh.parting == hair_parting::side ? 0.32 : 0.0;
    c += sh.frame.to_local(p).x() / sh.frame.radii.x() < part ? 1 : 0;
  }
  return c;
}

// Grows the centreline of a free strand (fine steps): it follows the combed flow while it lies
// on the head, falls under gravity once it leaves it, and slides over the head where it would
// enter it. Fringe strands stop at the brows.
inline std::vector<Eigen::Vector3d> grow(const shared& sh, const strand_seed& seed, rng& r, double length,
                                         const root_frame& f, bool fringe) {
  const head_model& head = *sh.head;
  const int steps = std::max(8, 3 * (sh.options.points_per_strand - 1));
  const double h = length / steps;
  const double layer_margin = sh.options.margin + sh.volume * seed.layer;
  const double noise = 0.03 * sh.options.noise;
  std::vector<Eigen::Vector3d> p;
  p.reserve(std::size_t(steps) + 1);
  p.push_back(f.root);
  Eigen::Vector3d d = (0.3 * f.n + flow_field(sh, f.root, head.probe(f.root).normal, fringe)).normalized();
  Eigen::Vector3d wander = random_unit_vector(r);
  const Eigen::Vector3d gravity = -sh.frame.up;
  const double brow_front = 0.3 * sh.frame.radii.z(), brow_height = (0.012 / 0.095) * sh.frame.radii.y();
  double arc = 0;
  for (int k = 0; k < steps; ++k) {
    const Eigen::Vector3d& x = p.back();
    // Slowly varying random direction: a per-strand wander, not white noise.
    wander = (wander + 0.25 * random_unit_vector(r)).normalized();
    // Where the head supports it (its surface faces up) and the strand lies on it, the strand
    // is combed along the flow and pressed onto its layer; elsewhere it hangs under gravity.
    const head_probe at = head.probe(x);
    const Eigen::Vector3d& n = at.normal;
    const double gap = at.signed_distance - layer_margin;
    const double support = std::clamp((n.dot(sh.frame.up) + 0.25) / 0.5, 0.0, 1.0);
    const double on_head = support * std::clamp(1.0 - gap / 0.01, 0.0, 1.0);
    const Eigen::Vector3d combed = flow_field(sh, x, n, fringe) - 0.6 * std::clamp(gap / 0.004, -1.0, 1.0) * n;
    Eigen::Vector3d target = on_head * combed.normalized() + (1.0 - on_head) * gravity;
    target = target.norm() > 1e-9 ? Eigen::Vector3d(target.normalized()) : gravity;
    const double turn = h / (0.008 + 0.03 * (1.0 - on_head));  // combed hair turns quickly, hanging hair slowly
    d = (d + turn * (target - target.dot(d) * d) + noise * (h / 0.01) * (wander - wander.dot(d) * d)).normalized();
    Eigen::Vector3d y = x + h * d;
    // The layer height is reached gradually (at most a 1:2 slope from the root).
    const double m = std::min(layer_margin, sh.options.margin * std::min(1.0, arc / 0.004) + 0.5 * arc);
    if (head.inside(y, m)) {
      y = outside(head, y, m);
      const Eigen::Vector3d step = y - x;
      if (step.norm() > 0) d = step.normalized();
    }
    arc += (y - x).norm();
    p.push_back(y);
    if (fringe) {  // cut at the brows
      const Eigen::Vector3d l = sh.frame.to_local(y);
      if (l.z() > brow_front && l.y() < brow_height) break;
    }
  }
  return p;
}

// The path of a ponytail or bun strand over the scalp to the tie.
inline std::vector<Eigen::Vector3d> gather(const shared& sh, const strand_seed& seed, rng& r, const root_frame& f,
                                           double& used) {
  const head_model& head = *sh.head;
  const double h = 0.0015;
  const double layer_margin = sh.options.margin + sh.volume * seed.layer;
  std::vector<Eigen::Vector3d> p{f.root};
  Eigen::Vector3d q = f.root;
  used = 0;
  const Eigen::Vector3d jitter = 0.002 * sh.options.noise * random_unit_vector(r);
  for (int k = 0; k < 400; ++k) {
    const Eigen::Vector3d to = sh.tie + jitter - q;
    if (to.norm() < sh.tie_radius) break;
    const Eigen::Vector3d n = head.probe(q).normal;
    Eigen::Vector3d d = to - to.dot(n) * n;
    if (d.norm() < 1e-9) break;
    d.normalize();
    if (k == 0) d = (d + 0.15 * f.n).normalized();
    const double m = std::min(layer_margin, sh.options.margin + 0.5 * used);
    Eigen::Vector3d next = q + h * d;
    if (head.inside(next, m)) next = outside(head, next, m);
    // Pulled hair is tight: keep it on its layer rather than lifting off.
    if (used > 0.01) next = head.onto_layer(next, m);
    used += (next - q).norm();
    q = next;
    p.push_back(q);
  }
  return p;
}

inline void transport(const std::vector<Eigen::Vector3d>& c, const Eigen::Vector3d& start,
                      std::vector<Eigen::Vector3d>& e1, std::vector<Eigen::Vector3d>& e2) {
  // Parallel transport of a normal vector along a polyline (rotation-minimising frame).
  const std::size_t n = c.size();
  e1.assign(n, Eigen::Vector3d::UnitX());
  e2.assign(n, Eigen::Vector3d::UnitY());
  if (n < 2) return;
  Eigen::Vector3d t = (c[1] - c[0]).normalized();
  Eigen::Vector3d a = start - start.dot(t) * t;
  a = a.norm() > 1e-9 ? Eigen::Vector3d(a.normalized()) : any_perpendicular(t);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d ti = i + 1 < n ? Eigen::Vector3d((c[i + 1] - c[i]).normalized()) : t;
    const Eigen::Vector3d axis = t.cross(ti);
    const double s = axis.norm(), cosang = std::clamp(t.dot(ti), -1.0, 1.0);
    if (s > 1e-12) a = Eigen::AngleAxisd(std::atan2(s, cosang), axis / s) * a;
    a = (a - a.dot(ti) * ti).normalized();
    t = ti;
    e1[i] = a;
    e2[i] = ti.cross(a);
  }
}

inline void prepare(shared& sh) {
  const head_model& head = *sh.head;
  const hairstyle style = sh.options.style;
  if (style != hairstyle::ponytail && style != hairstyle::bun) return;
  const Eigen::Vector3d up = sh.frame.up, right = sh.frame.right;
  // The tie: on the back of the head (ponytail) or high at the back (bun).
  const double angle = style == hairstyle::ponytail ? 172.0 : 138.0;
  const double a = angle * pi / 180.0;
  const Eigen::Vector3d dir(0, std::sin(a), std::cos(a));
  const Eigen::Vector3d on = head.surface_point(dir);
  sh.tie_normal = head.probe(on).normal;
  sh.tie = on + sh.tie_normal * (sh.options.margin + sh.volume);
  if (style == hairstyle::ponytail) {
    // The tail leaves the tie backwards and bends down under gravity.
    const double step = sh.tail_step;
    Eigen::Vector3d p = sh.tie + sh.tie_normal * 0.004, d = (sh.tie_normal - 0.3 * up).normalized();
    const int steps = int(std::ceil(0.6 / step));
    sh.tail.clear();
    for (int k = 0; k <= steps; ++k) {
      sh.tail.push_back(p);
      const Eigen::Vector3d g = -up;
      d = (d + (step / 0.06) * (g - g.dot(d) * d)).normalized();
      p += step * d;
      // The tail hangs behind the neck: never closer to the head than its own radius.
      p = outside(head, p, 0.03);
    }
    transport(sh.tail, right, sh.tail_e1, sh.tail_e2);
  } else {
    const double scale = sh.options.length == hair_length::short_hair ? 0.6
                         : sh.options.length == hair_length::medium   ? 0.85
                                                                      : 1.0;
    sh.bun_major = 0.022 * scale;
    sh.bun_minor = 0.013 * scale;
    sh.bun_axis = sh.tie_normal;
    sh.bun_center = sh.tie + sh.bun_axis * (sh.bun_minor + 0.002);
    sh.bun_e1 = right - right.dot(sh.bun_axis) * sh.bun_axis;
    sh.bun_e1.normalize();
    sh.bun_e2 = sh.bun_axis.cross(sh.bun_e1);
  }
}

// The centreline (fine points) of one strand of the style.
inline std::vector<Eigen::Vector3d> centreline(const shared& sh, const strand_seed& seed, rng& r) {
  const hairstyle style = sh.options.style;
  const root_frame f = sh.scalp->frame(seed.uv.x(), seed.uv.y());
  double length = sh.length * seed.length_scale;
  if (style == hairstyle::curly) length *= 0.5;  // the helix takes up the rest
  if (style == hairstyle::wavy) length *= 0.88;
  if (style != hairstyle::ponytail && style != hairstyle::bun) {
    const bool fringe = fringe_root(sh, seed.uv, f.root);
    return grow(sh, seed, r, fringe ? std::max(length, 0.12) : length, f, fringe);
  }
  double used = 0;
  std::vector<Eigen::Vector3d> p = gather(sh, seed, r, f, used);
  const double rest = std::max(0.01, length - used);
  // Where the strand sits in the tail's or bun's cross-section: by its approach direction.
  const Eigen::Vector3d from = p.back() - sh.tie;
  const double rho = std::sqrt(r.uniform());
  if (style == hairstyle::ponytail) {
    const Eigen::Vector3d e1 = sh.tail_e1[0], e2 = sh.tail_e2[0];
    const double theta = std::atan2(from.dot(e2), from.dot(e1)) + 0.3 * r.normal();
    const int n = std::min(int(sh.tail.size()) - 1, int(rest / sh.tail_step));
    const Eigen::Vector3d start = p.back();
    for (int k = 1; k <= n; ++k) {
      const double s = k * sh.tail_step;
      const double radius = sh.tie_radius * rho * (1.0 + 2.5 * std::min(1.0, s / 0.25));
      const Eigen::Vector3d target = sh.tail[std::size_t(k)] + radius * (std::cos(theta) * sh.tail_e1[std::size_t(k)] +
                                                                         std::sin(theta) * sh.tail_e2[std::size_t(k)]);
      // Blend from the tie into the tail over the first centimetres.
      const double w = std::min(1.0, s / 0.03);
      p.push_back((1 - w) * (start + (target - start) * (s / 0.03)) + w * target);
    }
  } else {
    // Coil around the bun: phi advances with arc length, psi places it in the cross-section.
    const double phi0 = std::atan2(from.dot(sh.bun_e2), from.dot(sh.bun_e1));
    const double psi = 2 * pi * r.uniform();
    const double rr = sh.bun_minor * rho;
    const Eigen::Vector3d start = p.back();
    const double step = 0.0015;
    const int n = int(rest / step);
    for (int k = 1; k <= n; ++k) {
      const double s = k * step;
      const double phi = phi0 + s / sh.bun_major;
      const double ps = psi + s / (3 * sh.bun_major);
      const Eigen::Vector3d radial = std::cos(phi) * sh.bun_e1 + std::sin(phi) * sh.bun_e2;
      const Eigen::Vector3d target =
          sh.bun_center + (sh.bun_major + rr * std::cos(ps)) * radial + rr * std::sin(ps) * sh.bun_axis;
      const double w = std::min(1.0, s / 0.02);
      p.push_back((1 - w) * (start + (target - start) * std::min(1.0, s / 0.02)) + w * target);
    }
  }
  return p;
}

// Resamples a fine polyline to L points by arc length.
inline Eigen::MatrixXd to_points(const std::vector<Eigen::Vector3d>& fine, int L) {
  strand_set one;
  one.counts = {int(fine.size())};
  one.points.resize(Eigen::Index(fine.size()), 3);
  for (std::size_t i = 0; i < fine.size(); ++i) one.points.row(Eigen::Index(i)) = fine[i].transpose();
  return resample_strands(one, L).points;
}

}  // namespace detail

/// Generates a hairstyle growing from `scalp` and colliding with `head` (see the file comment;
/// head_model.hpp for a user's head and scalp meshes). Lengths of `options` are in the head's
/// units, which should therefore be metres (scale a head in other units first).
/// \return `options.strands` strands of `options.points_per_strand` points, root UVs set (the
///         scalp's texture UVs), in the head's units, up axis 'y' or 'z' after the head frame's
inline strand_set generate_hairstyle(const head_model& head, const scalp_model& scalp,
                                     const hairstyle_options& options = {}, const progress_callback& progress = {}) {
  using namespace detail;
  if (options.strands < 1 || options.strands > 10000000)
    throw error("strand count must be in [1, 1e7]", "generate_hairstyle");
  if (options.points_per_strand < 2) throw error("points per strand must be >= 2", "generate_hairstyle");
  if (!(options.clump_size > 0) || !(options.clump_strength >= 0 && options.clump_strength <= 1) ||
      !(options.noise >= 0) || !(options.margin > 0) || !(options.volume >= 0))
    throw error("invalid hairstyle options", "generate_hairstyle");
  shared sh;
  sh.head = &head;
  sh.scalp = &scalp;
  sh.frame = head.frame();
  sh.options = options;
  sh.parting = parting_of(options);
  sh.length = base_length(options);
  sh.volume = style_volume(options);
  prepare(sh);
  const int L = options.points_per_strand;
  const std::size_t S = std::size_t(options.strands);

  // Roots: stratified in (u, v), cells taken in a seeded random order.
  rng root_rng = rng::stream(options.seed, 0x726f6f74);
  const auto grid = std::size_t(std::ceil(std::sqrt(double(S))));
  std::vector<std::size_t> cells(grid * grid);
  for (std::size_t i = 0; i < cells.size(); ++i) cells[i] = i;
  root_rng.shuffle(cells.begin(), cells.end());
  std::vector<strand_seed> seeds(S);
  for (std::size_t s = 0; s < S; ++s) {
    const std::size_t c = cells[s];
    seeds[s].uv = Eigen::Vector2d((double(c % grid) + root_rng.uniform()) / double(grid),
                                  (double(c / grid) + root_rng.uniform()) / double(grid));
    seeds[s].stream = s;
  }
  // Wisps: clump roots stratified the same way, about clump_size apart on the head.
  // (At most one wisp per three strands: with few strands, wisps get wider rather than empty.)
  const auto clumps = std::size_t(std::max(
      1.0, std::min(std::round(scalp.area() / (options.clump_size * options.clump_size)), std::floor(double(S) / 3))));
  const auto clump_grid = std::size_t(std::ceil(std::sqrt(double(clumps))));
  rng clump_rng = rng::stream(options.seed, 0x636c756d);
  std::vector<strand_seed> guide_seeds(clumps);
  std::vector<Eigen::Vector3d> guide_roots(clumps);
  std::vector<std::size_t> clump_cells(clump_grid * clump_grid);
  for (std::size_t i = 0; i < clump_cells.size(); ++i) clump_cells[i] = i;
  clump_rng.shuffle(clump_cells.begin(), clump_cells.end());
  std::vector<double> clump_phase(clumps), clump_twist(clumps);
  std::vector<int> clump_class(clumps);
  for (std::size_t c = 0; c < clumps; ++c) {
    const std::size_t cell = clump_cells[c];
    guide_seeds[c].uv = Eigen::Vector2d((double(cell % clump_grid) + clump_rng.uniform()) / double(clump_grid),
                                        (double(cell / clump_grid) + clump_rng.uniform()) / double(clump_grid));
    guide_seeds[c].layer = clump_rng.uniform();
    guide_seeds[c].length_scale = 1.0 + 0.06 * clump_rng.normal();
    guide_seeds[c].stream = S + c;
    guide_roots[c] = scalp.at(guide_seeds[c].uv.x(), guide_seeds[c].uv.y()).position;
    clump_class[c] = flow_class(sh, guide_seeds[c].uv, guide_roots[c]);
    clump_phase[c] = 2 * pi * clump_rng.uniform();
    clump_twist[c] = clump_rng.uniform(0.8, 1.25);
  }
  // Each strand joins the wisp whose root is nearest; it takes the wisp's layer (with a little
  // spread) and a length close to the wisp's.
  std::vector<std::uint32_t> clump_of(S);
  parallel_for(
      0, S,
      [&](std::size_t s) {
        const Eigen::Vector3d p = scalp.at(seeds[s].uv.x(), seeds[s].uv.y()).position;
        const int cls = flow_class(sh, seeds[s].uv, p);
        double best = 1e300;
        std::uint32_t arg = 0;
        for (std::size_t c = 0; c < clumps; ++c) {
          // A wisp of another class counts as far away (but still beats none).
          const double d = (guide_roots[c] - p).squaredNorm() + (clump_class[c] == cls ? 0.0 : 1.0);
          if (d < best) {
            best = d;
            arg = std::uint32_t(c);
          }
        }
        clump_of[s] = arg;
        rng r = rng::stream(options.seed ^ 0x6c61796572ULL, s);
        seeds[s].layer = std::clamp(guide_seeds[arg].layer + 0.15 * r.normal(), 0.0, 1.0);
        seeds[s].length_scale = std::max(0.5, guide_seeds[arg].length_scale + 0.05 * r.normal());
      },
      256);
  report_progress(progress, "hairstyle: guides", 0, clumps);
  std::vector<Eigen::MatrixXd> guides(clumps);
  parallel_for(
      0, clumps,
      [&](std::size_t c) {
        rng r = rng::stream(options.seed, 0x6775696465ULL + c);
        guides[c] = to_points(centreline(sh, guide_seeds[c], r), L);
      },
      4);
  report_progress(progress, "hairstyle: guides", clumps, clumps);

  strand_set out;
  out.counts.assign(S, L);
  out.points.resize(Eigen::Index(S) * L, 3);
  out.root_uv.resize(Eigen::Index(S), 2);
  out.up_axis = std::abs(sh.frame.up.z()) > std::abs(sh.frame.up.y()) ? 'z' : 'y';
  out.meters_per_unit = 1.0;
  const bool wavy = options.style == hairstyle::wavy, curly = options.style == hairstyle::curly;
  const std::size_t batch = 4096;
  for (std::size_t lo = 0; lo < S; lo += batch) {
    const std::size_t hi = std::min(S, lo + batch);
    parallel_for(
        lo, hi,
        [&](std::size_t s) {
          rng r = rng::stream(options.seed, 0x737472616e64ULL + s);
          Eigen::MatrixXd p = to_points(centreline(sh, seeds[s], r), L);
          const std::size_t c = clump_of[s];
          const Eigen::MatrixXd& g = guides[c];
          // Clumping: towards the guide, more towards the tip, never at the root.
          for (int k = 1; k < L; ++k) {
            const double t = double(k) / (L - 1);
            const double pull = options.clump_strength * std::pow(t, 0.7);
            p.row(k) += pull * (g.row(k) - p.row(k));
          }
          // Waves and curls around the clumped centreline, in the wisp's phase.
          if (wavy || curly) {
            std::vector<Eigen::Vector3d> c_line(static_cast<std::size_t>(L)), e1, e2;
            for (int k = 0; k < L; ++k) c_line[std::size_t(k)] = p.row(k).transpose();
            const root_frame f = scalp.frame(seeds[s].uv.x(), seeds[s].uv.y());
            transport(c_line, f.t, e1, e2);
            double arc = 0;
            const double amplitude = (curly ? 0.007 : 0.006) * clump_twist[c];
            const double wavelength = (curly ? 0.022 : 0.065) * clump_twist[c];
            const double phase = clump_phase[c] + 0.25 * options.noise * r.normal();
            for (int k = 1; k < L; ++k) {
              arc += (c_line[std::size_t(k)] - c_line[std::size_t(k - 1)]).norm();
              const double ramp = std::min(1.0, arc / 0.03);
              const double a = 2 * pi * arc / wavelength + phase;
              Eigen::Vector3d offset =
                  curly ? Eigen::Vector3d(amplitude * ramp *
                                          (std::cos(a) * e1[std::size_t(k)] + std::sin(a) * e2[std::size_t(k)]))
                        : Eigen::Vector3d(amplitude * ramp * std::sin(a) * e1[std::size_t(k)]);
              p.row(k) += offset.transpose();
            }
          }
          // Frizz, then the head must stay clear.
          const double frizz = 0.0002 * options.noise;
          for (int k = 1; k < L; ++k) {
            Eigen::Vector3d q = p.row(k).transpose() + frizz * double(k) / (L - 1) * random_unit_vector(r);
            q = outside(head, q, options.margin);
            p.row(k) = q.transpose();
          }
          // Segments too: a chord between two points outside can cut through a bump of the head
          // (or a tight bend around it); lift its free end (and the other one, unless the root)
          // out along the normal there.
          for (int k = 1; k < L; ++k) {
            const Eigen::Vector3d mid = 0.5 * (p.row(k - 1) + p.row(k)).transpose();
            if (!head.inside(mid, 0.5 * options.margin)) continue;
            const head_probe h = head.probe(mid);
            const Eigen::Vector3d lift = (options.margin - h.signed_distance) * h.normal;
            p.row(k) += lift.transpose();
            if (k > 1) p.row(k - 1) += lift.transpose();
          }
          out.points.middleRows(Eigen::Index(s) * L, L) = p;
          out.root_uv.row(Eigen::Index(s)) = scalp.texture_uv(seeds[s].uv.x(), seeds[s].uv.y()).transpose();
        },
        16);
    report_progress(progress, "hairstyle: strands", hi, S);
  }
  return out;
}

/// Generates a hairstyle on the head proxy (metres, Y-up).
inline strand_set generate_hairstyle(const head_proxy& head, const ellipsoid_scalp& scalp,
                                     const hairstyle_options& options = {}, const progress_callback& progress = {}) {
  return generate_hairstyle(proxy_head_model(head), ellipsoid_scalp_model(scalp), options, progress);
}

}  // namespace geomhair
