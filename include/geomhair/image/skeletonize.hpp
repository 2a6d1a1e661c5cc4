#pragma once
/// \file skeletonize.hpp
/// 2D thinning of binary images, bit-identical to scikit-image's `skimage.morphology.skeletonize`
/// (method "zhang", the 2D default; scikit-image 0.19).
///
/// The algorithm is Zhang-Suen's two-subiteration parallel thinning driven by scikit-image's
/// 256-entry lookup table (which differs from textbook Zhang-Suen in 25 entries; that is what
/// keeps staircase diagonals one pixel thin): each pixel's 8 neighbours (bits 1, 2, 4, ... 128 for
/// NW, N, NE, E, SE, S, SW, W) index the table, whose entry 1 marks pixels removable in the
/// first subiteration, 2 in the second, 3 in both. Within a subiteration every decision uses
/// the image as it was at its start; the passes alternate until a full iteration removes
/// nothing. Pixels outside the image count as background.
///
/// Instead of scanning the whole image in every subiteration, this implementation keeps, per
/// subiteration kind, a worklist of the pixels whose neighbourhood changed since they were last
/// examined for that kind (initially every foreground pixel the table does not protect), so the
/// cost follows the border, not the area. Which pixels a subiteration removes is exactly the
/// same, so the result is the same to the bit.

#include <cstdint>
#include <vector>

#include "../core/error.hpp"
#include "../render/image.hpp"

namespace geomhair {

namespace detail {

// scikit-image 0.19, skimage/morphology/_skeletonize_cy.pyx, `_fast_skeletonize`.
inline const std::uint8_t* skeleton_lut() {
  static const std::uint8_t lut[256] = {
      0, 0, 0, 1, 0, 0, 1, 3, 0, 0, 3, 1, 1, 0, 1, 3, 0, 0, 0, 0, 0, 0, 0, 0, 2, 0, 2, 0, 3, 0, 3, 3, 0, 0, 0, 0, 0,
      0, 0, 0, 3, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 2, 0, 0, 0, 3, 0, 2, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
      0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 2, 0, 0, 0, 2, 0, 0,
      0, 3, 0, 0, 0, 0, 0, 0, 0, 3, 0, 0, 0, 3, 0, 2, 0, 0, 0, 3, 1, 0, 0, 1, 3, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0,
      0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 3, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0,
      0, 0, 0, 0, 0, 0, 0, 2, 3, 1, 3, 0, 0, 1, 3, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
      0, 0, 2, 3, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 3, 3, 0, 1, 0, 0, 0, 0, 2, 2, 0, 0, 2, 0, 0, 0};
  return lut;
}

}  // namespace detail

/// Skeleton of a binary image: `binary` is single-channel, any non-zero pixel is foreground.
/// Returns an image of the same size holding 1 on the skeleton and 0 elsewhere.
inline byte_image skeletonize(const byte_image& binary) {
  if (binary.channels != 1) throw error("skeletonize needs a single-channel image", "skeletonize");
  const int W = binary.width, H = binary.height;
  if (binary.empty()) return byte_image(W, H, 1, 0);
  // One byte per pixel of the image with one pixel of background around it (no bounds checks):
  // bit 0 foreground, bit 1 queued for the first subiteration kind, bit 2 for the second.
  // The same buffer becomes the output at the end, so the only large allocation is this one.
  const std::size_t stride = std::size_t(W) + 2;
  const std::size_t padded = stride * (std::size_t(H) + 2);
  if (padded > std::size_t(UINT32_MAX)) throw error("image too large", "skeletonize");
  std::vector<std::uint8_t> state(padded, 0);
  for (int y = 0; y < H; ++y) {
    const std::uint8_t* in = binary.data.data() + std::size_t(y) * std::size_t(W);
    std::uint8_t* row = state.data() + (std::size_t(y) + 1) * stride + 1;
    for (int x = 0; x < W; ++x) row[x] = in[x] != 0;
  }

  const std::uint8_t* lut = detail::skeleton_lut();
  const std::ptrdiff_t s = std::ptrdiff_t(stride);
  const std::ptrdiff_t offsets[8] = {-s - 1, -s, -s + 1, 1, s + 1, s, s - 1, -1};  // bit k of the code
  auto code = [&](std::size_t i) {
    const std::uint8_t* p = state.data() + i;
    return (p[-s - 1] & 1) | ((p[-s] & 1) << 1) | ((p[-s + 1] & 1) << 2) | ((p[1] & 1) << 3) | ((p[s + 1] & 1) << 4) |
           ((p[s] & 1) << 5) | ((p[s - 1] & 1) << 6) | ((p[-1] & 1) << 7);
  };

  std::vector<std::uint32_t> worklist[2];
  for (std::size_t y = 1; y <= std::size_t(H); ++y)
    for (std::size_t i = y * stride + 1, end = i + std::size_t(W); i < end; ++i)
      if (state[i] && lut[code(i)] != 0) {
        worklist[0].push_back(std::uint32_t(i));
        state[i] = 1 | 2 | 4;
      }
  worklist[1] = worklist[0];

  std::vector<std::uint32_t> current, removed;
  int empty_passes = 0;
  for (int pass = 0; empty_passes < 2; pass ^= 1) {
    current.swap(worklist[pass]);
    worklist[pass].clear();
    const std::uint8_t kind = std::uint8_t(pass + 1), queued_bit = std::uint8_t(2u << pass);
    removed.clear();
    for (std::uint32_t i : current) {
      state[i] &= std::uint8_t(~queued_bit);
      if (!(state[i] & 1)) continue;
      const std::uint8_t type = lut[code(i)];
      if (type == kind || type == 3) removed.push_back(i);
    }
    current.clear();
    if (removed.empty()) {
      ++empty_passes;
      continue;
    }
    empty_passes = 0;
    for (std::uint32_t i : removed) state[i] = 0;
    // The neighbours of removed pixels have new codes: examine them again in both kinds.
    for (std::uint32_t i : removed)
      for (std::ptrdiff_t o : offsets) {
        const std::size_t j = std::size_t(std::ptrdiff_t(i) + o);
        const std::uint8_t v = state[j];
        if (!(v & 1)) continue;
        if (!(v & 2)) worklist[0].push_back(std::uint32_t(j));
        if (!(v & 4)) worklist[1].push_back(std::uint32_t(j));
        state[j] = 1 | 2 | 4;
      }
  }
  // Compact the padded rows into the output in place (row y moves to a lower offset).
  for (std::size_t y = 0; y < std::size_t(H); ++y) {
    const std::uint8_t* from = state.data() + (y + 1) * stride + 1;
    std::uint8_t* to = state.data() + y * std::size_t(W);
    for (std::size_t x = 0; x < std::size_t(W); ++x) to[x] = from[x] & 1;
  }
  state.resize(std::size_t(W) * std::size_t(H));
  byte_image out;
  out.width = W;
  out.height = H;
  out.channels = 1;
  out.data = std::move(state);
  return out;
}

}  // namespace geomhair
