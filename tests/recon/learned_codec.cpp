// The learned strand codec: procedural strand families, gradients against finite differences,
// save/load round trip, a training smoke test, and the shipped weights.

#include "geomhair_test.hpp"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>

#include <geomhair/core/file_io.hpp>
#include <geomhair/core/random.hpp>
#include <geomhair/recon/codec_train.hpp>
#include <geomhair/recon/learned_codec.hpp>
#include <geomhair/recon/pca_codec_v0.hpp>
#include <geomhair/strands/strand_families.hpp>

namespace {

geomhair::codec_train_params tiny_params() {
  geomhair::codec_train_params p;
  p.config.points_per_strand = 12;
  p.config.latent = 4;
  p.config.hidden = 16;
  p.batch = 32;
  p.steps = 150;
  p.lr = 1e-2;
  p.seed = 5;
  return p;
}

}  // namespace

TEST_CASE("strand families: root at the origin, requested length, reproducible, varied") {
  for (geomhair::strand_family f : geomhair::all_strand_families()) {
    geomhair::strand_rows A, B;
    geomhair::validation_strands(f, 50, 100, A);
    geomhair::validation_strands(f, 50, 100, B);
    CHECK((A - B).cwiseAbs().maxCoeff() == 0.0f);
    REQUIRE(A.allFinite());
    for (int r = 0; r < A.rows(); ++r) {
      CHECK(A.row(r).head(3).norm() == 0.0f);
      double len = 0, hi = 0;
      std::vector<double> segs;
      for (int j = 1; j < 100; ++j) {
        const double seg = (A.row(r).segment(3 * j, 3) - A.row(r).segment(3 * (j - 1), 3)).norm();
        len += seg;
        hi = std::max(hi, seg);
        segs.push_back(seg);
      }
      const bool smooth = f == geomhair::strand_family::straight || f == geomhair::strand_family::wavy ||
                          f == geomhair::strand_family::clumped;
      CHECK(len > (smooth ? 0.019 : 0.01));  // chords of detail below the point spacing are shorter than its arc
      CHECK(len < 0.8001);
      // Evenly spaced by arc length of the fine curve: on smooth families most chords equal the
      // spacing (frizz, coils and braids, and the occasional sharp gravity turn, have detail below
      // the point spacing, where chords are shorter).
      std::nth_element(segs.begin(), segs.begin() + 49, segs.end());
      if (smooth) CHECK(segs[49] > 0.8 * hi);
    }
  }
  // The training stream differs from the validation one and mixes the families.
  geomhair::strand_rows T;
  geomhair::training_strands(1, 0, 64, 100, T);
  int seen[geomhair::strand_family_count] = {};
  for (int i = 0; i < 64; ++i) seen[int(geomhair::training_family(1, std::uint64_t(i)))]++;
  for (int c : seen) CHECK(c > 0);
}

TEST_CASE("learned codec: decode_backward and training gradients match finite differences") {
  geomhair::codec_train_params p = tiny_params();
  geomhair::codec_train_state s = geomhair::start_codec_training(p);
  const auto& codec = s.codec;
  const int L = p.config.points_per_strand, C = p.config.latent;
  geomhair::rng g(3);
  geomhair::strand_rows Z(3, C), W(3, 3 * L), dZ;
  for (int i = 0; i < Z.size(); ++i) Z.data()[i] = float(g.normal());
  for (int i = 0; i < W.size(); ++i) W.data()[i] = float(g.normal());
  codec.decode_backward(Z, W, dZ);
  auto f = [&](const geomhair::strand_rows& z) {
    geomhair::strand_rows X;
    codec.decode(z, X);
    return double((X.cast<double>().array() * W.cast<double>().array()).sum());
  };
  for (int i = 0; i < Z.size(); ++i) {
    geomhair::strand_rows a = Z, b = Z;
    const float h = 1e-2f;
    a.data()[i] += h;
    b.data()[i] -= h;
    const double fd = (f(a) - f(b)) / (2.0 * h);
    CHECK(std::abs(fd - dZ.data()[i]) <= 2e-3 * (1 + std::abs(fd)));
  }
  // Parameter gradient of the full training loss (encoder, noise, decoder, KL).
  geomhair::strand_rows X, eps;
  geomhair::codec_training_batch(p, 0, X, eps);
  X = X.topRows(6).eval();
  eps = eps.topRows(6).eval();
  std::vector<float> grad, scratch;
  geomhair::codec_loss_and_gradient(codec, p, X, eps, grad);
  geomhair::learned_strand_codec probe = codec;
  int checked = 0, close = 0;
  for (std::size_t i = 0; i < grad.size(); i += 7) {
    const float keep = probe.parameters()[i];
    const float h = 1e-2f * std::max(1.0f, std::abs(keep));
    probe.parameters()[i] = keep + h;
    const double up = geomhair::codec_loss_and_gradient(probe, p, X, eps, scratch).loss;
    probe.parameters()[i] = keep - h;
    const double down = geomhair::codec_loss_and_gradient(probe, p, X, eps, scratch).loss;
    probe.parameters()[i] = keep;
    const double fd = (up - down) / (2.0 * h);
    close += std::abs(fd - grad[i]) <= 0.05 * (std::abs(fd) + std::abs(grad[i])) + 1e-3 * (1 + std::abs(fd));
    ++checked;
  }
  CHECK(checked > 50);
  CHECK(close >= int(0.95 * checked));  // float finite differences of a float network
  // Along the gradient: the directional derivative is |g|².
  double g2 = 0;
  for (float v : grad) g2 += double(v) * v;
  const double step = 1e-3 / std::sqrt(g2);
  std::vector<float> base = codec.parameters();
  for (std::size_t i = 0; i < grad.size(); ++i) probe.parameters()[i] = float(base[i] + step * grad[i]);
  const double up = geomhair::codec_loss_and_gradient(probe, p, X, eps, scratch).loss;
  for (std::size_t i = 0; i < grad.size(); ++i) probe.parameters()[i] = float(base[i] - step * grad[i]);
  const double down = geomhair::codec_loss_and_gradient(probe, p, X, eps, scratch).loss;
  CHECK((up - down) / (2 * step) == doctest::Approx(g2).epsilon(0.02));
}

