// Parity with PyTorch 1.13: outputs and input/weight gradients agree to 1e-5 relative for an MLP,
// a modulated SIREN, a conditional U-Net with attention and TEED; Adam training of an MLP
// follows PyTorch's loss trajectory. One Python process runs every case (importing torch is slow).
#include "parity_util.hpp"

#include <cstring>

using namespace nn_test;
using nn::var;

TEST_CASE("PyTorch parity: MLP, modulated SIREN, conditional U-Net, TEED, Adam training") {
  GEOMHAIR_REQUIRE_PYTHON("torch numpy");
  std::vector<std::pair<nn::parameter_store*, parity_spec>> cases;

  // MLPs with four activations.
  std::vector<std::unique_ptr<nn::parameter_store>> stores;
  std::vector<std::unique_ptr<nn::mlp>> nets;
  const std::pair<const char*, nn::activation> acts[] = {{"silu", nn::activation::silu},
                                                         {"relu", nn::activation::relu},
                                                         {"tanh", nn::activation::tanh},
                                                         {"gelu", nn::activation::gelu}};
  for (const auto& [act, a] : acts) {
    stores.push_back(std::make_unique<nn::parameter_store>());
    geomhair::rng g(11);
    nets.push_back(std::make_unique<nn::mlp>(*stores.back(), "net",
                                             nn::mlp_options{{5, 16, 16, 3}, a, nn::activation::none, true}, g));
    nn::mlp* net = nets.back().get();
    parity_spec spec;
    spec.case_name = "mlp";
    spec.settings = {{"sizes", "5,16,16,3"}, {"activation", act}};
    spec.inputs = {{"x", random_tensor({7, 5}, 3, 2.0)}};
    spec.build = [net](const std::vector<var>& v) { return (*net)(v[0]); };
    cases.emplace_back(stores.back().get(), spec);
  }

  // Modulated SIREN (the strand decoder's structure, small).
  nn::parameter_store siren_store;
  geomhair::rng g1(21);
  nn::siren_options so;
  so.hidden = 32;
  so.layers = 4;
  so.latent = 8;
  so.length = 11;
  nn::modulated_siren siren(siren_store, "wrapper", so, g1);
  parity_spec s1;
  s1.case_name = "siren";
  s1.settings = {{"in", "1"}, {"hidden", "32"},     {"out", "3"},    {"layers", "4"},
                 {"w0", "1"}, {"w0_initial", "30"}, {"latent", "8"}, {"length", "11"}};
  s1.inputs = {{"z", random_tensor({3, 8}, 22)}};
  s1.build = [&](const std::vector<var>& v) { return siren(v[0]); };
  cases.emplace_back(&siren_store, s1);

  // A small conditional U-Net: two levels, attention at the lower one, FiLM and cross-attention
  // to three conditioning tokens.
  nn::parameter_store unet_store;
  geomhair::rng g2(23);
  nn::unet_options uo;
  uo.in_channels = 4;
  uo.out_channels = 3;
  uo.channels = {8, 16};
  uo.res_blocks = 1;
  uo.attention_levels = {1};
  uo.heads = 2;
  uo.norm_groups = 4;
  uo.cond_dim = 6;
  nn::unet net(unet_store, "unet", uo, g2);
  parity_spec s2;
  s2.case_name = "unet";
  s2.settings = {
      {"in_channels", "4"}, {"out_channels", "3"}, {"channels", "8,16"}, {"res_blocks", "1"}, {"attention_levels", "1"},
      {"heads", "2"},       {"norm_groups", "4"},  {"cond_dim", "6"},    {"film", "1"},       {"cross_attention", "1"}};
  s2.inputs = {{"x", random_tensor({2, 8, 8, 4}, 24)},
               {"noise", random_tensor({2}, 25, 1.0)},
               {"cond", random_tensor({2, 3, 6}, 26)}};
  s2.build = [&](const std::vector<var>& v) { return net(v[0], v[1], v[2]); };
  cases.emplace_back(&unet_store, s2);

  // TEED at a small size: every conv kind, the max pool, transposed convs, depthwise fusion, smish.
  nn::parameter_store teed_store;
  geomhair::rng g3(27);
  nn::teed edges(teed_store, "teed", g3);
  parity_spec s3;
  s3.case_name = "teed";
  s3.inputs = {{"x", random_tensor({1, 16, 12, 3}, 28, 2.0)}};
  s3.build = [&](const std::vector<var>& v) { return nn::concat(edges(v[0]), -1); };
  cases.emplace_back(&teed_store, s3);

  // Adam on an MLP regression, 100 steps from the same initial weights as the peer.
  geomhair_test::temp_dir dir("nn_parity_train");
  nn::parameter_store train_store;
  geomhair::rng g4(5);
  nn::mlp train_net(train_store, "net", {{2, 32, 32, 1}, nn::activation::silu, nn::activation::none, true}, g4);
  nn::tensor x, y;
  regression_problem(x, y);
  auto file = nn::state_dict(train_store);
  for (auto& kv : file) kv.second = kv.second.clone();
  file.emplace_back("input.x", x);
  file.emplace_back("input.y", y);
  const int steps = 100;
  nn::write_safetensors(
      dir / "in.safetensors", file,
      {{"sizes", "2,32,32,1"}, {"activation", "silu"}, {"lr", "0.01"}, {"steps", std::to_string(steps)}});
  nn::adam opt(train_store.trainable(), {0.01});
  nn::tape t;
  std::vector<float> losses;
  for (int s = 0; s < steps; ++s) {
    train_store.zero_grad();
    var loss = nn::mse_loss(train_net(t.input(x)), t.constant(y));
    t.backward(loss);
    losses.push_back(loss.item());
    opt.step();
    t.reset();
  }

  const double worst =
      run_parity(cases, 1e-5, " train_mlp '" + (dir / "in.safetensors") + "' '" + (dir / "out.safetensors") + "'");
  MESSAGE("worst relative error over all outputs and gradients: " << worst);

  auto peer = nn::read_safetensors(dir / "out.safetensors");
  const nn::tensor* theirs = peer.find("losses");
  REQUIRE(theirs);
  // Rounding differences grow slowly along a trajectory; after 100 steps they stay tiny.
  const double e = rel_error(nn::tensor({steps}, losses), *theirs);
  MESSAGE("Adam loss trajectory rel error " << e << ", final loss ours " << losses.back() << " torch "
                                            << (*theirs)[steps - 1]);
  CHECK(e < 1e-4);
  CHECK(losses.back() < 0.05 * losses.front());
  for (const nn::parameter* p : train_store.all()) {
    const nn::tensor* w = peer.find("final." + p->name);
    REQUIRE(w);
    CHECK(rel_error(p->value, *w) < 1e-4);
  }
}
