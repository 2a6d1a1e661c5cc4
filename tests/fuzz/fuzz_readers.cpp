// Coverage-guided fuzzing of every reader (clang's libFuzzer), one binary for all of them: the
// environment variable GEOMHAIR_FUZZ_TARGET picks the reader (obj ply off hair data bin npy usda
// ply_strands obj_strands safetensors png json codec). A reader may only return or throw
// geomhair::error; anything else (a crash, a sanitizer report, another exception, a leak, a
// timeout, more than -rss_limit_mb) is a finding. Built and run by .ci/fuzz; seeds in
// tests/fuzz/corpus/<target>/.

#include <cstdio>
#include <cstdlib>

#include "fuzz_targets.hpp"

namespace {
geomhair_fuzz::target chosen = geomhair_fuzz::target::obj;
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* name = std::getenv("GEOMHAIR_FUZZ_TARGET");
  if (!name || !geomhair_fuzz::choose(name, chosen)) {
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
    geomhair_fuzz::run(chosen, std::string_view(reinterpret_cast<const char*>(data), size));
  } catch (const geomhair::error&) {
    // refused with a message: the expected outcome for bad input
  }
  return 0;
}
