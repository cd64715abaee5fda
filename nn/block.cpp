#include "nn/block.h"

#include <string>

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

// The norms and FFNs are the nn layers themselves (so their parameters sit right
// under the block's child name, e.g. "norm_self.proj.weight"), seen through the
// sub-layer interfaces.
class AdaNorm final : public AdaLN, public SubLayerNorm {
 public:
  AdaNorm(int64_t dim, int64_t t_dim, Rng& rng) : AdaLN(dim, t_dim, rng) {}
  Var apply(const Var& x, const Var& gelu_tau) const override { return forward_activated(x, gelu_tau); }
  Module& module() override { return *this; }
};

class PlainNorm final : public LayerNorm, public SubLayerNorm {
 public:
  explicit PlainNorm(int64_t dim) : LayerNorm(dim) {}
  Var apply(const Var& x, const Var&) const override { return forward(x); }
  Module& module() override { return *this; }
};

template <typename Ffn>
class BlockFfn final : public Ffn, public SubLayerFfn {
 public:
  BlockFfn(int64_t dim, int64_t hidden, Rng& rng) : Ffn(dim, hidden, rng) {}
  Var apply(const Var& x) const override { return Ffn::forward(x); }
  Module& module() override { return *this; }
};

std::unique_ptr<SubLayerNorm> make_norm(const BlockConfig& c, Rng& rng) {
  if (c.norm == NormKind::AdaLN) return std::make_unique<AdaNorm>(c.dim, c.t_dim, rng);
  return std::make_unique<PlainNorm>(c.dim);
}

std::unique_ptr<SubLayerFfn> make_ffn(const BlockConfig& c, Rng& rng) {
  if (c.ffn == FfnKind::Geglu) return std::make_unique<BlockFfn<GegluFfn>>(c.dim, c.ffn_hidden, rng);
  return std::make_unique<BlockFfn<GeluFfn>>(c.dim, c.ffn_hidden, rng);
}

// Names modules another module owns "0", "1", ... (the block's cross-attention norms).
class IndexedNames final : public Module {
 public:
  void add(Module& m) { register_module(std::to_string(n_++), m); }
  std::string type_name() const override { return "ModuleList[" + std::to_string(n_) + "]"; }

 private:
  int n_ = 0;
};

}  // namespace

TransformerBlock::TransformerBlock(const BlockConfig& config, Rng& rng) : cfg_(resolved(config)) {
  norm_self_ = make_norm(cfg_, rng);
  self_ = std::make_unique<MultiHeadAttention>(
      AttentionConfig{cfg_.dim, cfg_.heads, cfg_.dim, cfg_.qkv_bias, true, cfg_.self_fusion}, rng);
  norm_ffn_ = make_norm(cfg_, rng);
  ffn_ = make_ffn(cfg_, rng);
  auto names = std::make_unique<IndexedNames>();
  for (int k = 0; k < cfg_.num_cross; ++k) {
    norm_cross_.push_back(make_norm(cfg_, rng));
    names->add(norm_cross_.back()->module());
    if (cfg_.norm_context) ctx_norm_.emplace(cfg_.ctx_dim);
    cross_.emplace(AttentionConfig{cfg_.dim, cfg_.heads, cfg_.ctx_dim, cfg_.qkv_bias, true, cfg_.cross_fusion},
                   rng);
  }
  norm_cross_names_ = std::move(names);
  register_module("norm_self", norm_self_->module());
  register_module("self", *self_);
  if (cfg_.num_cross > 0) {
    register_module("norm_cross", *norm_cross_names_);
    if (cfg_.norm_context) register_module("ctx_norm", ctx_norm_);
    register_module("cross", cross_);
  }
  register_module("norm_ffn", norm_ffn_->module());
  register_module("ffn", ffn_->module());
}

Var TransformerBlock::drop(const Var& x, Rng* rng) const {
  if (!rng || !training() || cfg_.dropout == 0.f) return x;
  return dropout(x, cfg_.dropout, true, *rng);
}

KvCache TransformerBlock::compute_kv(int k, const Var& tokens) const {
  CL_CHECK(k >= 0 && k < cfg_.num_cross, "TransformerBlock: no cross-attention ", k);
  const size_t i = static_cast<size_t>(k);
  return cross_[i].compute_kv(cfg_.norm_context ? ctx_norm_[i].forward(tokens) : tokens);
}

Var TransformerBlock::forward(const Var& x, const Var& tau, const Tensor& key_mask,
                              const std::vector<CrossContext>& contexts, Rng* rng) const {
  Var gt;
  if (cfg_.norm == NormKind::AdaLN) {
    CL_CHECK(tau.defined(), "TransformerBlock: AdaLN needs tau");
    gt = gelu(tau);
  }
  return forward_activated(x, gt, key_mask, contexts, rng);
}

Var TransformerBlock::forward_activated(const Var& x, const Var& gelu_tau, const Tensor& key_mask,
                                        const std::vector<CrossContext>& contexts, Rng* rng) const {
  CL_CHECK(static_cast<int>(contexts.size()) == cfg_.num_cross, "TransformerBlock: ", contexts.size(),
           " contexts for ", cfg_.num_cross, " cross-attentions");
  CL_CHECK(cfg_.norm != NormKind::AdaLN || gelu_tau.defined(), "TransformerBlock: AdaLN needs tau");
  Var h = add(x, drop(self_->forward_self(norm_self_->apply(x, gelu_tau), key_mask), rng));
  for (int k = 0; k < cfg_.num_cross; ++k) {
    const size_t i = static_cast<size_t>(k);
    const CrossContext& c = contexts[i];
    const Var q = norm_cross_[i]->apply(h, gelu_tau);
    // Uncached, the context goes to the attention as is (a fused KV projection then
    // runs as one kernel, no split copies).
    const Var a = c.kv ? cross_[i].forward(q, *c.kv, c.key_mask)
                       : cross_[i].forward(q, cfg_.norm_context ? ctx_norm_[i].forward(c.tokens) : c.tokens, c.key_mask);
    h = add(h, drop(a, rng));
  }
  return add(h, drop(ffn_->apply(norm_ffn_->apply(h, gelu_tau)), rng));
}

std::string TransformerBlock::type_name() const {
  return std::string("TransformerBlock(") + std::to_string(cfg_.dim) + ", " + std::to_string(cfg_.heads) +
         " heads, " + std::to_string(cfg_.num_cross) + " cross, " +
         (cfg_.norm == NormKind::AdaLN ? "AdaLN" : "LayerNorm") + ", " +
         (cfg_.ffn == FfnKind::Geglu ? "GEGLU" : "GELU") + ")";
}

}  // namespace caslayout::nn
