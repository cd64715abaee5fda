#include "relation/vae_model.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/ops/dropout.h"
#include "core/ops/elementwise.h"
#include "core/ops/reduce.h"
#include "core/ops/shape_ops.h"

namespace caslayout::relation {

namespace {

nn::AttentionConfig edge_attention(const VaeConfig& c) {
  nn::AttentionConfig a;
  a.dim = c.d_model;
  a.heads = c.heads;
  a.kv_dim = c.edge_key_dim();
  // No output bias: a node with no edges of this direction gets exactly 0 from
  // the sub-layer (its attention row is all masked), not a learned constant.
  a.out_bias = false;
  a.fusion = nn::QkvFusion::Kv;
  return a;
}

nn::AttentionConfig node_attention(const VaeConfig& c) {
  nn::AttentionConfig a;
  a.dim = c.d_model;
  a.heads = c.heads;
  a.fusion = nn::QkvFusion::Qkv;
  return a;
}

nn::BlockConfig decoder_block(const VaeConfig& c) {
  nn::BlockConfig b;
  b.dim = c.d_model;
  b.heads = c.heads;
  b.num_cross = 0;
  b.ffn_hidden = c.ffn();
  b.norm = nn::NormKind::LayerNorm;
  b.ffn = nn::FfnKind::Geglu;
  b.self_fusion = nn::QkvFusion::Qkv;
  b.dropout = float(c.dropout);
  return b;
}

const VaeConfig& checked(const VaeConfig& c) {
  validate(c, "VAE config");
  return c;
}

void check_nodes(const VaeNodes& n, const VaeConfig& c) {
  CL_CHECK(n.type_onehot.ndim() == 3 && n.type_onehot.size(2) == c.vocab_size, "VAE nodes: type one-hot ",
           n.type_onehot.shape().str(), " must be (B, N, ", c.vocab_size, ")");
  const int64_t B = n.type_onehot.size(0), N = n.type_onehot.size(1);
  CL_CHECK(n.slot_code.shape() == Shape({B, N, c.slot_code_dim}), "VAE nodes: slot code ", n.slot_code.shape().str(),
           " must be (", B, ", ", N, ", ", c.slot_code_dim, ")");
  CL_CHECK(n.obb.shape() == Shape({B, N, kObbDim}), "VAE nodes: obb ", n.obb.shape().str());
  CL_CHECK(n.node_mask.shape() == Shape({B, N}), "VAE nodes: node mask ", n.node_mask.shape().str());
}

// [type one-hot ; slot code ; element OBB] as one constant input.
Var node_features(const VaeNodes& n) {
  return concat({Var(n.type_onehot), Var(n.slot_code), Var(n.obb)}, -1);
}

}  // namespace

InOutContext make_in_out_context(const Tensor& edge_tokens, const Tensor& edge_mask, EdgeKeys keys) {
  CL_CHECK(edge_tokens.ndim() == 4 && edge_tokens.size(1) == edge_tokens.size(2), "in-out context: edge tokens ",
           edge_tokens.shape().str(), " must be (B, N, N, E)");
  const int64_t B = edge_tokens.size(0), N = edge_tokens.size(1), E = edge_tokens.size(3);
  CL_CHECK(edge_mask.shape() == Shape({B, N, N}), "in-out context: edge mask ", edge_mask.shape().str(),
           " must be (", B, ", ", N, ", ", N, ")");
  // Entry (b, i, j) of the dense tensors is edge i -> j: node i's outgoing key j,
  // node j's incoming key i.
  auto exists = [&](int64_t b, int64_t i, int64_t j) { return edge_mask[(b * N + i) * N + j] != 0.f; };
  int64_t K = N;
  if (keys == EdgeKeys::Compact) {
    int64_t most = 0;
    for (int64_t b = 0; b < B; ++b)
      for (int64_t i = 0; i < N; ++i) {
        int64_t in = 0, out = 0;
        for (int64_t j = 0; j < N; ++j) in += exists(b, j, i), out += exists(b, i, j);
        most = std::max({most, in, out});
      }
    K = std::max<int64_t>(4, (most + 3) / 4 * 4);
  }
  InOutContext ctx;
  Tensor in_tok = Tensor::zeros({B * N, K, E}), out_tok = Tensor::zeros({B * N, K, E});
  ctx.in_mask = Tensor::zeros({B * N, K});
  ctx.out_mask = Tensor::zeros({B * N, K});
  for (int64_t b = 0; b < B; ++b)
    for (int64_t i = 0; i < N; ++i) {
      int64_t kin = 0, kout = 0;
      const int64_t q = b * N + i;
      for (int64_t j = 0; j < N; ++j) {
        if (keys == EdgeKeys::Dense || exists(b, j, i)) {
          const int64_t k = keys == EdgeKeys::Dense ? j : kin++;
          std::copy_n(edge_tokens.data() + ((b * N + j) * N + i) * E, E, in_tok.data() + (q * K + k) * E);
          ctx.in_mask[q * K + k] = exists(b, j, i) ? 1.f : 0.f;
        }
        if (keys == EdgeKeys::Dense || exists(b, i, j)) {
          const int64_t k = keys == EdgeKeys::Dense ? j : kout++;
          std::copy_n(edge_tokens.data() + ((b * N + i) * N + j) * E, E, out_tok.data() + (q * K + k) * E);
          ctx.out_mask[q * K + k] = exists(b, i, j) ? 1.f : 0.f;
        }
      }
    }
  ctx.in_tokens = Var(in_tok);
  ctx.out_tokens = Var(out_tok);
  return ctx;
}

VaeInOutBlock::VaeInOutBlock(const VaeConfig& c, Rng& rng)
    : norm_in_(c.d_model),
      norm_out_(c.d_model),
      norm_self_(c.d_model),
      norm_ffn_(c.d_model),
      in_(edge_attention(c), rng),
      out_(edge_attention(c), rng),
      self_(node_attention(c), rng),
      ffn_(c.d_model, c.ffn(), rng),
      dropout_(float(c.dropout)) {
  register_module("norm_in", norm_in_);
  register_module("norm_out", norm_out_);
  register_module("norm_self", norm_self_);
  register_module("norm_ffn", norm_ffn_);
  register_module("in_attn", in_);
  register_module("out_attn", out_);
  register_module("self_attn", self_);
  register_module("ffn", ffn_);
}

Var VaeInOutBlock::edge_term(const Var& x, const InOutContext& edges, bool incoming) const {
  const int64_t B = x.size(0), N = x.size(1), C = x.size(2);
  const Var& tokens = incoming ? edges.in_tokens : edges.out_tokens;
  CL_CHECK(tokens.shape().ndim() == 3 && tokens.size(0) == B * N,
           "VaeInOutBlock: edge tokens ", tokens.shape().str(), " do not fit x ", x.shape().str());
  // Each node is one query (B·N queries of length 1) over its own K edge tokens.
  const nn::LayerNorm& norm = incoming ? norm_in_ : norm_out_;
  const nn::MultiHeadAttention& attn = incoming ? in_ : out_;
  Var q = reshape(norm.forward(x), {B * N, 1, C});
  return reshape(attn.forward(q, tokens, incoming ? edges.in_mask : edges.out_mask), {B, N, C});
}

Var VaeInOutBlock::drop(const Var& x, Rng* rng) const {
  if (!training() || dropout_ == 0.f) return x;
  CL_CHECK(rng, "VaeInOutBlock: dropout in training mode needs an Rng");
  return dropout(x, dropout_, true, *rng);
}

Var VaeInOutBlock::forward(const Var& x, const InOutContext& edges, const Tensor& node_mask, Rng* rng) const {
  Var h = add(x, drop(edge_term(x, edges, /*incoming=*/true), rng));
  h = add(h, drop(edge_term(h, edges, /*incoming=*/false), rng));
  h = add(h, drop(self_.forward_self(norm_self_.forward(h), node_mask), rng));
  return add(h, drop(ffn_.forward(norm_ffn_.forward(h)), rng));
}

VaeEncoder::VaeEncoder(const VaeConfig& c, Rng& rng)
    : embed_(c.node_feat_dim(), c.d_model, rng),
      norm_(c.d_model),
      mu_(c.d_model, c.latent_dim, rng),
      logvar_(c.d_model, c.latent_dim, rng),
      compact_edges_(c.compact_edges) {
  if (c.edge_mlp) {
    edge_embed_.emplace(c.edge_feat_dim(), c.d_model, rng);
    edge_embed_.emplace(c.d_model, c.d_model, rng);
  }
  for (int k = 0; k < c.enc_blocks; ++k) blocks_.emplace(c, rng);
  register_module("embed", embed_);
  if (c.edge_mlp) register_module("edge_embed", edge_embed_);
  register_module("blocks", blocks_);
  register_module("norm", norm_);
  register_module("mu", mu_);
  register_module("logvar", logvar_);
}

VaePosterior VaeEncoder::forward(const VaeNodes& nodes, const Tensor& edge_tokens, const Tensor& edge_mask,
                                 Rng* rng) const {
  InOutContext ctx =
      make_in_out_context(edge_tokens, edge_mask, compact_edges_ ? EdgeKeys::Compact : EdgeKeys::Dense);
  if (!edge_embed_.empty()) {
    // Padding keys are embedded too (to a nonzero vector) but stay masked.
    auto embed = [&](const Var& t) { return edge_embed_[1].forward(gelu(edge_embed_[0].forward(t))); };
    ctx.in_tokens = embed(ctx.in_tokens);
    ctx.out_tokens = embed(ctx.out_tokens);
  }
  Var x = embed_.forward(node_features(nodes));
  for (size_t k = 0; k < blocks_.size(); ++k) x = blocks_[k].forward(x, ctx, nodes.node_mask, rng);
  x = norm_.forward(x);
  return {mu_.forward(x), logvar_.forward(x)};
}

VaePairHead::VaePairHead(int64_t dim, int64_t hidden, int64_t classes, Rng& rng, int64_t bilinear_rank)
    : subj_(dim, hidden, rng), ref_(dim, hidden, rng, /*bias=*/false), out_(hidden, classes, rng),
      classes_(classes), rank_(bilinear_rank) {
  register_module("subj", subj_);
  register_module("ref", ref_);
  register_module("out", out_);
  if (rank_ > 0) {
    for (int64_t k = 0; k < classes_; ++k) {
      bi_subj_.emplace(dim, rank_, rng, /*bias=*/false);
      bi_ref_.emplace(dim, rank_, rng, /*bias=*/false);
    }
    register_module("bi_subj", bi_subj_);
    register_module("bi_ref", bi_ref_);
  }
}

Var VaePairHead::forward(const Var& h) const {
  const int64_t B = h.size(0), N = h.size(1);
  const int64_t H = subj_.out_features();
  Var s = reshape(subj_.forward(h), {B, N, 1, H});
  Var r = reshape(ref_.forward(h), {B, 1, N, H});
  Var logits = out_.forward(gelu(add(s, r)));
  if (rank_ == 0) return logits;
  // Per class: (B, N, 1, r) * (B, 1, N, r) summed over r -> (B, N, N, 1), scaled
  // by 1/sqrt(r) so the term starts at the size of one projected feature.
  std::vector<Var> per_class;
  const float inv = static_cast<float>(1.0 / std::sqrt(static_cast<double>(rank_)));
  for (int64_t k = 0; k < classes_; ++k) {
    Var u = reshape(bi_subj_[static_cast<size_t>(k)].forward(h), {B, N, 1, rank_});
    Var v = reshape(bi_ref_[static_cast<size_t>(k)].forward(h), {B, 1, N, rank_});
    per_class.push_back(scale(sum(mul(u, v), 3, /*keepdim=*/true), inv));
  }
  return add(logits, concat(per_class, 3));
}

VaeDecoder::VaeDecoder(const VaeConfig& c, Rng& rng)
    : embed_(c.latent_dim + c.node_feat_dim(), c.d_model, rng), norm_(c.d_model) {
  for (int k = 0; k < c.dec_blocks; ++k) blocks_.emplace(decoder_block(c), rng);
  for (Category cat : all_categories())
    heads_.emplace(c.d_model, c.pair_hidden(), num_values(cat) + 1, rng, c.pair_bilinear_rank);
  register_module("embed", embed_);
  register_module("blocks", blocks_);
  register_module("norm", norm_);
  register_module("heads", heads_);
}

VaeLogits VaeDecoder::forward(const Var& z, const VaeNodes& nodes, Rng* rng) const {
  Var x = embed_.forward(concat({z, node_features(nodes)}, -1));
  for (size_t k = 0; k < blocks_.size(); ++k) x = blocks_[k].forward(x, Var(), nodes.node_mask, {}, rng);
  x = norm_.forward(x);
  VaeLogits out;
  for (size_t c = 0; c < heads_.size(); ++c) out[c] = heads_[c].forward(x);
  return out;
}

RelationVae::RelationVae(const VaeConfig& cfg, Rng& rng)
    : cfg_(checked(cfg)), encoder_(cfg_, rng), decoder_(cfg_, rng) {
  register_module("encoder", encoder_);
  register_module("decoder", decoder_);
}

VaePosterior RelationVae::encode(const VaeBatch& batch, Rng* rng) const {
  check_nodes(batch.nodes, cfg_);
  CL_CHECK(batch.edge_tokens.ndim() == 4 && batch.edge_tokens.size(3) == cfg_.edge_feat_dim(),
           "RelationVae::encode: edge tokens ", batch.edge_tokens.shape().str(), " must end in ",
           cfg_.edge_feat_dim());
  return encoder_.forward(batch.nodes, batch.edge_tokens, batch.edge_mask, rng);
}

Var RelationVae::sample(const VaePosterior& post, Rng& rng) const {
  Tensor eps(post.mu.shape());
  for (int64_t i = 0; i < eps.numel(); ++i) eps[i] = rng.normal();
  return add(post.mu, mul(exp(scale(post.logvar, 0.5f)), Var(eps)));
}

VaeLogits RelationVae::decode(const Var& z, const VaeNodes& nodes, Rng* rng) const {
  check_nodes(nodes, cfg_);
  CL_CHECK(z.shape() == Shape({nodes.node_mask.size(0), nodes.node_mask.size(1), cfg_.latent_dim}),
           "RelationVae::decode: latents ", z.shape().str(), " must be (B, N, ", cfg_.latent_dim, ")");
  return decoder_.forward(z, nodes, rng);
}

Var latents_to_slots(const Var& z, const VaeBatch& batch, int n_slots) {
  CL_CHECK(z.shape().ndim() == 3 && z.size(0) == batch.B && z.size(1) == batch.N, "latents_to_slots: z ",
           z.shape().str(), " does not fit the batch (", batch.B, ", ", batch.N, ")");
  const int64_t B = batch.B, N = batch.N, L = z.size(2);
  // Gather from z with one zero row appended; empty slots point at that row.
  Var padded = concat({z, Var(Tensor::zeros({B, 1, L}))}, 1);
  IndexTensor index = IndexTensor::full({B, n_slots, L}, int32_t(N));
  for (int64_t b = 0; b < B; ++b)
    for (int64_t i = 0; i < N; ++i) {
      const int32_t s = batch.slot[b * N + i];
      if (s < 0) continue;
      CL_CHECK(s < n_slots, "latents_to_slots: slot ", s, " of room ", b, " is outside [0, ", n_slots, ")");
      for (int64_t l = 0; l < L; ++l) index[(b * n_slots + s) * L + l] = int32_t(i);
    }
  return gather(padded, 1, index);
}

}  // namespace caslayout::relation
