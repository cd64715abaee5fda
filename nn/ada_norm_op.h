#pragma once
// AdaLN, fused (docs/design/cascade.md §3, IS form): y = LN_noaffine(x) ⊙ (1 + γ) + β with
// [γ ; β] given per batch element and broadcast over its N slots. One pass
// forward (normalise and modulate), one pass backward; per-row mean and 1/std
// are kept, the normalised x is not. This is the hottest non-GEMM op of the
// denoiser (one per sub-layer), hence fused rather than composed of five ops.
#include "core/var.h"

namespace caslayout::nn {

// x: (B, ..., C), scale_shift: (B, 2C) holding [γ ; β] -> same shape as x.
// Requires: C > 0, eps > 0.
Var ada_layer_norm(const Var& x, const Var& scale_shift, float eps = 1e-5f);

}  // namespace caslayout::nn
