#pragma once
/// \file tape.hpp
/// Reverse-mode automatic differentiation at the tensor level.
///
/// A `tape` records one node per operation (never one per scalar): the node holds the op's
/// output tensor, the inputs it read, the tensors it saved for its backward pass and two
/// closures (forward and backward). `backward(loss)` walks the recorded nodes in reverse order
/// and accumulates gradients; a parameter's gradient goes straight into `parameter::grad`.
///
/// Memory: outputs, saved tensors and gradients come from the tape's `memory_pool`, so a
/// training loop reuses the same blocks every step (no fresh pages after the first one);
/// `reset()` ends a step and returns all of them. Gradients of intermediate results are given
/// back as soon as their node's backward has run, so a backward pass holds only the gradient
/// frontier, not one gradient per node.
///
/// Modes:
///  - grad mode (default): ops whose inputs need gradients are recorded;
///  - `no_grad` (scoped guard): nothing is recorded, an op's output is an ordinary tensor that
///    is freed when the last `var` naming it goes (inference memory is the live set only);
///  - capture (`graph`): build once, run many. Every node keeps its forward closure, so
///    `graph::forward()` recomputes all outputs in place after the inputs or parameters changed
///    and `graph::backward()` recomputes the gradients, without rebuilding anything.
///
/// Lifetime and threads: a `var` keeps its node (and so its value) alive. A tape is used from
/// one thread at a time; the kernels inside ops run in parallel (core/parallel.hpp).

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "../core/error.hpp"
#include "tensor.hpp"

namespace geomhair {
namespace nn {

/// A trainable (or frozen) tensor with its gradient, named as in a PyTorch `state_dict`.
struct parameter {
  std::string name;
  tensor value;
  tensor grad;  ///< same shape as value, accumulated by backward passes; zeroed by optimizers
  bool trainable = true;
};

class tape;

/// One recorded operation (see the file comment). Ops are written against this interface.
struct node {
  tensor value;
  tensor grad;
  std::vector<std::shared_ptr<node>> inputs;
  std::vector<tensor> saved;
  std::function<void(node&)> forward;
  std::function<void(node&)> backward;
  const char* op = "";
  tape* owner = nullptr;
  parameter* param = nullptr;
  bool requires_grad = false;
  bool keep_grad = false;

  /// Value of input i.
  const tensor& in(int i) const { return inputs[static_cast<std::size_t>(i)]->value; }
  /// True when input i wants a gradient.
  bool needs_grad(int i) const { return inputs[static_cast<std::size_t>(i)]->requires_grad; }
  /// Gradient buffer of input i (zero-filled on first use) to accumulate into.
  inline tensor& input_grad(int i);
  /// A tensor from the tape's pool (for saved values and scratch).
  inline tensor allocate(const tensor_shape& shape, bool zero = false);
  /// This node's gradient buffer (zero-filled on first use).
  inline tensor& input_grad_self();
};

/// A handle to a node: the value of an expression, and after `backward` its gradient.
class var {
 public:
  var() = default;
  var(std::shared_ptr<node> n) : node_(std::move(n)) {}
  bool defined() const { return static_cast<bool>(node_); }
  const tensor& value() const { return node_->value; }
  /// Writable value (for inputs of a captured graph).
  tensor& value() { return node_->value; }
  const tensor_shape& shape() const { return node_->value.shape(); }
  index_t dim(int i) const { return node_->value.dim(i); }
  int rank() const { return node_->value.rank(); }
  index_t numel() const { return node_->value.numel(); }
  /// The gradient after backward (undefined when none reached this node).
  const tensor& grad() const { return node_->grad; }
  bool requires_grad() const { return node_->requires_grad; }
  float item() const { return node_->value.item(); }
  tape& owner() const { return *node_->owner; }
  const std::shared_ptr<node>& get() const { return node_; }

 private:
  std::shared_ptr<node> node_;
};

/// Forward and backward closures of an op.
using op_fn = std::function<void(node&)>;

class tape {
 public:
  tape() : pool_(memory_pool::create()) {}
  explicit tape(std::shared_ptr<memory_pool> pool) : pool_(std::move(pool)) {}
  tape(const tape&) = delete;
  tape& operator=(const tape&) = delete;

  /// A tensor from this tape's pool.
  tensor allocate(const tensor_shape& shape, bool zero = false) { return tensor::from_pool(pool_, shape, zero); }
  const std::shared_ptr<memory_pool>& pool() const { return pool_; }

