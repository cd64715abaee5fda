#pragma once
// The PyTorch reference denoiser (ref_denoiser.py, the speed anchor of docs/design/performance.md §3;
// the script itself is not in this repo), rebuilt
// from caslayout's own layers with the same shapes and FLOPs, for
// `caslayout bench denoiser` (a side-by-side speed anchor, not a CasLayout stage):
//   x_t (B, N, F) -> Linear(F, d) + temb(t) -> blocks × [x += SelfAttn(LN x) (fused QKV);
//   x += CrossAttn(LN x, LN ctx) (fused KV); x += FFN(LN x) (GELU, ffn·d)] -> LN -> Linear(d, F)
//   temb(t) = Linear(d, d) -> SiLU -> Linear(d, d) over sinusoid_d(1000 t), added to every token.
#include <memory>
#include <vector>

#include "core/rng.h"
#include "nn/attention.h"
#include "nn/block.h"
#include "nn/layer_norm.h"
#include "nn/linear.h"
#include "nn/module.h"

namespace caslayout::cli {

struct RefDenoiserConfig {
  int64_t feat = 32, d = 256, blocks = 5, ffn_mult = 4;
  int heads = 8;
  // A forward over at most this many scene tokens (B·N) runs on one thread
  // (SerialRegion): below it one fork/join per op costs more than it saves.
  int64_t serial_tokens = 0;
};

// The reference's block is nn::TransformerBlock in its reference form: LayerNorm,
// fused QKV / KV with bias, LayerNorm on the context, GELU FFN of ffn_mult·d.
nn::BlockConfig reference_block_config(const RefDenoiserConfig& c);

class RefDenoiser : public nn::Module {
 public:
  RefDenoiser(const RefDenoiserConfig& c, Rng& rng);
  // n: the scene tokens of the forwards that will read the cache; the projections run on one
  // thread when those forwards do (forward's SerialRegion), so that no OpenMP worker is left
  // spinning on the second core while the batch-1 helper thread wants it.
  std::vector<nn::KvCache> context_kv(const Var& ctx, int64_t n) const;
  // x: (B, N, F), t: (B) in [0, 1], ctx: (B, M, d) -> (B, N, F)
  Var forward(const Var& x, const Tensor& t, const Var& ctx, const std::vector<nn::KvCache>* kvs = nullptr) const;
  std::string type_name() const override { return "RefDenoiser"; }
  // Changes the one-thread threshold after construction (the bench's calibration).
  void set_serial_tokens(int64_t n) { cfg_.serial_tokens = n; }

 private:
  RefDenoiserConfig cfg_;
  nn::Linear inp_, temb1_, temb2_;
  nn::ModuleList<nn::TransformerBlock> blocks_;
  nn::LayerNorm ln_f_;
  nn::Linear outp_;
};

}  // namespace caslayout::cli
