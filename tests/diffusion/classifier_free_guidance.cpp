#include "geomhair_test.hpp"

#include <geomhair/diffusion.hpp>

using batch = geomhair::diffusion_batch<double>;

namespace {

// A conditional model: the cond row is a one-hot over three mixture components (zeros: the
// whole mixture). It counts its calls and the rows it saw.
struct class_model {
  geomhair::gaussian_mixture mixture;
  std::vector<geomhair::gaussian_mixture> components;
  int calls = 0;
  int rows = 0;
  batch last_cond;

  geomhair::diffusion_batch<double> operator()(const geomhair::diffusion_batch_view<double>& x,
                                               const geomhair::diffusion_vector_view<double>& sigma,
                                               const geomhair::diffusion_batch_view<double>& cond) {
    ++calls;
    rows += int(x.rows());
    last_cond = cond;
    batch out(x.rows(), x.cols());
    if (components.empty())
      for (Eigen::Index k = 0; k < mixture.components(); ++k)
        components.push_back(geomhair::single_gaussian(mixture.means.row(k).transpose(), mixture.stddevs[k]));
    for (Eigen::Index b = 0; b < x.rows(); ++b) {
      Eigen::Index k = -1;
      const bool conditional = cond.row(b).maxCoeff(&k) > 0;
      out.row(b) = geomhair::gaussian_mixture_denoise<double>(conditional ? components[std::size_t(k)] : mixture,
                                                              x.row(b), sigma.segment(b, 1));
    }
    return out;
  }
};

geomhair::gaussian_mixture blobs() {
  geomhair::gaussian_mixture g;
  g.means.resize(3, 2);
  g.means << -1.0, 0.5, 1.5, -0.25, 0.25, 2.0;
  g.stddevs = Eigen::Vector3d(0.3, 0.6, 0.45);
  g.weights = Eigen::Vector3d(0.5, 0.3, 0.2);
  return g;
}

}  // namespace

TEST_CASE("classifier-free guidance is uncond + (cond - uncond) * scale in one batched call") {
  auto counter = std::make_shared<class_model>();
  counter->mixture = blobs();
  const geomhair::denoiser_function<double> model = [counter](const auto& x, const auto& s, const auto& c) {
    return (*counter)(x, s, c);
  };
  batch x(4, 2);
  x << 0.3, 0.2, -1.0, 1.0, 2.0, -0.5, 0.0, 3.0;
  const Eigen::VectorXd sigma = Eigen::Vector4d(0.5, 1.0, 2.0, 4.0);
  batch cond = batch::Zero(4, 3);
  for (int b = 0; b < 4; ++b) cond(b, b % 3) = 1;
  const batch uncond = batch::Zero(1, 3);
  class_model direct;
  direct.mixture = blobs();
  const batch d_cond = direct(x, sigma, cond), d_uncond = direct(x, sigma, batch::Zero(4, 3));
  for (double scale : {0.0, 1.5, 4.0}) {
    counter->calls = counter->rows = 0;
    const batch guided = geomhair::guided_denoise<double>(model, x, sigma, cond, uncond, scale);
    CHECK(counter->calls == 1);
    CHECK(counter->rows == 8);
    // The unconditional rows come first, as k-diffusion's torch.cat([uncond, cond]).
    CHECK(counter->last_cond.topRows(4).cwiseAbs().maxCoeff() == 0.0);
    CHECK((counter->last_cond.bottomRows(4) - cond).cwiseAbs().maxCoeff() == 0.0);
    CHECK((guided - (d_uncond + (d_cond - d_uncond) * scale)).cwiseAbs().maxCoeff() < 1e-14);
  }
  // scale 1: only the conditional branch is evaluated.
  counter->calls = counter->rows = 0;
  CHECK((geomhair::guided_denoise<double>(model, x, sigma, cond, uncond, 1.0) - d_cond).cwiseAbs().maxCoeff() == 0.0);
  CHECK(counter->rows == 4);
  // An empty uncond is the zero context; a single cond row is shared by the batch.
  const auto wrapped = geomhair::classifier_free_guidance<double>(model, batch(), 2.0);
  const batch shared = wrapped(x, sigma, cond.topRows(1));
  batch repeated = cond.topRows(1).replicate(4, 1);
  CHECK((shared - geomhair::guided_denoise<double>(model, x, sigma, repeated, uncond, 2.0)).cwiseAbs().maxCoeff() ==
        0.0);
  CHECK_THROWS_AS(geomhair::guided_denoise<double>(model, x, sigma, cond.topRows(2), uncond, 2.0), geomhair::error);
  CHECK_THROWS_AS(geomhair::guided_denoise<double>(model, x, sigma, cond, batch::Zero(1, 2), 2.0), geomhair::error);
}

