#pragma once
/// \file ridge_detector.hpp
/// Multi-scale Hessian ridge and valley detector with non-maximum suppression: the default
/// line detector for head-light renders of grooved geometry.
///
/// At each scale sigma the image's Hessian (Gaussian second derivatives) has eigenvalues
/// l1, l2 with |l1| >= |l2|; the line strength is sigma^2 (|l1| - |l2|) (scale-normalised, high
/// across a thin bright or dark line, low on flat shading and on round blobs), counted only for
/// the polarity asked for (a bright ridge has l1 < 0, a dark valley l1 > 0). The line runs along
/// the eigenvector of l2. The strongest scale wins per pixel; then pixels that are not maxima
/// of the strength across the line (along the l1 eigenvector) are set to 0, which leaves lines
/// about one pixel wide for the threshold and the skeleton.
///
/// Why this detector: shading of a grooved surface under a head-light is a sum of thin bright
/// and dark bands along the grooves, exactly the structure the Hessian measures, at a cost of a
/// few separable blurs per scale (the Gabor bank needs 180 full 2D filters). tests/image/
/// orientation_lifting.cpp and bench_orient2d compare the two on a synthetic grooved mesh.

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "../core/error.hpp"
#include "../core/math.hpp"
#include "../core/parallel.hpp"
#include "../render/image.hpp"
#include "edge_detector.hpp"
#include "filters.hpp"

namespace geomhair {

/// Which lines the ridge detector looks for.
enum class line_polarity { both, bright, dark };

/// Settings of the ridge detector.
struct ridge_params {
  std::vector<double> scales = {1.0, 1.5, 2.25};  ///< Gaussian sigmas, in pixels
  line_polarity polarity = line_polarity::both;
  bool non_maximum_suppression = true;
  /// A pixel survives the suppression when no sample within this many pixels across the line
  /// is stronger; 2 also removes the weaker side lobes of opposite polarity that flank a
  /// groove's profile in the Hessian.
  int suppression_radius = 2;
};

/// Ridge/valley strength and line orientation of a single-channel image (see the file comment).
inline edge_response detect_ridges(const float_image& image, const ridge_params& params = {}) {
  if (image.channels != 1) throw error("needs a single-channel image", "detect_ridges");
  if (params.scales.empty()) throw error("needs at least one scale", "detect_ridges");
  const int W = image.width, H = image.height;
  const std::size_t n = image.pixel_count();
  edge_response out;
  out.strength = float_image(W, H, 1, 0.0f);
  out.orientation = float_image(W, H, 1, std::numeric_limits<float>::quiet_NaN());
  std::vector<float> normal_x(n, 0.0f), normal_y(n, 0.0f);  // across the line
  for (double sigma : params.scales) {
    float_image xx, xy, yy;
    gaussian_hessian(image, sigma, xx, xy, yy);
    const double norm = sigma * sigma;
    parallel_for(
        0, n,
        [&](std::size_t i) {
          const double a = xx.data[i], b = xy.data[i], c = yy.data[i];
          // Eigenvalues of [[a, b], [b, c]].
          const double mean = 0.5 * (a + c), r = std::sqrt(0.25 * (a - c) * (a - c) + b * b);
          const double e1 = mean + r, e2 = mean - r;
          const double big = std::abs(e1) >= std::abs(e2) ? e1 : e2, small = std::abs(e1) >= std::abs(e2) ? e2 : e1;
          if (params.polarity == line_polarity::bright && big > 0) return;
          if (params.polarity == line_polarity::dark && big < 0) return;
          const double strength = norm * (std::abs(big) - std::abs(small));
          if (!(strength > double(out.strength.data[i]))) return;
          // Eigenvector of `big`: (b, big - a), or (big - c, b); pick the better conditioned one.
          double vx = b, vy = big - a;
          if (std::abs(big - c) + std::abs(b) > std::abs(vx) + std::abs(vy)) {
            vx = big - c;
            vy = b;
          }
          const double len = std::hypot(vx, vy);
          if (!(len > 0)) {
            vx = std::abs(a) >= std::abs(c) ? 1 : 0;
            vy = 1 - vx;
          } else {
            vx /= len;
            vy /= len;
          }
          // One sign for every normal, so the tie rule of the suppression is the same on both
          // pixels of a line that falls between two pixel rows.
          if (vx < 0 || (vx == 0 && vy < 0)) {
            vx = -vx;
            vy = -vy;
          }
          out.strength.data[i] = float(strength);
          normal_x[i] = float(vx);
          normal_y[i] = float(vy);
          double theta = std::atan2(vx, -vy);  // the line runs perpendicular to the normal
          theta = std::fmod(theta, pi);
          if (theta < 0) theta += pi;
          if (theta >= pi) theta -= pi;
          out.orientation.data[i] = float(theta);
        },
        32768);
  }
  if (!params.non_maximum_suppression) return out;
  // Keep pixels whose strength is a maximum across the line (bilinear samples one pixel away).
  auto sample = [&](double x, double y) { return sample_bilinear(out.strength, x, y); };
  float_image suppressed(W, H, 1, 0.0f);
  parallel_for(
      0, std::size_t(H),
      [&](std::size_t yy) {
        const int y = int(yy);
        for (int x = 0; x < W; ++x) {
          const std::size_t i = out.strength.index(x, y);
          const float v = out.strength.data[i];
          if (!(v > 0)) continue;
          bool keep = true;
          for (int k = 1; k <= std::max(1, params.suppression_radius) && keep; ++k) {
            const double a = sample(x + k * normal_x[i], y + k * normal_y[i]);
            const double b = sample(x - k * normal_x[i], y - k * normal_y[i]);
            keep = double(v) >= a && double(v) > b;
          }
          if (keep) suppressed.data[i] = v;
        }
      },
      rows_per_task(W));
  out.strength = std::move(suppressed);
  return out;
}

/// The ridge detector as an edge_detector.
inline edge_detector ridge_detector(const ridge_params& params = {}) {
  return [params](const float_image& image) { return detect_ridges(image, params); };
}

}  // namespace geomhair
