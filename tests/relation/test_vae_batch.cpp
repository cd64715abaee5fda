// The relation VAE's batch form: node features, dense edge targets and tokens,
// slot ids, restriction to known nodes, decoding logits back to edges, configs.
#include <catch2/catch.hpp>

#include <set>

#include "nn/positional.h"
#include "relation/vae_batch.h"
#include "relation/vae_config.h"
#include "relation/vae_loss.h"
#include "vae_test_util.h"

using namespace caslayout;
using namespace caslayout::relation;
using namespace caslayout::relation::test;

namespace {

const data::Vocab& bedroom() { return data::builtin_vocab("bedroom"); }

VaeBatchSpec spec(int n_max = 16) {
  VaeBatchSpec s;
  s.vocab = &bedroom();
  s.element_bounds = unit_bounds();
  s.n_max = n_max;
  s.slot_code_dim = 4;
  return s;
}

}  // namespace

TEST_CASE("vae batch: node features, masks and padding", "[vae]") {
  const data::Room room = hand_room();
  const RelationGraph g = hand_graph();
  VaeBatchSpec s = spec();
  s.pad_to = 8;
  const VaeBatch vb = make_vae_batch({{&room, &g, {}}}, s);
  REQUIRE(vb.B == 1);
  REQUIRE(vb.N == 8);
  const int V = bedroom().num_node_types();
  CHECK(vb.nodes.type_onehot.shape() == Shape({1, 8, V}));
  CHECK(vb.edge_tokens.shape() == Shape({1, 8, 8, 2 * 4 + 5 + 16}));
  for (int k = 0; k < 8; ++k) {
    CHECK(vb.nodes.node_mask[k] == (k < 6 ? 1.f : 0.f));
    float sum = 0;
    for (int t = 0; t < V; ++t) sum += vb.nodes.type_onehot[k * V + t];
    CHECK(sum == 1.f);
  }
  CHECK(vb.nodes.type_onehot[0 * V + bedroom().class_index("double_bed")] == 1.f);
  CHECK(vb.nodes.type_onehot[4 * V + bedroom().element_type(data::ElementKind::Wall)] == 1.f);
  CHECK(vb.nodes.type_onehot[7 * V + bedroom().none_type()] == 1.f);
  CHECK(vb.kind[4] == int(NodeKind::Wall));
  CHECK(vb.kind[7] == -1);
  CHECK(vb.slot[5] == 5);  // positions are the slot ids by default
  CHECK(vb.slot[6] == -1);
  // Furniture carries no OBB; the first wall does: half sizes (2, 0, 1.4) of (3, 1, 3),
  // centre (0, 2, 1.4), yaw pi.
  for (int q = 0; q < kObbDim; ++q) CHECK(vb.nodes.obb[0 * kObbDim + q] == 0.f);
  const float* w = vb.nodes.obb.data() + 4 * kObbDim;
  const auto sz = unit_bounds().scale_size(room.elements[0].obb);
  const auto tr = unit_bounds().scale_translation(room.elements[0].obb);
  CHECK(w[0] == Approx(sz[0]));
  CHECK(w[3] == Approx(tr[0]));
  CHECK(w[4] == Approx(tr[1]));
  CHECK(w[6] == Approx(-1.0).margin(1e-6));
  CHECK(w[7] == Approx(0.0).margin(1e-6));
}

