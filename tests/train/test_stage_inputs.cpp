// Stage inputs and targets from a batch, per StageSpec (docs/design/cascade.md §1, §4, §8):
// what is noised, held clean, zeroed and weighted, and the IS normalisation of
// the ε loss (summed over a slot's channels, divided by the valid slots).
#include <catch2/catch.hpp>

#include "core/ops/loss.h"
#include "diffusion/sampler_random.h"
#include "diffusion/stage_spec.h"
#include "train/stage_inputs.h"
#include "train/train_data.h"
#include "train_test_util.h"

using namespace caslayout;
using namespace caslayout::train;
using diffusion::Field;
using diffusion::StageId;

namespace {

struct Fixture {
  TrainConfig cfg = testing::tiny_config();
  diffusion::Schedule schedule{cfg.schedule};
  TrainData data{cfg, cfg.model.denoiser.n_max, TrainDataOptions{false, true, "", ""}, nullptr};
};

Fixture& fx() {
  static Fixture f;
  return f;
}

Var latents_for(const data::NodeBatch& nb, uint64_t seed) {
  Rng rng(seed);
  Tensor t({nb.B, nb.N, diffusion::kRelLatentDims});
  for (int64_t i = 0; i < t.numel(); ++i) t[i] = rng.normal();
  return Var(t);
}

}  // namespace

TEST_CASE("stage inputs: loss and noise only where the spec and the slot allow", "[train][inputs]") {
  Fixture& f = fx();
  TrainBatch tb = f.data.train_batch(3, 16);
  const data::NodeBatch& nb = tb.nodes;
  const int V = nb.V;
  for (StageId id : diffusion::all_stages()) {
    const auto& spec = diffusion::stage_spec(id);
    INFO(spec.name);
    diffusion::SeededRandom noise(11);
    StageObjective obj{&f.schedule, f.cfg.objective, f.cfg.time_input};
    Var rl = latents_for(nb, 5);
    StageTargets st = make_stage_targets(spec, nb, V, obj, rl, noise);
    const int W = diffusion::noised_width(spec, V);
    REQUIRE(st.weight.shape() == Shape({nb.B, nb.N, W}));
    int64_t slots_with_weight = 0;
    for (int64_t s = 0; s < nb.B * nb.N; ++s) {
      const bool element = nb.element_mask[s] > 0.5f, furniture = nb.furniture_mask[s] > 0.5f;
      const bool kept = nb.known_mask[s] > 0.5f;
      bool any = false;
      for (int c = 0; c < W; ++c) any = any || st.weight[s * W + c] != 0.f;
      slots_with_weight += any;
      if (kept) REQUIRE_FALSE(any);  // completion-kept furniture carries no loss
      if (spec.noise_padding_slots) {
        // S1: furniture and padding slots, never building elements.
        REQUIRE(any == (!element && !kept));
      } else if (spec.noised.has(Field::RelLatent)) {
        // S3: every graph node's latent (furniture and elements), no padding.
        REQUIRE(any == ((furniture && !kept) || element));
      } else if (spec.noised.has(Field::Translation)) {
        REQUIRE(any == (furniture && !kept));
      } else {
        // S2 without feature codes: the sizes of furniture only.
        REQUIRE(any == (furniture && !kept));
        for (int c = 3; c < W; ++c) REQUIRE(st.weight[s * W + c] == 0.f);
      }
    }
    REQUIRE(st.valid_slots == slots_with_weight);
    REQUIRE(st.arch_count > 0);
    // Attention: S1 lets every slot take part; later stages only the room's nodes.
    for (int64_t s = 0; s < nb.B * nb.N; ++s)
      REQUIRE(st.input.slot_mask[s] == (spec.noise_padding_slots ? 1.f : nb.slot_mask[s]));
  }
}