TEST_CASE("learned codec: save/load round trip and one-line errors") {
  geomhair::codec_train_params p = tiny_params();
  geomhair::codec_train_state s = geomhair::start_codec_training(p);
  const std::string bytes = geomhair::learned_codec_bytes(s.codec);
  const geomhair::learned_strand_codec back = geomhair::parse_learned_codec(bytes, "mem.safetensors");
  CHECK(back.parameters() == s.codec.parameters());
  CHECK(back.latent_size() == 4);
  CHECK(back.points_per_strand() == 12);
  CHECK(geomhair::learned_codec_bytes(back) == bytes);
  // A corrupted value, a wrong format.
  std::string bad = bytes;
  const float nan = std::nanf("");
  std::memcpy(&bad[bad.size() - 4], &nan, 4);
  CHECK_THROWS_WITH_AS(geomhair::parse_learned_codec(bad, "bad.safetensors"), doctest::Contains("bad.safetensors"),
                       geomhair::error);
  CHECK_THROWS_WITH_AS(geomhair::parse_learned_codec(bad, "bad.safetensors"), doctest::Contains("non-finite"),
                       geomhair::error);
  const std::string other =
      geomhair::nn::safetensors_bytes({{"x", geomhair::nn::tensor(geomhair::nn::tensor_shape{1})}});
  CHECK_THROWS_WITH_AS(geomhair::parse_learned_codec(other, "x.safetensors"), doctest::Contains("x.safetensors"),
                       geomhair::error);
}

TEST_CASE("learned codec: training smoke test (loss decreases, deterministic, exact resume)") {
  geomhair::codec_train_params p = tiny_params();
  auto run = [&](std::int64_t stop_at, geomhair::codec_train_state* resume_from) {
    geomhair::codec_train_state s = resume_from ? *resume_from : geomhair::start_codec_training(p);
    while (s.step < stop_at) geomhair::codec_train_step(s, p);
    return s;
  };
  // Loss on a fixed held-out batch, before and after.
  geomhair::strand_rows V, zero;
  geomhair::validation_strands(geomhair::strand_family::wavy, 64, p.config.points_per_strand, V);
  zero = geomhair::strand_rows::Zero(V.rows(), p.config.latent);
  std::vector<float> grad;
  const geomhair::codec_train_state s0 = geomhair::start_codec_training(p);
  const double before = geomhair::codec_loss_and_gradient(s0.codec, p, V, zero, grad).loss;
  const geomhair::codec_train_state a = run(p.steps, nullptr);
  const double after = geomhair::codec_loss_and_gradient(a.codec, p, V, zero, grad).loss;
  CHECK(after < 0.7 * before);
  const geomhair::codec_train_state b = run(p.steps, nullptr);
  CHECK(geomhair::learned_codec_bytes(a.codec) == geomhair::learned_codec_bytes(b.codec));
  // Interrupted at step 67, checkpointed through bytes, resumed: the same result.
  geomhair::codec_train_state half = run(67, nullptr);
  const std::string ckpt = geomhair::codec_checkpoint_bytes(half, p);
  geomhair::codec_train_state resumed = geomhair::load_codec_checkpoint(ckpt, p, "ckpt");
  CHECK(resumed.step == 67);
  const geomhair::codec_train_state c = run(p.steps, &resumed);
  CHECK(geomhair::learned_codec_bytes(c.codec) == geomhair::learned_codec_bytes(a.codec));
  // A checkpoint of other settings is refused.
  geomhair::codec_train_params q = p;
  q.seed = 6;
  CHECK_THROWS_AS(geomhair::load_codec_checkpoint(ckpt, q, "ckpt"), geomhair::error);
}

TEST_CASE("learned codec: the shipped weights load and reproduce the recorded validation error") {
  const std::string path = geomhair_test::source_dir() + "/models/strand_codec.safetensors";
  REQUIRE(std::filesystem::exists(path));
  const geomhair::learned_strand_codec codec = geomhair::read_learned_codec(path);
  CHECK(codec.latent_size() == 64);
  CHECK(codec.points_per_strand() == 100);
  CHECK(std::filesystem::file_size(path) <= 4u * 1024u * 1024u);
  // models/README.md: held-out curly strands (validation_strands, 2000), mean point error.
  geomhair::strand_rows X;
  geomhair::validation_strands(geomhair::strand_family::curly, 2000, 100, X);
  const geomhair::codec_error e = geomhair::measure_codec(codec, X);
  const double recorded_mm = 0.257;
  CHECK(e.mean_mm == doctest::Approx(recorded_mm).epsilon(0.01));
  // And it beats the PCA codec v0 on them.
  CHECK(e.mean_mm < geomhair::measure_codec(geomhair::default_pca_codec(), X).mean_mm);
}
