#pragma once
// Settings of the bidirectional relation VAE (docs/design/cascade.md §5). Sizes default to the
// CPU size (d = 128); the paper size is d = 512, 8 heads. Everything the network
// shape depends on is here, so a checkpoint stores this block and the model is
// rebuilt from the file alone.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace caslayout::relation {

struct VaeConfig {
  int vocab_size = 0;   // V: node types (furniture classes + wall, door, window + None)
  int n_max = 0;        // period of the slot code (docs/design/cascade.md §2: fixed, never the
                        //   batch length)
  int d_model = 128;    // paper: 512
  int heads = 4;        // paper: 8
  int enc_blocks = 4;   // in-out blocks [P]
  int dec_blocks = 4;   // decoder self-attention blocks [PROP]
  int ffn_hidden = 0;   // GEGLU hidden width; 0 means 4 * d_model
  int head_hidden = 0;  // hidden width of each per-category pair MLP; 0 means d_model
  int latent_dim = 32;  // per node [P]
  int slot_code_dim = 32;
  bool use_slot_code = true;  // off: nodes are told apart only by type (permutation tests)
  // In-out attention keys: only each node's existing edges (true) or all N
  // entries of its row / column under the existence mask (false); same outputs.
  bool compact_edges = true;
  // Dropout on every residual sub-layer's output (training mode only); the paper
  // gives none for the VAE, docs/design/cascade.md's stage networks use 0.1.
  double dropout = 0.0;
  double kl_weight = 1e-3;    // [P]
  // Class weight of the None target in the relation cross-entropy (1 = plain CE,
  // the paper's loss; lower values counter the dominance of absent edges).
  double none_weight = 1.0;
  // Rank r of a bilinear term added to every pair head: logit_k(i, j) +=
  // (U_k h_i) · (V_k h_j), U_k, V_k of r rows per class k. It compares the two
  // nodes directly (the concatenated-pair MLP only adds their projections before
  // one GELU), aimed at telling two similar nodes apart (nightstand_1 vs
  // nightstand_2). 0 = off (the networks of older checkpoints).
  int pair_bilinear_rank = 0;
  // Edge-token embedding: each raw edge token goes through Linear -> GELU ->
  // Linear (width d_model) before the in-out attentions. The attentions' key/value
  // projections are linear, so on raw tokens a node's attended sum keeps
  // "which neighbour" (slot code j) and "which relation" (subcategory) as separate
  // terms and cannot tell "left of A, right of B" from "right of A, left of B";
  // the nonlinear embedding binds the two per edge. false = raw tokens (the
  // networks of checkpoints before 2026-12-13, session 4).
  bool edge_mlp = false;
  // Slot code frequencies. "geometric": f_k = n_max^(-k/h), the stage networks'
  // form (docs/design/cascade.md §2), whose low frequencies barely change from one slot to the
  // next, so neighbouring slot ids get nearly equal codes. "harmonic": f_k =
  // 2π(k+1)/n_max, k < h, the Fourier basis of the n_max-periodic slot index:
  // with h >= n_max/2 every two slots are as far apart as any other two, which is
  // what the VAE needs to point at one node among similar ones. "geometric" is
  // what checkpoints before 2026-12-13 (session 4) were trained with.
  std::string slot_code = "geometric";

  // Widths derived from the above.
  int ffn() const { return ffn_hidden > 0 ? ffn_hidden : 4 * d_model; }
  int pair_hidden() const { return head_hidden > 0 ? head_hidden : d_model; }
  // Node input: type one-hot, slot code, element OBB (s3, t3, cos, sin).
  int node_feat_dim() const { return vocab_size + slot_code_dim + 8; }
  // Edge token: slot codes of both ends, category multi-hot (5), subcategory multi-hot (16).
  int edge_feat_dim() const;
  // What the in-out attentions read per edge: the embedding's width, or the raw token's.
  int edge_key_dim() const { return edge_mlp ? d_model : edge_feat_dim(); }
};

// Throws InputError (naming `source` and the field) for non-positive sizes, heads
// that do not divide d_model, an odd slot-code width or a negative weight.
void validate(const VaeConfig& c, const std::string& source);

nlohmann::json vae_config_to_json(const VaeConfig& c);
// Missing keys keep their defaults; unknown keys and wrong types are InputErrors.
VaeConfig vae_config_from_json(const nlohmann::json& j, const std::string& source);

}  // namespace caslayout::relation
