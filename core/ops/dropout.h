#pragma once
// Inverted dropout: in training each element is kept with probability 1 − p and
// scaled by 1/(1 − p), so evaluation needs no rescaling. The Rng is explicit
// (STYLE B12: no hidden globals) so a seeded run draws the same masks.
#include "core/rng.h"
#include "core/var.h"

namespace caslayout {

// x: any -> same shape. Identity (the same Var, no draw) when !training or p == 0.
// Requires: 0 ≤ p < 1.
Var dropout(const Var& x, float p, bool training, Rng& rng);

}  // namespace caslayout
