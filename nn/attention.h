#pragma once
// MultiHeadAttention: the one attention module for self-, cross- and in-out
// attention (STYLE B12). Queries come from x, keys and values from a separate
// source (the context; x itself for self-attention). Projections are plain
// linears, the core's fused attention kernel does the heads, masking and
// softmax, and the output projection mixes the heads.
//   docs/design/cascade.md §3: q/k/v bias-free, output projection with bias (the defaults).
//   PyTorch reference (docs/design/performance.md §3): fused QKV for self, fused KV for cross, with
//   bias — QkvFusion::Qkv / ::Kv and qkv_bias = true.
// Parameters: fusion None: wq, wk, wv, wo; Kv: wq, wkv, wo; Qkv: wqkv, wo (each
// a Linear, so "wq.weight" etc.).
//
// Constant contexts (floor plan, relation latents) are projected once per
// sampling run: kv = compute_kv(context), then forward(x, kv, ...) at every step
// (docs/design/performance.md §5.4); the result equals forward(x, context, ...).
#include <cstdint>
#include <memory>
#include <string>

#include "core/rng.h"
#include "core/tensor.h"
#include "nn/linear.h"
#include "nn/module.h"

namespace caslayout::nn {

enum class QkvFusion { None, Kv, Qkv };

struct AttentionConfig {
  int64_t dim = 0;         // C: query / output width
  int heads = 1;           // H, must divide C
  int64_t kv_dim = 0;      // width of the key/value source; 0 means C
  bool qkv_bias = false;   // bias on the q/k/v projections
  bool out_bias = true;    // bias on the output projection
  QkvFusion fusion = QkvFusion::None;  // Qkv requires kv_dim == C and self-attention
};

// Projected keys and values of one context: k, v: (B, M, C).
struct KvCache {
  Var k, v;
};

class MultiHeadAttention : public Module {
 public:
  MultiHeadAttention(const AttentionConfig& cfg, Rng& rng);

  // x: (B, N, C), context: (B, M, kv_dim), key_mask: undefined or (B, M) with
  // 1 = valid key, attn_mask: undefined, (N, M) or (B, N, M) with 1 = may attend.
  // -> (B, N, C). A query with no valid key gets the output projection's bias
  // only (its attention output is 0, never NaN).
  Var forward(const Var& x, const Var& context, const Tensor& key_mask = Tensor(),
              const Tensor& attn_mask = Tensor()) const;
  // Self-attention: context = x (the only form QkvFusion::Qkv supports).
  Var forward_self(const Var& x, const Tensor& key_mask = Tensor(), const Tensor& attn_mask = Tensor()) const;
  // context: (B, M, kv_dim) -> its projected keys and values (not for Qkv fusion).
  KvCache compute_kv(const Var& context) const;
  // As forward(x, context, ...) with the context's K/V precomputed.
  Var forward(const Var& x, const KvCache& kv, const Tensor& key_mask = Tensor(),
              const Tensor& attn_mask = Tensor()) const;

  const AttentionConfig& config() const { return cfg_; }
  std::string type_name() const override;

 private:
  Var attend(const Var& q, const Var& k, const Var& v, const Tensor& key_mask, const Tensor& attn_mask) const;

  AttentionConfig cfg_;
  // Only the projections of the configured fusion are constructed and registered.
  std::unique_ptr<Linear> wq_, wk_, wv_, wkv_, wqkv_, wo_;
};

}  // namespace caslayout::nn
