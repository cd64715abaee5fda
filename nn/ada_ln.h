#pragma once
// AdaLN module (docs/design/cascade.md §3, InstructScene form, no gate, no zero-init):
//   AdaLN(x, τ) = LN_noaffine(x) ⊙ (1 + γ(τ)) + β(τ),  [γ ; β] = proj(GELU(τ))
// with proj: Linear(t_dim -> 2C). τ is one timestep embedding per batch element,
// broadcast over its N slots by the fused ada_layer_norm op.
#include <cstdint>

#include "core/rng.h"
#include "nn/linear.h"
#include "nn/module.h"

namespace caslayout::nn {

class AdaLN : public Module {
 public:
  AdaLN(int64_t dim, int64_t t_dim, Rng& rng, float eps = 1e-5f);
  // x: (B, ..., C), tau: (B, t_dim) -> same shape as x
  Var forward(const Var& x, const Var& tau) const;
  // As forward, with GELU(τ) already computed (several AdaLNs share one τ).
  Var forward_activated(const Var& x, const Var& gelu_tau) const;
  std::string type_name() const override;

 private:
  int64_t dim_;
  float eps_;
  Linear proj_;
};

}  // namespace caslayout::nn
