#pragma once
// Softmax and log-softmax over the last dim, with an optional 0/1 mask.
// Masked entries (mask == 0) are excluded from the normalisation: their
// probability is exactly 0 and they receive no gradient. A row whose entries are
// all masked has no distribution; it yields all zeros (never NaN) and a zero
// gradient, which is what padded slots need.
#include "core/tensor.h"
#include "core/var.h"

namespace caslayout {

// x: (..., K), mask: undefined or x's shape (1 = keep, 0 = masked) -> (..., K)
// Ensures: every row with a kept entry sums to 1; masked entries are 0.
Var softmax(const Var& x, const Tensor& mask = Tensor());

// x: (..., K), mask as above -> (..., K) holding log p for kept entries.
// Masked entries (and all-masked rows) output 0 rather than -inf so that sums
// over the output stay finite; callers weight them out (e.g. cross_entropy).
Var log_softmax(const Var& x, const Tensor& mask = Tensor());

}  // namespace caslayout
