#pragma once
// GEGLU gate, fused: the FFN's doubled projection h = [a ; g] becomes a ⊙ GELU(g)
// in one pass (docs/design/cascade.md §3: W2((W1a x) ⊙ GELU(W1b x))), without splitting h into
// two copies. GELU is the exact erf form; erf is evaluated with Eigen's
// vectorised kernel (~0.2 ns per element here, against ~17 ns for std::erf).
#include "core/var.h"

namespace caslayout::nn {

// h: (..., 2H) -> (..., H): out = h[..., :H] ⊙ GELU(h[..., H:])
Var geglu(const Var& h);

}  // namespace caslayout::nn
