#include "relation/graph_noise.h"

#include <set>
#include <tuple>

namespace caslayout::relation {

namespace {

// A value of c other than `old` (any value when old is 0); c must have 2 or more
// values when old != 0 (symmetry, with one value, is removed instead).
int other_value(Category c, int old, std::mt19937_64& rng) {
  const int k = num_values(c);
  if (old == 0) return std::uniform_int_distribution<int>(1, k)(rng);
  const int v = std::uniform_int_distribution<int>(1, k - 1)(rng);
  return v >= old ? v + 1 : v;
}

}  // namespace

RelationGraph perturb_relation_values(const RelationGraph& g, const GraphNoise& noise, std::mt19937_64& rng) {
  RelationGraph out = g;
  out.edges.clear();
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  std::set<std::tuple<int, int, int>> held;  // (cat, subj, ref) with a value in g
  int removed = 0;
  for (const RelationEdge& e : g.edges) {
    held.insert({int(e.cat), e.subj, e.ref});  // kept, changed or removed: no addition may take its place
    if (unif(rng) >= noise.rate) {
      out.edges.push_back(e);
      continue;
    }
    if (num_values(e.cat) > 1 && unif(rng) < 0.5) {
      RelationEdge changed = e;
      changed.sub = other_value(e.cat, e.sub, rng);
      out.edges.push_back(changed);
    } else {
      ++removed;
    }
  }
  // Additions: random valid (cat, subj, ref) triples without a value; a bounded
  // number of draws, so a graph with few free pairs cannot loop.
  const int n = int(g.nodes.size());
  if (n >= 2) {
    std::uniform_int_distribution<int> node(0, n - 1);
    std::uniform_int_distribution<int> cat(0, kNumCategories - 1);
    int added = 0;
    for (int draw = 0; added < removed && draw < 50 * (removed + 1); ++draw) {
      const Category c = Category(cat(rng));
      const int s = node(rng), r = node(rng);
      if (s == r || !category_joins(c, g.nodes[size_t(s)].kind, g.nodes[size_t(r)].kind) || held.count({int(c), s, r}))
        continue;
      out.edges.push_back({s, r, c, other_value(c, 0, rng)});
      held.insert({int(c), s, r});
      ++added;
    }
  }
  out.sort_edges();
  return out;
}

}  // namespace caslayout::relation
