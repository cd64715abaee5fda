#pragma once
// TransformerBlock: self-attention over the N slots, K cross-attentions to
// context token sets, and a feed-forward network, each a pre-norm residual
// sub-layer (STYLE B1 nn/block.h). The one block of the project's networks:
//   stage denoiser (diffusion/denoiser.h, docs/design/cascade.md §3): AdaLN(τ)
//     before every sub-layer, GEGLU FFN (hidden 4C), q/k/v bias-free; K = 1
//     (S1–S3) or 2 (S4: relation latents, then floor plan);
//   relation VAE decoder (relation/vae_model.h): LayerNorm, fused QKV, GEGLU, K = 0;
//   PyTorch reference form (docs/design/performance.md §3, `caslayout bench denoiser`,
//     cli/bench_reference_denoiser.h): LayerNorm, fused QKV / KV with bias, GELU FFN,
//     LayerNorm on the context.
//   x = x + drop(SelfAttn(norm(x), key_mask))
//   x = x + drop(CrossAttn_k(norm(x), ctx_k, ctx_mask_k))   for k = 0..K-1
//   x = x + drop(FFN(norm(x)))
// Children: "norm_self", "self", "norm_cross.k", ["ctx_norm.k"], "cross.k",
// "norm_ffn", "ffn" — so paths read "blocks.2.cross.0.wq.weight".
// Parameters are drawn in the order norm_self, self, norm_ffn, ffn, then per
// context norm_cross.k, ctx_norm.k, cross.k (the stage denoiser's order since its
// first checkpoints, so the same seed gives the same initial weights).
#include <cstdint>
#include <memory>
#include <vector>

#include "core/rng.h"
#include "core/tensor.h"
#include "nn/ada_ln.h"
#include "nn/attention.h"
#include "nn/feed_forward.h"
#include "nn/layer_norm.h"
#include "nn/module.h"

namespace caslayout::nn {

enum class NormKind { AdaLN, LayerNorm };
enum class FfnKind { Geglu, Gelu };

struct BlockConfig {
  int64_t dim = 0;         // C
  int heads = 1;
  int num_cross = 1;       // K
  int64_t ctx_dim = 0;     // width of every context; 0 means C
  int64_t t_dim = 128;     // width of τ (AdaLN only)
  int64_t ffn_hidden = 0;  // 0 means 4C
  NormKind norm = NormKind::AdaLN;
  FfnKind ffn = FfnKind::Geglu;
  bool qkv_bias = false;
  QkvFusion self_fusion = QkvFusion::None;   // None or Qkv
  QkvFusion cross_fusion = QkvFusion::None;  // None or Kv
  bool norm_context = false;  // LayerNorm on each context before its K/V projection
  float dropout = 0.f;        // on each sub-layer output, training only
};

// One cross-attention context: its tokens (B, M, ctx_dim) and key mask (B, M)
// or undefined; or, when kv is set, the K/V that compute_kv() made from them.
struct CrossContext {
  Var tokens;
  Tensor key_mask;
  const KvCache* kv = nullptr;
};

// The norm in front of a sub-layer, whichever BlockConfig::norm chose.
class SubLayerNorm {
 public:
  virtual ~SubLayerNorm() = default;
  // gelu_tau: GELU(τ), (B, t_dim); read by AdaLN only.
  virtual Var apply(const Var& x, const Var& gelu_tau) const = 0;
  virtual Module& module() = 0;
};

// The feed-forward sub-layer, whichever BlockConfig::ffn chose.
class SubLayerFfn {
 public:
  virtual ~SubLayerFfn() = default;
  virtual Var apply(const Var& x) const = 0;
  virtual Module& module() = 0;
};

class TransformerBlock : public Module {
 public:
  TransformerBlock(const BlockConfig& cfg, Rng& rng);
  // x: (B, N, C); tau: (B, t_dim) for AdaLN, ignored (may be undefined) for
  // LayerNorm; key_mask: (B, N) or undefined; contexts: exactly K entries.
  // rng: dropout in training mode when non-null (null: no dropout, as for evaluation).
  Var forward(const Var& x, const Var& tau, const Tensor& key_mask, const std::vector<CrossContext>& contexts,
              Rng* rng = nullptr) const;
  // As forward, with GELU(τ) already computed (a network whose blocks share one τ).
  Var forward_activated(const Var& x, const Var& gelu_tau, const Tensor& key_mask,
                        const std::vector<CrossContext>& contexts, Rng* rng = nullptr) const;
  // The K/V of context k (constant over a sampling run), context norm included.
  KvCache compute_kv(int k, const Var& tokens) const;
  const BlockConfig& config() const { return cfg_; }
  std::string type_name() const override;

 private:
  Var drop(const Var& x, Rng* rng) const;

  BlockConfig cfg_;
  std::unique_ptr<SubLayerNorm> norm_self_, norm_ffn_;
  std::vector<std::unique_ptr<SubLayerNorm>> norm_cross_;
  std::unique_ptr<Module> norm_cross_names_;  // registers norm_cross_ as "norm_cross.k"
  ModuleList<LayerNorm> ctx_norm_;
  std::unique_ptr<MultiHeadAttention> self_;
  ModuleList<MultiHeadAttention> cross_;
  std::unique_ptr<SubLayerFfn> ffn_;
};

}  // namespace caslayout::nn
