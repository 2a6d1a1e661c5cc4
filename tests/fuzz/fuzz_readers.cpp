// Coverage-guided fuzzing of every reader (clang's libFuzzer), one binary for all of them: the
// environment variable GEOMHAIR_FUZZ_TARGET picks the reader (obj ply off hair data bin npy usda
// ply_strands obj_strands safetensors png json codec). A reader may only return or throw
// geomhair::error; anything else (a crash, a sanitizer report, another exception, a leak, a
// timeout, more than -rss_limit_mb) is a finding. Built and run by .ci/fuzz; seeds in
// tests/fuzz/corpus/<target>/.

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
#include <geomhair/strands/usc_data_format.hpp>
#include <geomhair/strands/usda_format.hpp>

namespace {

enum class target { obj, ply, off, hair, data, bin, npy, usda, ply_strands, obj_strands, safetensors, png, json, codec };

target chosen = target::obj;

bool choose(const char* name) {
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
               {"codec", target::codec}};
  for (const auto& e : table)
    if (std::strcmp(e.name, name) == 0) {
      chosen = e.t;
      return true;
    }
  return false;
}

void run(std::string_view bytes) {
  const std::string name = "fuzz-input";
  switch (chosen) {
    case target::obj: (void)geomhair::parse_obj(bytes, name); break;
    case target::ply: {
      const geomhair::ply_data ply = geomhair::parse_ply(bytes, name, geomhair::ply_mesh_read_options());
      (void)geomhair::mesh_from_ply(ply, name);
      break;
    }
    case target::off: (void)geomhair::parse_off(bytes, name); break;
    case target::hair: (void)geomhair::read_hair_bytes(bytes, name); break;
    case target::data: (void)geomhair::read_usc_data_bytes(bytes, name); break;
    case target::bin: (void)geomhair::read_ct2hair_bytes(bytes, name); break;
    case target::npy: (void)geomhair::read_npy_strands_bytes(bytes, name, 0); break;
    case target::usda: (void)geomhair::read_usda_strands_text(bytes, name); break;
    case target::ply_strands: (void)geomhair::read_ply_strands_bytes(bytes, name, 4); break;
    case target::obj_strands: (void)geomhair::read_obj_strands_text(bytes, name); break;
    case target::safetensors: (void)geomhair::nn::parse_safetensors(bytes, name); break;
    case target::png: (void)geomhair::decode_image_float(bytes, name); break;
    case target::json: (void)geomhair::json::parse(bytes, name).dump(2); break;
    case target::codec: (void)geomhair::parse_pca_codec(bytes, name); break;
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* name = std::getenv("GEOMHAIR_FUZZ_TARGET");
  if (!name || !choose(name)) {
    std::fprintf(stderr,
                 "set GEOMHAIR_FUZZ_TARGET to one of obj ply off hair data bin npy usda ply_strands obj_strands "
                 "safetensors png json codec\n");
    std::exit(2);
  }
  // Small limits keep every execution fast; the checks are the same at any limit.
  setenv("GEOMHAIR_MAX_IMAGE_PIXELS", "1048576", 0);
  setenv("GEOMHAIR_MAX_MESH_ELEMENTS", "1000000", 0);
  setenv("GEOMHAIR_MAX_STRAND_POINTS", "1000000", 0);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    run(std::string_view(reinterpret_cast<const char*>(data), size));
  } catch (const geomhair::error&) {
    // refused with a message: the expected outcome for bad input
  }
  return 0;
}
