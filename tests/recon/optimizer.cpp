// The optimisation loop on an analytic scene: losses go down, runs are deterministic across
// thread counts, a saved state resumes bit-identically, and the prior's gradient reaches the
// latents.

#include "geomhair_test.hpp"
#include "recon_test_support.hpp"

#include <geomhair/core/parallel.hpp>
#include <geomhair/core/random.hpp>
#include <geomhair/recon/strand_optimizer.hpp>

using geomhair::point_rows;

namespace {

constexpr double pi = 3.14159265358979323846;

// A unit "head" sphere with roots on its upper cap, a "scan" sphere of radius 1.2 around it,
// guides running down the scan along meridians, and a codec fitted on strands that leave the
// root along the normal and bend.
struct scene {
  recon_test::sphere_field scan{Eigen::Vector3d::Zero(), 1.2};
  geomhair::strand_roots roots;
  point_rows samples;
  geomhair::oriented_points guides;
  std::unique_ptr<geomhair::orientation_field> field;
  std::unique_ptr<geomhair::pca_strand_codec> codec;
  int L = 12;

  scene() {
    const int R = 16;
    std::vector<double> uv;
    std::vector<Eigen::Vector3d> pos, tt, bb, nn;
    for (int y = 0; y < R; ++y)
      for (int x = 0; x < R; ++x) {
        const double u = (x + 0.5) / R, v = (y + 0.5) / R;
        const double theta = 0.9 * v, phi = 2 * pi * u;  // polar angle from +y
        const Eigen::Vector3d n(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
        Eigen::Vector3d t(-std::sin(phi), 0, std::cos(phi));
        pos.push_back(n);
        nn.push_back(n);
        tt.push_back(t);
        bb.push_back(n.cross(t));
        uv.push_back(u);
        uv.push_back(v);
      }
    const auto N = Eigen::Index(pos.size());
    roots.positions.resize(N, 3);
    roots.t.resize(N, 3);
    roots.b.resize(N, 3);
    roots.n.resize(N, 3);
    for (Eigen::Index i = 0; i < N; ++i) {
      roots.positions.row(i) = pos[std::size_t(i)].transpose();
      roots.t.row(i) = tt[std::size_t(i)].transpose();
      roots.b.row(i) = bb[std::size_t(i)].transpose();
      roots.n.row(i) = nn[std::size_t(i)].transpose();
    }
    roots.uv = uv;
    geomhair::rng r(4);
    samples.resize(600, 3);
    guides.positions.resize(600, 3);
    guides.directions.resize(600, 3);
    guides.weights = Eigen::VectorXd::Ones(600);
    for (Eigen::Index q = 0; q < 600; ++q) {
      const double theta = std::acos(1 - r.uniform() * (1 - std::cos(1.2))), phi = 2 * pi * r.uniform();
      const Eigen::Vector3d n(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
      samples.row(q) = 1.2 * n.transpose();
      guides.positions.row(q) = samples.row(q);
      const Eigen::Vector3d down(std::cos(theta) * std::cos(phi), -std::sin(theta), std::cos(theta) * std::sin(phi));
      guides.directions.row(q) = down.transpose();
      guides.line_ids.push_back(q);
    }
    field = std::make_unique<geomhair::orientation_field>(guides);
    Eigen::MatrixXd X(300, 3 * L);
    for (int s = 0; s < 300; ++s) {
      const double len = r.uniform(0.3, 0.8), bx = r.uniform(-1, 1), by = r.uniform(-1, 1);
      for (int j = 0; j < L; ++j) {
        const double a = double(j) / (L - 1);
        X(s, 3 * j) = len * bx * a * a;
        X(s, 3 * j + 1) = len * by * a * a;
        X(s, 3 * j + 2) = len * a * (1 - 0.5 * a);
      }
    }
    codec = std::make_unique<geomhair::pca_strand_codec>(geomhair::fit_pca_strand_codec(X, 6));
  }

  geomhair::strand_optimizer_inputs inputs(geomhair::latent_prior* prior = nullptr) const {
    geomhair::strand_optimizer_inputs in;
    in.codec = codec.get();
    in.scan_distance = &scan;
    in.scan_samples = &samples;
    in.field_3d = field.get();
    in.roots = &roots;
    in.prior = prior;
    in.map_resolution = 16;
    in.length_scale = 2.4;
    return in;
  }
};

geomhair::strand_optimizer_params small_params() {
  geomhair::strand_optimizer_params p;
  p.iterations = 40;
  p.strands_per_iteration = 48;
  p.latent_sizes = {2, 4, 8, 16};
  p.learning_rate = 2e-2;
  p.milestones = {30};
  p.chamfer_samples = 200;
  p.orientation_weight = 0.05;
  p.orientation_max_distance = 0.2;
  return p;
}

}  // namespace

TEST_CASE("optimizer: the losses go down") {
  const scene s;
  geomhair::strand_optimizer opt(s.inputs(), small_params());
  std::vector<geomhair::iteration_losses> h;
  while (!opt.done()) h.push_back(opt.step());
  CHECK(h.size() == 40);
  double first = 0, last = 0;
  for (int i = 0; i < 5; ++i) first += h[std::size_t(i)].total, last += h[h.size() - 1 - std::size_t(i)].total;
  CHECK(last < 0.5 * first);
  CHECK(h.back().learning_rate == doctest::Approx(1e-2));
  CHECK(h.back().supervised_share > 0);
}

TEST_CASE("optimizer: every texel is drawn once per epoch") {
  const scene s;
  auto p = small_params();
  p.strands_per_iteration = 100;  // 256 texels: epochs straddle iterations
  const geomhair::strand_optimizer opt(s.inputs(), p);
  std::vector<int> seen(256, 0);
  for (long long i = 0; i < 5; ++i)  // 500 draws: the first 512 cover every texel twice
    for (std::size_t t : opt.strands_of_iteration(i)) ++seen[t];
  int ones = 0, twos = 0;
  for (int c : seen) ones += c == 1, twos += c == 2;
  CHECK(ones + twos == 256);
  CHECK(twos == 500 - 256);
}

TEST_CASE("optimizer: same result with any thread count, and resuming is exact") {
  const scene s;
  auto run = [&](int threads, long long stop_at) {
    geomhair::set_thread_count(threads);
    geomhair::strand_optimizer opt(s.inputs(), small_params());
    while (opt.iteration() < stop_at) opt.step();
    if (stop_at < opt.params().iterations) {
      // "Kill" the run and continue in a fresh optimiser from the saved state.
      std::vector<float> values = opt.latents().values();
      geomhair::adam_state adam = opt.optimizer_state();
      std::vector<geomhair::iteration_losses> history = opt.history();
      geomhair::strand_optimizer resumed(s.inputs(), small_params());
      resumed.load_state(stop_at, values, adam, history);
      while (!resumed.done()) resumed.step();
      return std::make_pair(resumed.latents().values(), resumed.history().back().total);
    }
    while (!opt.done()) opt.step();
    return std::make_pair(opt.latents().values(), opt.history().back().total);
  };
  const auto a = run(1, 40), b = run(2, 40), c = run(2, 17);
  geomhair::set_thread_count(0);
  CHECK(a.first == b.first);
  CHECK(a.second == b.second);
  CHECK(a.first == c.first);
  CHECK(a.second == c.second);
  geomhair::strand_optimizer opt(s.inputs(), small_params());
  CHECK_THROWS_AS(opt.load_state(3, std::vector<float>(5), geomhair::adam_state{}, {}), geomhair::error);
}

namespace {
// A linear test prior: loss = Σ c_i·z_i over the grid, so the gradient is c.
struct linear_prior final : geomhair::latent_prior {
  int calls = 0;
  int seen_width = 0;
  std::size_t seen_mask = 0;
  int resolution() const override { return 4; }
  double loss_and_gradient(const geomhair::latent_grid& map, long long, std::uint64_t, std::vector<float>& g) override {
    ++calls;
    seen_width = map.width;
    seen_mask = map.mask.size();
    g.assign(map.values.size(), 1.0f);
    double v = 0;
    for (float z : map.values) v += z;
    return v;
  }
  std::string name() const override { return "linear"; }
};
}  // namespace

TEST_CASE("optimizer: the prior's gradient reaches the latents") {
  const scene s;
  linear_prior prior;
  auto p = small_params();
  p.volume_weight = p.chamfer_weight = p.orientation_weight = 0;
  p.prior_weight = 1;
  p.iterations = 3;
  p.latent_sizes = {4};
  auto in = s.inputs(&prior);
  std::vector<unsigned char> mask(16 * 16, 1);
  in.hair_mask = &mask;
  geomhair::strand_optimizer opt(in, p);
  opt.step();
  CHECK(prior.calls == 1);
  CHECK(prior.seen_width == 4);
  CHECK(prior.seen_mask == 16);
  // A positive gradient everywhere the 4×4 samples touch: Adam's first step is −lr there.
  int moved = 0;
  for (float v : opt.latents().values()) {
    CHECK(v <= 0.0f);
    moved += v < 0.0f;
  }
  CHECK(moved > 0);
  CHECK(opt.history().back().prior == 0.0);  // the latents start at zero
}

#include <geomhair/recon/checkpoint.hpp>

TEST_CASE("optimizer: checkpoint files resume exactly and refuse other settings") {
  const scene s;
  const auto p = small_params();
  const geomhair_test::temp_dir dir("recon_checkpoint");
  const std::string path = dir / "checkpoint.safetensors";
  geomhair::strand_optimizer full(s.inputs(), p);
  while (!full.done()) full.step();
  geomhair::strand_optimizer first(s.inputs(), p);
  while (first.iteration() < 13) first.step();
  const std::string fp = geomhair::optimizer_fingerprint(s.inputs(), p);
  geomhair::save_checkpoint(path, first, fp);
  geomhair::strand_optimizer second(s.inputs(), p);
  geomhair::load_checkpoint(path, second, fp);
  CHECK(second.iteration() == 13);
  CHECK(second.history().size() == 13);
  while (!second.done()) second.step();
  CHECK(second.latents().values() == full.latents().values());
  CHECK(second.history().back().total == full.history().back().total);
  // Other settings: another fingerprint, and the load refuses.
  auto q = p;
  q.learning_rate *= 2;
  const std::string other = geomhair::optimizer_fingerprint(s.inputs(), q);
  CHECK(other != fp);
  geomhair::strand_optimizer third(s.inputs(), q);
  CHECK_THROWS_AS(geomhair::load_checkpoint(path, third, other), geomhair::error);
  // A truncated file is an error, not a crash.
  const std::string bytes = geomhair::read_file(path);
  geomhair::write_file_atomically(path, bytes.substr(0, bytes.size() / 3));
  CHECK_THROWS_AS(geomhair::load_checkpoint(path, third, fp), geomhair::error);
}