TEST_CASE("stage inputs: given, zeroed and held-clean values", "[train][inputs]") {
  Fixture& f = fx();
  TrainBatch tb = f.data.train_batch(5, 16);
  const data::NodeBatch& nb = tb.nodes;
  diffusion::SeededRandom noise(3);
  StageObjective obj{&f.schedule, f.cfg.objective, f.cfg.time_input};
  // S1: translation is a zero placeholder except on elements (and kept furniture).
  StageTargets s1 = make_stage_targets(diffusion::stage_spec(StageId::Type), nb, nb.V, obj, Var(), noise);
  const Tensor& tr = s1.input.field(Field::Translation).value();
  const Tensor& cat = s1.input.field(Field::Category).value();
  int checked = 0;
  for (int64_t s = 0; s < nb.B * nb.N; ++s) {
    const bool element = nb.element_mask[s] > 0.5f, kept = nb.known_mask[s] > 0.5f;
    for (int q = 0; q < 3; ++q) REQUIRE(tr[s * 3 + q] == (element || kept ? nb.translation[s * 3 + q] : 0.f));
    if (element || kept) {
      // Held clean: the ±1 one-hot of the given type.
      for (int v = 0; v < nb.V; ++v) REQUIRE(cat[s * nb.V + v] == 2.f * nb.type_onehot[s * nb.V + v] - 1.f);
      ++checked;
    }
  }
  REQUIRE(checked > 0);
  // S4: relation latents are passed through as the same Var (co-training keeps the graph).
  Var rl = latents_for(nb, 9);
  StageTargets s4 = make_stage_targets(diffusion::stage_spec(StageId::Box), nb, nb.V, obj, rl, noise);
  REQUIRE(s4.input.field(Field::RelLatent).node() == rl.node());
  // Network time = the training index (time_input "index").
  for (int64_t b = 0; b < nb.B; ++b) REQUIRE(s4.input.t[b] == float(s4.t[size_t(b)]));
}

TEST_CASE("stage inputs: ε loss is summed over a slot's channels, divided by the valid slots", "[train][inputs]") {
  // A zero prediction scores Σ ε² / slots ≈ (channels per slot) — the IS normalisation;
  // averaging over channels instead would give ≈ 1.
  Fixture& f = fx();
  TrainBatch tb = f.data.train_batch(0, 32);
  diffusion::SeededRandom noise(21);
  StageObjective obj{&f.schedule, f.cfg.objective, f.cfg.time_input};
  StageTargets st = make_stage_targets(diffusion::stage_spec(StageId::Type), tb.nodes, tb.nodes.V, obj, Var(), noise);
  Var zero(Tensor::zeros(st.target.shape()));
  double l = masked_mse(zero, Var(st.target), st.weight, float(st.valid_slots)).value()[0];
  REQUIRE(st.valid_slots > 300);
  REQUIRE(l == Approx(tb.nodes.V).epsilon(0.08));
  // The arch-OBB target is (s3, t3, cos, sin) of each element slot.
  for (int64_t s = 0; s < tb.nodes.B * tb.nodes.N; ++s)
    if (tb.nodes.element_mask[s] > 0.5f) {
      REQUIRE(st.arch_target[s * 8 + 0] == tb.nodes.size[s * 3]);
      REQUIRE(st.arch_target[s * 8 + 5] == tb.nodes.translation[s * 3 + 2]);
      REQUIRE(st.arch_target[s * 8 + 7] == tb.nodes.rotation[s * 2 + 1]);
    }
}

TEST_CASE("train data: batches depend on (seed, step) only; slots follow the permutation", "[train][data]") {
  Fixture& f = fx();
  TrainBatch a = f.data.train_batch(7, 8), a2 = f.data.train_batch(7, 8), c = f.data.train_batch(8, 8);
  REQUIRE(a.nodes.type_index == a2.nodes.type_index);
  REQUIRE(a.nodes.translation == a2.nodes.translation);
  REQUIRE(a.room_ids == a2.room_ids);
  REQUIRE((a.room_ids != c.room_ids || a.nodes.type_index != c.nodes.type_index));
  // Slots are permuted: furniture is not always right after the elements.
  int moved = 0;
  for (int b = 0; b < a.nodes.B; ++b)
    for (int s = b * a.nodes.N + 1; s < (b + 1) * a.nodes.N; ++s)
      if (a.nodes.furniture_mask[s] > 0.5f && a.nodes.element_mask[s - 1] < 0.5f && a.nodes.furniture_mask[s - 1] < 0.5f)
        ++moved;
  REQUIRE(moved > 0);
}

