#pragma once
// The stage denoiser shared by all four CasLayout stages (docs/design/cascade.md §1-4). What a
// stage reads, predicts and attends to comes from its StageSpec:
//   tokens  e_i = Linear([E_c(c) ; E_box(s, t, cos, sin) ; E_feat(feat)? ; E_rl(rl)?]) + PE(slot i)
//   blocks  x += SelfAttn(AdaLN x) ; x += CrossAttn(AdaLN x, ctx_k) for each context ; x += GEGLU(AdaLN x)
//   heads   LN -> Linear onto the noised fields (ε), and -> Linear(8) reconstructing the
//           architectural OBBs (L_rc)
// Contexts: floor-plan tokens (FloorPlanEncoder) and, for the box stage, the
// relation-latent tokens (an MLP of each node's latent), attended first.
//
// Requires: inputs hold (B, N, width) tensors for every field the spec encodes
//   (undefined = zeros), 1 <= N <= n_max. N < n_max means slots N..n_max-1 were
//   dropped: slot i keeps its positional code PE(i), so when the dropped slots are
//   key-masked padding (slot_mask 0) the outputs of slots 0..N-1 equal the full
//   forward's up to float rounding.
// Ensures: forward with a DenoiserContext from encode_context() equals forward
//   without it (the context K/V are just computed once, for sampling).
#include <array>
#include <memory>
#include <vector>

#include "core/rng.h"
#include "diffusion/denoiser_config.h"
#include "diffusion/floor_plan_encoder.h"
#include "diffusion/stage_spec.h"
#include "nn/ada_ln.h"
#include "nn/attention.h"
#include "nn/block.h"
#include "nn/feed_forward.h"
#include "nn/layer_norm.h"
#include "nn/linear.h"
#include "nn/mlp.h"
#include "nn/module.h"
#include "nn/positional.h"

namespace caslayout::diffusion {

struct DenoiserInput {
  std::array<Var, kNumFields> fields;  // (B, N, width) per Field; undefined = zeros
  Tensor slot_mask;   // (B, N): 1 = the slot takes part in self-attention (undefined: all)
  Tensor t;           // (B): the network's time value per sample
  Tensor floor_mask;  // (B, R, R) binary floor plan
  Var& field(Field f) { return fields[static_cast<size_t>(f)]; }
  const Var& field(Field f) const { return fields[static_cast<size_t>(f)]; }
};

struct DenoiserOutput {
  Var eps;       // (B, N, noised_width): the noised fields in Field order
  Var arch_obb;  // (B, N, 8): reconstructed (s3, t3, cos, sin) per slot (used on element slots)
};

// Context tokens of one forward and, if requested, their per-block K/V.
struct DenoiserContext {
  std::vector<Var> tokens;                  // per spec.cross entry: (B, M_k, d)
  std::vector<Tensor> masks;                // per entry: (B, M_k) key mask or undefined
  std::vector<std::vector<nn::KvCache>> kv; // [block][entry], empty when not cached
};

// The block of the stage networks: nn::TransformerBlock with AdaLN(τ) before every
// sub-layer, bias-free q/k/v, GEGLU, one cross-attention per context.
nn::BlockConfig stage_block_config(const DenoiserConfig& c, int num_contexts);

class StageDenoiser : public nn::Module {
 public:
  StageDenoiser(const StageSpec& spec, const DenoiserConfig& cfg, Rng& rng);

  // Context tokens (and their K/V per block if cache_kv) for the inputs' floor
  // plan and, for the box stage, relation latents.
  DenoiserContext encode_context(const DenoiserInput& in, bool cache_kv) const;
  // ctx: from encode_context (cached K/V are used when present) or nullptr.
  // dropout_rng: dropout in training mode when non-null.
  DenoiserOutput forward(const DenoiserInput& in, const DenoiserContext* ctx = nullptr,
                         Rng* dropout_rng = nullptr) const;

  const StageSpec& spec() const { return spec_; }
  const DenoiserConfig& config() const { return cfg_; }
  int noised_width() const { return noised_width_; }
  std::string type_name() const override;

 private:
  Var encode_tokens(const DenoiserInput& in) const;

  StageSpec spec_;
  DenoiserConfig cfg_;
  int noised_width_;
  // token encoders
  nn::Linear enc_category_;
  nn::Mlp enc_box_;
  std::unique_ptr<nn::Mlp> enc_feat_, enc_rel_;
  nn::Linear project_;
  Tensor slot_code_;  // (N, d) constant
  nn::TimestepEmbedding time_;
  // contexts
  FloorPlanEncoder floor_;
  std::unique_ptr<nn::Mlp> rel_context_;
  nn::ModuleList<nn::TransformerBlock> blocks_;
  nn::LayerNorm norm_out_;
  nn::Linear head_eps_, head_arch_;
};

}  // namespace caslayout::diffusion
