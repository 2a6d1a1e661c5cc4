#pragma once
/// \file threshold.hpp
/// Otsu's threshold, as `skimage.filters.threshold_otsu` computes it for float64 images (to the
/// bit): a histogram of `bins` equal bins over [min, max] (numpy.histogram's binning), the
/// between-class variance maximised over the cuts between bins, the threshold the centre of the
/// last bin of the lower class; foreground is value > threshold.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "../core/error.hpp"
#include "../render/image.hpp"

namespace geomhair {

/// Otsu threshold of the finite values in `values` (bins >= 2). When all values are equal
/// that value is returned; throws when there is no finite value.
inline double otsu_threshold(const std::vector<float>& values, int bins = 256) {
  if (bins < 2) throw error("need at least 2 bins", "otsu_threshold");
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  std::size_t n = 0;
  for (float v : values)
    if (std::isfinite(v)) {
      lo = std::min(lo, double(v));
      hi = std::max(hi, double(v));
      ++n;
    }
  if (n == 0) throw error("no finite value to threshold", "otsu_threshold");
  if (!(hi > lo)) return lo;
  // numpy.histogram's binning, to the bit: edges = linspace(lo, hi, bins + 1), a first guess
  // from the scaled value, corrected against the edges; the last bin is closed.
  const std::size_t nb = std::size_t(bins);
  std::vector<double> edges(nb + 1), counts(nb, 0.0), centres(nb);
  const double step = (hi - lo) / bins;
  for (int b = 0; b < bins; ++b) edges[std::size_t(b)] = double(b) * step + lo;
  edges[std::size_t(bins)] = hi;
  for (int b = 0; b < bins; ++b) centres[std::size_t(b)] = (edges[std::size_t(b)] + edges[std::size_t(b) + 1]) / 2;
  const double norm = bins / (hi - lo);
  for (float f : values) {
    if (!std::isfinite(f)) continue;
    const double v = f;
    int b = int((v - lo) * norm);
    if (b == bins) --b;
    if (v < edges[std::size_t(b)]) --b;
    if (v >= edges[std::size_t(b) + 1] && b != bins - 1) ++b;
    counts[std::size_t(b)] += 1;
  }
  std::vector<double> weight1(nb), mean1(nb), weight2(nb), mean2(nb);
  double w = 0, m = 0;
  for (int b = 0; b < bins; ++b) {
    w += counts[std::size_t(b)];
    m += counts[std::size_t(b)] * centres[std::size_t(b)];
    weight1[std::size_t(b)] = w;
    mean1[std::size_t(b)] = w > 0 ? m / w : 0;
  }
  w = m = 0;
  for (int b = bins - 1; b >= 0; --b) {
    w += counts[std::size_t(b)];
    m += counts[std::size_t(b)] * centres[std::size_t(b)];
    weight2[std::size_t(b)] = w;
    mean2[std::size_t(b)] = w > 0 ? m / w : 0;
  }
  int best = 0;
  double best_variance = -1;
  for (int b = 0; b + 1 < bins; ++b) {
    const double d = mean1[std::size_t(b)] - mean2[std::size_t(b) + 1];
    const double variance = (weight1[std::size_t(b)] * weight2[std::size_t(b) + 1]) * (d * d);
    if (variance > best_variance) {
      best_variance = variance;
      best = b;
    }
  }
  return centres[std::size_t(best)];
}

/// Otsu threshold of a single-channel image, over the pixels where `mask` (same size, may be
/// null) is non-zero.
inline double otsu_threshold(const float_image& img, const byte_image* mask = nullptr, int bins = 256) {
  if (img.channels != 1) throw error("needs a single-channel image", "otsu_threshold");
  if (mask && (mask->width != img.width || mask->height != img.height || mask->channels != 1))
    throw error("mask size differs from the image's", "otsu_threshold");
  std::vector<float> values;
  values.reserve(img.data.size());
  for (std::size_t i = 0; i < img.data.size(); ++i)
    if (!mask || mask->data[i]) values.push_back(img.data[i]);
  return otsu_threshold(values, bins);
}

/// 1 where img > threshold (and mask, when given, is non-zero), else 0.
inline byte_image threshold_image(const float_image& img, double threshold, const byte_image* mask = nullptr) {
  if (img.channels != 1) throw error("needs a single-channel image", "threshold_image");
  byte_image out(img.width, img.height, 1, 0);
  for (std::size_t i = 0; i < img.data.size(); ++i)
    out.data[i] = double(img.data[i]) > threshold && (!mask || mask->data[i]);
  return out;
}

}  // namespace geomhair
