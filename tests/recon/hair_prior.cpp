// The hair prior: latent hair maps of procedural hairstyles, training (smoke, determinism,
// exact resume), save/load, the latent_prior's gradient, and the shipped weights.

#include "geomhair_test.hpp"

#include <cmath>
#include <filesystem>
#include <string>

#include <geomhair/recon/codec_io.hpp>
#include <geomhair/recon/hair_prior.hpp>
#include <geomhair/recon/hair_prompt.hpp>
#include <geomhair/recon/pca_codec_v0.hpp>
#include <geomhair/recon/prior_data.hpp>
#include <geomhair/recon/prior_train.hpp>
#include <geomhair/strands/resample_strands.hpp>

namespace {

const geomhair::strand_codec& shipped_codec() {
  static const auto codec =
      geomhair::read_strand_codec(geomhair_test::source_dir() + "/models/strand_codec.safetensors");
  return *codec;
}

geomhair::prior_train_params tiny_prior_params() {
  geomhair::prior_train_params p;
  p.config.size = 8;
  p.config.widths = {8, 16};
  p.config.norm_groups = 4;
  p.batch = 2;
  p.reuse = 2;
  p.pool = 4;
  p.stat_maps = 1;
  p.steps = 3;
  p.warmup = 2;
  p.seed = 7;
  return p;
}

}  // namespace

TEST_CASE("prior data: a map's latents decode to its strands, attributes follow the options") {
  const geomhair::strand_codec& codec = shipped_codec();
  const int S = 8, L = codec.points_per_strand(), C = codec.latent_size();
  geomhair::hairstyle_options o;
  const geomhair::prior_map m = geomhair::make_prior_map(codec, 3, 1, S);
  REQUIRE(m.values.size() == std::size_t(S * S * C));
  const geomhair::prior_map again = geomhair::make_prior_map(codec, 3, 1, S);
  CHECK(m.values == again.values);
  // Cell (row, column) holds the strand rooted in it, in its root frame.
  // (The codec sees the strands resampled to equal segment lengths.)
  const geomhair::strand_set strands = geomhair::resample_strands(geomhair::prior_map_strands(3, 1, S, L, &o), L);
  CHECK(o.style == m.options.style);
  const auto& scalp = geomhair::prior_data_scalp();
  double sum = 0;
  int n = 0;
  for (std::size_t s = 0; s < strands.num_strands(); ++s) {
    const double u = strands.root_uv(Eigen::Index(s), 0), v = strands.root_uv(Eigen::Index(s), 1);
    const int c = int(u * S), r = int(v * S);
    geomhair::strand_rows Z(1, C), X;
    for (int k = 0; k < C; ++k)
      Z(0, k) = m.values[(std::size_t(r) * S + std::size_t(c)) * std::size_t(C) + std::size_t(k)];
    codec.decode(Z, X);
    const geomhair::root_frame f = scalp.frame(u, v);
    for (int j = 1; j < L; ++j) {
      const Eigen::Vector3d local(X(0, 3 * j), X(0, 3 * j + 1), X(0, 3 * j + 2));
      const Eigen::Vector3d world =
          strands.points.row(Eigen::Index(s) * L).transpose() + local.x() * f.t + local.y() * f.b + local.z() * f.n;
      sum += (world - strands.points.row(Eigen::Index(s) * L + j).transpose()).norm() * 1000.0;
      ++n;
    }
  }
  CHECK(sum / n < 1.0);  // mm: the codec's error on these strands (0.29 mm)
  // Attributes.
  geomhair::hairstyle_options b;
  b.style = geomhair::hairstyle::curly;
  b.length = geomhair::hair_length::long_hair;
  const std::vector<float> a = geomhair::hairstyle_attributes(b);
  REQUIRE(a.size() == std::size_t(geomhair::hair_attribute_count));
  CHECK(a[0] == 1.0f);
  CHECK(a[1] == 0.0f);
  CHECK(a[2] == 1.0f);
  CHECK(a[6] == 1.0f);  // automatic parting of curly: side
  CHECK(a[7] == doctest::Approx(1.0));
  b.style = geomhair::hairstyle::bun;
  CHECK(geomhair::hairstyle_attributes(b)[5] == 1.0f);
  CHECK(geomhair::hairstyle_attributes(b)[6] == -1.0f);
}

