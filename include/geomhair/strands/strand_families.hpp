#pragma once
/// \file strand_families.hpp
/// Procedural root-local strands for training and validating strand codecs.
///
/// Every strand is L points (100 by default) evenly spaced by arc length, in metres, in the
/// root frame of strand_frames.hpp: point 0 is the root at the origin, +z is the scalp normal,
/// x and y are tangent to the scalp. A strand is a centre line (a start direction tilted up to
/// 80° from the normal, relaxing towards a random "down" direction with a random stiffness, as
/// gravity does, plus a slow random bend) with a family's detail on top:
///
/// | family   | detail |
/// |---|---|
/// | straight | none |
/// | wavy     | planar sine, amplitude 2–30 mm, wavelength 2–15 cm |
/// | curly    | helix, radius 3–40 mm, pitch 0.5–6 radii, any phase, starting 0–30 % down the strand |
/// | coily    | tight helix, radius 1.5–5 mm, pitch 0.6–2.5 radii |
/// | frizzy   | a straight, wavy or curly strand with correlated direction noise of 5–35° |
/// | clumped  | the tip pulled sideways towards a clump centre 0.5–4 cm away, sometimes wavy |
/// | ponytail | straight to a gather point 4–20 cm away, then a turn down (sometimes curly after) |
/// | braid    | from 5–30 % down, a figure-eight path of 3–10 mm, period 1.5–5 cm |
///
/// Length is 2–80 cm (log-uniform); helices are limited to lengths where a turn spans at least
/// five point spacings (tighter coils on long strands cannot be represented by L points, even
/// exactly). Strand i of stream (seed, family) depends only on (seed, family, i), so batches
/// are streamed, reproducible and independent of the thread count. Training uses
/// `training_strand` (family chosen per index); held-out sets use `validation_strands`, a
/// different seed stream, never used for training.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "../core/error.hpp"
#include "../core/math.hpp"
#include "../core/parallel.hpp"
#include "../core/random.hpp"