  /// A leaf that never needs a gradient. The tensor is not copied.
  var constant(const tensor& t) { return leaf(t, false, "constant"); }
  /// A leaf; with requires_grad its gradient is kept after backward (input gradients).
  /// The tensor is not copied: in a captured graph, write new inputs into it and rerun.
  var input(const tensor& t, bool requires_grad = false) { return leaf(t, requires_grad, "input"); }
  /// A leaf bound to a parameter: its value is the parameter's storage and its gradient is
  /// accumulated into `p.grad` (allocated here when missing).
  var param(parameter& p) {
    if (!p.grad.defined() || p.grad.shape() != p.value.shape()) p.grad = tensor(p.value.shape());
    auto n = std::make_shared<node>();
    n->value = p.value;
    n->op = "parameter";
    n->owner = this;
    n->param = &p;
    n->requires_grad = p.trainable && grad_enabled_;
    n->keep_grad = true;
    if (n->requires_grad) n->grad = p.grad;
    if (grad_enabled_) nodes_.push_back(n);
    return var(n);
  }

  /// Records an op: allocates its output (unless `value` is given, e.g. a view of an input),
  /// runs `forward`, and keeps the node for backward when an input needs a gradient (or always
  /// while capturing). In no_grad mode nothing is kept.
  var record(const char* op, std::vector<var> inputs, const tensor_shape& out_shape, op_fn forward, op_fn backward,
             tensor value = tensor()) {
    auto n = std::make_shared<node>();
    n->op = op;
    n->owner = this;
    bool any = false;
    n->inputs.reserve(inputs.size());
    for (auto& v : inputs) {
      if (!v.defined()) throw error("undefined input", std::string("op ") + op);
      if (v.get()->owner != this) throw error("input recorded on another tape", std::string("op ") + op);
      any = any || v.requires_grad();
      n->inputs.push_back(v.get());
    }
    n->value = value.defined() ? value : allocate(out_shape, false);
    // Known before forward runs, so that an op can skip saving what only its backward needs.
    n->requires_grad = grad_enabled_ && any;
    if (profiling_) {
      const auto t0 = std::chrono::steady_clock::now();
      forward(*n);
      auto& e = profile_[op];
      e.forward_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      ++e.calls;
    } else {
      forward(*n);
    }
    if (capturing_ && grad_enabled_) {
      n->forward = std::move(forward);
      n->backward = std::move(backward);
      nodes_.push_back(n);
    } else if (n->requires_grad) {
      n->backward = std::move(backward);
      nodes_.push_back(n);
    } else {
      n->inputs.clear();
      n->saved.clear();
    }
    return var(n);
  }

  /// Backward pass from a one-element root (seed 1).
  void backward(const var& root) {
    if (!root.defined() || root.numel() != 1)
      throw error("backward needs a one-element root; give a seed gradient otherwise", "tape::backward");
    tensor seed = allocate(root.shape(), false);
    seed[0] = 1.0f;
    backward(root, seed);
  }
  /// Backward pass from `root` with d(objective)/d(root) = seed (same shape as root).
  void backward(const var& root, const tensor& seed) {
    if (!root.defined() || root.get()->owner != this) throw error("root is not on this tape", "tape::backward");
    if (seed.shape() != root.shape())
      throw error("seed shape " + seed.shape().str() + " differs from root shape " + root.shape().str(),
                  "tape::backward");
    node* r = root.get().get();
    if (!r->requires_grad) return;  // nothing to differentiate
    if (capturing_) {
      for (auto& n : nodes_)
        if (n->grad.defined() && !n->param) n->grad.set_zero();
    }
    std::size_t start = nodes_.size();
    while (start > 0 && nodes_[start - 1].get() != r) --start;
    if (start == 0) throw error("root was not recorded on this tape (built under no_grad?)", "tape::backward");
    tensor& g = r->input_grad_self();
    for (index_t i = 0; i < g.numel(); ++i) g[i] += seed[i];
    for (std::size_t i = start; i-- > 0;) {
      node& n = *nodes_[i];
      if (!n.grad.defined() || !n.backward) continue;
      if (profiling_) {
        const auto t0 = std::chrono::steady_clock::now();
        n.backward(n);
        profile_[n.op].backward_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      } else {
        n.backward(n);
      }
      if (!n.keep_grad && !capturing_) n.grad = tensor();
    }
  }

