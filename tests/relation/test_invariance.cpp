// Rigid-motion invariance: turning and moving a whole room by any angle leaves
// every relation unchanged, because every relation is measured in the reference
// object's own frame.
#include <catch2/catch.hpp>
#include <map>
#include <set>
#include <tuple>

#include "relation/extract.h"
#include "relation_test_util.h"

using namespace caslayout;
using namespace caslayout::relation;
using namespace caslayout::relation::test;

namespace {

data::Room rich_living_room() {
  std::vector<data::Object> o = {
      obj("multi_seat_sofa", -2.0, -1.5, 1.0, 0.46, 0, 0, 0.4, "sofa"),
      obj("coffee_table", -2.0, -0.5, 0.6, 0.3, 0, 0, 0.22, "ct"),
      obj("armchair", -3.3, -0.5, 0.4, 0.4, -kPi / 2, 0, 0.4, "ac"),
      obj("armchair", -0.7, -0.5, 0.4, 0.4, kPi / 2, 0, 0.4, "ac"),
      obj("tv_stand", -2.0, 1.31, 0.9, 0.25, kPi, 0, 0.3, "tv"),
      obj("corner_side_table", -3.4, -1.6, 0.25, 0.25, 0.1, 0, 0.3, "cst"),
      obj("pendant_lamp", 2.0, 0.02, 0.3, 0.3, 0.4, 2.2, 0.2, "pl"),
      obj("ceiling_lamp", -2.05, -0.5, 0.3, 0.3, 0, 2.6, 0.1, "cl"),
      obj("bookshelf", 3.5, -2.0, 0.4, 0.2, kPi / 2, 0, 1.0, "bs"),
      obj("cabinet", -3.5, 2.0, 0.4, 0.25, kPi, 0, 0.5, "cab"),
      obj("dining_table", 2.0, 0, 0.8, 0.45, 0.05, 0, 0.375, "dt"),
      obj("dining_chair", 1.65, 0.76, 0.22, 0.25, kPi + 0.05, 0, 0.45, "dc"),
      obj("dining_chair", 2.35, 0.77, 0.22, 0.25, kPi, 0, 0.45, "dc"),
      obj("dining_chair", 1.62, -0.77, 0.22, 0.25, 0.02, 0, 0.45, "dc"),
      obj("dining_chair", 2.35, -0.79, 0.22, 0.25, 0, 0, 0.45, "dc"),
      obj("stool", 2.83, 0.05, 0.2, 0.2, 0.7, 0, 0.25, "st"),
      obj("stool", -1.75, -0.45, 0.15, 0.15, 0.2, 0, 0.18, "st2"),  // under the coffee table
      obj("console_table", 3.0, 2.3, 0.6, 0.2, kPi, 0, 0.4, "cons")};
  // Millimetre offsets keep every test away from exact threshold values (a gap of
  // exactly 0.05 m can land on either side of the 0.05 m tolerance once turned).
  for (size_t i = 0; i < o.size(); ++i) {
    o[i].obb.cx += 0.0031 * std::sin(1.7 * double(i));
    o[i].obb.cy += 0.0027 * std::cos(2.3 * double(i));
  }
  data::Room r = room("livingroom", o, 4, 3);
  r.elements = {element(data::ElementKind::Wall, 0, -3, 4, 0),
                element(data::ElementKind::Wall, 4, 0, 3, -kPi / 2),
                element(data::ElementKind::Wall, 0, 3, 4, kPi),
                element(data::ElementKind::Wall, -4, 0, 3, kPi / 2),
                element(data::ElementKind::Door, -4, 1.5, 0.45, kPi / 2),
                element(data::ElementKind::Window, 1.0, 3, 0.9, kPi, 0.9, 2.2),
                element(data::ElementKind::Window, 4, -1.0, 0.6, -kPi / 2, 0.9, 2.2)};
  return r;
}

// Edges keyed by the objects' stored indices (ids may renumber when x/y order
// changes), with element nodes keyed by their kind and index.
using Key =
    std::tuple<int, int, int, int, int>;  // subj source, ref kind, ref source, category, value
std::map<std::tuple<int, int, int, int>, int> edge_map(const RelationGraph& g) {
  std::map<std::tuple<int, int, int, int>, int> m;
  for (const auto& e : g.edges) {
    const Node& a = g.nodes[size_t(e.subj)];
    const Node& b = g.nodes[size_t(e.ref)];
    m[{a.source, int(b.kind), b.source, int(e.cat)}] = e.sub;
  }
  return m;
}

bool same_shape(const data::Object& a, const data::Object& b) {
  return a.label == b.label && std::abs(a.obb.hx * a.obb.hy - b.obb.hx * b.obb.hy) < 1e-9;
}

// Every relation of g0 is in g1 with the same value, with the same subject and
// reference; a pair of indistinguishable objects (same class and footprint, each
// as far in front of and to the left of the other) may take the other orientation.
void require_same_relations(const data::Room& r, const RelationGraph& g0, const RelationGraph& g1) {
  const auto m0 = edge_map(g0), m1 = edge_map(g1);
  for (const auto& kv : m1) {
    const auto& [s, kind, ref, cat] = kv.first;
    INFO("edge " << s << " -> " << node_kind_name(NodeKind(kind)) << " " << ref << " category "
                 << cat << " value " << kv.second << " appeared");
    CHECK((m0.count(kv.first) || m0.count({ref, kind, s, cat})));
  }
  for (const auto& kv : m0) {
    const auto& [s, kind, ref, cat] = kv.first;
    INFO("edge " << s << " -> " << node_kind_name(NodeKind(kind)) << " " << ref << " category "
                 << cat << " value " << kv.second);
    auto it = m1.find(kv.first);
    if (it == m1.end() && kind == int(NodeKind::Furniture) &&
        same_shape(r.objects[size_t(s)], r.objects[size_t(ref)]))
      it = m1.find({ref, kind, s, cat});
    REQUIRE(it != m1.end());
    CHECK(it->second == kv.second);
  }
  CHECK(m0.size() == m1.size());
}

}  // namespace