TEST_CASE("vae batch: dense targets hold edges, None on valid pairs and ignore elsewhere", "[vae]") {
  const data::Room room = hand_room();
  const RelationGraph g = hand_graph();
  VaeBatchSpec s = spec();
  s.pad_to = 7;
  const VaeBatch vb = make_vae_batch({{&room, &g, {}}}, s);
  const int N = 7;
  auto t = [&](Category c, int i, int j) { return vb.targets[size_t(c)][i * N + j]; };
  CHECK(t(Category::Direction, 1, 0) == int(Direction::Left));
  CHECK(t(Category::Direction, 0, 1) == 0);  // the reverse pair is a None target
  CHECK(t(Category::Direction, 3, 0) == 0);  // the wardrobe has no edge: None
  CHECK(t(Category::Direction, 1, 1) == kIgnoreTarget);
  CHECK(t(Category::Direction, 1, 4) == kIgnoreTarget);  // furniture category to a wall
  CHECK(t(Category::Direction, 6, 0) == kIgnoreTarget);  // padding
  CHECK(t(Category::Symmetry, 1, 2) == int(Symmetry::Symmetric));
  CHECK(t(Category::ArchDistance, 2, 5) == int(Distance::Adjacent));
  CHECK(t(Category::ArchDistance, 3, 4) == 0);
  CHECK(t(Category::ArchDistance, 4, 0) == kIgnoreTarget);  // element -> furniture
  CHECK(t(Category::ArchDistance, 0, 1) == kIgnoreTarget);  // furniture -> furniture
  CHECK(t(Category::ArchDistance, 4, 5) == kIgnoreTarget);  // element -> element
  // 4 furniture nodes: 12 ordered pairs per furniture category; 4 x 2 arch pairs.
  CHECK(vb.valid_pairs(Category::Direction) == 12);
  CHECK(vb.valid_pairs(Category::ArchDistance) == 8);
  CHECK(vb.edge_count(Category::Distance) == 2);
  CHECK(vb.edge_count(Category::ArchDistance) == 3);
}

TEST_CASE("vae batch: one merged token per pair with slot codes, categories and values", "[vae]") {
  const data::Room room = hand_room();
  const RelationGraph g = hand_graph();
  const VaeBatch vb = make_vae_batch({{&room, &g, {}}}, spec());
  const int64_t N = vb.N, P = 4, E = vb.edge_tokens.size(3);
  REQUIRE(N == 6);
  int edges = 0;
  for (int64_t ij = 0; ij < N * N; ++ij) edges += vb.edge_mask[ij] != 0.f;
  CHECK(edges == 6);  // 1->0, 2->0, 1->2, 0->4, 1->4, 2->5
  const float* tok = vb.edge_tokens.data() + (1 * N + 0) * E;  // nightstand_1 -> bed: 3 categories
  for (int64_t k = 0; k < P; ++k) {
    CHECK(tok[k] == vb.nodes.slot_code[1 * P + k]);
    CHECK(tok[P + k] == vb.nodes.slot_code[0 * P + k]);
  }
  const float* cat = tok + 2 * P;
  const float* sub = cat + kNumCategories;
  CHECK(cat[int(Category::Direction)] == 1.f);
  CHECK(cat[int(Category::Distance)] == 1.f);
  CHECK(cat[int(Category::Alignment)] == 1.f);
  CHECK(cat[int(Category::Symmetry)] == 0.f);
  float subs = 0;
  for (int k = 0; k < kNumSubcategories; ++k) subs += sub[k];
  CHECK(subs == 3.f);
  CHECK(sub[subcategory_index(Category::Direction, int(Direction::Left))] == 1.f);
  CHECK(sub[subcategory_index(Category::Distance, int(Distance::Attach))] == 1.f);
  CHECK(sub[subcategory_index(Category::Alignment, int(Alignment::Edge))] == 1.f);
  // No edge, no token.
  for (int64_t e = 0; e < E; ++e) CHECK(vb.edge_tokens[(0 * N + 1) * E + e] == 0.f);
}

