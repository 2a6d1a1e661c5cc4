#pragma once
/// \file image.hpp
/// Images: a width by height grid of pixels with interleaved channels, stored row by row.
///
/// Pixel (x, y) is column x (0 at the left) of row y (0 at the top); channel c of it is
/// `data[(y * width + x) * channels + c]`. In camera coordinates pixel (x, y) covers the square
/// [x, x + 1) by [y, y + 1), so its centre is (x + 0.5, y + 0.5) (see camera.hpp).
/// Float images hold linear values, normally in [0, 1]; byte images hold 0..255.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "../core/error.hpp"

namespace geomhair {

/// A width by height image with `channels` interleaved channels of type T.
template <class T>
struct image {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<T> data;  ///< width * height * channels values, row by row

  image() = default;
  /// A width by height image with `channels` channels, every value `fill`.
  image(int width_, int height_, int channels_ = 1, T fill = T())
      : width(width_), height(height_), channels(channels_) {
    if (width_ < 0 || height_ < 0 || channels_ < 1 || channels_ > 4)
      throw error(
          "bad image size " + std::to_string(width_) + "x" + std::to_string(height_) + "x" + std::to_string(channels_),
          "image");
    data.assign(std::size_t(width_) * std::size_t(height_) * std::size_t(channels_), fill);
  }

  bool empty() const { return width == 0 || height == 0; }
  /// width * height.
  std::size_t pixel_count() const { return std::size_t(width) * std::size_t(height); }
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  /// Index of pixel (x, y) in [0, pixel_count()).
  std::size_t index(int x, int y) const { return std::size_t(y) * std::size_t(width) + std::size_t(x); }

  T& operator()(int x, int y, int c = 0) { return data[index(x, y) * std::size_t(channels) + std::size_t(c)]; }
  const T& operator()(int x, int y, int c = 0) const {
    return data[index(x, y) * std::size_t(channels) + std::size_t(c)];
  }
  /// Channel c of the pixel with index i (i = y * width + x).
  T& at_index(std::size_t i, int c = 0) { return data[i * std::size_t(channels) + std::size_t(c)]; }
  const T& at_index(std::size_t i, int c = 0) const { return data[i * std::size_t(channels) + std::size_t(c)]; }

  void fill(T value) { std::fill(data.begin(), data.end(), value); }
};

/// Rows per task for a parallel loop over the rows of a `width`-wide image, so each task
/// covers about `pixels_per_task` pixels (small images then run on one thread: starting
/// threads costs more than they save there).
inline std::size_t rows_per_task(int width, std::size_t pixels_per_task = 32768) {
  const std::size_t w = width > 0 ? std::size_t(width) : 1;
  return std::max<std::size_t>(1, pixels_per_task / w);
}

using float_image = image<float>;
using byte_image = image<std::uint8_t>;

/// 8-bit copy of a float image: each value clamped to [0, 1], times 255, rounded.
/// NaN becomes 0.
inline byte_image to_byte_image(const float_image& in) {
  byte_image out(in.width, in.height, in.channels);
  for (std::size_t i = 0; i < in.data.size(); ++i) {
    const float v = in.data[i];
    const float c = v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f;  // NaN fails v > 0 and maps to 0
    out.data[i] = static_cast<std::uint8_t>(std::lround(c * 255.0f));
  }
  return out;
}

/// Float copy of a byte image, values divided by 255.
inline float_image to_float_image(const byte_image& in) {
  float_image out(in.width, in.height, in.channels);
  for (std::size_t i = 0; i < in.data.size(); ++i) out.data[i] = float(in.data[i]) * (1.0f / 255.0f);
  return out;
}

/// One channel of an image as a single-channel image.
template <class T>
image<T> image_channel(const image<T>& in, int c) {
  if (c < 0 || c >= in.channels) throw error("channel " + std::to_string(c) + " out of range", "image_channel");
  image<T> out(in.width, in.height, 1);
  for (std::size_t i = 0; i < in.pixel_count(); ++i) out.data[i] = in.at_index(i, c);
  return out;
}

/// Grey version of a float image: single channel as is; RGB / RGBA by the Rec. 601 luma weights
/// (0.299, 0.587, 0.114; alpha ignored); two channels (grey + alpha) keep the grey.
inline float_image to_grey(const float_image& in) {
  if (in.channels == 1) return in;
  float_image out(in.width, in.height, 1);
  for (std::size_t i = 0; i < in.pixel_count(); ++i) {
    if (in.channels < 3) {
      out.data[i] = in.at_index(i, 0);
    } else {
      out.data[i] = 0.299f * in.at_index(i, 0) + 0.587f * in.at_index(i, 1) + 0.114f * in.at_index(i, 2);
    }
  }
  return out;
}

/// An RGB image from a single-channel one (the value copied to all three channels).
inline float_image grey_to_rgb(const float_image& in) {
  if (in.channels != 1) throw error("expected a single-channel image", "grey_to_rgb");
  float_image out(in.width, in.height, 3);
  for (std::size_t i = 0; i < in.pixel_count(); ++i)
    for (int c = 0; c < 3; ++c) out.at_index(i, c) = in.data[i];
  return out;
}

/// Rescales a single-channel image linearly so its finite values span [0, 1] (constant images
/// become 0); non-finite values become 0.
inline float_image normalize_range(const float_image& in) {
  float lo = INFINITY, hi = -INFINITY;
  for (float v : in.data)
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  float_image out(in.width, in.height, in.channels, 0.0f);
  if (!(hi > lo)) return out;
  const float scale = 1.0f / (hi - lo);
  for (std::size_t i = 0; i < in.data.size(); ++i)
    out.data[i] = std::isfinite(in.data[i]) ? (in.data[i] - lo) * scale : 0.0f;
  return out;
}

}  // namespace geomhair
