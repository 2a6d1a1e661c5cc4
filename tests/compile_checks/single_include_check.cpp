// The generated single header must compile alone (no include/ on the path) and work; so must the
// opt-in embedded codec v0 on top of it.
#include <geomhair/geomhair.hpp>
#include <geomhair/pca_codec_v0.hpp>

#include <cstdio>

int main() {
  geomhair::rng random(7);
  const double x = random.uniform();
  if (!(x >= 0.0 && x < 1.0)) return 1;
  const geomhair::pca_strand_codec codec = geomhair::default_pca_codec();
  if (codec.latent_size() != 64) return 1;
  std::printf("geomhair %s single header OK (codec v0: %d latents)\n", geomhair::version_string, codec.latent_size());
  return 0;
}
