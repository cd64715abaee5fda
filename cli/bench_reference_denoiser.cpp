#include "cli/bench_reference_denoiser.h"

#include "core/ops/elementwise.h"
#include "core/parallel.h"
#include "core/ops/shape_ops.h"
#include "nn/positional.h"

namespace caslayout::cli {

namespace {
nn::AttentionConfig self_cfg(const RefDenoiserConfig& c) {
  nn::AttentionConfig a;
  a.dim = c.d;
  a.heads = c.heads;
  a.qkv_bias = true;
  a.out_bias = true;
  a.fusion = nn::QkvFusion::Qkv;
  return a;
}
nn::AttentionConfig cross_cfg(const RefDenoiserConfig& c) {
  nn::AttentionConfig a = self_cfg(c);
  a.kv_dim = c.d;
  a.fusion = nn::QkvFusion::Kv;
  return a;
}
}  // namespace

RefBlock::RefBlock(const RefDenoiserConfig& c, Rng& rng)
    : ln1_(c.d), ln2_(c.d), ln_ctx_(c.d), ln3_(c.d), sa_(self_cfg(c), rng), ca_(cross_cfg(c), rng),
      ffn_(c.d, c.ffn_mult * c.d, rng) {
  register_module("ln1", ln1_);
  register_module("sa", sa_);
  register_module("ln2", ln2_);
  register_module("ln_ctx", ln_ctx_);
  register_module("ca", ca_);
  register_module("ln3", ln3_);
  register_module("ffn", ffn_);
}

nn::KvCache RefBlock::context_kv(const Var& ctx) const { return ca_.compute_kv(ln_ctx_.forward(ctx)); }

Var RefBlock::forward(const Var& x, const Var& ctx, const nn::KvCache* kv) const {
  Var h = add(x, sa_.forward_self(ln1_.forward(x)));
  Var c = kv ? ca_.forward(ln2_.forward(h), *kv) : ca_.forward(ln2_.forward(h), ln_ctx_.forward(ctx));
  h = add(h, c);
  return add(h, ffn_.forward(ln3_.forward(h)));
}

RefDenoiser::RefDenoiser(const RefDenoiserConfig& c, Rng& rng)
    : cfg_(c), inp_(c.feat, c.d, rng), temb1_(c.d, c.d, rng), temb2_(c.d, c.d, rng), ln_f_(c.d),
      outp_(c.d, c.feat, rng) {
  register_module("inp", inp_);
  register_module("temb1", temb1_);
  register_module("temb2", temb2_);
  for (int64_t i = 0; i < c.blocks; ++i) blocks_.emplace(c, rng);
  register_module("blocks", blocks_);
  register_module("ln_f", ln_f_);
  register_module("outp", outp_);
}

std::vector<nn::KvCache> RefDenoiser::context_kv(const Var& ctx) const {
  std::vector<nn::KvCache> kvs;
  for (size_t i = 0; i < blocks_.size(); ++i) kvs.push_back(blocks_[i].context_kv(ctx));
  return kvs;
}

Var RefDenoiser::forward(const Var& x, const Tensor& t, const Var& ctx,
                         const std::vector<nn::KvCache>* kvs) const {
  const int64_t B = x.size(0), N = x.size(1);
  SerialRegion serial(B * N <= cfg_.serial_tokens);
  Tensor t1000(t.shape());
  for (int64_t i = 0; i < t.numel(); ++i) t1000[i] = 1000.f * t[i];
  Var te = temb2_.forward(silu(temb1_.forward(Var(nn::timestep_embedding(t1000, cfg_.d)))));  // (B, d)
  Var h = add(inp_.forward(x), reshape(te, {B, 1, cfg_.d}));  // broadcast over the N tokens
  for (size_t i = 0; i < blocks_.size(); ++i) h = blocks_[i].forward(h, ctx, kvs ? &(*kvs)[i] : nullptr);
  return outp_.forward(ln_f_.forward(h));
}

}  // namespace caslayout::cli
