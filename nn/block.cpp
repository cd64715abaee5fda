#include "nn/block.h"

#include "core/error.h"
#include "core/ops/dropout.h"
#include "core/ops/elementwise.h"

namespace caslayout::nn {

namespace {
BlockConfig resolved(BlockConfig c) {
  if (c.ctx_dim == 0) c.ctx_dim = c.dim;
  if (c.ffn_hidden == 0) c.ffn_hidden = 4 * c.dim;
  CL_CHECK(c.dim > 0 && c.num_cross >= 0 && c.ffn_hidden > 0 && (c.norm != NormKind::AdaLN || c.t_dim > 0),
           "TransformerBlock: bad config (dim ", c.dim, ", num_cross ", c.num_cross, ", t_dim ", c.t_dim, ")");
  CL_CHECK(c.self_fusion != QkvFusion::Kv && c.cross_fusion != QkvFusion::Qkv,
           "TransformerBlock: self-attention fuses QKV or nothing, cross-attention KV or nothing");
  CL_CHECK(c.dropout >= 0.f && c.dropout < 1.f, "TransformerBlock: dropout ", c.dropout);
  return c;
}
}  // namespace

TransformerBlock::TransformerBlock(const BlockConfig& config, Rng& rng) : cfg_(resolved(config)) {
  const bool ada = cfg_.norm == NormKind::AdaLN;
  auto make_norm = [&](std::unique_ptr<AdaLN>& a, std::unique_ptr<LayerNorm>& l, const char* name) {
    if (ada) {
      a = std::make_unique<AdaLN>(cfg_.dim, cfg_.t_dim, rng);
      register_module(name, *a);
    } else {
      l = std::make_unique<LayerNorm>(cfg_.dim);
      register_module(name, *l);
    }
  };
  make_norm(ada_self_, ln_self_, "norm_self");
  self_ = std::make_unique<MultiHeadAttention>(
      AttentionConfig{cfg_.dim, cfg_.heads, cfg_.dim, cfg_.qkv_bias, true, cfg_.self_fusion}, rng);
  register_module("self", *self_);
  for (int k = 0; k < cfg_.num_cross; ++k) {
    if (ada)
      ada_cross_.emplace(cfg_.dim, cfg_.t_dim, rng);
    else
      ln_cross_.emplace(cfg_.dim);
    if (cfg_.norm_context) ctx_norm_.emplace(cfg_.ctx_dim);
    cross_.emplace(AttentionConfig{cfg_.dim, cfg_.heads, cfg_.ctx_dim, cfg_.qkv_bias, true, cfg_.cross_fusion},
                   rng);
  }
  if (cfg_.num_cross > 0) {
    if (ada)
      register_module("norm_cross", ada_cross_);
    else
      register_module("norm_cross", ln_cross_);
    if (cfg_.norm_context) register_module("ctx_norm", ctx_norm_);
    register_module("cross", cross_);
  }
  make_norm(ada_ffn_, ln_ffn_, "norm_ffn");
  if (cfg_.ffn == FfnKind::Geglu) {
    geglu_ = std::make_unique<GegluFfn>(cfg_.dim, cfg_.ffn_hidden, rng);
    register_module("ffn", *geglu_);
  } else {
    gelu_ffn_ = std::make_unique<GeluFfn>(cfg_.dim, cfg_.ffn_hidden, rng);
    register_module("ffn", *gelu_ffn_);
  }
}

Var TransformerBlock::norm(int which, const Var& x, const Var& gelu_tau) const {
  const int k = cfg_.num_cross;
  if (cfg_.norm == NormKind::AdaLN) {
    const AdaLN& a = which == 0 ? *ada_self_ : which <= k ? ada_cross_[static_cast<size_t>(which - 1)] : *ada_ffn_;
    return a.forward_activated(x, gelu_tau);
  }
  const LayerNorm& l = which == 0 ? *ln_self_ : which <= k ? ln_cross_[static_cast<size_t>(which - 1)] : *ln_ffn_;
  return l.forward(x);
}

Var TransformerBlock::drop(const Var& x, Rng* rng) const {
  if (!training() || cfg_.dropout == 0.f) return x;
  CL_CHECK(rng, "TransformerBlock: dropout in training mode needs an Rng");
  return dropout(x, cfg_.dropout, true, *rng);
}

KvCache TransformerBlock::compute_kv(int k, const Var& tokens) const {
  CL_CHECK(k >= 0 && k < cfg_.num_cross, "TransformerBlock: no cross-attention ", k);
  const size_t i = static_cast<size_t>(k);
  return cross_[i].compute_kv(cfg_.norm_context ? ctx_norm_[i].forward(tokens) : tokens);
}

Var TransformerBlock::forward(const Var& x, const Var& tau, const Tensor& key_mask,
                              const std::vector<CrossContext>& contexts, Rng* rng) const {
  CL_CHECK(static_cast<int>(contexts.size()) == cfg_.num_cross, "TransformerBlock: ", contexts.size(),
           " contexts for ", cfg_.num_cross, " cross-attentions");
  Var gt;
  if (cfg_.norm == NormKind::AdaLN) {
    CL_CHECK(tau.defined(), "TransformerBlock: AdaLN needs tau");
    gt = gelu(tau);  // shared by every AdaLN of the block
  }
  Var h = add(x, drop(self_->forward_self(norm(0, x, gt), key_mask), rng));
  for (int k = 0; k < cfg_.num_cross; ++k) {
    const CrossContext& c = contexts[static_cast<size_t>(k)];
    const KvCache kv = c.kv ? *c.kv : compute_kv(k, c.tokens);
    h = add(h, drop(cross_[static_cast<size_t>(k)].forward(norm(k + 1, h, gt), kv, c.key_mask), rng));
  }
  const Var f = norm(cfg_.num_cross + 1, h, gt);
  return add(h, drop(geglu_ ? geglu_->forward(f) : gelu_ffn_->forward(f), rng));
}

std::string TransformerBlock::type_name() const {
  return std::string("TransformerBlock(") + std::to_string(cfg_.dim) + ", " + std::to_string(cfg_.heads) +
         " heads, " + std::to_string(cfg_.num_cross) + " cross, " +
         (cfg_.norm == NormKind::AdaLN ? "AdaLN" : "LayerNorm") + ", " +
         (cfg_.ffn == FfnKind::Geglu ? "GEGLU" : "GELU") + ")";
}

}  // namespace caslayout::nn
