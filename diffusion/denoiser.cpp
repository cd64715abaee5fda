#include "diffusion/denoiser.h"

#include "core/error.h"
#include "core/ops/dropout.h"
#include "core/ops/elementwise.h"
#include "core/ops/shape_ops.h"
#include "nn/activation.h"

namespace caslayout::diffusion {

namespace {

nn::AttentionConfig attn_cfg(const DenoiserConfig& c) {
  nn::AttentionConfig a;
  a.dim = c.d_model;
  a.heads = c.heads;
  a.kv_dim = c.d_model;
  a.qkv_bias = false;  // docs/design/cascade.md §3: q/k/v bias-free, output projection with bias
  a.out_bias = true;
  a.fusion = nn::QkvFusion::None;
  return a;
}

int64_t token_width(const StageSpec& s, const DenoiserConfig& c) {
  int64_t w = c.enc_category + c.enc_box;
  if (s.encoded.has(Field::Feat)) w += c.enc_feat;
  if (s.encoded.has(Field::RelLatent)) w += c.enc_rel;
  return w;
}

// The field's (B, N, w) input, or zeros when the caller left it undefined.
Var field_or_zeros(const DenoiserInput& in, Field f, int64_t B, int64_t N, int vocab) {
  const Var& v = in.field(f);
  const int64_t w = field_width(f, vocab);
  if (!v.defined()) return Var(Tensor::zeros({B, N, w}));
  CL_CHECK(v.value().ndim() == 3 && v.size(0) == B && v.size(1) == N && v.size(2) == w, "denoiser input ",
           field_name(f), ": ", v.shape().str(), ", expected (", B, ", ", N, ", ", w, ")");
  return v;
}

}  // namespace

// ---- block --------------------------------------------------------------------

StageBlock::StageBlock(const DenoiserConfig& c, int num_contexts, Rng& rng)
    : dropout_(c.dropout), norm_self_(c.d_model, c.t_dim, rng), self_(attn_cfg(c), rng),
      norm_ffn_(c.d_model, c.t_dim, rng), ffn_(c.d_model, c.ffn_hidden, rng) {
  for (int k = 0; k < num_contexts; ++k) {
    norm_cross_.emplace(c.d_model, c.t_dim, rng);
    cross_.emplace(attn_cfg(c), rng);
  }
  register_module("norm_self", norm_self_);
  register_module("self", self_);
  register_module("norm_cross", norm_cross_);
  register_module("cross", cross_);
  register_module("norm_ffn", norm_ffn_);
  register_module("ffn", ffn_);
}

Var StageBlock::drop(const Var& x, Rng* rng) const {
  if (!rng || !training() || dropout_ <= 0) return x;
  return dropout(x, static_cast<float>(dropout_), true, *rng);
}

Var StageBlock::forward(const Var& x, const Var& gelu_tau, const Tensor& slot_mask, const DenoiserContext& ctx,
                        size_t block_index, Rng* dropout_rng) const {
  Var h = add(x, drop(self_.forward_self(norm_self_.forward_activated(x, gelu_tau), slot_mask), dropout_rng));
  for (size_t k = 0; k < cross_.size(); ++k) {
    Var q = norm_cross_[k].forward_activated(h, gelu_tau);
    Var c = ctx.kv.empty() ? cross_[k].forward(q, ctx.tokens[k], ctx.masks[k])
                           : cross_[k].forward(q, ctx.kv[block_index][k], ctx.masks[k]);
    h = add(h, drop(c, dropout_rng));
  }
  return add(h, drop(ffn_.forward(norm_ffn_.forward_activated(h, gelu_tau)), dropout_rng));
}

std::string StageBlock::type_name() const {
  return "StageBlock(self + " + std::to_string(cross_.size()) + " cross + GEGLU)";
}

// ---- denoiser -----------------------------------------------------------------

StageDenoiser::StageDenoiser(const StageSpec& spec, const DenoiserConfig& cfg, Rng& rng)
    : spec_(spec), cfg_(cfg), noised_width_(diffusion::noised_width(spec, cfg.vocab_size)),
      enc_category_(cfg.vocab_size, cfg.enc_category, rng),
      enc_box_({8, cfg.enc_box, cfg.enc_box}, nn::Activation::Gelu, rng),
      project_(token_width(spec, cfg), cfg.d_model, rng),
      time_(cfg.t_dim, cfg.t_dim, cfg.t_dim, rng),
      floor_(cfg.floor_resolution, cfg.floor_patch, cfg.d_model, rng),
      norm_out_(cfg.d_model), head_eps_(cfg.d_model, noised_width_, rng), head_arch_(cfg.d_model, kArchObbDims, rng) {
  register_module("enc_category", enc_category_);
  register_module("enc_box", enc_box_);
  if (spec.encoded.has(Field::Feat)) {
    enc_feat_ = std::make_unique<nn::Mlp>(std::vector<int64_t>{kFeatDims, cfg.enc_feat, cfg.enc_feat},
                                          nn::Activation::Gelu, rng);
    register_module("enc_feat", *enc_feat_);
  }
  if (spec.encoded.has(Field::RelLatent)) {
    enc_rel_ = std::make_unique<nn::Mlp>(std::vector<int64_t>{kRelLatentDims, cfg.enc_rel, cfg.enc_rel},
                                         nn::Activation::Gelu, rng);
    register_module("enc_rel", *enc_rel_);
  }
  register_module("project", project_);
  slot_code_ = nn::slot_positional_code(cfg.n_max, cfg.d_model, static_cast<double>(cfg.n_max));
  register_module("time", time_);
  register_module("floor", floor_);
  for (Context c : spec.cross)
    if (c == Context::RelLatent) {
      rel_context_ = std::make_unique<nn::Mlp>(std::vector<int64_t>{kRelLatentDims, cfg.d_model, cfg.d_model},
                                               nn::Activation::Gelu, rng);
      register_module("rel_context", *rel_context_);
    }
  for (int b = 0; b < cfg.blocks; ++b) blocks_.emplace(cfg, static_cast<int>(spec.cross.size()), rng);
  register_module("blocks", blocks_);
  register_module("norm_out", norm_out_);
  register_module("head_eps", head_eps_);
  register_module("head_arch", head_arch_);
}

Var StageDenoiser::encode_tokens(const DenoiserInput& in) const {
  const Var& cat = in.field(Field::Category);
  CL_CHECK(cat.defined() && cat.value().ndim() == 3, "denoiser input: the category field is required");
  const int64_t B = cat.size(0), N = cat.size(1);
  CL_CHECK(N >= 1 && N <= cfg_.n_max, "denoiser input: ", N, " slots, the model was built for 1..n_max = ", cfg_.n_max);
  const int V = cfg_.vocab_size;
  std::vector<Var> parts;
  parts.push_back(enc_category_.forward(field_or_zeros(in, Field::Category, B, N, V)));
  Var box = concat({field_or_zeros(in, Field::Size, B, N, V), field_or_zeros(in, Field::Translation, B, N, V),
                    field_or_zeros(in, Field::Rotation, B, N, V)},
                   2);
  parts.push_back(enc_box_.forward(box));
  if (enc_feat_) parts.push_back(enc_feat_->forward(field_or_zeros(in, Field::Feat, B, N, V)));
  if (enc_rel_) parts.push_back(enc_rel_->forward(field_or_zeros(in, Field::RelLatent, B, N, V)));
  Var tokens = project_.forward(concat(parts, 2));
  if (!cfg_.slot_code) return tokens;
  // Slot i always gets PE(i): a batch trimmed to its first N slots (the sampler drops
  // trailing padding, which attention masks out anyway) sees the same codes.
  return add(tokens, N == cfg_.n_max ? Var(slot_code_) : slice(Var(slot_code_), 0, 0, N));
}

DenoiserContext StageDenoiser::encode_context(const DenoiserInput& in, bool cache_kv) const {
  DenoiserContext ctx;
  for (Context c : spec_.cross) {
    if (c == Context::FloorPlan) {
      CL_CHECK(in.floor_mask.defined(), "denoiser input: the floor mask is required");
      ctx.tokens.push_back(floor_.forward(in.floor_mask));
      ctx.masks.push_back(Tensor());
    } else {
      const Var& rl = in.field(Field::RelLatent);
      CL_CHECK(rl.defined(), "denoiser input: the box stage needs relation latents");
      ctx.tokens.push_back(rel_context_->forward(rl));
      ctx.masks.push_back(in.slot_mask);
    }
  }
  if (cache_kv) {
    ctx.kv.resize(blocks_.size());
    for (size_t b = 0; b < blocks_.size(); ++b)
      for (size_t k = 0; k < ctx.tokens.size(); ++k) ctx.kv[b].push_back(blocks_[b].context_kv(k, ctx.tokens[k]));
  }
  return ctx;
}

DenoiserOutput StageDenoiser::forward(const DenoiserInput& in, const DenoiserContext* ctx, Rng* dropout_rng) const {
  CL_CHECK(in.t.defined() && in.t.ndim() == 1, "denoiser input: t must be (B)");
  DenoiserContext local;
  if (!ctx) {
    local = encode_context(in, false);
    ctx = &local;
  }
  Var x = encode_tokens(in);
  Var gelu_tau = nn::activate(time_.forward(in.t), nn::Activation::Gelu);  // shared by every AdaLN
  for (size_t b = 0; b < blocks_.size(); ++b) x = blocks_[b].forward(x, gelu_tau, in.slot_mask, *ctx, b, dropout_rng);
  Var h = norm_out_.forward(x);
  return {head_eps_.forward(h), head_arch_.forward(h)};
}

std::string StageDenoiser::type_name() const {
  return "StageDenoiser[" + spec_.name + "](d=" + std::to_string(cfg_.d_model) + ", " + std::to_string(cfg_.blocks) +
         " blocks, noised " + spec_.noised.str() + ")";
}

}  // namespace caslayout::diffusion
