#include "infer/latent_projection.h"

#include <algorithm>
#include <string>

#include "core/var.h"
#include "relation/vae_batch.h"
#include "relation/vae_model.h"

namespace caslayout::infer {

using relation::Node;
using relation::NodeKind;

namespace {

// The scene's nodes without edges (furniture in slot order, then elements), and the slot of each.
relation::RelationGraph scene_nodes(const ModelSet& ms, const SceneState& sc, std::vector<int>* slots) {
  relation::RelationGraph g;
  g.room_uid = sc.uid;
  g.room_type = ms.room_type();
  for (size_t n = 0; n < sc.slots.size(); ++n) {
    const Slot& s = sc.slots[n];
    if (s.kind != SlotKind::Furniture) continue;
    Node nd;
    nd.kind = NodeKind::Furniture;
    nd.label = ms.vocab().classes[static_cast<size_t>(s.type)];
    nd.source = static_cast<int>(g.nodes.size());
    nd.id = nd.label + "_" + std::to_string(nd.source);
    g.nodes.push_back(nd);
    slots->push_back(static_cast<int>(n));
  }
  const ElementNodes en = element_nodes(sc);
  for (size_t e = 0; e < en.nodes.size(); ++e) {
    g.nodes.push_back(en.nodes[e]);
    slots->push_back(en.slots[e]);
  }
  return g;
}

// S3 generated every latent of a scene without an input graph; a graph request's
// latents come from its graph (and S3 only fills added objects): left alone.
bool projectable(const SceneState& sc) {
  if (sc.req->graph) return false;
  bool any = false;
  for (const Slot& s : sc.slots)
    if (s.occupied()) {
      if (!s.latent_known) return false;
      any = true;
    }
  return any;
}

// The decoder's most likely value of every pair the category can hold; None adds no edge.
void add_decoded_edges(const relation::VaeLogits& logits, const relation::VaeBatch& vb, int64_t b,
                       relation::RelationGraph* g) {
  const int64_t N = vb.N;
  for (relation::Category c : relation::all_categories()) {
    const int K = relation::num_values(c) + 1;
    const float* l = logits[static_cast<size_t>(c)].value().data();
    const IndexTensor& target = vb.targets[static_cast<size_t>(c)];
    for (int64_t ij = 0; ij < N * N; ++ij) {
      const int64_t r = b * N * N + ij;
      if (target[r] == relation::kIgnoreTarget) continue;
      const int pred = static_cast<int>(std::max_element(l + r * K, l + (r + 1) * K) - (l + r * K));
      if (pred > 0)
        g->edges.push_back({static_cast<int>(ij / N), static_cast<int>(ij % N), c, pred});
    }
  }
  g->sort_edges();
}

}  // namespace

std::vector<relation::RelationGraph> project_generated_latents(const ModelSet& ms,
                                                               const std::vector<SceneState*>& batch) {
  std::vector<relation::RelationGraph> graphs(batch.size());
  std::vector<size_t> todo;
  for (size_t i = 0; i < batch.size(); ++i)
    if (projectable(*batch[i])) todo.push_back(i);
  if (todo.empty()) return graphs;

  std::vector<std::vector<int>> slots(todo.size());
  std::vector<relation::RelationGraph> g(todo.size());
  std::vector<relation::VaeRoom> rooms;
  for (size_t k = 0; k < todo.size(); ++k) g[k] = scene_nodes(ms, *batch[todo[k]], &slots[k]);
  for (size_t k = 0; k < todo.size(); ++k) rooms.push_back({&batch[todo[k]]->room, &g[k], slots[k]});

  NoGradGuard ng;
  const relation::VaeBatchSpec spec = vae_spec(ms);
  const relation::VaeBatch nodes_only = relation::make_vae_batch(rooms, spec);
  const int64_t N = nodes_only.N, L = diffusion::kRelLatentDims;
  Tensor z = Tensor::zeros({nodes_only.B, N, L});
  for (size_t k = 0; k < todo.size(); ++k)
    for (size_t p = 0; p < slots[k].size(); ++p) {
      const Slot& s = batch[todo[k]]->slots[static_cast<size_t>(slots[k][p])];
      for (int64_t q = 0; q < L; ++q)
        z[(static_cast<int64_t>(k) * N + static_cast<int64_t>(p)) * L + q] = s.latent[static_cast<size_t>(q)];
    }
  const relation::VaeLogits logits = ms.vae().decode(Var(z), nodes_only.nodes);
  for (size_t k = 0; k < todo.size(); ++k) add_decoded_edges(logits, nodes_only, static_cast<int64_t>(k), &g[k]);

  const relation::VaeBatch with_edges = relation::make_vae_batch(rooms, spec);
  const Tensor& mu = ms.vae().encode(with_edges).mu.value();
  const int64_t N2 = with_edges.N;
  for (size_t k = 0; k < todo.size(); ++k) {
    SceneState& sc = *batch[todo[k]];
    for (size_t p = 0; p < slots[k].size(); ++p) {
      Slot& s = sc.slots[static_cast<size_t>(slots[k][p])];
      for (int64_t q = 0; q < L; ++q)
        s.latent[static_cast<size_t>(q)] = mu[(static_cast<int64_t>(k) * N2 + static_cast<int64_t>(p)) * L + q];
    }
    graphs[todo[k]] = std::move(g[k]);
  }
  return graphs;
}

}  // namespace caslayout::infer
