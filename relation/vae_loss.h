#pragma once
// Losses, accuracy and latent gradients of the relation VAE (docs/design/cascade.md §5,
// docs/design/samplers.md §8).
//
// loss_rel_ce = Σ over the 5 categories of the mean cross-entropy over that
//   category's valid ordered pairs (targets 0 = None .. K, ignored pairs skipped);
// loss_kl     = KL(q(z|G) || N(0, I)) summed over the latent dims, averaged over
//   the real nodes; total = loss_rel_ce + kl_weight · loss_kl.
#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/rng.h"
#include "core/tensor.h"
#include "core/var.h"
#include "relation/relations.h"
#include "relation/vae_batch.h"
#include "relation/vae_model.h"

namespace caslayout::relation {

struct VaeLossTerms {
  Var total;                                   // what backward() is called on
  Var rel_ce;                                  // "loss_rel_ce"
  Var kl;                                      // "loss_kl" (unweighted)
  std::array<double, kNumCategories> ce_per_category{};  // for logging
  VaePosterior posterior;
  Var latents;  // the z that was decoded (a sample, or mu when not sampling)

  // ("loss_rel_ce", value), ("loss_kl", value): the named terms a trainer logs.
  std::vector<std::pair<std::string, double>> named() const;
};

// Relation cross-entropy of decoded logits against the batch's targets (Σ over
// categories of each category's mean). per_category, if given, receives each mean.
Var relation_ce(const VaeLogits& logits, const VaeBatch& batch, const VaeConfig& cfg,
                std::array<double, kNumCategories>* per_category = nullptr);

// Encode, draw z (sample = true: reparameterised sample from rng; false: mu), decode,
// loss. rng also feeds dropout when the VAE is in training mode.
VaeLossTerms vae_loss(const RelationVae& vae, const VaeBatch& batch, Rng& rng, bool sample = true);

// Counts of correctly predicted subcategories (argmax of the logits) per category:
// over all valid pairs (None targets included) and over the pairs that are edges.
struct VaeAccuracy {
  std::array<int64_t, kNumCategories> correct{}, total{};            // all valid pairs
  std::array<int64_t, kNumCategories> edge_correct{}, edge_total{};  // target is an edge
  std::array<int64_t, kNumCategories> false_edges{};                 // None predicted as an edge
  int64_t graphs = 0, graphs_exact = 0;                              // rooms with every pair right

  void add(const VaeAccuracy& o);
  double accuracy(Category c) const;       // correct / total (1 when there is nothing to count)
  double edge_accuracy(Category c) const;  // edge_correct / edge_total
  double overall() const;                  // pooled over categories
  double edge_overall() const;
};
VaeAccuracy relation_accuracy(const VaeLogits& logits, const VaeBatch& batch);

// The edges the logits decode to for room b (argmax, None dropped), in graph node
// indices (position k of the batch = graph node k), sorted like RelationGraph.
std::vector<RelationEdge> decoded_edges(const VaeLogits& logits, const VaeBatch& batch, int b);

// dL/dz of the decoded-relation cross-entropy L = relation_ce(decode(z), target)
// (docs/design/samplers.md §8 completion guidance). latents: (B, N, latent_dim) in the batch's
// positions; target: the graph to match (restrict_targets for the partial layout).
// Parameters receive no gradient (their grad buffers are left untouched); the
// decoder runs in evaluation mode (no dropout) and its mode is restored. `loss`,
// if given, receives L. Works under NoGradGuard (opens its own grad scope).
Tensor relation_ce_latent_grad(RelationVae& vae, const Tensor& latents, const VaeBatch& target,
                               double* loss = nullptr);

}  // namespace caslayout::relation
