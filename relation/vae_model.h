#pragma once
// The bidirectional relation VAE (docs/design/cascade.md §5; paper "Bidirectional relation VAE").
//
// Encoder: node tokens e_i = Linear([type one-hot ; slot code ; element OBB]),
// edge tokens optionally embedded by a small MLP (VaeConfig::edge_mlp),
// then enc_blocks in-out blocks, each a pre-norm residual sequence of
//   (1) cross-attention from node i to its incoming edge tokens (edges j -> i,
//       column i of the dense edge tensor),
//   (2) cross-attention to its outgoing edge tokens (i -> j, row i),
//   (3) self-attention over the nodes (padding masked),
//   (4) GEGLU feed-forward;
// then LayerNorm and two linear heads: mean and log-variance of a latent per node.
// (1) and (2) run node by node: the N nodes of a room become B·N queries of length
// 1, each with its own keys: the N entries of its column / row under the existence
// mask, or only its existing edges (EdgeKeys below; the same result). A node without
// edges of a direction has an all-masked row: the attention gives 0 and, since
// these two attentions have no output bias, so does the sub-layer, leaving the
// node's features unchanged (docs/design/cascade.md §5).
//
// Decoder: h_i = Linear([z_i ; type one-hot ; slot code ; element OBB]), dec_blocks
// self-attention blocks (LayerNorm, GEGLU), LayerNorm; then per relation category
// one MLP over the concatenated pair [h_i ; h_j] -> hidden -> GELU -> K_c + 1
// logits (None first). Its first layer is applied as W_s h_i + W_r h_j + b, the
// same product as W [h_i ; h_j] + b, computed per node instead of per pair.
#include <array>
#include <memory>
#include <string>

#include "core/rng.h"
#include "core/tensor.h"
#include "core/var.h"
#include "nn/attention.h"
#include "nn/block.h"
#include "nn/feed_forward.h"
#include "nn/layer_norm.h"
#include "nn/linear.h"
#include "nn/module.h"
#include "relation/relations.h"
#include "relation/vae_batch.h"
#include "relation/vae_config.h"

namespace caslayout::relation {

// Per category c: (B, N, N, num_values(c) + 1) logits of pair i -> j, index 0 = None.
using VaeLogits = std::array<Var, kNumCategories>;

struct VaePosterior {
  Var mu, logvar;  // (B, N, latent_dim) each
};

// The edge tokens arranged for the in-out attention: node i's keys are its
// incoming tokens (column i of the dense tensor) or its outgoing ones (row i).
//   Dense:   all N entries of the column / row, the existence mask as key mask.
//   Compact: only the entries that exist, packed to the front and padded (mask 0)
//            to the batch's largest degree rounded up to a multiple of 4. Masked
//            keys carry no weight, so the attention is the same (up to summation
//            order); sparse graphs (bedroom degrees <= 7, N up to 24+) need a
//            fraction of the key projections. The padding step keeps the number
//            of distinct shapes small for the tensor pool.
enum class EdgeKeys { Dense, Compact };
struct InOutContext {
  Var in_tokens, out_tokens;  // (B·N, K, E): row b·N + i holds node i's incoming / outgoing tokens
  Tensor in_mask, out_mask;   // (B·N, K) 1 = an edge
};
// edge_tokens: (B, N, N, E), edge_mask: (B, N, N).
InOutContext make_in_out_context(const Tensor& edge_tokens, const Tensor& edge_mask,
                                 EdgeKeys keys = EdgeKeys::Compact);

class VaeInOutBlock : public nn::Module {
 public:
  VaeInOutBlock(const VaeConfig& cfg, Rng& rng);
  // x: (B, N, C), node_mask: (B, N) -> (B, N, C). rng: dropout draws (training
  // mode with dropout > 0 only; may be null otherwise).
  Var forward(const Var& x, const InOutContext& edges, const Tensor& node_mask, Rng* rng = nullptr) const;
  // The incoming (or outgoing) edge sub-layer's residual term alone: (B, N, C),
  // exactly 0 for a node without edges of that direction.
  Var edge_term(const Var& x, const InOutContext& edges, bool incoming) const;
  std::string type_name() const override { return "VaeInOutBlock"; }