TEST_CASE("vae batch: random and explicit slot ids", "[vae]") {
  const data::Room room = hand_room();
  const RelationGraph g = hand_graph();
  VaeBatchSpec s = spec(32);
  s.random_slots = true;
  Rng rng(3);
  std::set<int> seen_beyond;
  for (int rep = 0; rep < 20; ++rep) {
    const VaeBatch vb = make_vae_batch({{&room, &g, {}}}, s, &rng);
    std::set<int> ids;
    for (int k = 0; k < 6; ++k) {
      ids.insert(vb.slot[k]);
      CHECK(vb.slot[k] >= 0);
      CHECK(vb.slot[k] < 32);
      if (vb.slot[k] >= 6) seen_beyond.insert(vb.slot[k]);
    }
    CHECK(ids.size() == 6);  // without replacement
  }
  CHECK(seen_beyond.size() > 10);  // draws cover [0, n_max), not only the first positions

  s.random_slots = false;
  const VaeBatch vb = make_vae_batch({{&room, &g, {9, 3, 30, 0, 17, 5}}}, s);
  CHECK(vb.slot[2] == 30);
  const Tensor codes = nn::slot_positional_code(32, 4, 32);
  for (int k = 0; k < 4; ++k) CHECK(vb.nodes.slot_code[2 * 4 + k] == codes[30 * 4 + k]);
  CHECK_THROWS_AS(make_vae_batch({{&room, &g, {9, 3, 30, 0, 17, 9}}}, s), InputError);  // used twice
  CHECK_THROWS_AS(make_vae_batch({{&room, &g, {9, 3, 30, 0, 17}}}, s), InputError);     // one short
  CHECK_THROWS_AS(make_vae_batch({{&room, &g, {9, 3, 32, 0, 17, 5}}}, s), InputError);  // out of range

  s.use_slot_code = false;
  const VaeBatch off = make_vae_batch({{&room, &g, {}}}, s);
  for (int64_t i = 0; i < off.nodes.slot_code.numel(); ++i) CHECK(off.nodes.slot_code[i] == 0.f);
}

TEST_CASE("vae batch: bad graphs are input errors naming the room", "[vae]") {
  const data::Room room = hand_room();
  auto fails_with = [&](RelationGraph g, const std::string& part) {
    try {
      make_vae_batch({{&room, &g, {}}}, spec());
      FAIL("no error for " << part);
    } catch (const InputError& e) {
      INFO(e.what());
      CHECK(std::string(e.what()).find(part) != std::string::npos);
      CHECK(e.loc().field == "room hand_bedroom");
    }
  };
  RelationGraph g = hand_graph();
  g.edges.push_back({0, 9, Category::Direction, 1});
  fails_with(g, "node indices");
  g = hand_graph();
  g.edges.push_back({0, 1, Category::Distance, 4});
  fails_with(g, "value in 1..3");
  g = hand_graph();
  g.edges.push_back({0, 4, Category::Direction, 1});
  fails_with(g, "cannot join");
  g = hand_graph();
  g.edges.push_back({1, 0, Category::Direction, 2});
  fails_with(g, "two values");
  g = hand_graph();
  g.nodes[3].label = "spaceship";
  fails_with(g, "not in the vocabulary");
  g = hand_graph();
  CHECK_THROWS_AS(make_vae_batch({{nullptr, &g, {}}}, spec()), InputError);  // walls need a room
  CHECK_THROWS_AS(make_vae_batch({{&room, &g, {}}}, spec(5)), InputError);   // 6 nodes > n_max 5
}

TEST_CASE("vae batch: walls from the floor polygon when the room lists none", "[vae]") {
  data::Room room = hand_room();
  room.elements.clear();
  room.ceiling = 2.6;
  RelationGraph g = hand_graph();
  const auto cond = element_conditions(room, g, unit_bounds());
  // Node 4 = polygon edge 0: from (-2, -2) to (2, -2), centre (0, -2), yaw 0, floor to ceiling.
  data::Obb expect;
  expect.cx = 0, expect.cy = -2, expect.hx = 2, expect.hz = 1.3, expect.cz = 1.3;
  const auto t = unit_bounds().scale_translation(expect);
  CHECK(cond[4][4] == Approx(t[1]));
  CHECK(cond[4][6] == Approx(1.0));
  CHECK(cond[4][7] == Approx(0.0).margin(1e-7));
  for (float v : cond[0]) CHECK(v == 0.f);
}

