#include "diffusion_test_support.hpp"
#include "geomhair_test.hpp"

#include <geomhair/diffusion.hpp>
#include <geomhair/diffusion/nn_denoiser.hpp>
#include <geomhair/nn.hpp>

#include <cmath>

#include <geomhair/core/parallel.hpp>

using batchf = geomhair::diffusion_batch<float>;

namespace {

// Eight Gaussians on the unit circle, std 0.1, weights ∝ 1..8 (per-axis std ≈ 0.71).
geomhair::gaussian_mixture ring() {
  geomhair::gaussian_mixture g;
  g.means.resize(8, 2);
  g.stddevs = Eigen::VectorXd::Constant(8, 0.1);
  g.weights.resize(8);
  for (int k = 0; k < 8; ++k) {
    const double a = 2 * 3.14159265358979323846 * k / 8;
    g.means.row(k) << std::cos(a), std::sin(a);
    g.weights[k] = 1.0 + k;
  }
  g.weights /= g.weights.sum();
  return g;
}

// F = MLP(concat(c_in·x, c_noise)): 3 → 32 → 32 → 32 → 2 with SiLU.
struct small_mlp {
  geomhair::nn::parameter_store store;
  geomhair::nn::mlp net;
  explicit small_mlp(geomhair::rng& random, geomhair::nn::index_t width = 32) {
    geomhair::nn::mlp_options o;
    o.sizes = {3, width, width, width, 2};
    o.hidden_activation = geomhair::nn::activation::silu;
    net = geomhair::nn::mlp(store, "net", o, random);
  }
  geomhair::nn_network network() {
    return [this](geomhair::nn::tape&, const geomhair::nn::var& input, const geomhair::nn::var& noise,
                  const geomhair::nn::var&) {
      return net(geomhair::nn::concat({input, noise}, 1));
    };
  }
};

// Tiny networks gain nothing from threads, and on a loaded machine OpenMP's waiting makes them
// slower: these tests run single-threaded (results do not depend on the thread count).
struct single_thread {
  int previous = geomhair::thread_count();
  single_thread() { geomhair::set_thread_count(1); }
  ~single_thread() { geomhair::set_thread_count(previous); }
};

}  // namespace

TEST_CASE("nn_edm_denoiser preconditions a network and its vjp matches finite differences") {
  const single_thread threads;
  geomhair::rng random(4);
  small_mlp model(random, 16);
  geomhair::nn_denoiser_params params;
  params.sigma_data = 0.7;
  params.parameters = model.store.all();
  const auto d = geomhair::nn_edm_denoiser(model.network(), params);
  batchf x(3, 2), v(3, 2);
  x << 0.3f, -0.5f, 1.2f, 0.1f, -2.0f, 4.0f;
  v << 0.7f, -1.1f, 0.2f, 0.9f, -0.4f, 0.3f;
  Eigen::VectorXf sigma(3);
  sigma << 0.05f, 0.8f, 6.0f;
  // D = c_skip x + c_out F(c_in x, c_noise): recompute F directly on a tape.
  const batchf out = d.denoise(x, sigma, batchf());
  for (int b = 0; b < 3; ++b) {
    const geomhair::edm_scalings c = geomhair::edm_preconditioning(sigma[b], 0.7);
    geomhair::nn::tape t;
    geomhair::nn::tensor in(geomhair::nn::tensor_shape{1, 3});
    in.data()[0] = float(c.c_in * x(b, 0));
    in.data()[1] = float(c.c_in * x(b, 1));
    in.data()[2] = float(c.c_noise);
    const geomhair::nn::var f = model.net(t.constant(in));
    for (int j = 0; j < 2; ++j)
      CHECK(out(b, j) == doctest::Approx(c.c_skip * x(b, j) + c.c_out * f.value().data()[j]).epsilon(1e-5));
  }
  const batchf vjp = d.vjp(x, sigma, batchf(), v);
  const float h = 1e-2f;
  for (int b = 0; b < 3; ++b)
    for (int j = 0; j < 2; ++j) {
      batchf plus = x, minus = x;
      plus(b, j) += h;
      minus(b, j) -= h;
      const batchf dd = (d.denoise(plus, sigma, batchf()) - d.denoise(minus, sigma, batchf())) / (2 * h);
      CHECK(vjp(b, j) == doctest::Approx(v.row(b).dot(dd.row(b))).epsilon(2e-3));
    }
  // The parameters' gradients were not touched by the vjp, and they are trainable again after it.
  for (const auto* p : model.store.all()) {
    CHECK((!p->grad.defined() || p->grad.vector().cwiseAbs().maxCoeff() == 0.0f));
    CHECK(p->trainable);
  }
}

TEST_CASE("a small MLP denoiser trained on eight Gaussians on a ring samples all modes with their weights") {
  const single_thread threads;
  const geomhair::gaussian_mixture g = ring();
  geomhair::rng random(1);
  small_mlp model(random);
  const geomhair::nn_network network = model.network();
  geomhair::edm_training_params training;
  training.sigma_data = 0.7;  // the data's per-axis standard deviation
  geomhair::nn::adam_options adam;
  adam.lr = 5e-3;
  geomhair::nn::adam optimizer(model.store.trainable(), adam);
  const int steps = 3000, batch = 256;
  double first = 0, average = 0;
  for (int s = 0; s < steps; ++s) {
    const batchf x0 = geomhair::sample_gaussian_mixture(g, batch, random).cast<float>();
    optimizer.zero_grad();
    const double loss = geomhair::nn_edm_training_step(network, x0, random, training);
    optimizer.set_lr(geomhair::nn::cosine_lr(adam.lr, s, steps));
    optimizer.step();
    average = s == 0 ? loss : 0.99 * average + 0.01 * loss;
    if (s == 0) first = loss;
  }
  MESSAGE("EDM loss: first batch " << first << ", running average at the end " << average);
  CHECK(average < 0.85 * first);

  geomhair::nn_denoiser_params params;
  params.sigma_data = training.sigma_data;
  params.noise = training.noise;
  const auto denoiser = geomhair::nn_edm_denoiser(network, params);
  const int n = 2000;
  batchf x(n, 2);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = float(80 * random.normal());
  geomhair::sample_heun(denoiser.denoise, x, geomhair::karras_sigmas(30, 0.002, 80), random);
  std::vector<int> counts(8, 0);
  double near = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::RowVectorXd p = x.row(i).cast<double>();
    const int k = diffusion_test::nearest_component(g, p);
    ++counts[std::size_t(k)];
    if ((p - g.means.row(k)).norm() < 3 * 0.1) near += 1.0 / n;
  }
  double tv = 0;
  for (int k = 0; k < 8; ++k) {
    const double share = counts[std::size_t(k)] / double(n);
    MESSAGE("mode " << k << ": " << share << " (weight " << g.weights[k] << ")");
    // Every mode is found with its weight to ±35% (the smallest weight is 1/36).
    CHECK(share == doctest::Approx(g.weights[k]).epsilon(0.35));
    tv += 0.5 * std::fabs(share - g.weights[k]);
  }
  // Total variation to the true weights: sampling noise alone gives ≈ 0.02 here, a sampler that
  // ignored the weights (uniform modes) 0.22.
  MESSAGE("total variation " << tv << ", share within 3 std of a mode " << near);
  CHECK(tv < 0.06);
  CHECK(near > 0.9);
}
