#pragma once
// Shared pieces of the relation-VAE tests: a hand-made bedroom graph whose every
// edge is known, tiny model configs, and a node permutation of whole batches.
#include <string>
#include <vector>

#include "data/layout.h"
#include "data/normalize.h"
#include "data/vocab.h"
#include "relation/relations.h"
#include "relation/vae_batch.h"
#include "relation/vae_config.h"

namespace caslayout::relation::test {

// Bedroom with a bed, two nightstands, a wardrobe without any edge, and two walls.
// Nodes: 0 double_bed, 1 nightstand_1, 2 nightstand_2, 3 wardrobe, 4 wall_1, 5 wall_2.
inline data::Room hand_room() {
  data::Room r;
  r.uid = "hand_bedroom";
  r.room_type = "bedroom";
  r.floor_polygon = {{-2, -2}, {2, -2}, {2, 2}, {-2, 2}};
  auto object = [](const std::string& label, double x, double y) {
    data::Object o;
    o.label = label;
    o.obb.cx = x;
    o.obb.cy = y;
    o.obb.hx = o.obb.hy = o.obb.hz = 0.4;
    o.obb.cz = 0.4;
    return o;
  };
  r.objects = {object("double_bed", 0, 1), object("nightstand", 1, 1.5), object("nightstand", -1, 1.5),
               object("wardrobe", 1.5, -1.5)};
  data::Element w1, w2;
  w1.obb.cx = 0, w1.obb.cy = 2, w1.obb.hx = 2, w1.obb.cz = 1.4, w1.obb.hz = 1.4, w1.obb.theta = 3.14159265;
  w2.obb.cx = 2, w2.obb.cy = 0, w2.obb.hx = 2, w2.obb.cz = 1.4, w2.obb.hz = 1.4, w2.obb.theta = 1.5707963;
  r.elements = {w1, w2};
  return r;
}

inline RelationGraph hand_graph() {
  RelationGraph g;
  g.room_uid = "hand_bedroom";
  g.room_type = "bedroom";
  auto node = [](const std::string& id, const std::string& label, NodeKind k, int src) {
    Node n;
    n.id = id;
    n.label = label;
    n.kind = k;
    n.source = src;
    return n;
  };
  g.nodes = {node("double_bed_1", "double_bed", NodeKind::Furniture, 0),
             node("nightstand_1", "nightstand", NodeKind::Furniture, 1),
             node("nightstand_2", "nightstand", NodeKind::Furniture, 2),
             node("wardrobe_1", "wardrobe", NodeKind::Furniture, 3),
             node("wall_1", "wall", NodeKind::Wall, 0),
             node("wall_2", "wall", NodeKind::Wall, 1)};
  g.edges = {{1, 0, Category::Direction, int(Direction::Left)},
             {2, 0, Category::Direction, int(Direction::Right)},
             {1, 0, Category::Distance, int(Distance::Attach)},
             {2, 0, Category::Distance, int(Distance::Attach)},
             {1, 0, Category::Alignment, int(Alignment::Edge)},
             {1, 2, Category::Symmetry, int(Symmetry::Symmetric)},
             {0, 4, Category::ArchDistance, int(Distance::Attach)},
             {1, 4, Category::ArchDistance, int(Distance::Attach)},
             {2, 5, Category::ArchDistance, int(Distance::Adjacent)}};
  g.sort_edges();
  return g;
}

inline data::Bounds unit_bounds() {
  data::Bounds b;
  b.ground = 3;
  b.z_lo = 0, b.z_hi = 3;
  b.size_lo = {0, 0, 0};
  b.size_hi = {3, 1, 3};
  return b;
}

// A small network for gradient and invariance tests.
inline VaeConfig tiny_config(int vocab_size, int n_max, int d = 16) {
  VaeConfig c;
  c.vocab_size = vocab_size;
  c.n_max = n_max;
  c.d_model = d;
  c.heads = 2;
  c.enc_blocks = 2;
  c.dec_blocks = 1;
  c.ffn_hidden = 2 * d;
  c.head_hidden = d;
  c.latent_dim = 4;
  c.slot_code_dim = 4;
  return c;
}

// Batch with positions reordered: new position p holds old position perm[p].
inline VaeBatch permute_batch(const VaeBatch& in, const std::vector<int>& perm) {
  VaeBatch out = in;
  const int64_t B = in.B, N = in.N;
  auto rows = [&](const Tensor& src, int64_t width) {
    Tensor dst = src.clone();
    for (int64_t b = 0; b < B; ++b)
      for (int64_t p = 0; p < N; ++p)
        for (int64_t k = 0; k < width; ++k)
          dst[(b * N + p) * width + k] = src[(b * N + perm[size_t(p)]) * width + k];
    return dst;
  };
  out.nodes.type_onehot = rows(in.nodes.type_onehot, in.nodes.type_onehot.size(2));
  out.nodes.slot_code = rows(in.nodes.slot_code, in.nodes.slot_code.size(2));
  out.nodes.obb = rows(in.nodes.obb, kObbDim);
  out.nodes.node_mask = rows(in.nodes.node_mask, 1);
  const int64_t E = in.edge_tokens.size(3);
  out.edge_tokens = in.edge_tokens.clone();
  out.edge_mask = in.edge_mask.clone();
  for (int64_t b = 0; b < B; ++b)
    for (int64_t p = 0; p < N; ++p)
      for (int64_t q = 0; q < N; ++q) {
        const int64_t dst = (b * N + p) * N + q, src = (b * N + perm[size_t(p)]) * N + perm[size_t(q)];
        out.edge_mask[dst] = in.edge_mask[src];
        for (int64_t e = 0; e < E; ++e) out.edge_tokens[dst * E + e] = in.edge_tokens[src * E + e];
        for (size_t c = 0; c < out.targets.size(); ++c) out.targets[c][dst] = in.targets[c][src];
      }
  for (int64_t b = 0; b < B; ++b)
    for (int64_t p = 0; p < N; ++p) {
      out.slot[b * N + p] = in.slot[b * N + perm[size_t(p)]];
      out.kind[b * N + p] = in.kind[b * N + perm[size_t(p)]];
    }
  return out;
}

}  // namespace caslayout::relation::test
