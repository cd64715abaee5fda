#pragma once
// Fused multi-head scaled-dot-product attention: the one attention kernel used
// for self-, cross- and in-out attention (STYLE B12: no copied attention math).
// Heads are packed along the channel dim (head h owns channels [h·D, (h+1)·D)),
// so the projections in nn/ stay plain linears and no head permute is needed.
//
// Per (b, h): S = Q·Kᵀ / sqrt(D); masked logits are excluded; P = softmax(S) over
// keys; O = P·V. A query row whose keys are all masked outputs 0 (its gradient is
// 0), never NaN: the relation VAE and padded slots rely on that.
// The forward keeps P (B, H, Nq, Nk) for the backward; it is allocated once per
// call. Work is split over (b, h) with parallel_for.
#include "core/tensor.h"
#include "core/var.h"

namespace caslayout {

// q: (B, Nq, H·D), k: (B, Nk, H·D), v: (B, Nk, H·Dv)
// key_mask:  undefined or (B, Nk), 1 = valid key, 0 = padding
// attn_mask: undefined, (Nq, Nk) or (B, Nq, Nk), 1 = query may attend to key
// -> (B, Nq, H·Dv)
// Requires: heads divides the channel dims of q/k and v; q and k channels equal;
//   masks hold only 0 and 1 (they are used as multipliers).
Var attention(const Var& q, const Var& k, const Var& v, int heads, const Tensor& key_mask = Tensor(),
              const Tensor& attn_mask = Tensor());

// The same on fused projections, without splitting them into copies (the
// gradients land side by side in the fused tensor's gradient):
// qkv: (B, N, 3·C) = [q | k | v] along channels -> self-attention (B, N, C).
Var attention_qkv(const Var& qkv, int heads, const Tensor& key_mask = Tensor(), const Tensor& attn_mask = Tensor());
// q: (B, Nq, C), kv: (B, Nk, 2·C) = [k | v] along channels -> (B, Nq, C).
Var attention_kv(const Var& q, const Var& kv, int heads, const Tensor& key_mask = Tensor(),
                 const Tensor& attn_mask = Tensor());

// Where the per-(b, h) products run: Eigen (default when Eigen itself is built
// for AVX2 or wider) or the GEMM kernels of core/ops/gemm_kernels.h (default in
// a build without -march=native, whose Eigen is SSE2-only, when the CPU has a
// kernel level). Results agree to float rounding. Tests switch it; not to be
// called while another thread runs attention.
void set_attention_uses_kernels(bool on);
bool attention_uses_kernels();

}  // namespace caslayout
