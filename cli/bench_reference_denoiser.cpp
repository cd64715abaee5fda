#include "cli/bench_reference_denoiser.h"

#include "core/ops/elementwise.h"
#include "core/parallel.h"
#include "core/ops/shape_ops.h"
#include "nn/positional.h"

namespace caslayout::cli {

nn::BlockConfig reference_block_config(const RefDenoiserConfig& c) {
  nn::BlockConfig b;
  b.dim = c.d;
  b.heads = c.heads;
  b.num_cross = 1;
  b.ctx_dim = c.d;
  b.ffn_hidden = c.ffn_mult * c.d;
  b.norm = nn::NormKind::LayerNorm;
  b.ffn = nn::FfnKind::Gelu;
  b.qkv_bias = true;
  b.self_fusion = nn::QkvFusion::Qkv;
  b.cross_fusion = nn::QkvFusion::Kv;
  b.norm_context = true;
  return b;
}

RefDenoiser::RefDenoiser(const RefDenoiserConfig& c, Rng& rng)
    : cfg_(c), inp_(c.feat, c.d, rng), temb1_(c.d, c.d, rng), temb2_(c.d, c.d, rng), ln_f_(c.d),
      outp_(c.d, c.feat, rng) {
  register_module("inp", inp_);
  register_module("temb1", temb1_);
  register_module("temb2", temb2_);
  for (int64_t i = 0; i < c.blocks; ++i) blocks_.emplace(reference_block_config(c), rng);
  register_module("blocks", blocks_);
  register_module("ln_f", ln_f_);
  register_module("outp", outp_);
}

std::vector<nn::KvCache> RefDenoiser::context_kv(const Var& ctx, int64_t n) const {
  SerialRegion serial(ctx.size(0) * n <= cfg_.serial_tokens);
  std::vector<nn::KvCache> kvs;
  for (size_t i = 0; i < blocks_.size(); ++i) kvs.push_back(blocks_[i].compute_kv(0, ctx));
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
  for (size_t i = 0; i < blocks_.size(); ++i)
    h = blocks_[i].forward(h, Var(), Tensor(), {nn::CrossContext{ctx, Tensor(), kvs ? &(*kvs)[i] : nullptr}});
  return outp_.forward(ln_f_.forward(h));
}

}  // namespace caslayout::cli
