#include "relation/vae_batch.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"
#include "nn/positional.h"

namespace caslayout::relation {

namespace {

[[noreturn]] void room_error(const std::string& uid, const std::string& what) {
  throw InputError(SourceLoc{"", 0, 0, "room " + uid}, what);
}

data::ElementKind element_kind(NodeKind k) {
  switch (k) {
    case NodeKind::Wall:
      return data::ElementKind::Wall;
    case NodeKind::Door:
      return data::ElementKind::Door;
    default:
      return data::ElementKind::Window;
  }
}

// Floor-polygon edge k as a wall: from vertex k to k+1, +y pointing into the
// counter-clockwise polygon (as relation/extract_geometry's polygon walls), and
// floor-to-ceiling high like a listed wall element.
data::Obb polygon_wall(const data::Room& room, size_t k) {
  const auto& p0 = room.floor_polygon[k];
  const auto& p1 = room.floor_polygon[(k + 1) % room.floor_polygon.size()];
  const double dx = p1[0] - p0[0], dy = p1[1] - p0[1];
  data::Obb o;
  o.cx = 0.5 * (p0[0] + p1[0]);
  o.cy = 0.5 * (p0[1] + p1[1]);
  o.hx = 0.5 * std::sqrt(dx * dx + dy * dy);
  o.hy = 0;
  o.hz = 0.5 * room.ceiling;
  o.cz = o.hz;
  o.theta = std::atan2(-dy, dx);
  return o;
}

}  // namespace

int64_t VaeBatch::valid_pairs(Category c) const {
  const auto& t = targets[size_t(c)];
  return std::count_if(t.data.begin(), t.data.end(), [](int32_t v) { return v != kIgnoreTarget; });
}

int64_t VaeBatch::edge_count(Category c) const {
  const auto& t = targets[size_t(c)];
  return std::count_if(t.data.begin(), t.data.end(), [](int32_t v) { return v > 0; });
}

VaeBatchSpec vae_batch_spec(const VaeConfig& cfg, const data::Vocab& vocab, const data::Bounds& element_bounds) {
  CL_CHECK(vocab.num_node_types() == cfg.vocab_size, "vae_batch_spec: vocabulary ", vocab.source, " has ",
           vocab.num_node_types(), " node types, the VAE config ", cfg.vocab_size);
  VaeBatchSpec s;
  s.vocab = &vocab;
  s.element_bounds = element_bounds;
  s.n_max = cfg.n_max;
  s.slot_code_dim = cfg.slot_code_dim;
  s.use_slot_code = cfg.use_slot_code;
  s.harmonic_slot_code = cfg.slot_code == "harmonic";
  return s;
}

std::vector<std::array<float, kObbDim>> element_conditions(const data::Room& room, const RelationGraph& graph,
                                                           const data::Bounds& bounds) {
  // Elements of each kind in stored order: graph element nodes follow the same order.
  std::array<std::vector<const data::Obb*>, 3> listed;
  for (const auto& e : room.elements) listed[size_t(e.kind)].push_back(&e.obb);
  const bool walls_from_polygon = listed[0].empty() && room.floor_polygon.size() >= 3;
  std::array<size_t, 3> seen{};
  std::vector<std::array<float, kObbDim>> out(graph.nodes.size());
  for (size_t n = 0; n < graph.nodes.size(); ++n) {
    const Node& node = graph.nodes[n];
    out[n].fill(0.f);
    if (node.kind == NodeKind::Furniture) continue;
    const size_t k = size_t(element_kind(node.kind));
    const size_t idx = seen[k]++;
    data::Obb obb;
    if (k == 0 && walls_from_polygon) {
      if (idx >= room.floor_polygon.size())
        room_error(room.uid, "graph lists " + std::to_string(idx + 1) + " walls, the floor polygon has " +
                                 std::to_string(room.floor_polygon.size()) + " edges");
      obb = polygon_wall(room, idx);
    } else {
      if (idx >= listed[k].size())
        room_error(room.uid, std::string("graph lists more ") + node_kind_name(node.kind) +
                                 " nodes than the room's " + std::to_string(listed[k].size()));
      obb = *listed[k][idx];
    }
    const auto s = bounds.scale_size(obb), t = bounds.scale_translation(obb);
    out[n] = {s[0], s[1], s[2], t[0], t[1], t[2], float(std::cos(obb.theta)), float(std::sin(obb.theta))};
  }
  return out;
}

VaeBatch make_vae_batch(const std::vector<VaeRoom>& rooms, const VaeBatchSpec& spec, Rng* rng) {
  CL_CHECK(spec.vocab != nullptr && spec.n_max > 0 && spec.slot_code_dim > 0 && spec.slot_code_dim % 2 == 0,
           "make_vae_batch: incomplete VaeBatchSpec");
  CL_CHECK(!spec.random_slots || rng != nullptr, "make_vae_batch: random_slots needs an Rng");
  CL_CHECK(!rooms.empty(), "make_vae_batch: no rooms");
  const data::Vocab& vocab = *spec.vocab;
  VaeBatch vb;
  vb.B = int(rooms.size());
  int longest = 0;
  for (const auto& r : rooms) {
    CL_CHECK(r.graph != nullptr, "make_vae_batch: room without a graph");
    longest = std::max(longest, int(r.graph->nodes.size()));
  }
  const int limit = spec.pad_to > 0 ? std::min(spec.pad_to, spec.n_max) : spec.n_max;
  CL_CHECK(spec.pad_multiple > 0, "make_vae_batch: pad_multiple ", spec.pad_multiple);
  vb.N = spec.pad_to > 0 ? spec.pad_to
                         : std::max(1, (longest + spec.pad_multiple - 1) / spec.pad_multiple * spec.pad_multiple);
  const int64_t B = vb.B, N = vb.N, V = vocab.num_node_types(), P = spec.slot_code_dim;
  const int64_t E = 2 * P + kNumCategories + kNumSubcategories;

  vb.nodes.type_onehot = Tensor::zeros({B, N, V});
  vb.nodes.slot_code = Tensor::zeros({B, N, P});
  vb.nodes.obb = Tensor::zeros({B, N, kObbDim});
  vb.nodes.node_mask = Tensor::zeros({B, N});
  vb.slot = IndexTensor::full({B, N}, -1);
  vb.kind = IndexTensor::full({B, N}, -1);
  vb.edge_tokens = Tensor::zeros({B, N, N, E});
  vb.edge_mask = Tensor::zeros({B, N, N});
  for (auto& t : vb.targets) t = IndexTensor::full({B, N, N}, kIgnoreTarget);

  // Slot codes of all n_max slots, computed once.
  const Tensor codes = spec.harmonic_slot_code ? nn::harmonic_slot_code(spec.n_max, P)
                                               : nn::slot_positional_code(spec.n_max, P, double(spec.n_max));
  std::vector<int> all_slots(size_t(spec.n_max));

  for (int64_t b = 0; b < B; ++b) {
    const VaeRoom& vr = rooms[size_t(b)];
    const RelationGraph& g = *vr.graph;
    const std::string uid = g.room_uid.empty() && vr.room ? vr.room->uid : g.room_uid;
    vb.uids.push_back(uid);
    const int n = int(g.nodes.size());
    vb.num_nodes.push_back(n);
    if (n > limit)
      room_error(uid, "expected at most " + std::to_string(limit) + " nodes (n_max " + std::to_string(spec.n_max) +
                          (spec.pad_to > 0 ? ", pad_to " + std::to_string(spec.pad_to) : std::string()) +
                          "), found " + std::to_string(n));

    // Slot ids.
    std::vector<int> slots(static_cast<size_t>(n), 0);
    if (!vr.slots.empty()) {
      if (int(vr.slots.size()) != n)
        room_error(uid, "expected one slot per graph node (" + std::to_string(n) + "), found " +
                            std::to_string(vr.slots.size()));
      std::vector<char> used(size_t(spec.n_max), 0);
      for (int k = 0; k < n; ++k) {
        const int s = vr.slots[size_t(k)];
        if (s < 0 || s >= spec.n_max || used[size_t(s)])
          room_error(uid, "slot " + std::to_string(s) + " of node " + std::to_string(k) +
                              " is outside [0, n_max) or used twice");
        used[size_t(s)] = 1;
        slots[size_t(k)] = s;
      }
    } else if (spec.random_slots) {
      std::iota(all_slots.begin(), all_slots.end(), 0);
      // Partial Fisher-Yates: the first n entries are a uniform draw without replacement.
      for (int k = 0; k < n; ++k) {
        const int64_t r = k + rng->randint(spec.n_max - k);
        std::swap(all_slots[size_t(k)], all_slots[size_t(r)]);
        slots[size_t(k)] = all_slots[size_t(k)];
      }
    } else {
      std::iota(slots.begin(), slots.end(), 0);
    }

    // Nodes.
    bool has_elements = false;
    for (int k = 0; k < n; ++k) {
      const Node& node = g.nodes[size_t(k)];
      int type = -1;
      if (node.kind == NodeKind::Furniture) {
        type = vocab.class_index(node.label);
        if (type < 0)
          room_error(uid, "node " + node.id + ": class \"" + node.label + "\" is not in the vocabulary " +
                              vocab.source);
      } else {
        type = vocab.element_type(element_kind(node.kind));
        has_elements = true;
      }
      const int64_t p = b * N + k;
      vb.nodes.type_onehot[p * V + type] = 1.f;
      vb.nodes.node_mask[p] = 1.f;
      vb.slot[p] = slots[size_t(k)];
      vb.kind[p] = int(node.kind);
      if (spec.use_slot_code)
        std::copy_n(codes.data() + int64_t(slots[size_t(k)]) * P, P, vb.nodes.slot_code.data() + p * P);
    }
    for (int64_t k = n; k < N; ++k) vb.nodes.type_onehot[(b * N + k) * V + vocab.none_type()] = 1.f;
    if (has_elements) {
      if (!vr.room) room_error(uid, "graph has building-element nodes but no room gives their OBBs");
      const auto cond = element_conditions(*vr.room, g, spec.element_bounds);
      for (int k = 0; k < n; ++k)
        std::copy(cond[size_t(k)].begin(), cond[size_t(k)].end(), vb.nodes.obb.data() + (b * N + k) * kObbDim);
    }

    // Targets: None on every valid pair, then the edges.
    for (Category c : all_categories()) {
      auto& t = vb.targets[size_t(c)];
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
          if (i != j && category_joins(c, g.nodes[size_t(i)].kind, g.nodes[size_t(j)].kind))
            t[(b * N + i) * N + j] = 0;
    }
    for (const RelationEdge& e : g.edges) {
      const std::string where = "edge " + std::to_string(e.subj) + " -> " + std::to_string(e.ref) + " (" +
                                category_name(e.cat) + ")";
      if (e.subj < 0 || e.subj >= n || e.ref < 0 || e.ref >= n)
        room_error(uid, where + ": expected node indices in [0, " + std::to_string(n) + ")");
      if (e.sub < 1 || e.sub > num_values(e.cat))
        room_error(uid, where + ": expected a value in 1.." + std::to_string(num_values(e.cat)) + ", found " +
                            std::to_string(e.sub));
      const int64_t ij = (b * N + e.subj) * N + e.ref;
      int32_t& t = vb.targets[size_t(e.cat)][ij];
      if (t == kIgnoreTarget)
        room_error(uid, where + ": this category cannot join a " + node_kind_name(g.nodes[size_t(e.subj)].kind) +
                            " to a " + node_kind_name(g.nodes[size_t(e.ref)].kind));
      if (t != 0) room_error(uid, where + ": the pair has two values in this category");
      t = e.sub;
      float* tok = vb.edge_tokens.data() + ij * E;
      if (vb.edge_mask[ij] == 0.f) {
        vb.edge_mask[ij] = 1.f;
        std::copy_n(vb.nodes.slot_code.data() + (b * N + e.subj) * P, P, tok);
        std::copy_n(vb.nodes.slot_code.data() + (b * N + e.ref) * P, P, tok + P);
      }
      tok[2 * P + int(e.cat)] = 1.f;
      tok[2 * P + kNumCategories + subcategory_index(e.cat, e.sub)] = 1.f;
    }
  }
  return vb;
}

VaeBatch restrict_targets(const VaeBatch& batch, const Tensor& known) {
  CL_CHECK(known.shape() == Shape({batch.B, batch.N}), "restrict_targets: known ", known.shape().str(),
           " must be (", batch.B, ", ", batch.N, ")");
  VaeBatch out = batch;
  const int64_t N = batch.N;
  for (auto& t : out.targets) {
    for (int64_t b = 0; b < batch.B; ++b)
      for (int64_t i = 0; i < N; ++i)
        for (int64_t j = 0; j < N; ++j)
          if (known[b * N + i] == 0.f || known[b * N + j] == 0.f) t[(b * N + i) * N + j] = kIgnoreTarget;
  }
  return out;
}

}  // namespace caslayout::relation
