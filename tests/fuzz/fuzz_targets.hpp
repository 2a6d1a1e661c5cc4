#pragma once
// The readers the fuzzer drives, by target name: shared by tests/fuzz/fuzz_readers.cpp and the
// regression test of its findings (tests/hostile/fuzz_regressions.cpp).

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include <geomhair/core/error.hpp>
#include <geomhair/core/json.hpp>
#include <geomhair/mesh/obj.hpp>
#include <geomhair/mesh/off.hpp>
#include <geomhair/mesh/ply_mesh.hpp>
#include <geomhair/nn/safetensors.hpp>
#include <geomhair/recon/pca_codec_io.hpp>
#include <geomhair/render/png.hpp>
#include <geomhair/strands/hair_format.hpp>
#include <geomhair/strands/npy_format.hpp>
#include <geomhair/strands/obj_strands_format.hpp>
#include <geomhair/strands/ply_strands_format.hpp>
#include <geomhair/strands/tfx_format.hpp>
#include <geomhair/strands/usc_data_format.hpp>
#include <geomhair/strands/usda_format.hpp>

namespace geomhair_fuzz {

enum class target {
  obj,
  ply,
  off,
  hair,
  data,
  bin,
  npy,
  usda,
  ply_strands,
  obj_strands,
  safetensors,
  png,
  json,
  codec,
  tfx
};

/// Parses a target name; false when unknown.
inline bool choose(const char* name, target& chosen) {
  static const struct {
    const char* name;
    target t;
  } table[] = {{"obj", target::obj},
               {"ply", target::ply},
               {"off", target::off},
               {"hair", target::hair},
               {"data", target::data},
               {"bin", target::bin},
               {"npy", target::npy},
               {"usda", target::usda},
               {"ply_strands", target::ply_strands},
               {"obj_strands", target::obj_strands},
               {"safetensors", target::safetensors},
               {"png", target::png},
               {"json", target::json},
               {"codec", target::codec},
               {"tfx", target::tfx}};
  for (const auto& e : table)
    if (std::strcmp(e.name, name) == 0) {
      chosen = e.t;
      return true;
    }
  return false;
}

/// Runs the reader of `chosen` on `bytes`: returns, or throws geomhair::error.
inline void run(target chosen, std::string_view bytes) {
  const std::string name = "fuzz-input";
  switch (chosen) {
    case target::obj:
      (void)geomhair::parse_obj(bytes, name);
      break;
    case target::ply: {
      const geomhair::ply_data ply = geomhair::parse_ply(bytes, name, geomhair::ply_mesh_read_options());
      (void)geomhair::mesh_from_ply(ply, name);
      break;
    }
    case target::off:
      (void)geomhair::parse_off(bytes, name);
      break;
    case target::hair:
      (void)geomhair::read_hair_bytes(bytes, name);
      break;
    case target::data:
      (void)geomhair::read_usc_data_bytes(bytes, name);
      break;
    case target::bin:
      (void)geomhair::read_ct2hair_bytes(bytes, name);
      break;
    case target::npy:
      (void)geomhair::read_npy_strands_bytes(bytes, name, 0);
      break;
    case target::usda:
      (void)geomhair::read_usda_strands_text(bytes, name);
      break;
    case target::tfx:
      (void)geomhair::read_tfx_bytes(bytes, name);
      break;
    case target::ply_strands:
      (void)geomhair::read_ply_strands_bytes(bytes, name, 4);
      break;
    case target::obj_strands:
      (void)geomhair::read_obj_strands_text(bytes, name);
      break;
    case target::safetensors:
      (void)geomhair::nn::parse_safetensors(bytes, name);
      break;
    case target::png:
      (void)geomhair::decode_image_float(bytes, name);
      break;
    case target::json:
      (void)geomhair::json::parse(bytes, name).dump(2);
      break;
    case target::codec:
      (void)geomhair::parse_pca_codec(bytes, name);
      break;
  }
}

}  // namespace geomhair_fuzz
