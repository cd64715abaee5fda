#pragma once
// Layer normalisation over the last dim, fused with its optional affine
// (y = x̂·gamma + beta in one pass). Forward saves per-row mean and 1/std for the
// backward, never the normalised output.
#include "core/var.h"

namespace caslayout {

// x: (..., C), gamma: (C) or undefined, beta: (C) or undefined -> same shape as x.
// Undefined gamma means scale 1, undefined beta means shift 0 (no affine when
// both are undefined). Requires: C > 0.
Var layer_norm(const Var& x, const Var& gamma = Var(), const Var& beta = Var(), float eps = 1e-5f);

}  // namespace caslayout