TEST_CASE("guided sampling follows the condition, and guidance above 1 sharpens it") {
  class_model m;
  m.mixture = blobs();
  const geomhair::denoiser_function<double> model = [&m](const auto& x, const auto& s, const auto& c) {
    return m(x, s, c);
  };
  batch cond = batch::Zero(1, 3);
  cond(0, 2) = 1;  // component 2: N((0.25, 2), 0.45²)
  Eigen::RowVector2d means[2];
  double variances[2];
  const double scales[2] = {1.0, 3.0};
  for (int t = 0; t < 2; ++t) {
    geomhair::rng random(11);
    batch x(2000, 2);
    for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = 80 * random.normal();
    geomhair::sample_heun(geomhair::classifier_free_guidance<double>(model, batch(), scales[t]), x,
                          geomhair::karras_sigmas(30, 0.002, 80), random, cond);
    means[t] = x.colwise().mean();
    variances[t] = (x.rowwise() - means[t]).squaredNorm() / (2.0 * (x.rows() - 1));
    MESSAGE("scale " << scales[t] << ": mean (" << means[t](0) << ", " << means[t](1) << "), variance per axis "
                     << variances[t]);
  }
  // Scale 1 samples the conditional model: component 2 itself.
  CHECK(means[0](0) == doctest::Approx(0.25).epsilon(0.1));
  CHECK(means[0](1) == doctest::Approx(2.0).epsilon(0.02));
  CHECK(variances[0] == doctest::Approx(0.45 * 0.45).epsilon(0.1));
  // Guidance 3 concentrates the samples further.
  CHECK(variances[1] < 0.9 * variances[0]);
}

TEST_CASE("guidance of a differentiable denoiser guides its vector-Jacobian product") {
  const geomhair::gaussian_mixture g = blobs();
  const auto pair = geomhair::differentiable_gaussian_mixture_denoiser<double>(g);
  // A model whose conditioning shifts the data by cond (so cond and uncond differ): D_c(x) = D(x − c) + c.
  geomhair::differentiable_denoiser<double> shifted;
  shifted.denoise = [pair](const auto& x, const auto& s, const auto& c) {
    batch shift = c.cols() == 2 ? batch(c) : batch(batch::Zero(x.rows(), 2));
    return batch(pair.denoise(x - shift, s, batch()) + shift);
  };
  shifted.vjp = [pair](const auto& x, const auto& s, const auto& c, const auto& v) {
    batch shift = c.cols() == 2 ? batch(c) : batch(batch::Zero(x.rows(), 2));
    return pair.vjp(x - shift, s, batch(), v);
  };
  const double scale = 3.0;
  const auto guided = geomhair::classifier_free_guidance<double>(shifted, batch(), scale);
  batch x(2, 2), v(2, 2), cond(2, 2);
  x << 0.1, -0.3, 1.0, 1.0;
  v << 0.7, -1.1, 0.2, 0.9;
  cond << 0.5, 0.5, -1.0, 0.2;
  const Eigen::VectorXd sigma = Eigen::Vector2d(0.3, 1.2);
  const batch vjp = guided.vjp(x, sigma, cond, v);
  const double h = 1e-6;
  for (int r = 0; r < 2; ++r)
    for (int j = 0; j < 2; ++j) {
      batch plus = x, minus = x;
      plus(r, j) += h;
      minus(r, j) -= h;
      const batch dd = (guided.denoise(plus, sigma, cond) - guided.denoise(minus, sigma, cond)) / (2 * h);
      CHECK(vjp(r, j) == doctest::Approx(v.row(r).dot(dd.row(r))).epsilon(1e-6));
    }
}