TEST_CASE("train data: graph nodes land on the slots of their objects", "[train][data]") {
  TrainConfig cfg = testing::tiny_config();
  TrainData data(cfg, cfg.model.denoiser.n_max, TrainDataOptions{true, true, "", ""}, nullptr);
  TrainBatch tb = data.train_batch(2, 8);
  REQUIRE(tb.graphs.size() == 8);
  const data::Vocab& vocab = data.vocab();
  for (size_t b = 0; b < tb.graphs.size(); ++b) {
    const auto& g = *tb.graphs[b];
    const auto& room = tb.rooms[b];
    std::vector<int> seen(tb.nodes.N, 0);
    for (size_t k = 0; k < g.nodes.size(); ++k) {
      const int slot = tb.graph_slots[b][k];
      REQUIRE(slot >= 0);
      REQUIRE(slot < tb.nodes.N);
      REQUIRE(++seen[size_t(slot)] == 1);
      const size_t s = b * size_t(tb.nodes.N) + size_t(slot);
      if (g.nodes[k].kind == relation::NodeKind::Furniture) {
        // The slot holds this object: same class and the same scaled centre.
        const auto& o = room.objects[size_t(g.nodes[k].source)];
        REQUIRE(tb.nodes.type_index[s] == vocab.class_index(o.label));
        auto t = data.normalizer().furniture.scale_translation(o.obb);
        REQUIRE(tb.nodes.translation[s * 3] == t[0]);
        REQUIRE(tb.nodes.translation[s * 3 + 1] == t[1]);
      } else if (tb.nodes.element_mask[s] > 0.5f) {
        // Element nodes count their own kind: wall_k is the k-th wall of room.elements.
        const data::Element* found = nullptr;
        int seen_kind = 0;
        for (const auto& el : room.elements)
          if (relation::node_kind_name(g.nodes[k].kind) == std::string(data::element_kind_name(el.kind)) &&
              seen_kind++ == g.nodes[k].source)
            found = &el;
        REQUIRE(found != nullptr);
        const auto& e = *found;
        REQUIRE(tb.nodes.type_index[s] == vocab.element_type(e.kind));
        auto t = data.normalizer().elements.scale_translation(e.obb);
        REQUIRE(tb.nodes.translation[s * 3] == t[0]);
      } else {
        REQUIRE(tb.nodes.type_index[s] == vocab.none_type());  // a masked element
      }
    }
  }
}

TEST_CASE("train data: element nodes count their kind in room.elements; polygon walls take padding", "[train][data]") {
  // Walls, doors and windows interleaved, as raw 3D-FRONT rooms list them.
  data::Room room;
  room.uid = "hand_built";
  room.objects.resize(2);
  for (auto k : {data::ElementKind::Wall, data::ElementKind::Door, data::ElementKind::Wall, data::ElementKind::Window})
    room.elements.push_back(data::Element{k, data::Obb{}});
  auto node = [](relation::NodeKind kind, int source) {
    relation::Node n;
    n.kind = kind;
    n.source = source;
    n.id = std::string(relation::node_kind_name(kind)) + "_" + std::to_string(source + 1);
    return n;
  };
  using relation::NodeKind;
  relation::RelationGraph g;
  g.nodes = {node(NodeKind::Furniture, 1), node(NodeKind::Furniture, 0), node(NodeKind::Wall, 0),
             node(NodeKind::Wall, 1),      node(NodeKind::Door, 0),      node(NodeKind::Window, 0)};
  REQUIRE(graph_node_positions(room, g, 8) == std::vector<int>{5, 4, 0, 2, 1, 3});

  // A room listing no walls: the polygon's walls go to the first padding slots, after the furniture.
  room.elements = {data::Element{data::ElementKind::Window, {}}, data::Element{data::ElementKind::Door, {}}};
  g.nodes = {node(NodeKind::Furniture, 0), node(NodeKind::Wall, 0), node(NodeKind::Wall, 1),
             node(NodeKind::Door, 0), node(NodeKind::Window, 0)};
  REQUIRE(graph_node_positions(room, g, 8) == std::vector<int>{2, 4, 5, 1, 0});
  REQUIRE_THROWS_AS(graph_node_positions(room, g, 5), InputError);  // the second polygon wall has no slot
  g.nodes.push_back(node(NodeKind::Door, 1));                        // the room has one door only
  REQUIRE_THROWS_AS(graph_node_positions(room, g, 8), InputError);
}