TEST_CASE("prior training: deterministic, a resumed run equals an uninterrupted one, the file round-trips") {
  const geomhair::strand_codec& codec = shipped_codec();
  const geomhair::prior_train_params p = tiny_prior_params();
  auto run = [&](int steps) {
    geomhair::prior_train_state s = geomhair::start_prior_training(codec, p);
    geomhair::prior_map_cache cache;
    std::vector<double> losses;
    for (int i = 0; i < steps; ++i) losses.push_back(geomhair::prior_train_step(s, p, codec, cache).loss);
    for (double l : losses) CHECK(std::isfinite(l));
    return s;
  };
  geomhair::prior_train_state a = run(3);
  const geomhair::prior_train_state b = run(3);
  CHECK(a.theta == b.theta);
  // Two steps, checkpoint, restore, one more step.
  geomhair::prior_train_state c = run(2);
  const std::string ckpt = geomhair::prior_checkpoint_bytes(c, p);
  geomhair::prior_train_state d = geomhair::load_prior_checkpoint(ckpt, p, codec, "ckpt");
  CHECK(d.step == 2);
  geomhair::prior_map_cache fresh;
  geomhair::prior_train_step(d, p, codec, fresh);
  CHECK(d.theta == a.theta);
  CHECK(d.adam.m == a.adam.m);
  // Another seed is refused.
  geomhair::prior_train_params q = p;
  q.seed = 8;
  CHECK_THROWS_AS(geomhair::load_prior_checkpoint(ckpt, q, codec, "ckpt"), geomhair::error);
  // Save, load: same denoiser output.
  const std::string bytes = geomhair::nn::safetensors_bytes(a.prior.tensors(), a.prior.metadata());
  const geomhair::hair_prior back = geomhair::parse_hair_prior(bytes, "prior");
  CHECK_NOTHROW(geomhair::check_prior_codec(back, codec, "prior"));
  const std::vector<double> va = geomhair::prior_validation(a.prior, codec, 1, {0.5});
  const std::vector<double> vb = geomhair::prior_validation(back, codec, 1, {0.5});
  CHECK(va[0] == vb[0]);
  // Another codec is refused.
  CHECK_THROWS_AS(geomhair::check_prior_codec(back, geomhair::default_pca_codec(), "prior"), geomhair::error);
}

TEST_CASE("the diffusion latent prior: two phases, and its gradient is GeomHair's chained through the normalisation") {
  const geomhair::strand_codec& codec = shipped_codec();
  const geomhair::prior_train_params p = tiny_prior_params();
  geomhair::prior_train_state s = geomhair::start_prior_training(codec, p);
  auto prior = std::make_shared<geomhair::hair_prior>(std::move(s.prior));
  geomhair::hair_prior_usage use;
  use.attributes = geomhair::hairstyle_attributes(geomhair::hairstyle_options{});
  geomhair::diffusion_latent_prior lp(prior, use, 75);
  CHECK(lp.schedule().warmup_iterations == 10);
  CHECK(lp.resolution() == 8);
  const geomhair::prior_map m = geomhair::make_prior_map(codec, 11, 0, 8);
  geomhair::latent_grid grid;
  grid.width = grid.height = 8;
  grid.channels = codec.latent_size();
  grid.values = m.values;
  grid.mask.assign(64, 1);
  grid.mask[5] = 0;
  for (long long it : {3LL, 40LL}) {
    std::vector<float> g;
    const double loss = lp.loss_and_gradient(grid, it, 99, g);
    CHECK(lp.last_phase() == (it < 10 ? 1 : 2));
    REQUIRE(g.size() == grid.values.size());
    // The same call of prior_loss.hpp in the normalised space.
    geomhair::diffusion_batch<float> x(1, Eigen::Index(g.size())), mask(1, Eigen::Index(g.size()));
    std::copy(grid.values.begin(), grid.values.end(), x.data());
    prior->normalise(x.data(), 64);
    for (std::size_t i = 0; i < g.size(); ++i) mask(0, Eigen::Index(i)) = grid.mask[i / std::size_t(grid.channels)];
    geomhair::diffusion_batch<float> cond(1, 9), uncond = geomhair::diffusion_batch<float>::Zero(1, 9);
    for (int k = 0; k < 8; ++k) cond(0, k) = use.attributes[std::size_t(k)];
    cond(0, 8) = 1;
    geomhair::rng r(99);
    const auto ref =
        geomhair::geomhair_prior_loss(prior->denoiser().denoise, x, it, r, cond, uncond, mask, lp.schedule());
    CHECK(loss == doctest::Approx(ref.loss).epsilon(1e-6));
    double err = 0, scale = 0;
    for (std::size_t i = 0; i < g.size(); ++i) {
      const std::size_t c = i % std::size_t(grid.channels);
      const double want = ref.gradient(0, Eigen::Index(i)) * 0.5 / prior->channel_std()[c];
      err = std::max(err, std::abs(double(g[i]) - want));
      scale = std::max(scale, std::abs(want));
    }
    CHECK(err <= 1e-6 * scale);
    CHECK(scale > 0);
    for (int c = 0; c < grid.channels; ++c) CHECK(g[5 * std::size_t(grid.channels) + std::size_t(c)] == 0.0f);
    // A finite difference along the gradient agrees with it when the target is held fixed:
    // loss(z) = ½ mean(mask (n(z) − t)²) with t = ref.target.
    const double h = 1e-3 / scale / 2;  // moves no coordinate by more than 1e-3 (normalised)
    double lp_sum = 0, lm_sum = 0, dir = 0;
    for (std::size_t i = 0; i < g.size(); ++i) {
      const std::size_t c = i % std::size_t(grid.channels);
      const double z = grid.values[i], d = g[i];
      auto nrm = [&](double v) { return 0.5 * (v - prior->channel_mean()[c]) / prior->channel_std()[c]; };
      const double t = ref.target(0, Eigen::Index(i)), mk = mask(0, Eigen::Index(i));
      lp_sum += 0.5 * mk * std::pow(nrm(z + h * d) - t, 2);
      lm_sum += 0.5 * mk * std::pow(nrm(z - h * d) - t, 2);
      dir += d * d;
    }
    const double fd = (lp_sum - lm_sum) / double(g.size()) / (2 * h);
    CHECK(fd == doctest::Approx(dir).epsilon(1e-3));
  }
}

