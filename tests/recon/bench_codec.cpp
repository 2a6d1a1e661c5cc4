// bench_codec: the learned strand codec against the PCA codec v0.
//
// 1. Held-out reconstruction error (encode then decode) per procedural family
//    (strand_families.hpp's validation streams, never trained on) and on real strands
//    (../shared/data: CT2Hair Bangs and Curly subsets, TressFX Ratboy and ponytail tail; frames
//    from the strands alone, see codec_rows_from_strands).
// 2. Decode throughput: N latents (standard normal) decoded by ours and by a PyTorch copy of the
//    same decoder (tests/recon/bench_codec_peer.py, same weights, same threads), with a parity
//    check (max |ours − peer| / max |peer| ≤ 1e-5). Last line: bench_codec: ours=SECONDS
//    peer=SECONDS ratio=peer/ours.
//
//   bench_codec [--quick] [--codec FILE] [--strands N] [--decode N] [--threads T] [--no-peer]

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include <geomhair/core/file_io.hpp>
#include <geomhair/core/parallel.hpp>
#include <geomhair/core/random.hpp>
#include <geomhair/core/stopwatch.hpp>
#include <geomhair/recon/codec_train.hpp>
#include <geomhair/recon/learned_codec.hpp>
#include <geomhair/recon/pca_codec_v0.hpp>
#include <geomhair/strands/strand_io.hpp>

#include "geomhair_test.hpp"

