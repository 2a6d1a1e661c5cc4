#pragma once
// Parity with PyTorch: write parameters, inputs and a seed gradient to safetensors, let
// tests/nn/torch_peer.py build the same network in PyTorch, and compare outputs and gradients.

#include "nn_test_util.hpp"

#include <map>
#include <string>

namespace nn_test {

struct parity_spec {
  std::string case_name;
  std::vector<std::pair<std::string, std::string>> settings;  // metadata for the peer
  std::vector<std::pair<std::string, nn::tensor>> inputs;     // geomhair layout
  std::function<nn::var(const std::vector<nn::var>&)> build;  // inputs in the same order
};

/// ‖a − b‖/‖b‖ over float tensors.
inline double rel_error(const nn::tensor& a, const nn::tensor& b) { return rel_error(to_double(a), to_double(b)); }

/// Runs the cases here and in PyTorch (one Python process for all of them: importing torch is
/// slow); CHECKs every compared tensor to `tol`. Returns the worst error.
/// `extra_jobs` are appended to the peer's command line (other "CASE IN OUT" triples, run in the
/// same process; the caller checks their outputs).
inline double run_parity(const std::vector<std::pair<nn::parameter_store*, parity_spec>>& cases, double tol = 1e-5,
                         const std::string& extra_jobs = "") {
  geomhair_test::temp_dir dir("nn_parity_" + cases.at(0).second.case_name);
  struct ours {
    nn::tensor output;
    std::vector<nn::tensor> input_grads;
    std::vector<std::pair<std::string, nn::tensor>> param_grads;
  };
  std::vector<ours> results;
  std::string jobs;
  for (std::size_t c = 0; c < cases.size(); ++c) {
    nn::parameter_store& store = *cases[c].first;
    const parity_spec& spec = cases[c].second;
    nn::tape t;
    std::vector<nn::var> vars;
    for (const auto& in : spec.inputs) vars.push_back(t.input(in.second, true));
    store.zero_grad();
    nn::var out = spec.build(vars);
    nn::tensor seed = random_tensor(out.shape(), 12345, 1.0);
    t.backward(out, seed);
    ours r;
    r.output = out.value().clone();
    for (auto& v : vars) r.input_grads.push_back(v.grad().defined() ? v.grad().clone() : nn::tensor(v.shape()));
    for (const nn::parameter* p : store.all())
      if (p->trainable) r.param_grads.emplace_back(p->name, p->grad.clone());
    results.push_back(r);
    auto file = nn::state_dict(store);
    for (const auto& in : spec.inputs) file.emplace_back("input." + in.first, in.second);
    file.emplace_back("seed", seed);
    const std::string in_path = dir / ("in" + std::to_string(c) + ".safetensors");
    const std::string out_path = dir / ("out" + std::to_string(c) + ".safetensors");
    nn::write_safetensors(in_path, file, spec.settings);
    jobs += " " + spec.case_name + " '" + in_path + "' '" + out_path + "'";
  }
  std::string log;
  const std::string cmd = "'" + geomhair_test::python() + "' '" + geomhair_test::source_dir() +
                          "/tests/nn/torch_peer.py'" + jobs + extra_jobs;
  const int status = geomhair_test::run(cmd, &log);
  INFO(log);
  REQUIRE(status == 0);
  double worst = 0;
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const parity_spec& spec = cases[c].second;
    const auto peer = nn::read_safetensors(dir / ("out" + std::to_string(c) + ".safetensors"));
    auto compare = [&](const std::string& name, const nn::tensor& mine) {
      const nn::tensor* theirs = peer.find(name);
      CAPTURE(spec.case_name);
      CAPTURE(name);
      REQUIRE(theirs != nullptr);
      REQUIRE(theirs->numel() == mine.numel());
      const double e = rel_error(mine, *theirs);
      MESSAGE(spec.case_name << " " << name << " rel error " << e);
      CHECK(e < tol);
      worst = std::max(worst, e);
    };
    compare("output", results[c].output);
    for (std::size_t i = 0; i < spec.inputs.size(); ++i)
      if (spec.inputs[i].first.rfind("const_", 0) != 0)
        compare("grad.input." + spec.inputs[i].first, results[c].input_grads[i]);
    for (const auto& pg : results[c].param_grads) compare("grad." + pg.first, pg.second);
  }
  return worst;
}

}  // namespace nn_test
