#pragma once
/// \file morphology.hpp
/// Binary morphology on single-channel byte images (any non-zero pixel is foreground; results
/// hold 1 and 0): rectangular dilation, erosion and closing, hole filling, connected components,
/// small-component removal, and the silhouette clean-up of the GeomHair research code.
///
/// Rectangular windows run as two 1D sliding-window passes, so their cost does not depend on
/// the window size. A k-pixel window covers offsets [-(k/2), k - 1 - k/2] for dilation and the
/// mirrored offsets for erosion, so closing does not shift even windows.

#include <algorithm>
#include <cstdint>
#include <vector>

#include "../core/error.hpp"
#include "../render/image.hpp"

namespace geomhair {

namespace detail {

inline void require_binary(const byte_image& img, const char* where) {
  if (img.channels != 1) throw error("needs a single-channel image", where);
  if (img.pixel_count() > std::size_t(UINT32_MAX)) throw error("image too large (over 2^32 pixels)", where);
}

// 1D pass over lines (rows when horizontal, else columns): out = 1 where the window
// [i - before, i + after] holds any foreground (dilate) or only foreground (erode; pixels
// outside the image count as `outside`).
inline void window_pass(const std::vector<std::uint8_t>& in, std::vector<std::uint8_t>& out, int width, int height,
                        bool horizontal, int before, int after, bool erode, bool outside) {
  const int length = horizontal ? width : height, lines = horizontal ? height : width;
  const std::size_t step = horizontal ? 1 : std::size_t(width);
  std::vector<int> prefix(std::size_t(length) + 1);
  for (int l = 0; l < lines; ++l) {
    const std::size_t base = horizontal ? std::size_t(l) * std::size_t(width) : std::size_t(l);
    prefix[0] = 0;
    for (int i = 0; i < length; ++i)
      prefix[std::size_t(i) + 1] = prefix[std::size_t(i)] + (in[base + std::size_t(i) * step] != 0);
    for (int i = 0; i < length; ++i) {
      const int lo = i - before, hi = i + after;
      const int clo = std::max(lo, 0), chi = std::min(hi, length - 1);
      const int inside = prefix[std::size_t(chi) + 1] - prefix[std::size_t(clo)];
      const int window = hi - lo + 1, in_image = chi - clo + 1;
      bool value;
      if (erode) value = inside == in_image && (outside || in_image == window);
      else value = inside > 0 || (outside && in_image < window);
      out[base + std::size_t(i) * step] = value;
    }
  }
}

inline byte_image rectangle_op(const byte_image& in, int kx, int ky, bool erode, bool outside, const char* where) {
  require_binary(in, where);
  if (kx < 1 || ky < 1) throw error("window size must be at least 1", where);
  byte_image out(in.width, in.height, 1, 0);
  if (in.empty()) return out;
  std::vector<std::uint8_t> tmp(in.data.size());
  // Dilation reaches i + o for o in [-(k/2), k - 1 - k/2], i.e. looks back k - 1 - k/2 and ahead
  // k/2; erosion uses the mirrored window.
  const int bx = erode ? kx / 2 : kx - 1 - kx / 2, ax = erode ? kx - 1 - kx / 2 : kx / 2;
  const int by = erode ? ky / 2 : ky - 1 - ky / 2, ay = erode ? ky - 1 - ky / 2 : ky / 2;
  window_pass(in.data, tmp, in.width, in.height, true, bx, ax, erode, outside);
  window_pass(tmp, out.data, in.width, in.height, false, by, ay, erode, outside);
  return out;
}

}  // namespace detail

/// Dilation by a kx by ky rectangle (outside the image is background).
inline byte_image dilate(const byte_image& binary, int kx, int ky) {
  return detail::rectangle_op(binary, kx, ky, false, false, "dilate");
}

/// Erosion by a kx by ky rectangle; `outside_is_foreground` decides whether the image border
/// erodes (false, the default) or not.
inline byte_image erode(const byte_image& binary, int kx, int ky, bool outside_is_foreground = false) {
  return detail::rectangle_op(binary, kx, ky, true, outside_is_foreground, "erode");
}

/// Closing (dilation then erosion) by a kx by ky rectangle, of the image as if it continued
/// with background beyond its border (it is padded by the window size, closed, cropped), so
/// shapes near the border are closed like shapes anywhere else.
inline byte_image close(const byte_image& binary, int kx, int ky) {
  detail::require_binary(binary, "close");
  if (kx < 1 || ky < 1) throw error("window size must be at least 1", "close");
  if (binary.empty()) return byte_image(binary.width, binary.height, 1, 0);
  byte_image padded(binary.width + 2 * kx, binary.height + 2 * ky, 1, 0);
  for (int y = 0; y < binary.height; ++y)
    for (int x = 0; x < binary.width; ++x) padded(x + kx, y + ky) = binary(x, y) != 0;
  const byte_image closed = erode(dilate(padded, kx, ky), kx, ky);
  byte_image out(binary.width, binary.height, 1, 0);
  for (int y = 0; y < binary.height; ++y)
    for (int x = 0; x < binary.width; ++x) out(x, y) = closed(x + kx, y + ky);
  return out;
}

/// Pixels reachable from the image border through background (4-connected): the "outside".
inline byte_image outside_region(const byte_image& binary) {
  detail::require_binary(binary, "outside_region");
  const int W = binary.width, H = binary.height;
  byte_image out(W, H, 1, 0);
  std::vector<std::uint32_t> stack;
  auto push = [&](int x, int y) {
    const std::size_t i = binary.index(x, y);
    if (binary.data[i] || out.data[i]) return;
    out.data[i] = 1;
    stack.push_back(std::uint32_t(i));
  };
  for (int x = 0; x < W; ++x) {
    push(x, 0);
    push(x, H - 1);
  }
  for (int y = 0; y < H; ++y) {
    push(0, y);
    push(W - 1, y);
  }
  while (!stack.empty()) {
    const std::uint32_t i = stack.back();
    stack.pop_back();
    const int x = int(i % std::uint32_t(W)), y = int(i / std::uint32_t(W));
    if (x > 0) push(x - 1, y);
    if (x + 1 < W) push(x + 1, y);
    if (y > 0) push(x, y - 1);
    if (y + 1 < H) push(x, y + 1);
  }
  return out;
}

/// Fills the holes of a binary image: everything not reachable from the border through
/// background becomes foreground.
inline byte_image fill_holes(const byte_image& binary) {
  byte_image out = outside_region(binary);
  for (auto& v : out.data) v = !v;
  return out;
}

/// Labels the connected components of the foreground (8-connected unless `connectivity` is 4):
/// returns labels (-1 background, 0..count-1 in raster order of first pixel) and sets `count`.
inline std::vector<std::int32_t> connected_components(const byte_image& binary, int& count, int connectivity = 8) {
  detail::require_binary(binary, "connected_components");
  if (connectivity != 4 && connectivity != 8) throw error("connectivity must be 4 or 8", "connected_components");
  const int W = binary.width, H = binary.height;
  std::vector<std::int32_t> label(binary.pixel_count(), -1);
  std::vector<std::uint32_t> stack;
  count = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const std::size_t start = binary.index(x, y);
      if (!binary.data[start] || label[start] >= 0) continue;
      const std::int32_t id = count++;
      label[start] = id;
      stack.push_back(std::uint32_t(start));
      while (!stack.empty()) {
        const std::uint32_t i = stack.back();
        stack.pop_back();
        const int px = int(i % std::uint32_t(W)), py = int(i / std::uint32_t(W));
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            if ((dx == 0 && dy == 0) || (connectivity == 4 && dx != 0 && dy != 0)) continue;
            const int nx = px + dx, ny = py + dy;
            if (nx < 0 || ny < 0 || nx >= W || ny >= H) continue;
            const std::size_t j = binary.index(nx, ny);
            if (!binary.data[j] || label[j] >= 0) continue;
            label[j] = id;
            stack.push_back(std::uint32_t(j));
          }
      }
    }
  return label;
}