namespace geomhair {

enum class strand_family { straight, wavy, curly, coily, frizzy, clumped, ponytail, braid };
constexpr int strand_family_count = 8;

inline const char* strand_family_name(strand_family f) {
  switch (f) {
    case strand_family::straight:
      return "straight";
    case strand_family::wavy:
      return "wavy";
    case strand_family::curly:
      return "curly";
    case strand_family::coily:
      return "coily";
    case strand_family::frizzy:
      return "frizzy";
    case strand_family::clumped:
      return "clumped";
    case strand_family::ponytail:
      return "ponytail";
    case strand_family::braid:
      return "braid";
  }
  return "?";
}

inline std::vector<strand_family> all_strand_families() {
  std::vector<strand_family> v;
  for (int i = 0; i < strand_family_count; ++i) v.push_back(strand_family(i));
  return v;
}

namespace detail {

inline double log_uniform(rng& g, double lo, double hi) { return std::exp(g.uniform(std::log(lo), std::log(hi))); }
inline double smoothstep(double a, double b, double x) {
  if (b <= a) return x >= a ? 1.0 : 0.0;
  const double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

/// Resamples the polyline P (rows) to L points evenly spaced by arc length and scales it to
/// `length`; writes 3L values to out.
inline void resample_scaled(const std::vector<Eigen::Vector3d>& P, int L, double length, float* out) {
  const std::size_t n = P.size();
  std::vector<double> arc(n, 0.0);
  for (std::size_t i = 1; i < n; ++i) arc[i] = arc[i - 1] + (P[i] - P[i - 1]).norm();
  const double total = arc.back();
  const double scale = total > 0 ? length / total : 0.0;
  std::size_t seg = 0;
  for (int j = 0; j < L; ++j) {
    const double target = total * double(j) / double(L - 1);
    while (seg + 2 < n && arc[seg + 1] < target) ++seg;
    const double span = arc[seg + 1] - arc[seg];
    const double w = span > 0 ? std::clamp((target - arc[seg]) / span, 0.0, 1.0) : 0.0;
    Eigen::Vector3d p = j == L - 1 ? P.back() : Eigen::Vector3d((1 - w) * P[seg] + w * P[seg + 1]);
    p = (p - P[0]) * scale;
    for (int c = 0; c < 3; ++c) out[3 * j + c] = float(p[c]);
  }
}

}  // namespace detail

/// One strand of family `f` drawn with g; writes 3L floats (metres, root frame) to out.
inline void generate_family_strand(strand_family f, rng& g, int L, float* out) {
  using namespace detail;
  if (L < 2) throw error("strands need at least 2 points", "generate_family_strand");
  const int M = 8 * L;  // fine samples of the curve before resampling
  // Family details first: helices bound the length (see the file comment).
  strand_family detail = f;
  double frizz = 0;
  if (f == strand_family::frizzy) {
    const double u = g.uniform();
    detail = u < 0.4 ? strand_family::straight : (u < 0.7 ? strand_family::wavy : strand_family::curly);
    frizz = g.uniform(5, 35) * pi / 180;
  }
  double radius = 0, pitch = 0, amplitude = 0, wavelength = 0;
  double max_length = 0.8;
  bool helix = false, wave = false;
  if (detail == strand_family::curly || detail == strand_family::coily) {
    helix = true;
    radius = detail == strand_family::curly ? log_uniform(g, 0.003, 0.040) : log_uniform(g, 0.0015, 0.005);
    pitch = radius * (detail == strand_family::curly ? g.uniform(0.5, 6.0) : g.uniform(0.6, 2.5));
  } else if (detail == strand_family::wavy || (f == strand_family::clumped && g.uniform() < 0.4)) {
    wave = true;
    wavelength = g.uniform(0.02, 0.15);
    amplitude = std::min(g.uniform(0.002, 0.030), 0.35 * wavelength);
  }
  bool ponytail_curls = false;
  if (f == strand_family::ponytail && g.uniform() < 0.35) {
    ponytail_curls = true;
    helix = true;
    radius = log_uniform(g, 0.005, 0.030);
    pitch = radius * g.uniform(1.0, 5.0);
  }
  if (helix) {
    // Arc length of one turn; a turn must span >= 5 point spacings of the final strand.
    const double turn = std::sqrt(std::pow(2 * pi * radius, 2) + pitch * pitch);
    max_length = std::min(max_length, turn * double(L - 1) / 5.0);
  }
  const double length = log_uniform(g, 0.02, std::max(0.0205, max_length));
  // Centre-line arc length: the helix and the wave lengthen the curve.
  double stretch = 1;
  if (helix) stretch = std::sqrt(1 + std::pow(2 * pi * radius / pitch, 2));
  if (wave) stretch = 1 + std::pow(2 * pi * amplitude / wavelength, 2) / 4;
  const double Lc = length / stretch;
  // Centre line: start direction, "down", stiffness.
  const double tilt = g.uniform(0, 80) * pi / 180, az = g.uniform(0, 2 * pi);
  const Eigen::Vector3d d0(std::sin(tilt) * std::cos(az), std::sin(tilt) * std::sin(az), std::cos(tilt));
  const double dpol = g.uniform(60, 175) * pi / 180, daz = g.uniform(0, 2 * pi);
  const Eigen::Vector3d down(std::sin(dpol) * std::cos(daz), std::sin(dpol) * std::sin(daz), std::cos(dpol));
  const double gravity = g.uniform() < 0.15 ? 0.0 : g.uniform(0.2, 1.0);
  const double stiff = log_uniform(g, 0.01, 0.3);
  // Slow bend: a direction perturbation of two low frequencies.
  const Eigen::Vector3d bend_a = random_unit_vector(g), bend_b = random_unit_vector(g);
  const double bend_amp = g.uniform(0, 0.6), bend_fa = g.uniform(0.3, 2.0), bend_fb = g.uniform(0.3, 2.0);
  const double bend_pa = g.uniform(0, 2 * pi), bend_pb = g.uniform(0, 2 * pi);
  // Ponytail: towards a gather point, then down.
  double gather_at = 0;
  Eigen::Vector3d gather_dir = Eigen::Vector3d::Zero();
  if (f == strand_family::ponytail) {
    gather_at = std::min(0.7 * Lc, g.uniform(0.04, 0.20));
    const double ga = g.uniform(0, 2 * pi), gt = g.uniform(40, 95) * pi / 180;
    gather_dir = Eigen::Vector3d(std::sin(gt) * std::cos(ga), std::sin(gt) * std::sin(ga), std::cos(gt));
  }
  // Clumping: a sideways pull of the tip.
  Eigen::Vector3d clump = Eigen::Vector3d::Zero();
  if (f == strand_family::clumped) clump = random_unit_vector(g) * g.uniform(0.005, 0.04);
  // Detail phases and ramps.
  const double phase = g.uniform(0, 2 * pi);
  const double handed = g.uniform() < 0.5 ? -1.0 : 1.0;
  const double detail_start = ponytail_curls ? gather_at : g.uniform(0, 0.3) * Lc;
  const double ramp = std::max(0.005, g.uniform(0.0, 0.05));
  double braid_amp = 0, braid_period = 0, braid_start = 0;
  if (f == strand_family::braid) {
    braid_amp = g.uniform(0.003, 0.010);
    braid_period = g.uniform(0.015, 0.05);
    braid_start = g.uniform(0.05, 0.3) * Lc;
  }
  // Frizz: direction noise, correlated over 1–3 point spacings of the final strand.
  const double corr = std::max(1.0, g.uniform(1.0, 3.0) * double(M) / double(L - 1));
  Eigen::Vector3d noise = Eigen::Vector3d::Zero();
  const double keep = std::exp(-1.0 / corr);
  // Straight strands get a faint noise too (real hair is never a perfect line).
  const double noise_angle = frizz > 0 ? frizz : g.uniform(0, 2) * pi / 180;

  const double du = Lc / double(M - 1);
  std::vector<Eigen::Vector3d> centre(static_cast<std::size_t>(M)), tangent(static_cast<std::size_t>(M));
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i = 0; i < M; ++i) {
    const double u = du * i;
    Eigen::Vector3d d;
    if (f == strand_family::ponytail) {
      const double w = smoothstep(gather_at - 0.01, gather_at + 0.01, u);
      d = (1 - w) * gather_dir + w * down;
      d += 0.2 * (1 - w) * d0;
    } else {
      const double w = gravity * (1 - std::exp(-u / stiff));
      d = (1 - w) * d0 + w * down;
    }
    const double s = u / std::max(Lc, 1e-9);
    d += bend_amp *
         (std::sin(2 * pi * bend_fa * s + bend_pa) * bend_a + std::sin(2 * pi * bend_fb * s + bend_pb) * bend_b) * 0.5;
    noise = keep * noise + std::sqrt(1 - keep * keep) * Eigen::Vector3d(g.normal(), g.normal(), g.normal());
    d = d.normalized() + std::tan(noise_angle) / std::sqrt(3.0) * noise;
    if (!(d.norm() > 1e-9)) d = d0;
    d.normalize();
    tangent[std::size_t(i)] = d;
    centre[std::size_t(i)] = c;
    c += du * d;
  }
  // Parallel-transported frame along the centre line, for the details.
  std::vector<Eigen::Vector3d> P(static_cast<std::size_t>(M));
  Eigen::Vector3d e1 = any_perpendicular(tangent[0]);
  for (int i = 0; i < M; ++i) {
    const Eigen::Vector3d& t = tangent[std::size_t(i)];
    if (i > 0) {
      e1 -= e1.dot(t) * t;
      if (e1.norm() < 1e-9) e1 = any_perpendicular(t);
      e1.normalize();
    }
    const Eigen::Vector3d e2 = handed * t.cross(e1);
    const double u = du * i;
    Eigen::Vector3d p = centre[std::size_t(i)];
    const double a = smoothstep(detail_start, detail_start + ramp, u);
    if (helix && a > 0) {
      const double th = 2 * pi * (u - detail_start) / pitch + phase;
      // Offset from the centre line, zero where the ramp starts (the curl grows out of the line).
      p += a * radius * ((std::cos(th) - std::cos(phase)) * e1 + (std::sin(th) - std::sin(phase)) * e2);
    }
    if (wave && a > 0)
      p += a * amplitude * (std::sin(2 * pi * (u - detail_start) / wavelength + phase) - std::sin(phase)) * e1;
    if (f == strand_family::braid) {
      const double b = smoothstep(braid_start, braid_start + 0.01, u);
      const double th = 2 * pi * (u - braid_start) / braid_period + phase;
      p += b * braid_amp * (std::sin(th) * e1 + 0.5 * std::sin(2 * th) * e2);
    }
    if (f == strand_family::clumped) {
      const double s = u / std::max(Lc, 1e-9);
      p += s * s * clump;
    }
    P[std::size_t(i)] = p;
  }
  detail::resample_scaled(P, L, length, out);
}

/// The family of training strand `index` (uniform over the families).
inline strand_family training_family(std::uint64_t seed, std::uint64_t index) {
  rng g = rng::stream(seed ^ 0x6661d11e5ULL, index);
  return strand_family(g.below(strand_family_count));
}

/// Training strands [first, first + count) of stream `seed` into X (count by 3L, resized).
template <class Matrix>
void training_strands(std::uint64_t seed, std::uint64_t first, int count, int L, Matrix& X) {
  X.resize(count, 3 * L);
  parallel_for(
      0, std::size_t(count),
      [&](std::size_t k) {
        const std::uint64_t index = first + k;
        rng g = rng::stream(seed, index);
        float row[3 * 1024];
        if (L > 1024) throw error("too many points per strand", "training_strands");
        generate_family_strand(training_family(seed, index), g, L, row);
        for (int c = 0; c < 3 * L; ++c) X(Eigen::Index(k), c) = row[c];
      },
      16);
}

/// The held-out set of family f: `count` strands from a seed stream disjoint from training's
/// (training streams use the caller's seed; validation uses this fixed stream per family).
template <class Matrix>
void validation_strands(strand_family f, int count, int L, Matrix& X) {
  X.resize(count, 3 * L);
  const std::uint64_t seed = 0x7a11da7e00000000ULL + std::uint64_t(f);
  parallel_for(
      0, std::size_t(count),
      [&](std::size_t k) {
        rng g = rng::stream(seed, k);
        float row[3 * 1024];
        if (L > 1024) throw error("too many points per strand", "validation_strands");
        generate_family_strand(f, g, L, row);
        for (int c = 0; c < 3 * L; ++c) X(Eigen::Index(k), c) = row[c];
      },
      16);
}

}  // namespace geomhair