TEST_CASE("the shipped hair prior loads and reproduces its recorded validation figure") {
  const std::string path = geomhair_test::source_dir() + "/models/hair_prior.safetensors";
  if (!std::filesystem::exists(path)) GEOMHAIR_SKIP("no models/hair_prior.safetensors in this checkout");
  const geomhair::hair_prior prior = geomhair::read_hair_prior(path);
  CHECK(std::filesystem::file_size(path) <= 10u * 1024u * 1024u);
  CHECK_NOTHROW(geomhair::check_prior_codec(prior, shipped_codec(), path));
  // models/README.md: held-out relative denoising error at sigma 0.5 on 16 maps (what prior-train prints).
  const std::vector<double> v = geomhair::prior_validation(prior, shipped_codec(), 16, {0.5});
  const double recorded = 0.3505;
  CHECK(v[0] == doctest::Approx(recorded).epsilon(0.01));
}

TEST_CASE("hair prompts: keywords to attributes, unknown words reported") {
  const geomhair::hair_prompt_result a = geomhair::parse_hair_prompt("Long CURLY hair, centre-parted, voluminous!");
  REQUIRE(a.attributes.size() == std::size_t(geomhair::hair_attribute_count));
  CHECK(a.attributes[0] == 1.0f);
  CHECK(a.attributes[2] == 1.0f);
  CHECK(a.attributes[6] == 0.0f);
  CHECK(a.attributes[7] == doctest::Approx(1.4));
  CHECK(a.unknown.empty());
  const geomhair::hair_prompt_result b = geomhair::parse_hair_prompt("short ponytail with sparkly ribbons");
  CHECK(b.attributes[0] == 0.0f);
  CHECK(b.attributes[4] == 1.0f);
  CHECK(b.attributes[6] == -1.0f);
  CHECK(b.options.style == geomhair::hairstyle::ponytail);
  REQUIRE(b.unknown.size() == 2);
  CHECK(b.unknown[0] == "sparkly");
  CHECK(b.unknown[1] == "ribbons");
  const geomhair::hair_prompt_result c = geomhair::parse_hair_prompt("");
  CHECK(c.attributes == geomhair::hairstyle_attributes(geomhair::hairstyle_options{}));
}

