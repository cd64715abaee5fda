// Random edge edits for the relation VAE (relation/graph_noise.h).
#include <catch2/catch.hpp>

#include <set>
#include <tuple>

#include "relation/graph_noise.h"

using namespace caslayout::relation;

namespace {

// Four furniture nodes and two walls, with one edge of every category.
RelationGraph small_graph() {
  RelationGraph g;
  g.room_uid = "r";
  g.room_type = "bedroom";
  for (int i = 0; i < 4; ++i) g.nodes.push_back({"chair_" + std::to_string(i), "chair", NodeKind::Furniture, i});
  for (int i = 0; i < 2; ++i) g.nodes.push_back({"wall_" + std::to_string(i), "wall", NodeKind::Wall, i});
  g.edges = {{0, 1, Category::Direction, 1}, {1, 0, Category::Direction, 2}, {0, 2, Category::Distance, 2},
             {2, 3, Category::Alignment, 1}, {0, 3, Category::Symmetry, 1},  {0, 4, Category::ArchDistance, 1},
             {3, 5, Category::ArchDistance, 3}};
  g.sort_edges();
  return g;
}

}  // namespace

TEST_CASE("graph noise: rate 0 keeps the graph", "[relation]") {
  const RelationGraph g = small_graph();
  std::mt19937_64 rng(3);
  CHECK(perturb_relation_values(g, GraphNoise{0.0}, rng) == g);
}

TEST_CASE("graph noise: edited graphs stay valid and differ from the input", "[relation]") {
  const RelationGraph g = small_graph();
  std::mt19937_64 rng(5);
  int changed = 0, total_edges = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const RelationGraph p = perturb_relation_values(g, GraphNoise{0.5}, rng);
    CHECK(p.nodes == g.nodes);
    changed += p.edges != g.edges;
    total_edges += int(p.edges.size());
    std::set<std::tuple<int, int, int>> seen;
    for (const RelationEdge& e : p.edges) {
      INFO("edge " << e.subj << " -> " << e.ref << " category " << category_name(e.cat) << " value " << e.sub);
      CHECK(seen.insert({int(e.cat), e.subj, e.ref}).second);  // one value per pair and category
      CHECK(e.sub >= 1);
      CHECK(e.sub <= num_values(e.cat));
      CHECK(e.subj != e.ref);
      CHECK(p.nodes[size_t(e.subj)].kind == NodeKind::Furniture);
      const bool ref_furniture = p.nodes[size_t(e.ref)].kind == NodeKind::Furniture;
      CHECK(ref_furniture == (e.cat != Category::ArchDistance));
    }
    RelationGraph sorted = p;
    sorted.sort_edges();
    CHECK(sorted.edges == p.edges);
  }
  CHECK(changed > 150);  // at rate 0.5 nearly every graph of 7 edges changes
  // Removals and additions balance (additions can only fall short): the edge
  // count stays near 7 on average, within sampling noise.
  CHECK(double(total_edges) / 200 > 5.5);
  CHECK(double(total_edges) / 200 < 7.5);
}

TEST_CASE("graph noise: an edited value is another value of the category", "[relation]") {
  RelationGraph g = small_graph();
  g.edges = {{0, 1, Category::Direction, 3}};
  std::mt19937_64 rng(11);
  int kept_pair_new_value = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const RelationGraph p = perturb_relation_values(g, GraphNoise{1.0}, rng);
    for (const RelationEdge& e : p.edges)
      if (e.subj == 0 && e.ref == 1 && e.cat == Category::Direction) {
        CHECK(e.sub != 3);
        ++kept_pair_new_value;
      }
  }
  CHECK(kept_pair_new_value > 100);  // about half of the edits change the value (the rest remove it)
}
