#include "geomhair_test.hpp"

#include <geomhair/diffusion.hpp>

#include <vector>

TEST_CASE("latent subsamples are the research code's strided views with one phase per row") {
  // A 16×16×3 map whose texel (r, c) holds (r, c, r·16 + c); views of 4×4 (stride 4).
  const int H = 16, W = 16, C = 3, n = 4;
  std::vector<float> map(std::size_t(H * W * C));
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      map[std::size_t((r * W + c) * C + 0)] = float(r);
      map[std::size_t((r * W + c) * C + 1)] = float(c);
      map[std::size_t((r * W + c) * C + 2)] = float(r * W + c);
    }
  const std::vector<geomhair::subsample_phase> phases = {{0, 0}, {3, 1}, {2, 3}};
  const auto views = geomhair::gather_latent_subsamples(map.data(), H, W, C, n, phases);
  REQUIRE(views.rows() == 3);
  REQUIRE(views.cols() == n * n * C);
  for (int b = 0; b < 3; ++b)
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        CHECK(views(b, (i * n + j) * C + 0) == float(i * 4 + phases[std::size_t(b)].row));
        CHECK(views(b, (i * n + j) * C + 1) == float(j * 4 + phases[std::size_t(b)].col));
      }
  // The scatter is the gather's adjoint: <gather(m), g> = <m, scatter(g)>.
  geomhair::rng random(3);
  geomhair::diffusion_batch<double> g(3, n * n * C);
  for (Eigen::Index i = 0; i < g.size(); ++i) g.data()[i] = random.normal();
  std::vector<double> m(map.begin(), map.end()), back(map.size(), 0.0);
  const auto gathered = geomhair::gather_latent_subsamples(m.data(), H, W, C, n, phases);
  geomhair::scatter_latent_subsamples<double>(g, H, W, C, n, phases, back.data());
  double lhs = (gathered.array() * g.array()).sum(), rhs = 0;
  for (std::size_t i = 0; i < m.size(); ++i) rhs += m[i] * back[i];
  CHECK(lhs == doctest::Approx(rhs).epsilon(1e-12));
  // Phases are uniform over the cell.
  std::vector<int> counts(16, 0);
  for (const auto& p : geomhair::draw_subsample_phases(16000, 4, random)) ++counts[std::size_t(p.row * 4 + p.col)];
  for (int c : counts) CHECK(c == doctest::Approx(1000).epsilon(0.12));
  CHECK_THROWS_AS(geomhair::gather_latent_subsamples(map.data(), H, W, C, 5, phases), geomhair::error);
  CHECK_THROWS_AS(geomhair::gather_latent_subsamples(map.data(), H, W, C, n, {{4, 0}}), geomhair::error);
}

TEST_CASE("the GeomHair prior on a latent map: gather, loss, scatter gives the map gradient") {
  // 32×32×2 map, 8×8 views, 4 rows; phase two (fixed target), so the map-level loss is
  // L(map) = ½ mean over the batch of mask (target − gather(map))², whose gradient is scatter(∂L/∂x).
  const int H = 32, C = 2, n = 8;
  geomhair::rng random(5);
  std::vector<double> map(std::size_t(H * H * C));
  for (double& v : map) v = random.normal();
  const auto phases = geomhair::draw_subsample_phases(4, H / n, random);
  const auto x = geomhair::gather_latent_subsamples(map.data(), H, H, C, n, phases);
  const auto model =
      geomhair::gaussian_mixture_denoiser<double>(geomhair::single_gaussian(Eigen::VectorXd::Zero(n * n * C), 0.5));
  geomhair::geomhair_prior_params p;
  p.warmup_iterations = 0;
  const auto result =
      geomhair::geomhair_prior_loss(model, x, 0, random, geomhair::diffusion_batch<double>(),
                                    geomhair::diffusion_batch<double>(), geomhair::diffusion_batch<double>(), p);
  std::vector<double> grad(map.size(), 0.0);
  geomhair::scatter_latent_subsamples<double>(result.gradient, H, H, C, n, phases, grad.data());
  const auto loss_of = [&](const std::vector<double>& m) {
    const auto y = geomhair::gather_latent_subsamples(m.data(), H, H, C, n, phases);
    return 0.5 * (result.target - y).squaredNorm() / double(y.size());
  };
  int checked = 0;
  for (std::size_t i = 0; i < map.size(); i += 37) {
    std::vector<double> plus = map, minus = map;
    plus[i] += 1e-6;
    minus[i] -= 1e-6;
    CHECK(grad[i] == doctest::Approx((loss_of(plus) - loss_of(minus)) / 2e-6).epsilon(1e-6));
    ++checked;
  }
  CHECK(checked > 50);
}
