#include "diffusion/denoiser.h"

#include "core/error.h"
#include "core/ops/dropout.h"
#include "core/ops/elementwise.h"
#include "core/ops/shape_ops.h"
#include "nn/activation.h"

namespace caslayout::diffusion {

namespace {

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

nn::BlockConfig stage_block_config(const DenoiserConfig& c, int num_contexts) {
  nn::BlockConfig b;
  b.dim = c.d_model;
  b.heads = c.heads;
  b.num_cross = num_contexts;
  b.ctx_dim = c.d_model;
  b.t_dim = c.t_dim;
  b.ffn_hidden = c.ffn_hidden;
  b.norm = nn::NormKind::AdaLN;
  b.ffn = nn::FfnKind::Geglu;
  b.qkv_bias = false;  // docs/design/cascade.md §3: q/k/v bias-free, output projection with bias
  b.self_fusion = nn::QkvFusion::None;
  b.cross_fusion = nn::QkvFusion::None;
  b.dropout = static_cast<float>(c.dropout);
  return b;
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
  for (int b = 0; b < cfg.blocks; ++b) blocks_.emplace(stage_block_config(cfg, static_cast<int>(spec.cross.size())), rng);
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
      for (size_t k = 0; k < ctx.tokens.size(); ++k) ctx.kv[b].push_back(blocks_[b].compute_kv(static_cast<int>(k), ctx.tokens[k]));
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
  std::vector<nn::CrossContext> contexts(ctx->tokens.size());
  for (size_t b = 0; b < blocks_.size(); ++b) {
    for (size_t k = 0; k < contexts.size(); ++k)
      contexts[k] = {ctx->tokens[k], ctx->masks[k], ctx->kv.empty() ? nullptr : &ctx->kv[b][k]};
    x = blocks_[b].forward_activated(x, gelu_tau, in.slot_mask, contexts, dropout_rng);
  }
  Var h = norm_out_.forward(x);
  return {head_eps_.forward(h), head_arch_.forward(h)};
}

std::string StageDenoiser::type_name() const {
  return "StageDenoiser[" + spec_.name + "](d=" + std::to_string(cfg_.d_model) + ", " + std::to_string(cfg_.blocks) +
         " blocks, noised " + spec_.noised.str() + ")";
}

}  // namespace caslayout::diffusion
