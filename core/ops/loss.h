#pragma once
// Training losses, each returning a one-element Var (shape [1]). Masks are float
// 0/1 tensors; normalisers are given by the caller so the loss definition stays
// visible at the call site (e.g. the diffusion loss divides the per-slot sum of
// squared errors by the number of valid slots, not by the element count).
#include <cstdint>

#include "core/index_tensor.h"
#include "core/tensor.h"
#include "core/var.h"

namespace caslayout {

// pred, target: (..., C) same shape. mask: undefined (all ones), pred's shape
// (per element), pred's shape without the last dim or with last dim 1 (per row).
// -> [1]: Σ mask·(pred − target)² / normaliser.  Requires: normaliser > 0.
// Gradients flow to both pred and target (detach target if it is data).
Var masked_mse(const Var& pred, const Var& target, const Tensor& mask, float normaliser);

struct CrossEntropyOptions {
  int32_t ignore_index = -100;  // rows with this target contribute nothing
  Tensor class_weights;         // (K) or undefined (all 1)
  Tensor row_mask;              // (R) 0/1 or undefined; 0 acts like ignore_index
};

// logits: (R, K) (or (..., K), flattened to rows), targets: R ints in [0, K) or
// ignore_index.
// -> [1]: −Σ_r w_r·log softmax(logits_r)[t_r] / Σ_r w_r over kept rows, with
// w_r = class_weights[t_r] (or 1). No kept row (or Σ w_r = 0) gives 0 and zero grads.
// Softmax and the loss are fused; the backward is (p − onehot)·w_r / Σw.
Var cross_entropy(const Var& logits, const IndexTensor& targets,
                  const CrossEntropyOptions& opt = CrossEntropyOptions());

// KL( N(mu, exp(logvar)) || N(0, I) ) summed over masked elements.
// mu, logvar: (..., C) same shape; mask as in masked_mse.
// -> [1]: Σ mask·½(mu² + exp(logvar) − 1 − logvar) / normaliser.  Requires: normaliser > 0.
Var kl_normal(const Var& mu, const Var& logvar, const Tensor& mask, float normaliser);

}  // namespace caslayout
