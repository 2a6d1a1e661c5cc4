#pragma once
// The driver's 2D line detectors (`--detector ridge|gabor|teed`, `--teed FILE`): the Hessian
// ridge detector, the Gabor bank, or TEED with the weights of FILE or, without it, the built-in
// weights (models/teed.safetensors).

#include <memory>
#include <string>

#include <geomhair/core/file_io.hpp>
#include <geomhair/image/gabor.hpp>
#include <geomhair/image/ridge_detector.hpp>
#include <geomhair/image/teed_detector.hpp>

#include "../cli.hpp"
#include "embedded_models.hpp"

namespace geomhair_cli {

/// The detector the driver uses when --detector is not given.
inline const char* default_detector_name() { return "ridge"; }

/// TEED's weights: the file, or the built-in ones.
inline std::shared_ptr<geomhair::teed_model> load_teed_choice(const std::string& file) {
  if (!file.empty()) return geomhair::load_teed_model(geomhair::read_file(file), file);
  const auto m = embedded_model("teed");
  if (!m)
    throw usage_error(
        "--detector teed: this build has no built-in TEED weights (models/teed.safetensors); give --teed FILE");
  return geomhair::load_teed_model(*m, "built-in teed.safetensors");
}

/// The detector of `name` (ridge, gabor or teed); `teed_file` only for teed.
inline geomhair::edge_detector make_detector_choice(const std::string& name, const std::string& teed_file) {
  if (!teed_file.empty() && name != "teed") throw usage_error("--teed needs --detector teed");
  if (name == "gabor") return geomhair::gabor_detector();
  if (name == "teed") return geomhair::teed_detector(load_teed_choice(teed_file));
  return geomhair::ridge_detector();
}

}  // namespace geomhair_cli