 private:
  nn::LayerNorm norm_in_, norm_out_, norm_self_, norm_ffn_;
  nn::MultiHeadAttention in_, out_, self_;
  nn::GegluFfn ffn_;
  float dropout_;
  Var drop(const Var& x, Rng* rng) const;
};

class VaeEncoder : public nn::Module {
 public:
  VaeEncoder(const VaeConfig& cfg, Rng& rng);
  // edge_tokens: (B, N, N, E), edge_mask: (B, N, N)
  VaePosterior forward(const VaeNodes& nodes, const Tensor& edge_tokens, const Tensor& edge_mask,
                       Rng* rng = nullptr) const;
  std::string type_name() const override { return "VaeEncoder"; }

 private:
  nn::Linear embed_;
  // edge_mlp: raw edge token -> hidden -> GELU -> d_model, shared by every block
  // and both directions (empty otherwise).
  nn::ModuleList<nn::Linear> edge_embed_;
  nn::ModuleList<VaeInOutBlock> blocks_;
  nn::LayerNorm norm_;
  nn::Linear mu_, logvar_;
  bool compact_edges_;
};

// One category's pair classifier: logits(i, j) = out(GELU(W_s h_i + W_r h_j + b)),
// plus with rank r > 0 the bilinear term (U_k h_i) · (V_k h_j) per class k.
class VaePairHead : public nn::Module {
 public:
  VaePairHead(int64_t dim, int64_t hidden, int64_t classes, Rng& rng, int64_t bilinear_rank = 0);
  // h: (B, N, C) -> (B, N, N, classes)
  Var forward(const Var& h) const;
  std::string type_name() const override { return "VaePairHead"; }

 private:
  nn::Linear subj_, ref_, out_;
  int64_t classes_ = 0, rank_ = 0;
  // Per class k: U_k, V_k (dim -> rank, no bias); one Linear each keeps every
  // tensor within the 4 dims the Tensor allows.
  nn::ModuleList<nn::Linear> bi_subj_, bi_ref_;
};

class VaeDecoder : public nn::Module {
 public:
  VaeDecoder(const VaeConfig& cfg, Rng& rng);
  // z: (B, N, latent_dim)
  VaeLogits forward(const Var& z, const VaeNodes& nodes, Rng* rng = nullptr) const;
  std::string type_name() const override { return "VaeDecoder"; }

 private:
  nn::Linear embed_;
  nn::ModuleList<nn::TransformerBlock> blocks_;
  nn::LayerNorm norm_;
  nn::ModuleList<VaePairHead> heads_;  // one per Category, in Category order
};

// The whole VAE. Children "encoder", "decoder".
class RelationVae : public nn::Module {
 public:
  // Validates cfg (InputError naming "VAE config").
  RelationVae(const VaeConfig& cfg, Rng& rng);
  const VaeConfig& config() const { return cfg_; }

  // rng: dropout draws, needed in training mode when dropout > 0.
  VaePosterior encode(const VaeBatch& batch, Rng* rng = nullptr) const;
  // z = mu + exp(logvar / 2) * eps, eps ~ N(0, I) from rng (differentiable in mu, logvar).
  Var sample(const VaePosterior& post, Rng& rng) const;
  // The posterior mean (the latent used at inference and as the S3 target).
  Var mean(const VaePosterior& post) const { return post.mu; }
  // z: (B, N, latent_dim) -> logits per category.
  VaeLogits decode(const Var& z, const VaeNodes& nodes, Rng* rng = nullptr) const;
  std::string type_name() const override { return "RelationVae"; }

 private:
  VaeConfig cfg_;
  VaeEncoder encoder_;
  VaeDecoder decoder_;
};

// Latents per VAE position -> per stage-network slot: out[b, slot[b, i]] = z[b, i],
// zeros in slots no node occupies (co-training: the box stage reads latents in its
// own slot order). z: (B, N, L) -> (B, n_slots, L); differentiable in z.
Var latents_to_slots(const Var& z, const VaeBatch& batch, int n_slots);

}  // namespace caslayout::relation