TEST_CASE("invariance: turning and moving a whole room leaves every relation unchanged",
          "[relation]") {
  const RelationExtractor ex(config("livingroom"));
  const data::Room r0 = rich_living_room();
  for (GraphKind kind : {GraphKind::Sparse, GraphKind::Dense}) {
    const RelationGraph g0 = ex.extract(r0, kind);
    REQUIRE(g0.edges.size() > 100);
    // The scene exercises every furniture value the layout can show.
    std::set<std::pair<int, int>> values;
    for (const auto& e : g0.edges) values.insert({int(e.cat), e.sub});
    for (Category c : {Category::Direction, Category::Distance, Category::Alignment})
      for (int v = 1; v <= num_values(c); ++v) {
        if (kind == GraphKind::Sparse && c == Category::Direction && v == int(Direction::Above))
          continue;  // lamps, the only objects above others, keep alignment only
        INFO(category_name(c) << " " << value_name(c, v));
        CHECK(values.count({int(c), v}));
      }
    CHECK(values.count({int(Category::Symmetry), 1}));
    for (double angle : {kPi / 2, kPi, -kPi / 2, 0.3, 1.234, 2.5, -2.0, 3.0}) {
      INFO("angle " << angle << " " << graph_kind_name(kind));
      const data::Room r1 = rigid_motion(r0, angle, 0.37, -1.9);
      const RelationGraph g1 = ex.extract(r1, kind);
      require_same_relations(r0, g0, g1);
      REQUIRE(g1.pairs.size() == g0.pairs.size());
    }
  }
}

TEST_CASE("invariance: walls taken from a turned floor polygon", "[relation]") {
  const RelationExtractor ex(config("livingroom"));
  data::Room r0 = rich_living_room();
  r0.elements.erase(r0.elements.begin(), r0.elements.begin() + 4);  // keep door and windows
  const RelationGraph g0 = ex.extract(r0, GraphKind::Sparse);
  for (double angle : {0.77, -2.9}) {
    const RelationGraph g1 = ex.extract(rigid_motion(r0, angle, -3, 5), GraphKind::Sparse);
    require_same_relations(r0, g0, g1);
  }
}
