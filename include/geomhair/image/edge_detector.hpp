#pragma once
/// \file edge_detector.hpp
/// The interface every 2D line detector of the orientation path implements: an image in, an
/// edge strength map (and optionally a per-pixel orientation and confidence) out.
///
/// A detector is any callable `edge_response(const float_image& image)`. The image is the
/// single-channel head-light render in [0, 1] (a detector that wants colour, like TEED,
/// replicates the channel). `strength` must be single-channel, of the image's size, larger
/// where a line is more likely (any scale: it is thresholded with Otsu; a neural detector
/// returns its probability map). `orientation` (radians in [0, pi), line direction with
/// theta = atan2(dy, dx), x right, y down; NaN where unknown) and `confidence` are optional:
/// leave them empty when the detector has none (the orientation then comes from the skeleton
/// paths, as in the paper).

#include <functional>
#include <string>

#include "../core/error.hpp"
#include "../render/image.hpp"

namespace geomhair {

/// What an edge detector returns.
struct edge_response {
  float_image strength;     ///< W by H, single channel
  float_image orientation;  ///< empty, or W by H line angles in [0, pi)
  float_image confidence;   ///< empty, or W by H in [0, 1]
};

/// Any line detector: image in, response out.
using edge_detector = std::function<edge_response(const float_image& image)>;

/// Throws unless `response` fits an image of width by height (see the file comment).
inline void validate_edge_response(const edge_response& response, int width, int height,
                                   const std::string& where = "edge detector") {
  auto fits = [&](const float_image& img) {
    return img.width == width && img.height == height && img.channels == 1 &&
           img.data.size() == std::size_t(width) * std::size_t(height);
  };
  if (!fits(response.strength)) throw error("strength map does not match the image size", where);
  if (!response.orientation.empty() && !fits(response.orientation))
    throw error("orientation map does not match the image size", where);
  if (!response.confidence.empty() && !fits(response.confidence))
    throw error("confidence map does not match the image size", where);
}

}  // namespace geomhair
