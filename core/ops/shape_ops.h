#pragma once
// Ops that move, select or combine elements without arithmetic. Tensors have no
// strided views, so every op here that reorders data produces a new contiguous
// tensor (reshape alone shares storage). Dims may be negative (counted from the
// back). Index arguments are IndexTensors and are range-checked (InternalError).
#include <cstdint>
#include <vector>

#include "core/index_tensor.h"
#include "core/tensor.h"
#include "core/var.h"

namespace caslayout {

// x: any -> `shape` with the same numel; the result shares x's storage.
Var reshape(const Var& x, const Shape& shape);
// x: (d0..dn-1), perm a permutation of 0..n-1 (n ≤ 4) -> (d_perm[0] .. d_perm[n-1]), a copy.
Var permute(const Var& x, const std::vector<int>& perm);
// Swaps dims d0 and d1 (a permute).
Var transpose(const Var& x, int d0, int d1);

// xs: all the same shape except along dim -> sizes along dim added up.
Var concat(const std::vector<Var>& xs, int dim);
// x: (.., S, ..) with Σ sizes = S -> one piece per size, in order.
std::vector<Var> split(const Var& x, const std::vector<int64_t>& sizes, int dim);
// x: (.., S, ..) -> (.., end − begin, ..), 0 ≤ begin ≤ end ≤ S.
Var slice(const Var& x, int dim, int64_t begin, int64_t end);

// torch.gather: index has x's ndim and index.size(d) ≤ x.size(d) for d ≠ dim;
// out[i..] = x[i.. with i_dim replaced by index[i..]] -> index's shape.
Var gather(const Var& x, int dim, const IndexTensor& index);
// indices: (L) -> x with size L along dim: out[.., j, ..] = x[.., indices[j], ..].
Var index_select(const Var& x, int dim, const IndexTensor& indices);
// torch.scatter_add (out of place): out = base; out[i.. with i_dim = index[i..]] += src[i..].
// index and src share one shape, with index.size(d) ≤ base.size(d) for d ≠ dim.
Var scatter_add(const Var& base, int dim, const IndexTensor& index, const Var& src);

// mask broadcastable to x (right-aligned, dims equal or 1) -> x with `value`
// where mask != 0. No gradient reaches filled entries.
Var masked_fill(const Var& x, const Tensor& mask, float value);
// cond, a, b broadcastable to one shape -> that shape: a where cond != 0, else b.
// The backward sums each operand's gradient back to its own shape.
Var where(const Tensor& cond, const Var& a, const Var& b);

}  // namespace caslayout