TEST_CASE("train data: mirrored rooms carry the graph extracted from the mirrored layout", "[train][data]") {
  TrainConfig cfg = testing::tiny_config();
  cfg.augmentations.rotate_90 = false;  // compare the batch rooms with the mirrored source directly
  cfg.p_mirror = 1.0;
  TrainData data(cfg, cfg.model.denoiser.n_max, TrainDataOptions{true, true, "", ""}, nullptr);
  TrainConfig plain_cfg = cfg;
  plain_cfg.p_mirror = 0.0;
  TrainData plain(plain_cfg, plain_cfg.model.denoiser.n_max, TrainDataOptions{true, true, "", ""}, nullptr);
  const relation::RelationExtractor ex(*data.relation_config());
  TrainBatch tb = data.train_batch(2, 8), pb = plain.train_batch(2, 8);
  REQUIRE(tb.room_ids == pb.room_ids);
  int graphs_changed = 0;
  for (size_t b = 0; b < tb.graphs.size(); ++b) {
    const data::Room& src = data.rooms(Split::Train)[tb.room_ids[b]];
    const data::Room& room = tb.rooms[b];
    REQUIRE(room.objects.size() == src.objects.size());
    for (size_t k = 0; k < src.objects.size(); ++k) {
      CHECK(room.objects[k].obb.cx == -src.objects[k].obb.cx);
      CHECK(room.objects[k].obb.cy == src.objects[k].obb.cy);
      CHECK(room.objects[k].obb.theta == -src.objects[k].obb.theta);
    }
    // The graph is a fresh extraction from the mirrored room, not the stored one.
    const relation::RelationGraph fresh = ex.extract(room, relation::GraphKind::Sparse);
    CHECK(tb.graphs[b]->edges == fresh.edges);
    CHECK(tb.graphs[b] != pb.graphs[b]);
    const bool same = tb.graphs[b]->edges == pb.graphs[b]->edges;
    graphs_changed += same ? 0 : 1;
  }
  // Left and right swap: most bedrooms have some left/right relation.
  CHECK(graphs_changed > 0);
  // Validation batches are never mirrored.
  TrainBatch vb = data.val_batch(0, 4), pvb = plain.val_batch(0, 4);
  for (size_t b = 0; b < vb.rooms.size(); ++b) CHECK(vb.rooms[b].objects[0].obb.cx == pvb.rooms[b].objects[0].obb.cx);
}

