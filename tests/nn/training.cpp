// Training: a small regression problem reaches a known loss, identically for the same seed,
// with every optimizer; schedules, clipping and EMA.
#include "nn_test_util.hpp"

#include <cstring>
#include <string>

using namespace nn_test;
using nn::var;

namespace {
// Fits y = sin(2x0) + x1² on 64 fixed points with a 2-32-32-1 SiLU MLP.
double train(int optimizer, std::uint64_t seed, int steps, std::vector<float>* weights = nullptr) {
  nn::parameter_store store;
  geomhair::rng g(seed);
  nn::mlp net(store, "net", {{2, 32, 32, 1}, nn::activation::silu, nn::activation::none, true}, g);
  nn::tensor x, y;
  regression_problem(x, y);
  nn::adam adam(store.trainable(), {1e-2});
  nn::adam adamw(store.trainable(), nn::adamw_options(1e-2, 1e-2));
  nn::sgd sgd(store.trainable(), {0.1, 0.9});
  nn::tape t;
  double loss_value = 0;
  for (int s = 0; s < steps; ++s) {
    store.zero_grad();
    var loss = nn::mse_loss(net(t.input(x)), t.constant(y));
    t.backward(loss);
    loss_value = loss.item();
    if (optimizer == 0) adam.step();
    if (optimizer == 1) adamw.step();
    if (optimizer == 2) sgd.step();
    t.reset();
  }
  if (weights) *weights = store.get("net.2.weight").value.to_vector();
  return loss_value;
}
}  // namespace

TEST_CASE("an MLP regression reaches a low loss, identically for the same seed") {
  for (int opt = 0; opt < 3; ++opt) {
    CAPTURE(opt);
    std::vector<float> w1, w2;
    const double first = train(opt, 3, 1);
    const double l1 = train(opt, 3, 300, &w1);
    const double l2 = train(opt, 3, 300, &w2);
    MESSAGE(std::string(opt == 0   ? "Adam"
                        : opt == 1 ? "AdamW"
                                   : "SGD+momentum")
            << ": loss " << first << " -> " << l1 << " after 300 steps");
    CHECK(l1 == l2);
    CHECK(std::memcmp(w1.data(), w2.data(), w1.size() * 4) == 0);
    // Known losses: Adam and AdamW fit to below 5e-3 in 300 steps, SGD with momentum to 2e-2.
    CHECK(l1 < 0.05 * first);
    CHECK(l1 < (opt == 2 ? 2e-2 : 5e-3));
    const double other = train(opt, 4, 300);
    CHECK(other != l1);
  }
}

TEST_CASE("learning-rate schedules, gradient clipping and EMA") {
  CHECK(nn::multistep_lr(1e-3, {40, 60}, 0.5, 39) == doctest::Approx(1e-3));
  CHECK(nn::multistep_lr(1e-3, {40, 60}, 0.5, 40) == doctest::Approx(5e-4));
  CHECK(nn::multistep_lr(1e-3, {40, 60}, 0.5, 75) == doctest::Approx(2.5e-4));
  CHECK(nn::cosine_lr(1.0, 0, 100) == doctest::Approx(1.0));
  CHECK(nn::cosine_lr(1.0, 50, 100) == doctest::Approx(0.5));
  CHECK(nn::cosine_lr(1.0, 100, 100, 0.1) == doctest::Approx(0.1));
  CHECK(nn::cosine_lr(1.0, 4, 100, 0.0, 10) == doctest::Approx(0.5));

  nn::parameter a{"a", nn::tensor({2}), nn::tensor({2}, {3.0f, 4.0f}), true};
  nn::parameter b{"b", nn::tensor({1}), nn::tensor({1}, {12.0f}), true};
  const double norm = nn::clip_grad_norm({&a, &b}, 1.3);
  CHECK(norm == doctest::Approx(13.0));
  CHECK(a.grad[0] == doctest::Approx(0.3).epsilon(1e-5));
  CHECK(b.grad[0] == doctest::Approx(1.2).epsilon(1e-5));
  nn::clip_grad_value({&b}, 1.0f);
  CHECK(b.grad[0] == 1.0f);

  nn::parameter w{"w", nn::tensor({1}, {0.0f}), nn::tensor({1}), true};
  nn::ema avg({&w}, {0.5});
  w.value[0] = 1.0f;
  avg.update();
  CHECK(avg.shadow(0)[0] == doctest::Approx(0.5));
  avg.update();
  CHECK(avg.shadow(0)[0] == doctest::Approx(0.75));
  avg.swap_with_parameters();
  CHECK(w.value[0] == doctest::Approx(0.75));
  nn::ema warm({&w}, {0.999, 2.0 / 3.0, 1.0, 0.0, 0.9999});
  CHECK(warm.current_decay() == 0.0);
}
