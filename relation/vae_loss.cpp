#include "relation/vae_loss.h"

#include <algorithm>

#include "core/error.h"
#include "core/ops/elementwise.h"
#include "core/ops/loss.h"

namespace caslayout::relation {

namespace {

// Index of the largest logit of row r of a (R, K) block.
int argmax_row(const float* row, int K) {
  return int(std::max_element(row, row + K) - row);
}

void check_logits(const VaeLogits& logits, const VaeBatch& batch) {
  for (Category c : all_categories()) {
    const Var& l = logits[size_t(c)];
    CL_CHECK(l.defined() && l.shape() == Shape({batch.B, batch.N, batch.N, num_values(c) + 1}), "VAE logits of ",
             category_name(c), " ", l.defined() ? l.shape().str() : "(undefined)", " do not fit the batch (",
             batch.B, ", ", batch.N, ")");
  }
}

}  // namespace

std::vector<std::pair<std::string, double>> VaeLossTerms::named() const {
  return {{"loss_rel_ce", rel_ce.value()[0]}, {"loss_kl", kl.value()[0]}};
}

Var relation_ce(const VaeLogits& logits, const VaeBatch& batch, const VaeConfig& cfg,
                std::array<double, kNumCategories>* per_category) {
  check_logits(logits, batch);
  Var total;
  for (Category c : all_categories()) {
    CrossEntropyOptions opt;
    opt.ignore_index = kIgnoreTarget;
    if (cfg.none_weight != 1.0) {
      opt.class_weights = Tensor::full({num_values(c) + 1}, 1.f);
      opt.class_weights[0] = float(cfg.none_weight);
    }
    Var ce = cross_entropy(logits[size_t(c)], batch.targets[size_t(c)], opt);
    if (per_category) (*per_category)[size_t(c)] = ce.value()[0];
    total = total.defined() ? add(total, ce) : ce;
  }
  return total;
}

VaeLossTerms vae_loss(const RelationVae& vae, const VaeBatch& batch, Rng& rng, bool sample) {
  VaeLossTerms t;
  t.posterior = vae.encode(batch, &rng);
  t.latents = sample ? vae.sample(t.posterior, rng) : t.posterior.mu;
  const VaeLogits logits = vae.decode(t.latents, batch.nodes, &rng);
  t.rel_ce = relation_ce(logits, batch, vae.config(), &t.ce_per_category);
  double nodes = 0;
  for (int n : batch.num_nodes) nodes += n;
  t.kl = kl_normal(t.posterior.mu, t.posterior.logvar, batch.nodes.node_mask, float(std::max(1.0, nodes)));
  t.total = add(t.rel_ce, scale(t.kl, float(vae.config().kl_weight)));
  return t;
}

void VaeAccuracy::add(const VaeAccuracy& o) {
  for (size_t c = 0; c < size_t(kNumCategories); ++c) {
    correct[c] += o.correct[c];
    total[c] += o.total[c];
    edge_correct[c] += o.edge_correct[c];
    edge_total[c] += o.edge_total[c];
    false_edges[c] += o.false_edges[c];
  }
  graphs += o.graphs;
  graphs_exact += o.graphs_exact;
}

double VaeAccuracy::accuracy(Category c) const {
  const size_t i = size_t(c);
  return total[i] ? double(correct[i]) / double(total[i]) : 1.0;
}

double VaeAccuracy::edge_accuracy(Category c) const {
  const size_t i = size_t(c);
  return edge_total[i] ? double(edge_correct[i]) / double(edge_total[i]) : 1.0;
}

double VaeAccuracy::overall() const {
  int64_t k = 0, n = 0;
  for (size_t c = 0; c < size_t(kNumCategories); ++c) k += correct[c], n += total[c];
  return n ? double(k) / double(n) : 1.0;
}

double VaeAccuracy::edge_overall() const {
  int64_t k = 0, n = 0;
  for (size_t c = 0; c < size_t(kNumCategories); ++c) k += edge_correct[c], n += edge_total[c];
  return n ? double(k) / double(n) : 1.0;
}

VaeAccuracy relation_accuracy(const VaeLogits& logits, const VaeBatch& batch) {
  check_logits(logits, batch);
  VaeAccuracy acc;
  const int64_t N = batch.N;
  std::vector<char> exact(size_t(batch.B), 1);
  for (Category c : all_categories()) {
    const size_t ci = size_t(c);
    const int K = num_values(c) + 1;
    const float* l = logits[ci].value().data();
    const IndexTensor& t = batch.targets[ci];
    for (int64_t r = 0; r < t.numel(); ++r) {
      const int32_t target = t[r];
      if (target == kIgnoreTarget) continue;
      const int pred = argmax_row(l + r * K, K);
      const bool ok = pred == target;
      acc.total[ci]++;
      acc.correct[ci] += ok;
      if (target > 0) acc.edge_total[ci]++, acc.edge_correct[ci] += ok;
      else if (pred > 0) acc.false_edges[ci]++;
      if (!ok) exact[size_t(r / (N * N))] = 0;
    }
  }
  acc.graphs = batch.B;
  acc.graphs_exact = std::count(exact.begin(), exact.end(), 1);
  return acc;
}

std::vector<RelationEdge> decoded_edges(const VaeLogits& logits, const VaeBatch& batch, int b) {
  check_logits(logits, batch);
  CL_CHECK(b >= 0 && b < batch.B, "decoded_edges: room ", b, " of ", batch.B);
  const int64_t N = batch.N;
  std::vector<RelationEdge> edges;
  for (Category c : all_categories()) {
    const int K = num_values(c) + 1;
    const float* l = logits[size_t(c)].value().data();
    const IndexTensor& t = batch.targets[size_t(c)];
    for (int64_t i = 0; i < N; ++i)
      for (int64_t j = 0; j < N; ++j) {
        const int64_t r = (b * N + i) * N + j;
        // Only pairs the category can hold: ignored targets mark the impossible ones
        // (and, after restrict_targets, the pairs outside the known set).
        if (t[r] == kIgnoreTarget) continue;
        const int pred = argmax_row(l + r * K, K);
        if (pred > 0) edges.push_back({int(i), int(j), c, pred});
      }
  }
  std::sort(edges.begin(), edges.end(), [](const RelationEdge& x, const RelationEdge& y) {
    if (x.cat != y.cat) return x.cat < y.cat;
    if (x.subj != y.subj) return x.subj < y.subj;
    return x.ref < y.ref;
  });
  return edges;
}

Tensor relation_ce_latent_grad(RelationVae& vae, const Tensor& latents, const VaeBatch& target, double* loss) {
  // Freeze the parameters for this pass so their grad buffers stay untouched
  // (guidance runs between training steps or inside sampling).
  std::vector<Var> params = vae.parameters();
  std::vector<char> had(params.size());
  for (size_t k = 0; k < params.size(); ++k) {
    had[k] = params[k].requires_grad();
    params[k].set_requires_grad(false);
  }
  struct Restore {
    std::vector<Var>& p;
    std::vector<char>& h;
    ~Restore() {
      for (size_t k = 0; k < p.size(); ++k) p[k].set_requires_grad(h[k] != 0);
    }
  } restore{params, had};
  // The decoder's deterministic function (no dropout), whatever mode it is in.
  const bool was_training = vae.training();
  vae.eval();
  struct RestoreMode {
    RelationVae& v;
    bool on;
    ~RestoreMode() { v.train(on); }
  } restore_mode{vae, was_training};

  EnableGradGuard grad_on;
  Var z(latents.clone(), /*requires_grad=*/true);
  Var l = relation_ce(vae.decode(z, target.nodes), target, vae.config());
  if (loss) *loss = l.value()[0];
  l.backward();
  return z.has_grad() ? z.grad().clone() : Tensor::zeros(latents.shape());
}

}  // namespace caslayout::relation