/// Removes the foreground components (8-connected unless `connectivity` is 4) with fewer than
/// `min_pixels` pixels.
inline byte_image remove_small_components(const byte_image& binary, std::size_t min_pixels, int connectivity = 8) {
  int count = 0;
  const std::vector<std::int32_t> label = connected_components(binary, count, connectivity);
  std::vector<std::size_t> size(std::size_t(count), 0);
  for (std::int32_t l : label)
    if (l >= 0) ++size[std::size_t(l)];
  byte_image out(binary.width, binary.height, 1, 0);
  for (std::size_t i = 0; i < label.size(); ++i)
    out.data[i] = label[i] >= 0 && size[std::size_t(label[i])] >= min_pixels;
  return out;
}

/// How remove_outer_boundary finds the silhouette.
struct outer_boundary_params {
  int close_size = 40;  ///< closing window that turns the edge map into a solid silhouette
  int band_size = 7;    ///< width of the band around the silhouette's outline that is removed
};

/// Removes the silhouette's outer outline from an edge map, as the GeomHair research code does:
/// the edges are closed (close_size square), the outside is flood-filled from the image border,
/// its rim (outside pixels next to the silhouette) is dilated by a band_size square and
/// subtracted. With `silhouette` (e.g. the rendered coverage mask) the outside comes from it
/// instead of from closing the edges.
inline byte_image remove_outer_boundary(const byte_image& edges, const outer_boundary_params& params = {},
                                        const byte_image* silhouette = nullptr) {
  detail::require_binary(edges, "remove_outer_boundary");
  if (silhouette && (silhouette->width != edges.width || silhouette->height != edges.height))
    throw error("silhouette size differs from the edge map's", "remove_outer_boundary");
  const byte_image outside =
      outside_region(silhouette ? *silhouette : close(edges, params.close_size, params.close_size));
  // Rim: outside pixels with a 4-neighbour that is not outside (the image border counts as outside).
  const int W = edges.width, H = edges.height;
  byte_image rim(W, H, 1, 0);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      if (!outside(x, y)) continue;
      const bool inner = (x > 0 && !outside(x - 1, y)) || (x + 1 < W && !outside(x + 1, y)) ||
                         (y > 0 && !outside(x, y - 1)) || (y + 1 < H && !outside(x, y + 1));
      rim(x, y) = inner;
    }
  const byte_image band = dilate(rim, params.band_size, params.band_size);
  byte_image out(W, H, 1, 0);
  for (std::size_t i = 0; i < out.data.size(); ++i) out.data[i] = edges.data[i] && !band.data[i];
  return out;
}

}  // namespace geomhair
