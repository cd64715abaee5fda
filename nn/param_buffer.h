#pragma once
// ParamBuffer: the trainable parameters of a run gathered into ONE flat value
// buffer and ONE flat gradient buffer, so the optimizer, gradient clipping and
// EMA are single fused loops over contiguous memory (docs/design/performance.md §5.5) and a step
// allocates nothing.
//
// Requires: the parameters' Vars are not re-assigned afterwards and their grads
//   are never clear_grad()-ed (zero_grad() here instead); check_bound() detects
//   a violation (InternalError) and AdamW::step calls it.
// Ensures: after construction each parameter's value and grad are views into
//   values() / grads() (values copied in), so the model's forward and backward
//   read and write the flat buffers directly. Parameters that do not require
//   grad are left out; a parameter listed twice (tied weights) is kept once,
//   under its first name. Parameters with weight decay come first:
//   [0, decay_numel()) decays, the rest does not.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/tensor.h"
#include "core/var.h"
#include "nn/module.h"

namespace caslayout::nn {

struct ParamSegment {
  std::string name;
  Var param;
  int64_t offset = 0;  // floats from the start of the flat buffers
  int64_t numel = 0;
  bool decay = true;
};

// Decides whether a parameter gets weight decay (name, shape) -> bool.
using DecayRule = std::function<bool(const std::string& name, const Shape& shape)>;
// Decay every parameter (torch.optim.AdamW over model.parameters(), as docs/design/cascade.md's recipe).
bool decay_all(const std::string& name, const Shape& shape);
// Decay matrices only: no decay on biases, norm gains and other 1-D parameters.
bool decay_matrices_only(const std::string& name, const Shape& shape);

class ParamBuffer {
 public:
  explicit ParamBuffer(const std::vector<NamedParam>& params, const DecayRule& decay = decay_all);
  ParamBuffer(const ParamBuffer&) = delete;
  ParamBuffer& operator=(const ParamBuffer&) = delete;

  Tensor& values() { return values_; }  // (numel)
  const Tensor& values() const { return values_; }
  Tensor& grads() { return grads_; }  // (numel)
  const Tensor& grads() const { return grads_; }
  int64_t numel() const { return values_.numel(); }
  int64_t decay_numel() const { return decay_numel_; }
  const std::vector<ParamSegment>& segments() const { return segments_; }
  // Segment named `name`, or nullptr.
  const ParamSegment* find(const std::string& name) const;

  void zero_grad();
  // L2 norm of all gradients (accumulated in double over fixed blocks, so it
  // does not depend on the thread count).
  double grad_norm() const;
  // Scales the gradients so their norm is at most max_norm (as
  // torch.nn.utils.clip_grad_norm_, factor max_norm / (norm + 1e-6)); returns
  // the norm before clipping. A non-finite norm is returned as is and the
  // gradients are left alone (the trainer's NaN guard decides).
  double clip_grad_norm(double max_norm);
  // InternalError unless every parameter's value and grad still view the buffers.
  void check_bound() const;

 private:
  Tensor values_, grads_;
  int64_t decay_numel_ = 0;
  std::vector<ParamSegment> segments_;
};

}  // namespace caslayout::nn