TEST_CASE("train data: rooms with furniture dropped carry a freshly extracted graph", "[train][data]") {
  TrainConfig cfg = testing::tiny_config();
  cfg.augmentations.rotate_90 = false;  // compare the batch rooms with their source directly
  cfg.p_drop_furniture = 1.0;
  cfg.drop_furniture_rate = 0.5;
  TrainData data(cfg, cfg.model.denoiser.n_max, TrainDataOptions{true, true, "", ""}, nullptr);
  const relation::RelationExtractor ex(*data.relation_config());
  // Off until asked for (the recipe: the vae stage only).
  for (size_t b = 0; b < 8; ++b) {
    const TrainBatch tb = data.train_batch(0, 8);
    CHECK(tb.rooms[b].objects.size() == data.rooms(Split::Train)[tb.room_ids[b]].objects.size());
  }
  data.set_vae_augmentations(true);
  int shrunk = 0;
  for (int64_t step = 0; step < 3; ++step) {
    const TrainBatch tb = data.train_batch(step, 8);
    REQUIRE(tb.graphs.size() == tb.rooms.size());
    for (size_t b = 0; b < tb.rooms.size(); ++b) {
      const data::Room& src = data.rooms(Split::Train)[tb.room_ids[b]];
      const data::Room& room = tb.rooms[b];
      REQUIRE(!room.objects.empty());
      REQUIRE(room.objects.size() <= src.objects.size());
      // Every kept object is one of the source's, unchanged, in the source's order.
      size_t k = 0;
      for (const auto& o : room.objects) {
        while (k < src.objects.size() && !(src.objects[k].label == o.label && src.objects[k].obb.cx == o.obb.cx &&
                                           src.objects[k].obb.cy == o.obb.cy))
          ++k;
        CHECK(k < src.objects.size());
        ++k;
      }
      if (room.objects.size() < src.objects.size()) {
        ++shrunk;
        CHECK(tb.owned_graphs.size() > 0);
      }
      // The graph is the extractor's for the batch room, furniture nodes included.
      const relation::RelationGraph fresh = ex.extract(room, relation::GraphKind::Sparse);
      CHECK(tb.graphs[b]->edges == fresh.edges);
      CHECK(tb.graphs[b]->nodes == fresh.nodes);
      CHECK(tb.graph_slots[b].size() == fresh.nodes.size());
    }
    // The same step gives the same batch (resume stays exact).
    const TrainBatch again = data.train_batch(step, 8);
    for (size_t b = 0; b < tb.rooms.size(); ++b) CHECK(again.rooms[b].objects.size() == tb.rooms[b].objects.size());
  }
  CHECK(shrunk > 0);
  // Validation batches are never changed.
  TrainBatch vb = data.val_batch(0, 4);
  for (size_t b = 0; b < vb.rooms.size(); ++b)
    CHECK(vb.rooms[b].objects.size() == data.rooms(Split::Val)[vb.room_ids[b]].objects.size());
}

// Train data of the tiny config with relation-value noise on every train graph (half
// its edges edited) beside that of the plain config. TrainData keeps a reference to
// its config, so both configs live here with it.
struct NoisyAndPlain {
  TrainConfig noisy_cfg = [] {
    TrainConfig c = testing::tiny_config();
    c.p_relation_noise = 1.0;
    c.relation_noise_rate = 0.5;
    return c;
  }();
  TrainConfig plain_cfg = testing::tiny_config();
  TrainData data{noisy_cfg, noisy_cfg.model.denoiser.n_max, TrainDataOptions{true, true, "", ""}, nullptr};
  TrainData plain{plain_cfg, plain_cfg.model.denoiser.n_max, TrainDataOptions{true, true, "", ""}, nullptr};
};

TEST_CASE("train data: relation noise edits train graphs of the vae stage only", "[train][data]") {
  NoisyAndPlain both;
  TrainData &data = both.data, &plain = both.plain;
  // Off until asked for: the stored graphs.
  const TrainBatch off = data.train_batch(0, 8), ref = plain.train_batch(0, 8);
  for (size_t b = 0; b < off.graphs.size(); ++b) CHECK(off.graphs[b]->edges == ref.graphs[b]->edges);
  data.set_vae_augmentations(true);
  int edited = 0;
  for (int64_t step = 0; step < 3; ++step) {
    const TrainBatch tb = data.train_batch(step, 8), pb = plain.train_batch(step, 8);
    REQUIRE(tb.graphs.size() == pb.graphs.size());
    for (size_t b = 0; b < tb.graphs.size(); ++b) {
      // Same rooms and nodes; only edge values move.
      CHECK(tb.room_ids[b] == pb.room_ids[b]);
      CHECK(tb.graphs[b]->nodes == pb.graphs[b]->nodes);
      CHECK(tb.graph_slots[b] == pb.graph_slots[b]);
      edited += tb.graphs[b]->edges != pb.graphs[b]->edges;
    }
    const TrainBatch again = data.train_batch(step, 8);  // resume stays exact
    for (size_t b = 0; b < tb.graphs.size(); ++b) CHECK(again.graphs[b]->edges == tb.graphs[b]->edges);
  }
  CHECK(edited > 12);  // of 24 graphs at rate 0.5
  const TrainBatch vb = data.val_batch(0, 4), pvb = plain.val_batch(0, 4);
  for (size_t b = 0; b < vb.graphs.size(); ++b) CHECK(vb.graphs[b]->edges == pvb.graphs[b]->edges);
}

