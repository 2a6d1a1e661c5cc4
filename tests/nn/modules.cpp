// Modules: TEED's size and names, U-Net shapes and options, SIREN grid, and the AutoDiffScalar
// helpers that feed per-point gradients into the tape.
#include "nn_test_util.hpp"

#include <cstring>

using namespace nn_test;
using nn::var;

TEST_CASE("TEED has 58,910 parameters under the checkpoint's names and keeps the image size") {
  nn::parameter_store store;
  geomhair::rng g(1);
  nn::teed edges(store, "", g);
  CHECK(store.numel() == 58910);
  for (const char* name : {"block_1.conv1.weight", "dblock_3.denselayer1.conv1.weight", "up_block_3.features.5.weight",
                           "block_cat.DWconv1.weight", "block_cat.DWconv2.bias", "side_1.conv.weight"})
    CHECK(store.find(name) != nullptr);
  nn::tape t;
  nn::no_grad guard(t);
  auto outs = edges(t.input(random_tensor({1, 16, 20, 3}, 2)));
  REQUIRE(outs.size() == 4);
  for (const auto& o : outs) CHECK(o.shape() == nn::tensor_shape{1, 16, 20, 1});
  CHECK_THROWS_AS(edges(t.input(nn::tensor({1, 18, 20, 3}))), geomhair::error);
}

TEST_CASE("U-Net keeps the map size, needs divisible sizes, and works without conditioning") {
  nn::parameter_store store;
  geomhair::rng g(3);
  nn::unet_options o;
  o.in_channels = 3;
  o.out_channels = 2;
  o.channels = {8, 8, 16};
  o.res_blocks = 1;
  o.attention_levels = {2};
  o.heads = 2;
  o.norm_groups = 4;
  nn::unet net(store, "", o, g);
  nn::tape t;
  var y = net(t.input(random_tensor({1, 8, 8, 3}, 4)), t.input(nn::tensor({1}, {0.3f})));
  CHECK(y.shape() == nn::tensor_shape{1, 8, 8, 2});
  t.backward(nn::sum(y));
  CHECK(store.get("conv_in.weight").grad.vector().norm() > 0);
  CHECK_THROWS_AS(net(t.input(nn::tensor({1, 6, 8, 3})), t.input(nn::tensor({1}))), geomhair::error);
}

TEST_CASE("modulated SIREN uses its grid or given coordinates") {
  nn::parameter_store store;
  geomhair::rng g(5);
  nn::siren_options o;
  o.hidden = 16;
  o.layers = 3;
  o.latent = 4;
  o.length = 7;
  nn::modulated_siren net(store, "wrapper", o, g);
  CHECK(store.get("wrapper.grid").value[6] == 1.0f);
  CHECK(!store.get("wrapper.grid").trainable);
  nn::tape t;
  var z = t.input(random_tensor({2, 4}, 6));
  var a = net(z);
  CHECK(a.shape() == nn::tensor_shape{2, 7, 3});
  nn::tensor c({2, 7, 1});
  for (int b = 0; b < 2; ++b)
    for (int i = 0; i < 7; ++i) c.at({b, i, 0}) = store.get("wrapper.grid").value[i];
  var b = net(z, t.input(c));
  CHECK(rel_error(to_double(a.value()), to_double(b.value())) == 0.0);
}

namespace {
struct orientation_term {
  template <class S>
  void operator()(const S* in, S* out) const {
    using std::abs;
    using std::sqrt;
    const S dot = in[0] * in[3] + in[1] * in[4] + in[2] * in[5];
    const S nt = sqrt(in[0] * in[0] + in[1] * in[1] + in[2] * in[2]);
    const S ng = sqrt(in[3] * in[3] + in[4] * in[4] + in[5] * in[5]);
    out[0] = 1.0 - abs(dot / (nt * ng));
    out[1] = dot * dot;
  }
};
}  // namespace

