#include "nn/attention.h"

#include "core/error.h"
#include "core/ops/attention.h"
#include "core/ops/shape_ops.h"

namespace caslayout::nn {

namespace {
AttentionConfig resolved(AttentionConfig cfg) {
  if (cfg.kv_dim == 0) cfg.kv_dim = cfg.dim;
  CL_CHECK(cfg.dim > 0 && cfg.kv_dim > 0, "MultiHeadAttention: widths must be positive, got dim ", cfg.dim,
           ", kv_dim ", cfg.kv_dim);
  CL_CHECK(cfg.heads > 0 && cfg.dim % cfg.heads == 0, "MultiHeadAttention: ", cfg.heads,
           " heads do not divide dim ", cfg.dim);
  CL_CHECK(cfg.fusion != QkvFusion::Qkv || cfg.kv_dim == cfg.dim,
           "MultiHeadAttention: fused QKV needs kv_dim == dim, got ", cfg.kv_dim, " vs ", cfg.dim);
  return cfg;
}
}  // namespace

MultiHeadAttention::MultiHeadAttention(const AttentionConfig& cfg, Rng& rng) : cfg_(resolved(cfg)) {
  const int64_t c = cfg_.dim, kc = cfg_.kv_dim;
  const bool b = cfg_.qkv_bias;
  switch (cfg_.fusion) {
    case QkvFusion::None:
      wq_ = std::make_unique<Linear>(c, c, rng, b);
      wk_ = std::make_unique<Linear>(kc, c, rng, b);
      wv_ = std::make_unique<Linear>(kc, c, rng, b);
      register_module("wq", *wq_);
      register_module("wk", *wk_);
      register_module("wv", *wv_);
      break;
    case QkvFusion::Kv:
      wq_ = std::make_unique<Linear>(c, c, rng, b);
      wkv_ = std::make_unique<Linear>(kc, 2 * c, rng, b);
      register_module("wq", *wq_);
      register_module("wkv", *wkv_);
      break;
    case QkvFusion::Qkv:
      wqkv_ = std::make_unique<Linear>(c, 3 * c, rng, b);
      register_module("wqkv", *wqkv_);
      break;
  }
  wo_ = std::make_unique<Linear>(c, c, rng, cfg_.out_bias);
  register_module("wo", *wo_);
}

Var MultiHeadAttention::attend(const Var& q, const Var& k, const Var& v, const Tensor& key_mask,
                               const Tensor& attn_mask) const {
  return wo_->forward(attention(q, k, v, cfg_.heads, key_mask, attn_mask));
}

KvCache MultiHeadAttention::compute_kv(const Var& context) const {
  CL_CHECK(cfg_.fusion != QkvFusion::Qkv, "MultiHeadAttention: fused QKV is self-attention only");
  CL_CHECK(context.shape().ndim() == 3 && context.size(2) == cfg_.kv_dim, "MultiHeadAttention: context ",
           context.shape().str(), " must be (B, M, ", cfg_.kv_dim, ")");
  if (cfg_.fusion == QkvFusion::Kv) {
    auto kv = split(wkv_->forward(context), {cfg_.dim, cfg_.dim}, -1);
    return {kv[0], kv[1]};
  }
  return {wk_->forward(context), wv_->forward(context)};
}

Var MultiHeadAttention::forward(const Var& x, const KvCache& kv, const Tensor& key_mask,
                                const Tensor& attn_mask) const {
  CL_CHECK(cfg_.fusion != QkvFusion::Qkv, "MultiHeadAttention: fused QKV is self-attention only");
  CL_CHECK(x.shape().ndim() == 3 && x.size(2) == cfg_.dim, "MultiHeadAttention: x ", x.shape().str(),
           " must be (B, N, ", cfg_.dim, ")");
  CL_CHECK(kv.k.defined() && kv.v.defined() && kv.k.size(0) == x.size(0), "MultiHeadAttention: K/V cache ",
           kv.k.defined() ? kv.k.shape().str() : "(empty)", " does not fit x ", x.shape().str());
  return attend(wq_->forward(x), kv.k, kv.v, key_mask, attn_mask);
}

Var MultiHeadAttention::forward(const Var& x, const Var& context, const Tensor& key_mask,
                                const Tensor& attn_mask) const {
  if (cfg_.fusion == QkvFusion::Qkv) {
    CL_CHECK(context.node() == x.node(), "MultiHeadAttention: fused QKV is self-attention only");
    return forward_self(x, key_mask, attn_mask);
  }
  if (cfg_.fusion == QkvFusion::Kv) {
    // The fused K/V projection goes to the kernel as is (no split copies).
    CL_CHECK(x.shape().ndim() == 3 && x.size(2) == cfg_.dim, "MultiHeadAttention: x ", x.shape().str(),
             " must be (B, N, ", cfg_.dim, ")");
    CL_CHECK(context.shape().ndim() == 3 && context.size(2) == cfg_.kv_dim && context.size(0) == x.size(0),
             "MultiHeadAttention: context ", context.shape().str(), " must be (", x.size(0), ", M, ", cfg_.kv_dim,
             ")");
    return wo_->forward(attention_kv(wq_->forward(x), wkv_->forward(context), cfg_.heads, key_mask, attn_mask));
  }
  return forward(x, compute_kv(context), key_mask, attn_mask);
}

Var MultiHeadAttention::forward_self(const Var& x, const Tensor& key_mask, const Tensor& attn_mask) const {
  if (cfg_.fusion != QkvFusion::Qkv) return forward(x, compute_kv(x), key_mask, attn_mask);
  CL_CHECK(x.shape().ndim() == 3 && x.size(2) == cfg_.dim, "MultiHeadAttention: x ", x.shape().str(),
           " must be (B, N, ", cfg_.dim, ")");
  // The fused projection goes to the kernel as is (no split copies).
  return wo_->forward(attention_qkv(wqkv_->forward(x), cfg_.heads, key_mask, attn_mask));
}

std::string MultiHeadAttention::type_name() const {
  static const char* kFusion[] = {"", ", fused KV", ", fused QKV"};
  std::string s = "MultiHeadAttention(" + std::to_string(cfg_.dim) + ", " + std::to_string(cfg_.heads) + " heads";
  if (cfg_.kv_dim != cfg_.dim) s += ", kv " + std::to_string(cfg_.kv_dim);
  return s + kFusion[static_cast<int>(cfg_.fusion)] + ")";
}

}  // namespace caslayout::nn