TEST_CASE("train data: edited graph copies sit beside the real graphs, which stay as they were", "[train][data]") {
  NoisyAndPlain both;
  TrainData &data = both.data, &plain = both.plain;
  CHECK(data.train_batch(0, 8).noisy_graphs.empty());  // off until asked for
  data.set_noisy_graph_copies(true);
  int edited = 0;
  for (int64_t step = 0; step < 3; ++step) {
    const TrainBatch tb = data.train_batch(step, 8), pb = plain.train_batch(step, 8);
    REQUIRE(tb.noisy_graphs.size() == tb.graphs.size());
    for (size_t b = 0; b < tb.graphs.size(); ++b) {
      // The rooms, real graphs and slots of a batch without copies ...
      CHECK(tb.room_ids[b] == pb.room_ids[b]);
      CHECK(tb.rooms[b].objects.size() == pb.rooms[b].objects.size());
      CHECK(tb.graphs[b]->edges == pb.graphs[b]->edges);
      CHECK(tb.graph_slots[b] == pb.graph_slots[b]);
      // ... and a copy with the same nodes, values edited.
      CHECK(tb.noisy_graphs[b]->nodes == tb.graphs[b]->nodes);
      edited += tb.noisy_graphs[b]->edges != tb.graphs[b]->edges;
    }
    const TrainBatch again = data.train_batch(step, 8);  // resume stays exact
    for (size_t b = 0; b < tb.graphs.size(); ++b) CHECK(again.noisy_graphs[b]->edges == tb.noisy_graphs[b]->edges);
  }
  CHECK(edited > 12);  // of 24 graphs at rate 0.5
  CHECK(data.val_batch(0, 4).noisy_graphs.empty());
}

TEST_CASE("stage inputs: size_weight scales the size channels' loss weight only", "[train][inputs]") {
  Fixture& f = fx();
  TrainBatch tb = f.data.train_batch(3, 16);
  const data::NodeBatch& nb = tb.nodes;
  const auto& spec = diffusion::stage_spec(StageId::Property);
  StageObjective plain{&f.schedule, f.cfg.objective, f.cfg.time_input};
  StageObjective weighted = plain;
  weighted.size_weight = 7.f;
  diffusion::SeededRandom n1(11), n2(11);
  const StageTargets a = make_stage_targets(spec, nb, nb.V, plain, Var(), n1);
  const StageTargets b = make_stage_targets(spec, nb, nb.V, weighted, Var(), n2);
  const int W = diffusion::noised_width(spec, nb.V);
  int64_t sized = 0;
  for (int64_t s = 0; s < nb.B * nb.N; ++s)
    for (int c = 0; c < W; ++c) {
      // Size is S2's first noised field (Field order): channels 0..2.
      const float want = c < 3 ? 7.f * a.weight[s * W + c] : a.weight[s * W + c];
      REQUIRE(b.weight[s * W + c] == want);
      sized += c < 3 && a.weight[s * W + c] != 0.f;
    }
  REQUIRE(sized > 0);
  REQUIRE(a.valid_slots == b.valid_slots);
  for (int64_t i = 0; i < a.target.numel(); ++i) REQUIRE(a.target[i] == b.target[i]);  // same draws
  // The box stage has no size channel: unchanged.
  diffusion::SeededRandom n3(11), n4(11);
  const auto& box = diffusion::stage_spec(StageId::Box);
  Var rl = latents_for(nb, 5);
  const StageTargets c = make_stage_targets(box, nb, nb.V, plain, rl, n3);
  const StageTargets d = make_stage_targets(box, nb, nb.V, weighted, rl, n4);
  for (int64_t i = 0; i < c.weight.numel(); ++i) REQUIRE(c.weight[i] == d.weight[i]);
}