namespace {

double number_after(const std::string& text, const std::string& key) {
  const std::size_t at = text.find("\"" + key + "\"");
  if (at == std::string::npos) return -1;
  const std::size_t colon = text.find(':', at);
  return std::atof(text.c_str() + colon + 1);
}

// TressFX .tfx (v3: float3 positions after a 296-byte header; v4: float4 at the header's offset).
geomhair::strand_set read_tfx(const std::string& path) {
  const std::string bytes = geomhair::read_file(path);
  if (bytes.size() < 16) throw geomhair::error("too short for a .tfx", path);
  float version;
  std::uint32_t count, per, offset;
  std::memcpy(&version, bytes.data(), 4);
  std::memcpy(&count, bytes.data() + 4, 4);
  std::memcpy(&per, bytes.data() + 8, 4);
  std::memcpy(&offset, bytes.data() + 12, 4);
  const int stride = version >= 4.0f ? 4 : 3;
  const std::size_t start = version >= 4.0f ? offset : 296;
  if (start + std::size_t(count) * per * stride * 4 > bytes.size()) throw geomhair::error("truncated .tfx", path);
  geomhair::strand_set s;
  s.counts.assign(count, int(per));
  s.points.resize(Eigen::Index(count) * per, 3);
  for (std::size_t i = 0; i < std::size_t(count) * per; ++i)
    for (int c = 0; c < 3; ++c) {
      float v;
      std::memcpy(&v, bytes.data() + start + (i * stride + c) * 4, 4);
      s.points(Eigen::Index(i), c) = v;
    }
  return s;
}

double mean_length_mm(const geomhair::strand_rows& X) {
  double sum = 0;
  const int L = int(X.cols() / 3);
  for (Eigen::Index r = 0; r < X.rows(); ++r)
    for (int j = 1; j < L; ++j) sum += (X.row(r).segment(3 * j, 3) - X.row(r).segment(3 * (j - 1), 3)).norm();
  return X.rows() ? sum / double(X.rows()) * 1000 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false, peer = true;
  std::string codec_path = geomhair_test::source_dir() + "/models/strand_codec.safetensors";
  int strands = -1, decode_n = -1, threads = 2;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_codec: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--quick") quick = true;
    else if (a == "--no-peer") peer = false;
    else if (a == "--codec") codec_path = value();
    else if (a == "--strands") strands = std::atoi(value().c_str());
    else if (a == "--decode") decode_n = std::atoi(value().c_str());
    else if (a == "--threads") threads = std::atoi(value().c_str());
    else {
      std::fprintf(stderr, "bench_codec: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (strands < 1) strands = quick ? 200 : 2000;
  if (decode_n < 1) decode_n = quick ? 8000 : 60000;
  if (!std::filesystem::exists(codec_path)) {
    std::printf("GEOMHAIR_SKIPPED: no learned codec at %s\n", codec_path.c_str());
    return 0;
  }
  geomhair::set_thread_count(threads);
  const geomhair::learned_strand_codec learned = geomhair::read_learned_codec(codec_path);
  const geomhair::pca_strand_codec pca = geomhair::default_pca_codec();
  const int L = learned.points_per_strand();
  std::printf("bench_codec: %s (%zu parameters) vs pca-v0, %d threads\n", codec_path.c_str(),
              learned.parameters().size(), geomhair::thread_count());
  std::printf("held-out reconstruction error, mean point distance (p90) and median segment angle:\n");
  std::printf("  %-18s %7s %9s %18s %18s %7s\n", "set", "strands", "length", "learned", "pca-v0", "pca/ours");
  auto row = [&](const std::string& name, const geomhair::strand_rows& X) {
    const geomhair::codec_error a = geomhair::measure_codec(learned, X), b = geomhair::measure_codec(pca, X);
    std::printf("  %-18s %7zu %6.0f mm %6.3f (%6.3f) %4.1f° %6.3f (%6.3f) %4.1f° %6.2fx\n", name.c_str(), a.strands,
                mean_length_mm(X), a.mean_mm, a.p90_mm, a.median_angle_deg, b.mean_mm, b.p90_mm, b.median_angle_deg,
                b.mean_mm / std::max(a.mean_mm, 1e-12));
  };
  for (geomhair::strand_family f : geomhair::all_strand_families()) {
    geomhair::strand_rows X;
    geomhair::validation_strands(f, strands, L, X);
    row(geomhair::strand_family_name(f), X);
  }
  struct real_set {
    const char* name;
    std::string path;
    double mm_per_unit;
  };
  const std::vector<real_set> reals = {
      {"real Bangs_100", geomhair_test::shared_data("hairutil/Bangs_100.hair"), 1.0},
      {"real Curly_100", geomhair_test::shared_data("hairutil/Curly_100.ply"), 1.0},
      {"real TressFX ratboy", geomhair_test::shared_data("real/tressfx_ratboy/Ratboy_mohawk.tfx"), 10.0},
      {"real TressFX tail", geomhair_test::shared_data("real/tressfx_ponytail/tail.tfx"), 10.0},
  };
  for (const real_set& r : reals) {
    if (!std::filesystem::exists(r.path)) {
      std::printf("  %-18s (absent: %s)\n", r.name, r.path.c_str());
      continue;
    }
    const geomhair::strand_set set = r.path.size() > 4 && r.path.substr(r.path.size() - 4) == ".tfx"
                                         ? read_tfx(r.path)
                                         : geomhair::read_strands(r.path);
    row(r.name, geomhair::codec_rows_from_strands(set, L, r.mm_per_unit));
  }

  // Decode throughput.
  geomhair::strand_rows Z(decode_n, learned.latent_size()), X;
  geomhair::rng g(11);
  for (Eigen::Index i = 0; i < Z.size(); ++i) Z.data()[i] = float(g.normal());
  const int reps = quick ? 3 : 5;
  double ours = 1e300;
  for (int r = 0; r < reps + 1; ++r) {
    geomhair::stopwatch clock;
    learned.decode(Z, X);
    if (r > 0) ours = std::min(ours, clock.seconds());
  }
  double pca_seconds = 1e300;
  {
    geomhair::strand_rows Y;
    for (int r = 0; r < reps; ++r) {
      geomhair::stopwatch clock;
      pca.decode(Z, Y);
      pca_seconds = std::min(pca_seconds, clock.seconds());
    }
  }
  std::printf("decode %d strands: learned %.3f s (%.0f strands/s), pca-v0 %.3f s, %d threads\n", decode_n, ours,
              decode_n / ours, pca_seconds, geomhair::thread_count());
  if (!peer || !geomhair_test::python_has("torch numpy")) {
    std::printf("GEOMHAIR_SKIPPED: no PyTorch peer\n");
    return 0;
  }
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("bench_codec_" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(dir);
  {
    std::string bytes(reinterpret_cast<const char*>(Z.data()), std::size_t(Z.size()) * 4);
    geomhair::write_file_atomically(dir + "/z.f32", bytes);
  }
  const std::string cmd = "'" + geomhair_test::python() + "' '" + geomhair_test::source_dir() +
                          "/tests/recon/bench_codec_peer.py' " + std::to_string(geomhair::thread_count()) + " '" +
                          codec_path + "' '" + dir + "/z.f32' " + std::to_string(decode_n) + " '" + dir + "/x.f32' " +
                          std::to_string(reps);
  std::string out;
  const int status = geomhair_test::run(cmd, &out);
  const double peer_s = number_after(out, "decode_seconds");
  if (status != 0 || peer_s <= 0) {
    std::printf("%s\nGEOMHAIR_SKIPPED: the PyTorch peer did not run\n", out.c_str());
    return 0;
  }
  const std::string px = geomhair::read_file(dir + "/x.f32");
  std::filesystem::remove_all(dir);
  if (px.size() != std::size_t(X.size()) * 4) {
    std::printf("bench_codec: FAILED: the peer wrote %zu bytes, expected %zu\n", px.size(), std::size_t(X.size()) * 4);
    return 1;
  }
  double max_diff = 0, max_abs = 0;
  for (Eigen::Index i = 0; i < X.size(); ++i) {
    float p;
    std::memcpy(&p, px.data() + std::size_t(i) * 4, 4);
    max_diff = std::max(max_diff, double(std::abs(p - X.data()[i])));
    max_abs = std::max(max_abs, double(std::abs(p)));
  }
  const double rel = max_diff / std::max(max_abs, 1e-30);
  std::printf("parity with the PyTorch decoder: max |ours - peer| / max |peer| = %.2e (limit 1e-5) %s\n", rel,
              rel <= 1e-5 ? "ok" : "FAILED");
  std::printf("peer: %s\n", out.c_str());
  std::printf("bench_codec: ours=%.4f peer=%.4f ratio=%.3f\n", ours, peer_s, peer_s / ours);
  return rel <= 1e-5 ? 0 : 1;
}