TEST_CASE("vae batch: restrict_targets keeps only pairs of known nodes", "[vae]") {
  const data::Room room = hand_room();
  const RelationGraph g = hand_graph();
  const VaeBatch vb = make_vae_batch({{&room, &g, {}}}, spec());
  Tensor known = Tensor::zeros({1, vb.N});
  known[0] = known[1] = known[4] = 1.f;  // bed, nightstand_1, wall_1
  const VaeBatch r = restrict_targets(vb, known);
  const int N = vb.N;
  CHECK(r.targets[size_t(Category::Direction)][1 * N + 0] == int(Direction::Left));
  CHECK(r.targets[size_t(Category::Direction)][0 * N + 1] == 0);
  CHECK(r.targets[size_t(Category::Direction)][2 * N + 0] == kIgnoreTarget);
  CHECK(r.targets[size_t(Category::ArchDistance)][1 * N + 4] == int(Distance::Attach));
  CHECK(r.targets[size_t(Category::ArchDistance)][2 * N + 5] == kIgnoreTarget);
  CHECK(r.valid_pairs(Category::Direction) == 2);
  CHECK(vb.valid_pairs(Category::Direction) == 12);  // the original is untouched
}

TEST_CASE("vae: perfect logits decode back to the graph and score 100%", "[vae]") {
  const data::Room room = hand_room();
  const RelationGraph g = hand_graph();
  const VaeBatch vb = make_vae_batch({{&room, &g, {}}, {&room, &g, {}}}, spec());
  VaeLogits logits;
  for (Category c : all_categories()) {
    const int K = num_values(c) + 1;
    Tensor l = Tensor::zeros({vb.B, vb.N, vb.N, K});
    const auto& t = vb.targets[size_t(c)];
    for (int64_t r = 0; r < t.numel(); ++r) l[r * K + (t[r] < 0 ? 1 % K : t[r])] = 5.f;
    logits[size_t(c)] = Var(l);
  }
  CHECK(decoded_edges(logits, vb, 1) == g.edges);
  VaeAccuracy acc = relation_accuracy(logits, vb);
  CHECK(acc.overall() == 1.0);
  CHECK(acc.edge_overall() == 1.0);
  CHECK(acc.graphs_exact == 2);
  CHECK(acc.total[size_t(Category::Direction)] == 24);
  CHECK(acc.edge_total[size_t(Category::ArchDistance)] == 6);
  // One wrong pair: nightstand_1 -> bed predicted None.
  Tensor& d = logits[size_t(Category::Direction)].value();
  const int64_t row = (0 * vb.N + 1) * vb.N + 0;
  d[row * 7 + 0] = 9.f;
  acc = relation_accuracy(logits, vb);
  CHECK(acc.correct[size_t(Category::Direction)] == 23);
  CHECK(acc.edge_correct[size_t(Category::Direction)] == 3);
  CHECK(acc.graphs_exact == 1);
  CHECK(decoded_edges(logits, vb, 0).size() == g.edges.size() - 1);
}

TEST_CASE("vae config: JSON round trip and errors", "[vae]") {
  VaeConfig c;
  c.vocab_size = 25;
  c.n_max = 32;
  c.d_model = 64;
  c.use_slot_code = false;
  c.none_weight = 0.5;
  const VaeConfig r = vae_config_from_json(vae_config_to_json(c), "test");
  CHECK(vae_config_to_json(r) == vae_config_to_json(c));
  nlohmann::json j = vae_config_to_json(c);
  j["heads"] = 5;
  CHECK_THROWS_AS(vae_config_from_json(j, "test"), InputError);
  j = vae_config_to_json(c);
  j["latnt_dim"] = 8;
  CHECK_THROWS_AS(vae_config_from_json(j, "test"), InputError);
  j = vae_config_to_json(c);
  j["slot_code_dim"] = 7;
  CHECK_THROWS_AS(vae_config_from_json(j, "test"), InputError);
  j = vae_config_to_json(c);
  j["d_model"] = "wide";
  CHECK_THROWS_AS(vae_config_from_json(j, "test"), InputError);
}