  /// Ends a step: forgets every node (their memory returns to the pool unless a var holds it).
  void reset() {
    nodes_.clear();
    capturing_ = false;
  }
  /// Re-runs every recorded forward closure in order (captured graphs only).
  void replay_forward() {
    if (!capturing_) throw error("replay needs a captured graph", "tape::replay_forward");
    for (auto& n : nodes_)
      if (n->forward) n->forward(*n);
  }
  /// Starts capturing: every op recorded from now keeps its forward closure (see `graph`).
  void begin_capture() {
    nodes_.clear();
    capturing_ = true;
  }
  bool capturing() const { return capturing_; }

  /// Per-op timing (for finding where a model spends its time).
  struct op_profile {
    double forward_seconds = 0, backward_seconds = 0;
    std::size_t calls = 0;
  };
  void set_profiling(bool on) { profiling_ = on; }
  const std::map<std::string, op_profile>& profile() const { return profile_; }
  void clear_profile() { profile_.clear(); }
  /// One line per op: calls, forward and backward milliseconds, slowest first.
  std::string profile_report() const {
    std::vector<std::pair<std::string, op_profile>> rows(profile_.begin(), profile_.end());
    std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) {
      return a.second.forward_seconds + a.second.backward_seconds >
             b.second.forward_seconds + b.second.backward_seconds;
    });
    std::string out;
    char line[160];
    for (const auto& r : rows) {
      std::snprintf(line, sizeof line, "%-22s %7zu calls  forward %9.2f ms  backward %9.2f ms\n", r.first.c_str(),
                    r.second.calls, r.second.forward_seconds * 1e3, r.second.backward_seconds * 1e3);
      out += line;
    }
    return out;
  }

  bool grad_enabled() const { return grad_enabled_; }
  void set_grad_enabled(bool on) { grad_enabled_ = on; }
  std::size_t node_count() const { return nodes_.size(); }

 private:
  friend struct node;
  var leaf(const tensor& t, bool requires_grad, const char* op) {
    if (!t.defined()) throw error("undefined tensor", std::string("tape::") + op);
    auto n = std::make_shared<node>();
    n->value = t;
    n->op = op;
    n->owner = this;
    n->requires_grad = requires_grad && grad_enabled_;
    n->keep_grad = true;
    if (n->requires_grad || (capturing_ && grad_enabled_)) nodes_.push_back(n);
    return var(n);
  }

  std::shared_ptr<memory_pool> pool_;
  std::vector<std::shared_ptr<node>> nodes_;
  bool grad_enabled_ = true;
  bool capturing_ = false;
  bool profiling_ = false;
  std::map<std::string, op_profile> profile_;
};

inline tensor node::allocate(const tensor_shape& shape, bool zero) { return owner->allocate(shape, zero); }

inline tensor& node::input_grad_self() {
  if (!grad.defined()) grad = owner->allocate(value.shape(), true);
  return grad;
}

inline tensor& node::input_grad(int i) { return inputs[static_cast<std::size_t>(i)]->input_grad_self(); }

/// Scoped inference mode: ops record nothing while it lives.
class no_grad {
 public:
  explicit no_grad(tape& t) : tape_(t), previous_(t.grad_enabled()) { t.set_grad_enabled(false); }
  ~no_grad() { tape_.set_grad_enabled(previous_); }
  no_grad(const no_grad&) = delete;
  no_grad& operator=(const no_grad&) = delete;

 private:
  tape& tape_;
  bool previous_;
};

/// Build once, run many: records a fixed computation once, then recomputes it in place.
/// \code
///   nn::graph g;
///   nn::tensor x_data({8, 32});
///   nn::var x = g.tape().input(x_data);
///   nn::var loss = nn::mse_loss(model(g.tape(), x), g.tape().constant(target));
///   g.set_output(loss);                  // captured; this ran the forward once
///   for (...) { fill(x_data); g.forward(); g.backward(); optimizer.step(); }
/// \endcode
/// Shapes and the op sequence are fixed; parameters and input tensors may change between runs.
class graph {
 public:
  graph() { tape_.begin_capture(); }
  nn::tape& tape() { return tape_; }
  /// Marks the output; the graph is then complete.
  void set_output(const var& output) { output_ = output; }
  const var& output() const { return output_; }
  /// Recomputes every op from the current inputs and parameters.
  void forward() { tape_.replay_forward(); }
  /// Recomputes the gradients (parameters accumulate into parameter::grad).
  void backward() { tape_.backward(output_); }
  void backward(const tensor& seed) { tape_.backward(output_, seed); }

 private:
  nn::tape tape_;
  var output_;
};

}  // namespace nn
}  // namespace geomhair