TEST_CASE("AutoDiffScalar per-point functions and external Jacobians feed the tape") {
  nn::tensor x = random_tensor({5, 6}, 7);
  auto ref = [](const std::vector<std::vector<double>>& in) {
    std::vector<double> y;
    for (int p = 0; p < 5; ++p) {
      double v[6], o[2];
      for (int i = 0; i < 6; ++i) v[i] = in[0][p * 6 + i];
      orientation_term{}(v, o);
      y.push_back(o[0]);
      y.push_back(o[1]);
    }
    return y;
  };
  expect_ok(
      gradcheck([](const std::vector<var>& v) { return nn::pointwise<6, 2>(v[0], orientation_term{}); }, {x}, ref),
      2e-6, 5e-5);

  // f(x) = |x|² per row with its Jacobian 2x, computed outside the tape.
  nn::tensor pts = random_tensor({4, 3}, 8), vals({4, 1}), jac({4, 1, 3});
  for (int p = 0; p < 4; ++p)
    for (int i = 0; i < 3; ++i) {
      vals[p] += pts.at({p, i}) * pts.at({p, i});
      jac.at({p, 0, i}) = 2 * pts.at({p, i});
    }
  nn::tape t;
  var xp = t.input(pts, true);
  var loss = nn::sum(nn::square(nn::pointwise_jacobian(xp, vals, jac)));
  t.backward(loss);
  for (int p = 0; p < 4; ++p)
    for (int i = 0; i < 3; ++i) CHECK(xp.grad().at({p, i}) == doctest::Approx(2 * vals[p] * 2 * pts.at({p, i})));

  // custom_op: y = 3x with a hand-written vector-Jacobian product.
  nn::tape t2;
  var a = t2.input(nn::tensor({2}, {1.0f, 2.0f}), true);
  nn::tensor value({2}, {3.0f, 6.0f});
  var y = nn::custom_op({a}, value, [](const nn::tensor& g, const std::vector<nn::tensor*>& gi) {
    for (nn::index_t i = 0; i < 2; ++i) (*gi[0])[i] += 3.0f * g[i];
  });
  t2.backward(nn::sum(y * y));
  CHECK(a.grad()[1] == doctest::Approx(36.0));
}

TEST_CASE("a U-Net training step gives the same bytes with 1 and 2 threads") {
  auto run = [](int threads) {
    geomhair::set_thread_count(threads);
    nn::parameter_store store;
    geomhair::rng g(9);
    nn::unet_options o;
    o.in_channels = 4;
    o.out_channels = 4;
    o.channels = {16, 32};
    o.res_blocks = 1;
    o.heads = 2;
    o.norm_groups = 8;
    o.cond_dim = 8;
    nn::unet net(store, "", o, g);
    nn::tape t;
    var loss = nn::mse_loss(net(t.input(random_tensor({2, 16, 16, 4}, 10)), t.input(nn::tensor({2}, {0.1f, 0.7f})),
                                t.input(random_tensor({2, 8}, 11))),
                            t.constant(random_tensor({2, 16, 16, 4}, 12)));
    t.backward(loss);
    std::vector<float> out = {loss.item()};
    for (const nn::parameter* p : store.all()) out.insert(out.end(), p->grad.begin(), p->grad.end());
    return out;
  };
  const int before = geomhair::thread_count();
  const auto a = run(1), b = run(2);
  geomhair::set_thread_count(before);
  REQUIRE(a.size() == b.size());
  CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

TEST_CASE("a captured U-Net and TEED graph replay like eager runs") {
  nn::parameter_store store;
  geomhair::rng g(13);
  nn::unet_options o;
  o.in_channels = 3;
  o.out_channels = 3;
  o.channels = {8, 16};
  o.res_blocks = 1;
  o.heads = 2;
  o.norm_groups = 4;
  o.cond_dim = 4;
  nn::unet net(store, "", o, g);
  nn::tensor x = random_tensor({2, 8, 8, 3}, 14), noise = nn::tensor({2}, {0.2f, 0.9f}), c = random_tensor({2, 4}, 15);
  nn::tensor target = random_tensor({2, 8, 8, 3}, 16);
  nn::graph graph;
  nn::tape& gt = graph.tape();
  graph.set_output(nn::mse_loss(net(gt.input(x), gt.input(noise), gt.input(c)), gt.constant(target)));
  for (int run = 0; run < 2; ++run) {
    x.copy_from(random_tensor({2, 8, 8, 3}, 100 + run));
    store.zero_grad();
    graph.forward();
    graph.backward();
    std::vector<float> replay_grads;
    for (const nn::parameter* p : store.all()) replay_grads.insert(replay_grads.end(), p->grad.begin(), p->grad.end());
    store.zero_grad();
    nn::tape e;
    nn::var loss = nn::mse_loss(net(e.input(x.clone()), e.input(noise), e.input(c)), e.constant(target));
    e.backward(loss);
    std::vector<float> eager_grads;
    for (const nn::parameter* p : store.all()) eager_grads.insert(eager_grads.end(), p->grad.begin(), p->grad.end());
    CHECK(graph.output().item() == loss.item());
    CHECK(std::memcmp(replay_grads.data(), eager_grads.data(), eager_grads.size() * sizeof(float)) == 0);
  }
  // Inference graph of TEED (no parameter gradients needed; values only).
  nn::parameter_store ts;
  nn::teed edges(ts, "", g);
  nn::tensor img = random_tensor({1, 8, 12, 3}, 17);
  nn::graph tg;
  tg.set_output(edges(tg.tape().input(img)).back());
  img.copy_from(random_tensor({1, 8, 12, 3}, 18));
  tg.forward();
  nn::tape e;
  nn::no_grad guard(e);
  const nn::var fused = edges(e.input(img)).back();
  CHECK(std::memcmp(tg.output().value().data(), fused.value().data(), sizeof(float) * 96) == 0);
}
