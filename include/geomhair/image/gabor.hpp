#pragma once
/// \file gabor.hpp
/// The Gabor orientation filter bank of prior hair reconstruction methods (NeuralHaircut's
/// calc_orientation_maps.py), the baseline detector: grey image, difference of Gaussians
/// (0.4, 10), then `orientations` filters, each the real part of skimage's gabor_kernel with
/// frequency 0.23, sigma_x 1.8, sigma_y 2.4 at kernel angle pi - theta_i (theta_i = i pi / n),
/// convolved with wrap-around edges; the orientation is that of the filter with the largest
/// |response|, the strength that |response|, and the confidence comes from the
/// response-weighted angular variance V = sum_i d(theta, theta_i)^2 |F_i| / sum_i |F_i|.
///
/// Angles are reported in geomhair's convention (line direction, atan2(dy, dx), y down): the
/// kernel at angle phi oscillates along (cos phi, sin phi), so its stripes run at phi + pi/2,
/// i.e. at pi/2 - theta_i. Confidence is 1 - V / (pi^2 / 12) clamped to [0, 1] (pi^2 / 12 is V
/// for responses equal in every direction).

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

/// Settings of the Gabor bank (defaults: NeuralHaircut's).
struct gabor_params {
  int orientations = 180;
  double frequency = 0.23;
  double sigma_x = 1.8, sigma_y = 2.4;
  double dog_low = 0.4, dog_high = 10;  ///< difference-of-Gaussians pre-filter; dog_high <= 0 skips it
  double n_stds = 3;                    ///< kernel half-size in standard deviations (skimage's default)
};

/// One real Gabor kernel (skimage.filters.gabor_kernel(frequency, theta, sigma_x=, sigma_y=).real):
/// rows are y from -y0 to y0, columns x from -x0 to x0. `half_width` and `half_height` get x0, y0.
inline std::vector<double> gabor_kernel_real(double frequency, double theta, double sigma_x, double sigma_y,
                                             double n_stds, int& half_width, int& half_height) {
  const double ct = std::cos(theta), st = std::sin(theta);
  half_width = int(std::ceil(std::max({std::abs(n_stds * sigma_x * ct), std::abs(n_stds * sigma_y * st), 1.0})));
  half_height = int(std::ceil(std::max({std::abs(n_stds * sigma_y * ct), std::abs(n_stds * sigma_x * st), 1.0})));
  std::vector<double> k(std::size_t(2 * half_width + 1) * std::size_t(2 * half_height + 1));
  std::size_t i = 0;
  for (int y = -half_height; y <= half_height; ++y)
    for (int x = -half_width; x <= half_width; ++x) {
      const double rx = x * ct + y * st, ry = -x * st + y * ct;
      k[i++] = std::exp(-0.5 * (rx * rx / (sigma_x * sigma_x) + ry * ry / (sigma_y * sigma_y))) *
               std::cos(2 * pi * frequency * rx) / (2 * pi * sigma_x * sigma_y);
    }
  return k;
}

namespace detail {

struct gabor_bank {
  std::vector<std::vector<float>> kernels;
  std::vector<int> half_width, half_height;
  std::vector<double> theta;  // NeuralHaircut's theta_i
  int pad = 0;
};

inline gabor_bank make_gabor_bank(const gabor_params& p) {
  if (p.orientations < 2 || p.orientations > 3600) throw error("orientations must be in [2, 3600]", "gabor");
  if (!(p.frequency > 0 && p.sigma_x > 0 && p.sigma_y > 0 && p.n_stds > 0))
    throw error("bad Gabor parameters", "gabor");
  gabor_bank bank;
  for (int i = 0; i < p.orientations; ++i) {
    const double theta = pi * i / p.orientations;
    int hw = 0, hh = 0;
    const auto k = gabor_kernel_real(p.frequency, pi - theta, p.sigma_x, p.sigma_y, p.n_stds, hw, hh);
    bank.kernels.emplace_back(k.begin(), k.end());
    bank.half_width.push_back(hw);
    bank.half_height.push_back(hh);
    bank.theta.push_back(theta);
    bank.pad = std::max({bank.pad, hw, hh});
  }
  return bank;
}

// The pre-filtered image with `pad` pixels of wrap-around border on every side.
inline std::vector<float> wrap_padded(const float_image& img, int pad) {
  const int W = img.width, H = img.height, PW = W + 2 * pad;
  std::vector<float> out(std::size_t(PW) * std::size_t(H + 2 * pad));
  for (int y = -pad; y < H + pad; ++y)
    for (int x = -pad; x < W + pad; ++x)
      out[std::size_t(y + pad) * std::size_t(PW) + std::size_t(x + pad)] = img(((x % W) + W) % W, ((y % H) + H) % H);
  return out;
}

inline float_image gabor_prefilter(const float_image& image, const gabor_params& p) {
  if (image.channels != 1) throw error("needs a single-channel image", "gabor");
  if (p.dog_high > 0) return difference_of_gaussians(image, p.dog_low, p.dog_high);
  return image;
}

// Orientation, strength and confidence from the |responses| of one pixel.
inline void gabor_pick(const gabor_bank& bank, const float* response, float& orientation, float& strength,
                       float& confidence) {
  const std::size_t n = bank.kernels.size();
  std::size_t best = 0;
  double total = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (response[i] > response[best]) best = i;
    total += response[i];
  }
  const double theta = bank.theta[best];
  double variance = 0;
  if (total > 0)
    for (std::size_t i = 0; i < n; ++i) {
      double d = std::abs(theta - bank.theta[i]);
      d = std::min(d, pi - d);
      variance += d * d * response[i] / total;
    }
  else variance = pi * pi / 12;
  double angle = 0.5 * pi - theta;
  if (angle < 0) angle += pi;
  orientation = float(angle);
  strength = response[best];
  confidence = float(std::clamp(1.0 - variance / (pi * pi / 12), 0.0, 1.0));
}

}  // namespace detail

