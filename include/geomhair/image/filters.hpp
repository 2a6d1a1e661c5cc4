#pragma once
/// \file filters.hpp
/// Linear filters on single-channel float images: Gaussian blur (as scipy.ndimage's
/// gaussian_filter: kernel radius round(4 sigma), edges replicated), difference of Gaussians,
/// and Gaussian derivatives for Hessians.

#include <algorithm>
#include <cmath>
#include <vector>

#include "../core/error.hpp"
#include "../core/parallel.hpp"
#include "../render/image.hpp"

namespace geomhair {

namespace detail {

// Sampled, normalised Gaussian (order 0) or its first or second derivative, radius
// round(truncate * sigma) like scipy.ndimage (derivatives are normalised so that they give the
// exact derivative of a polynomial of that order).
inline std::vector<double> gaussian_kernel(double sigma, int order, double truncate = 4.0) {
  const int radius = std::max(1, int(truncate * sigma + 0.5));
  std::vector<double> k(std::size_t(2 * radius + 1));
  double sum = 0;
  for (int i = -radius; i <= radius; ++i) {
    const double v = std::exp(-0.5 * i * i / (sigma * sigma));
    k[std::size_t(i + radius)] = v;
    sum += v;
  }
  for (auto& v : k) v /= sum;
  if (order == 0) return k;
  std::vector<double> d(k.size());
  for (int i = -radius; i <= radius; ++i) {
    const double g = k[std::size_t(i + radius)], s2 = sigma * sigma;
    d[std::size_t(i + radius)] = order == 1 ? -i / s2 * g : (i * i - s2) / (s2 * s2) * g;
  }
  if (order == 2) {
    // Zero response to constants and the exact second derivative of x^2 / 2.
    double mean = 0, second = 0;
    for (double v : d) mean += v;
    mean /= double(d.size());
    for (int i = -radius; i <= radius; ++i) {
      d[std::size_t(i + radius)] -= mean;
      second += d[std::size_t(i + radius)] * 0.5 * i * i;
    }
    for (auto& v : d) v /= second;
  } else {
    double first = 0;
    for (int i = -radius; i <= radius; ++i) first += d[std::size_t(i + radius)] * -double(i);
    // correlation with the kernel of f(x) = x must give 1 at every point
    for (auto& v : d) v /= -first;
  }
  return d;
}

// Separable correlation: out(x, y) = sum_ij ky[j] kx[i] in(x + i - rx, y + j - ry), edges replicated.
inline float_image separable_filter(const float_image& in, const std::vector<double>& kx,
                                    const std::vector<double>& ky) {
  if (in.channels != 1) throw error("needs a single-channel image", "separable_filter");
  const int W = in.width, H = in.height;
  float_image tmp(W, H, 1, 0.0f), out(W, H, 1, 0.0f);
  if (in.empty()) return out;
  const int rx = int(kx.size() / 2), ry = int(ky.size() / 2);
  parallel_for(
      0, std::size_t(H),
      [&](std::size_t yy) {
        const int y = int(yy);
        std::vector<float> row(std::size_t(W + 2 * rx));
        for (int x = -rx; x < W + rx; ++x) row[std::size_t(x + rx)] = in(std::clamp(x, 0, W - 1), y);
        for (int x = 0; x < W; ++x) {
          double acc = 0;
          for (std::size_t i = 0; i < kx.size(); ++i) acc += kx[i] * row[std::size_t(x) + i];
          tmp(x, y) = float(acc);
        }
      },
      rows_per_task(W));
  parallel_for(
      0, std::size_t(H),
      [&](std::size_t yy) {
        const int y = int(yy);
        std::vector<double> acc(std::size_t(W), 0.0);
        for (std::size_t j = 0; j < ky.size(); ++j) {
          const int sy = std::clamp(y + int(j) - ry, 0, H - 1);
          const float* src = tmp.data.data() + std::size_t(sy) * std::size_t(W);
          const double w = ky[j];
          for (int x = 0; x < W; ++x) acc[std::size_t(x)] += w * src[x];
        }
        for (int x = 0; x < W; ++x) out(x, y) = float(acc[std::size_t(x)]);
      },
      rows_per_task(W));
  return out;
}

}  // namespace detail

/// Gaussian blur with standard deviation `sigma` pixels (kernel radius round(4 sigma), edges
/// replicated, as scipy.ndimage.gaussian_filter with mode "nearest").
inline float_image gaussian_blur(const float_image& img, double sigma) {
  if (!(sigma > 0)) throw error("sigma must be positive", "gaussian_blur");
  const auto k = detail::gaussian_kernel(sigma, 0);
  return detail::separable_filter(img, k, k);
}

/// Difference of Gaussians: blur(low_sigma) - blur(high_sigma) (skimage's difference_of_gaussians
/// on a grey image).
inline float_image difference_of_gaussians(const float_image& img, double low_sigma, double high_sigma) {
  const float_image a = gaussian_blur(img, low_sigma), b = gaussian_blur(img, high_sigma);
  float_image out(img.width, img.height, 1);
  for (std::size_t i = 0; i < out.data.size(); ++i) out.data[i] = a.data[i] - b.data[i];
  return out;
}

/// Second derivatives of the image blurred at `sigma`: Ixx, Ixy, Iyy (x right, y down).
inline void gaussian_hessian(const float_image& img, double sigma, float_image& xx, float_image& xy, float_image& yy) {
  if (!(sigma > 0)) throw error("sigma must be positive", "gaussian_hessian");
  const auto g0 = detail::gaussian_kernel(sigma, 0), g1 = detail::gaussian_kernel(sigma, 1),
             g2 = detail::gaussian_kernel(sigma, 2);
  xx = detail::separable_filter(img, g2, g0);
  yy = detail::separable_filter(img, g0, g2);
  xy = detail::separable_filter(img, g1, g1);
}

/// The single-channel image bilinearly interpolated at (x, y), clamped to the image.
inline double sample_bilinear(const float_image& img, double x, double y) {
  const int W = img.width, H = img.height;
  x = std::clamp(x, 0.0, double(W - 1));
  y = std::clamp(y, 0.0, double(H - 1));
  const int x0 = std::min(int(x), W - 2 < 0 ? 0 : W - 2), y0 = std::min(int(y), H - 2 < 0 ? 0 : H - 2);
  const int x1 = std::min(x0 + 1, W - 1), y1 = std::min(y0 + 1, H - 1);
  const double fx = x - x0, fy = y - y0;
  return (1 - fy) * ((1 - fx) * img(x0, y0) + fx * img(x1, y0)) + fy * ((1 - fx) * img(x0, y1) + fx * img(x1, y1));
}

}  // namespace geomhair
