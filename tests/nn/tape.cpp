// The tape: gradients accumulate, no_grad records nothing, memory returns to the pool, captured
// graphs replay, and parameters receive their gradients.
#include "nn_test_util.hpp"

using namespace nn_test;
using nn::var;

TEST_CASE("a value used twice accumulates both gradient paths") {
  nn::tape t;
  nn::tensor xt = nn::tensor({3}, {1.0f, 2.0f, 3.0f});
  var x = t.input(xt, true);
  var y = nn::sum(x * x + x);  // dy/dx = 2x + 1
  t.backward(y);
  CHECK(y.item() == doctest::Approx(20.0));
  CHECK(x.grad()[0] == doctest::Approx(3.0));
  CHECK(x.grad()[2] == doctest::Approx(7.0));
}

TEST_CASE("no_grad records nothing and frees values with their vars") {
  nn::tape t;
  nn::tensor xt = random_tensor({64, 64}, 1);
  nn::parameter p{"w", random_tensor({64, 64}, 2), nn::tensor({64, 64}), true};
  {
    nn::no_grad guard(t);
    var x = t.input(xt, true);
    var y = nn::relu(nn::linear(x, t.param(p)));
    CHECK(!y.requires_grad());
    CHECK(t.node_count() == 0);
    const std::size_t in_use = t.pool()->in_use_bytes();
    CHECK(in_use >= 64 * 64 * 4);
    y = var();
    CHECK(t.pool()->in_use_bytes() < in_use);
  }
  CHECK(t.grad_enabled());
  CHECK(t.pool()->in_use_bytes() == 0);
}

TEST_CASE("reset returns the step's memory to the pool and the next step reuses it") {
  nn::tape t;
  nn::parameter p{"w", random_tensor({32, 16}, 3), nn::tensor({32, 16}), true};
  nn::tensor xt = random_tensor({8, 16}, 4);
  std::size_t cached_after_first = 0;
  for (int step = 0; step < 3; ++step) {
    var loss = nn::mean(nn::square(nn::silu(nn::linear(t.input(xt), t.param(p)))));
    t.backward(loss);
    loss = var();
    t.reset();
    CHECK(t.pool()->in_use_bytes() == 0);
    if (step == 0) cached_after_first = t.pool()->cached_bytes();
    CHECK(t.pool()->cached_bytes() == cached_after_first);  // no new blocks after step 1
  }
}

TEST_CASE("parameters accumulate gradients across backward passes until zeroed") {
  nn::parameter p{"w", nn::tensor({2}, {1.0f, -2.0f}), nn::tensor({2}), true};
  nn::tape t;
  for (int i = 0; i < 2; ++i) {
    t.backward(nn::sum(nn::square(t.param(p))));
    t.reset();
  }
  CHECK(p.grad[0] == doctest::Approx(4.0));
  CHECK(p.grad[1] == doctest::Approx(-8.0));
  p.trainable = false;
  var q = t.param(p);
  CHECK(!q.requires_grad());
}

TEST_CASE("a captured graph replays forward and backward with new inputs") {
  nn::parameter w{"w", random_tensor({4, 3}, 5), nn::tensor({4, 3}), true};
  nn::tensor x_data = random_tensor({5, 3}, 6);
  nn::tensor target = random_tensor({5, 4}, 7);
  nn::graph g;
  var x = g.tape().input(x_data);
  g.set_output(nn::mse_loss(nn::tanh(nn::linear(x, g.tape().param(w))), g.tape().constant(target)));
  const std::size_t nodes = g.tape().node_count();
  for (int run = 0; run < 3; ++run) {
    x_data.copy_from(random_tensor({5, 3}, 100 + run));
    w.grad.set_zero();
    g.forward();
    g.backward();
    // The same computation recorded eagerly.
    nn::tape e;
    nn::parameter w2{"w", w.value.clone(), nn::tensor({4, 3}), true};
    var loss = nn::mse_loss(nn::tanh(nn::linear(e.input(x_data.clone()), e.param(w2))), e.constant(target));
    e.backward(loss);
    CHECK(g.output().item() == loss.item());
    CHECK(std::memcmp(w.grad.data(), w2.grad.data(), sizeof(float) * 12) == 0);
    CHECK(g.tape().node_count() == nodes);
  }
}

TEST_CASE("tensors: views, Eigen conversions, pool size classes") {
  Eigen::MatrixXd m(2, 3);
  m << 1, 2, 3, 4, 5, 6;
  nn::tensor t = nn::tensor_from(m);
  CHECK(t.shape() == nn::tensor_shape{2, 3});
  CHECK(t.at({1, 0}) == 4.0f);
  nn::tensor r = t.reshape({3, 2});
  CHECK(r.shape() == nn::tensor_shape{3, 2});
  CHECK(r.shares_storage_with(t));
  nn::tensor s = t.slice(1, 2);
  CHECK(s[2] == 6.0f);
  s[0] = 40.0f;
  CHECK(t.at({1, 0}) == 40.0f);
  CHECK(nn::to_matrixd(t)(1, 2) == 6.0);
  CHECK_THROWS_AS(t.reshape({4, 2}), geomhair::error);
  CHECK_THROWS_AS(t.at({2, 0}), geomhair::error);
  for (std::size_t n : {1u, 17u, 1000u, 123457u}) {
    const std::size_t c = nn::memory_pool::size_class(n);
    CHECK(c >= n);
    CHECK(c <= n + n / 8 + 16);
  }
}
