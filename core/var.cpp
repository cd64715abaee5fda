#include "core/var.h"

#include <unordered_set>

#include "core/error.h"

namespace caslayout {

namespace {
thread_local bool t_grad_enabled = true;

void ensure_grad(Node* n) {
  if (!n->grad.defined()) n->grad = Tensor::zeros(n->value.shape());
}
}  // namespace

bool grad_enabled() { return t_grad_enabled; }
NoGradGuard::NoGradGuard() : prev_(t_grad_enabled) { t_grad_enabled = false; }
NoGradGuard::~NoGradGuard() { t_grad_enabled = prev_; }
EnableGradGuard::EnableGradGuard() : prev_(t_grad_enabled) { t_grad_enabled = true; }
EnableGradGuard::~EnableGradGuard() { t_grad_enabled = prev_; }

float* GradInputs::grad_or_null(int i) {
  Tensor* t = grad_tensor_or_null(i);
  return t ? t->data() : nullptr;
}

Tensor* GradInputs::grad_tensor_or_null(int i) {
  CL_CHECK(i >= 0 && i < n_, "GradInputs: input ", i, " of ", n_);
  Node* n = nodes_[i];
  if (!n->requires_grad) return nullptr;
  ensure_grad(n);
  return &n->grad;
}

float* GradInputs::grad_for_write(int i, bool* fresh) {
  CL_CHECK(i >= 0 && i < n_, "GradInputs: input ", i, " of ", n_);
  Node* n = nodes_[i];
  *fresh = false;
  if (!n->requires_grad) return nullptr;
  if (!n->grad.defined()) {
    n->grad = Tensor(n->value.shape());
    *fresh = true;
  }
  return n->grad.data();
}

bool GradInputs::needs_grad(int i) const { return nodes_[i]->requires_grad; }
const Tensor& GradInputs::value(int i) const { return nodes_[i]->value; }

Var::Var(Tensor value, bool requires_grad) : n_(std::make_shared<Node>()) {
  n_->value = std::move(value);
  n_->requires_grad = requires_grad;
}

Tensor& Var::grad_buffer() {
  ensure_grad(n_.get());
  return n_->grad;
}

void Var::zero_grad() {
  if (n_->grad.defined()) n_->grad.zero();
}

void Var::clear_grad() { n_->grad = Tensor(); }

Var Var::detach() const { return Var(n_->value, false); }

void Var::backward(bool retain_graph) {
  CL_CHECK(numel() == 1, "backward() without a seed needs a single-element root, got ",
           shape().str());
  backward(Tensor::full(shape(), 1.f), retain_graph);
}

void Var::backward(const Tensor& seed, bool retain_graph) {
  CL_CHECK(defined() && n_->requires_grad, "backward on a Var that does not require grad");
  CL_CHECK(seed.shape() == shape(), "backward seed ", seed.shape().str(), " vs root ", shape().str());
  // Iterative DFS post-order = topological order (inputs before users).
  // `order` holds owning pointers: freeing a node's links below must not free
  // an input whose own backward has not run yet.
  std::vector<std::shared_ptr<Node>> order;
  std::unordered_set<Node*> seen;
  std::vector<std::pair<std::shared_ptr<Node>, size_t>> stack{{n_, 0}};
  seen.insert(n_.get());
  while (!stack.empty()) {
    auto& top = stack.back();
    if (top.second < top.first->inputs.size()) {
      std::shared_ptr<Node> in = top.first->inputs[top.second++];
      if (in->requires_grad && !in->inputs.empty() && seen.insert(in.get()).second)
        stack.push_back({std::move(in), 0});
      continue;
    }
    order.push_back(std::move(top.first));
    stack.pop_back();
  }
  ensure_grad(n_.get());
  n_->grad.vec() += seed.vec();
  std::vector<Node*> raw;
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    Node* node = it->get();
    if (!node->backward || !node->grad.defined()) continue;
    raw.clear();
    for (auto& in : node->inputs) raw.push_back(in.get());
    GradInputs gi(raw.data(), static_cast<int>(raw.size()));
    node->backward(node->grad, gi);
    if (!retain_graph) {
      // Interior nodes are done: free their closure (and captured buffers), their
      // links and their gradient so the graph releases memory as it goes.
      node->backward = nullptr;
      node->inputs.clear();
      if (node != n_.get()) node->grad = Tensor();
    }
  }
}

Var make_result(const char* op, Tensor value, const std::vector<Var>& inputs, BackwardFn backward) {
  Var out(std::move(value), false);
  out.n_->op = op;
  if (!t_grad_enabled) return out;
  bool any = false;
  for (const auto& v : inputs) any = any || v.requires_grad();
  if (!any) return out;
  out.n_->requires_grad = true;
  out.n_->inputs.reserve(inputs.size());
  for (const auto& v : inputs) out.n_->inputs.push_back(v.n_);
  out.n_->backward = std::move(backward);
  return out;
}

Var make_result(const char* op, Tensor value, std::initializer_list<Var> inputs, BackwardFn backward) {
  return make_result(op, std::move(value), std::vector<Var>(inputs), std::move(backward));
}

}  // namespace caslayout
