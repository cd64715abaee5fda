#pragma once
// Elementwise ops. Binary ops follow right-aligned broadcasting: each dim of a
// and b must be equal or 1 (a missing leading dim counts as 1); the result has
// the larger size per dim, and the backward sums the gradient back to each
// operand's shape (sum_to). Nothing else is broadcast or reshaped silently.
#include "core/var.h"

namespace caslayout {

Var add(const Var& a, const Var& b);
Var sub(const Var& a, const Var& b);
Var mul(const Var& a, const Var& b);
Var div(const Var& a, const Var& b);

Var scale(const Var& x, float s);        // s·x
Var add_scalar(const Var& x, float s);   // x + s
Var neg(const Var& x);
Var square(const Var& x);

Var exp(const Var& x);
Var log(const Var& x);    // requires x > 0
Var sqrt(const Var& x);   // requires x > 0
Var tanh(const Var& x);
Var sigmoid(const Var& x);
Var relu(const Var& x);
Var gelu(const Var& x);   // exact (erf) form, as torch.nn.GELU()
Var silu(const Var& x);

// x broadcast to `shape` (rules above) and its adjoint: sum over broadcast dims.
Var broadcast_to(const Var& x, const Shape& shape);
Var sum_to(const Var& x, const Shape& shape);

// Shape of broadcasting a with b, or an InternalError naming both shapes.
Shape broadcast_shape(const Shape& a, const Shape& b, const char* op);

}  // namespace caslayout