/// The Gabor bank's orientation, strength (max |response|) and confidence at every pixel of a
/// single-channel image.
inline edge_response detect_gabor(const float_image& image, const gabor_params& params = {}) {
  const detail::gabor_bank bank = detail::make_gabor_bank(params);
  const float_image pre = detail::gabor_prefilter(image, params);
  const int W = image.width, H = image.height, pad = bank.pad, PW = W + 2 * pad;
  edge_response out;
  out.strength = float_image(W, H, 1, 0.0f);
  out.orientation = float_image(W, H, 1, 0.0f);
  out.confidence = float_image(W, H, 1, 0.0f);
  if (image.empty()) return out;
  const std::vector<float> padded = detail::wrap_padded(pre, pad);
  const std::size_t n = bank.kernels.size();
  // Row by row: all filters' |responses| for the row's pixels, then the pick per pixel.
  parallel_for(
      0, std::size_t(H),
      [&](std::size_t yy) {
        const int y = int(yy);
        std::vector<float> response(n * static_cast<std::size_t>(W)), acc(static_cast<std::size_t>(W));
        for (std::size_t f = 0; f < n; ++f) {
          const int hw = bank.half_width[f], hh = bank.half_height[f], kw = 2 * hw + 1;
          const float* k = bank.kernels[f].data();
          std::fill(acc.begin(), acc.end(), 0.0f);
          // Convolution (not correlation): out(x) = sum k(dx, dy) in(x - dx, y - dy). The real
          // Gabor kernel is point-symmetric, so this equals the correlation; pair +d and -d taps.
          for (int dy = -hh; dy <= 0; ++dy) {
            const int last_dx = dy == 0 ? 0 : hw;
            for (int dx = -hw; dx <= last_dx; ++dx) {
              const float w = k[std::size_t(dy + hh) * std::size_t(kw) + std::size_t(dx + hw)];
              const float* a = padded.data() + std::size_t(y + pad + dy) * std::size_t(PW) + std::size_t(pad + dx);
              const float* b = padded.data() + std::size_t(y + pad - dy) * std::size_t(PW) + std::size_t(pad - dx);
              if (dy == 0 && dx == 0) {
                for (int x = 0; x < W; ++x) acc[std::size_t(x)] += w * a[x];
              } else {
                for (int x = 0; x < W; ++x) acc[std::size_t(x)] += w * (a[x] + b[x]);
              }
            }
          }
          for (int x = 0; x < W; ++x) response[std::size_t(x) * n + f] = std::abs(acc[std::size_t(x)]);
        }
        for (int x = 0; x < W; ++x)
          detail::gabor_pick(bank, response.data() + std::size_t(x) * n, out.orientation(x, y), out.strength(x, y),
                             out.confidence(x, y));
      },
      rows_per_task(W, 512));
  return out;
}

/// The Gabor bank at one pixel (x, y) of a single-channel image: same numbers as detect_gabor
/// there, computed directly (for spot checks and sparse use).
inline void gabor_at(const float_image& image, int x, int y, float& orientation, float& strength, float& confidence,
                     const gabor_params& params = {}) {
  if (!image.contains(x, y)) throw error("pixel out of range", "gabor_at");
  const detail::gabor_bank bank = detail::make_gabor_bank(params);
  const float_image pre = detail::gabor_prefilter(image, params);
  const int W = image.width, H = image.height;
  std::vector<float> response(bank.kernels.size());
  for (std::size_t f = 0; f < bank.kernels.size(); ++f) {
    const int hw = bank.half_width[f], hh = bank.half_height[f], kw = 2 * hw + 1;
    double acc = 0;
    for (int dy = -hh; dy <= hh; ++dy)
      for (int dx = -hw; dx <= hw; ++dx)
        acc += double(bank.kernels[f][std::size_t(dy + hh) * std::size_t(kw) + std::size_t(dx + hw)]) *
               pre((((x - dx) % W) + W) % W, (((y - dy) % H) + H) % H);
    response[f] = float(std::abs(acc));
  }
  detail::gabor_pick(bank, response.data(), orientation, strength, confidence);
}

/// The Gabor bank as an edge_detector.
inline edge_detector gabor_detector(const gabor_params& params = {}) {
  return [params](const float_image& image) { return detect_gabor(image, params); };
}

}  // namespace geomhair
