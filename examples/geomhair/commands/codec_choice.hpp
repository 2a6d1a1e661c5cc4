#pragma once
// The driver's codec names: `pca-v0` (the PCA codec v0 the library embeds), `learned` (the
// built-in learned codec, models/strand_codec.safetensors), `default` (the codec reconstruct
// uses when --codec is not given) or a codec file (PCA or learned, told apart by its metadata).

#include <memory>
#include <string>

#include <geomhair/recon/codec_io.hpp>
#include <geomhair/recon/pca_codec_v0.hpp>

#include "embedded_models.hpp"

namespace geomhair_cli {

/// What `default` means: the learned codec only where bench_reconstruct showed it better (see README).
inline const char* default_codec_name() { return "pca-v0"; }

struct codec_choice {
  std::string path;    ///< a file, or empty
  std::string bytes;   ///< built-in bytes (the learned codec or PCA v0), or empty
  std::string source;  ///< for errors
  std::string label;   ///< what was chosen
};

inline codec_choice resolve_codec_choice(std::string name) {
  codec_choice c;
  if (name.empty() || name == "default") name = default_codec_name();
  c.label = name;
  if (name == "pca-v0") {
    c.bytes = geomhair::pca_codec_v0_bytes();
    c.source = "embedded codec v0";
    return c;
  }
  if (name == "learned") {
    const auto m = embedded_model("strand_codec");
    if (!m)
      throw geomhair::error("this build has no built-in learned codec (models/strand_codec.safetensors)",
                            "--codec learned");
    c.bytes = std::string(*m);
    c.source = "built-in strand_codec.safetensors";
    return c;
  }
  c.path = name;
  return c;
}

inline std::unique_ptr<geomhair::strand_codec> load_codec_choice(const std::string& name) {
  const codec_choice c = resolve_codec_choice(name);
  if (!c.path.empty()) return geomhair::read_strand_codec(c.path);
  return geomhair::parse_strand_codec(c.bytes, c.source);
}

}  // namespace geomhair_cli
