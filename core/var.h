#pragma once
// Var: the autograd handle (flashlight style). A Var wraps a value Tensor and,
// when it was produced by an op with grad enabled, the op's inputs and a backward
// closure. backward() walks the graph in reverse topological order.
//
// Requires: ops create results through make_result(); backward closures ADD into
//   input gradients (never assign), so a Var used twice accumulates (STYLE B3).
// Ensures: after backward() every leaf that requires grad holds d(root)/d(leaf)
//   added to its previous grad; the graph is freed unless retain_graph is set.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/tensor.h"

namespace caslayout {

struct Node;

// What a backward closure sees of its inputs.
class GradInputs {
 public:
  GradInputs(Node* const* nodes, int n) : nodes_(nodes), n_(n) {}
  int size() const { return n_; }
  // The gradient buffer of input i (allocated zeroed on first use), or nullptr
  // when that input needs no gradient: kernels skip work for null outputs.
  float* grad_or_null(int i);
  Tensor* grad_tensor_or_null(int i);
  // As grad_or_null, but a gradient buffer created here is left uninitialised
  // and *fresh is set: the caller must then WRITE every element (=, not +=).
  // Saves the zero fill and one read pass for the common first accumulation.
  float* grad_for_write(int i, bool* fresh);
  bool needs_grad(int i) const;
  const Tensor& value(int i) const;

 private:
  Node* const* nodes_;
  int n_;
};

using BackwardFn = std::function<void(const Tensor& dy, GradInputs& in)>;

struct Node {
  Tensor value;
  Tensor grad;  // undefined until first accumulated into
  bool requires_grad = false;
  const char* op = "leaf";
  std::vector<std::shared_ptr<Node>> inputs;
  BackwardFn backward;
};

class Var {
 public:
  Var() = default;
  // A leaf. Parameters are leaves with requires_grad = true.
  explicit Var(Tensor value, bool requires_grad = false);

  bool defined() const { return static_cast<bool>(n_); }
  const Tensor& value() const { return n_->value; }
  Tensor& value() { return n_->value; }
  const Shape& shape() const { return n_->value.shape(); }
  int64_t numel() const { return n_->value.numel(); }
  int64_t size(int i) const { return n_->value.size(i); }
  bool requires_grad() const { return n_ && n_->requires_grad; }
  void set_requires_grad(bool r) { n_->requires_grad = r; }
  const char* op() const { return n_->op; }

  bool has_grad() const { return n_->grad.defined(); }
  const Tensor& grad() const { return n_->grad; }
  // The grad buffer, allocated zeroed if absent.
  Tensor& grad_buffer();
  void zero_grad();  // keeps the buffer, fills 0
  void clear_grad();  // drops the buffer

  // Seeds d(root) = 1 (root must have one element) or the given tensor.
  void backward(bool retain_graph = false);
  void backward(const Tensor& seed, bool retain_graph = false);

  // The same value without history (a new leaf sharing storage).
  Var detach() const;
  Node* node() const { return n_.get(); }

 private:
  friend Var make_result(const char*, Tensor, std::initializer_list<Var>, BackwardFn);
  friend Var make_result(const char*, Tensor, const std::vector<Var>&, BackwardFn);
  std::shared_ptr<Node> n_;
};

// Builds an op's result. If grad is disabled (NoGradGuard) or no input requires
// grad, the result is a plain leaf and `backward` is dropped.
Var make_result(const char* op, Tensor value, std::initializer_list<Var> inputs, BackwardFn backward);
Var make_result(const char* op, Tensor value, const std::vector<Var>& inputs, BackwardFn backward);

// Grad mode (per thread). Sampling runs under NoGradGuard.
bool grad_enabled();
class NoGradGuard {
 public:
  NoGradGuard();
  ~NoGradGuard();
  NoGradGuard(const NoGradGuard&) = delete;
  NoGradGuard& operator=(const NoGradGuard&) = delete;

 private:
  bool prev_;
};
// Re-enables grad inside a NoGradGuard (guided sampling's local grad scope).
class EnableGradGuard {
 public:
  EnableGradGuard();
  ~EnableGradGuard();
  EnableGradGuard(const EnableGradGuard&) = delete;
  EnableGradGuard& operator=(const EnableGradGuard&) = delete;

 private:
  bool prev_;
};

}  // namespace caslayout