TEST_CASE("sampling a hair map and decoding it: deterministic, finite, on the proxy's roots") {
  const geomhair::strand_codec& codec = shipped_codec();
  geomhair::prior_train_params p = tiny_prior_params();
  p.stat_maps = 1;
  const geomhair::prior_train_state s = geomhair::start_prior_training(codec, p);
  const std::vector<float> attrs = geomhair::parse_hair_prompt("long wavy").attributes;
  const std::vector<float> a = geomhair::sample_hair_map(s.prior, attrs, 3, 2);
  CHECK(a == geomhair::sample_hair_map(s.prior, attrs, 3, 2));
  CHECK(a != geomhair::sample_hair_map(s.prior, attrs, 4, 2));
  CHECK(a != geomhair::sample_hair_map(s.prior, {}, 3, 2));
  const geomhair::strand_set strands = geomhair::decode_hair_map(codec, a, 8, 4);
  REQUIRE(strands.num_strands() == 16);
  CHECK(strands.points.allFinite());
  const geomhair::root_frame f = geomhair::prior_data_scalp().frame(0.125, 0.125);
  CHECK((strands.points.row(0).transpose() - f.root).norm() < 1e-6);
}

#ifdef GEOMHAIR_CLI
TEST_CASE("driver: prior-train resumes to the same bytes, reconstruct --prior and sample use the prior") {
  const geomhair_test::temp_dir dir("hair_prior_driver");
  const std::string cli = std::string("OMP_WAIT_POLICY=PASSIVE ") + GEOMHAIR_CLI;
  const std::string tiny =
      " --steps 4 --size 8 --widths 8,16 --batch 2 --reuse 2 --stat-maps 1 --validate 1 --checkpoint-every 2"
      " --seed 3 --quiet --threads 1";
  std::string out;
  REQUIRE(geomhair_test::run(cli + " prior-train -o " + (dir / "a.safetensors") + tiny, &out) == 0);
  CHECK(out.find("held-out relative denoising error") != std::string::npos);
  const std::string a = geomhair_test::read_text(dir / "a.safetensors");
  CHECK(!a.empty());
  // The run left its step-2 checkpoint behind (none is written at the last step): resumed from
  // it, the same command writes the same bytes (the file records its command, so same path).
  REQUIRE(std::filesystem::exists(dir / "a.safetensors.ckpt"));
  std::filesystem::remove(dir / "a.safetensors");
  REQUIRE(geomhair_test::run(cli + " prior-train -o " + (dir / "a.safetensors") + tiny + " --resume", &out) == 0);
  CHECK(geomhair_test::read_text(dir / "a.safetensors") == a);
  // Other settings refuse the checkpoint.
  CHECK(geomhair_test::run(cli + " prior-train -o " + (dir / "a.safetensors") + tiny +
                           " --resume --lr 0.01 > /dev/null 2>&1") != 0);
  // reconstruct with the prior: needs its codec; the report names the prior.
  REQUIRE(geomhair_test::run(cli + " demo --quick --quiet --no-previews --iterations 1 -o " + (dir / "demo")) == 0);
  const std::string scan = dir / "demo/input/scan.ply";
  const std::string recon =
      " --iterations 8 --strands-per-iter 64 --latent-sizes 4,8 --resolution 16 --min-strands 300 --views 2"
      " --no-previews --quiet --threads 1 --prior " +
      (dir / "a.safetensors");
  CHECK(geomhair_test::run(cli + " reconstruct " + scan + " -o " + (dir / "r0") + recon + " > /dev/null 2>&1") == 1);
  REQUIRE(geomhair_test::run(cli + " reconstruct " + scan + " -o " + (dir / "r") + recon +
                                 " --codec learned --attributes curliness=1,length=0.5",
                             &out) == 0);
  const geomhair::json report = geomhair::json::parse(geomhair_test::read_text(dir / "r/report.json"));
  CHECK(report.at("settings").at("prior").as_string() == dir / "a.safetensors");
  CHECK(report.at("settings").at("prior_warmup_iterations").as_number() == 1);
  CHECK(geomhair_test::run(cli + " reconstruct " + scan + " -o " + (dir / "r1") + recon +
                           " --codec learned --attributes curls=1 > /dev/null 2>&1") == 2);
  // sample: text to strands.
  REQUIRE(geomhair_test::run(cli +
                                 " sample --prompt \"long curly hair with glitter\" --steps 2 --resolution 4 --prior " +
                                 (dir / "a.safetensors") + " -o " + (dir / "s.hair") + " 2>&1",
                             &out) == 0);
  CHECK(out.find("unknown words ignored: 'glitter'") != std::string::npos);
  CHECK(out.find("curliness=1") != std::string::npos);
  CHECK(std::filesystem::file_size(dir / "s.hair") > 0);
}
#endif
