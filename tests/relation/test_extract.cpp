// Whole-room extraction: node ids, edge direction, building-element edges, the
// sparse rule (zones, anchors, repeated zones, lamps, others) and the dense graph.
#include <algorithm>
#include <catch2/catch.hpp>
#include <map>
#include <set>
#include <tuple>

#include "core/error.h"
#include "relation/extract.h"
#include "relation_test_util.h"

using namespace caslayout;
using namespace caslayout::relation;
using namespace caslayout::relation::test;

namespace {

const RelationExtractor& living() {
  static const RelationExtractor ex(config("livingroom"));
  return ex;
}
const RelationExtractor& bedroom() {
  static const RelationExtractor ex(config("bedroom"));
  return ex;
}

// Value of (subject id, reference id, category), 0 if absent.
int val(const RelationGraph& g, const std::string& a, const std::string& b, Category c) {
  const int ia = g.find(a), ib = g.find(b);
  REQUIRE(ia >= 0);
  REQUIRE(ib >= 0);
  return g.value(ia, ib, c);
}

// Categories with an edge between a and b, either way.
std::set<Category> cats_between(const RelationGraph& g, const std::string& a,
                                const std::string& b) {
  const int ia = g.find(a), ib = g.find(b);
  std::set<Category> out;
  for (const auto& e : g.edges)
    if ((e.subj == ia && e.ref == ib) || (e.subj == ib && e.ref == ia)) out.insert(e.cat);
  return out;
}

bool kept(const RelationGraph& g, const std::string& a, const std::string& b,
          uint8_t* mask = nullptr) {
  const int ia = g.find(a), ib = g.find(b);
  for (const auto& p : g.pairs)
    if ((p.subj == ia && p.ref == ib) || (p.subj == ib && p.ref == ia)) {
      if (mask) *mask = p.categories;
      return true;
    }
  return false;
}

// A dining set: a table at (x, y) and four chairs around it, facing it.
void dining_set(std::vector<data::Object>& objs, double x, double y) {
  objs.push_back(obj("dining_table", x, y, 0.8, 0.45, 0, 0, 0.375, "table-A"));
  objs.push_back(obj("dining_chair", x - 0.35, y + 0.75, 0.22, 0.25, kPi, 0, 0.45, "chair-A"));
  objs.push_back(obj("dining_chair", x + 0.35, y + 0.75, 0.22, 0.25, kPi, 0, 0.45, "chair-A"));
  objs.push_back(obj("dining_chair", x - 0.35, y - 0.75, 0.22, 0.25, 0, 0, 0.45, "chair-A"));
  objs.push_back(obj("dining_chair", x + 0.35, y - 0.75, 0.22, 0.25, 0, 0, 0.45, "chair-A"));
}

}  // namespace

TEST_CASE("extract: ids number each class in canonical order; nodes follow the stored order",
          "[relation]") {
  std::vector<data::Object> objs;
  dining_set(objs, 0, 0);
  auto r = room("livingroom", objs);
  const RelationGraph g = living().extract(r, GraphKind::Sparse);
  REQUIRE(g.num_furniture() == 5);
  CHECK(g.nodes[0].id == "dining_table_1");
  // Canonical order is class, then x, then y: chair (-0.35, -0.75) is dining_chair_1.
  CHECK(g.nodes[3].id == "dining_chair_1");
  CHECK(g.nodes[1].id == "dining_chair_2");
  CHECK(g.nodes[4].id == "dining_chair_3");
  CHECK(g.nodes[2].id == "dining_chair_4");
  for (int i = 0; i < 5; ++i) CHECK(g.nodes[size_t(i)].source == i);
  // The room lists no walls, so its four polygon edges are the walls.
  REQUIRE(g.nodes.size() == 9);
  CHECK(g.nodes[5].id == "wall_1");
  CHECK(g.nodes[8].kind == NodeKind::Wall);
}

TEST_CASE("extract: chairs relate to their table, which is the reference", "[relation]") {
  std::vector<data::Object> objs;
  dining_set(objs, 0, 0);
  const RelationGraph g = living().extract(room("livingroom", objs), GraphKind::Sparse);
  for (const char* chair :
       {"dining_chair_1", "dining_chair_2", "dining_chair_3", "dining_chair_4"}) {
    CHECK(val(g, chair, "dining_table_1", Category::Distance) == int(Distance::Attach));
    CHECK(val(g, "dining_table_1", chair, Category::Distance) == 0);  // one direction only
  }
  CHECK(val(g, "dining_chair_2", "dining_table_1", Category::Direction) == int(Direction::Front));
  CHECK(val(g, "dining_chair_1", "dining_table_1", Category::Direction) == int(Direction::Behind));
  // Chairs side by side share the y line; opposite chairs are mirror images.
  const std::set<Category> side = cats_between(g, "dining_chair_1", "dining_chair_3");
  CHECK(side.count(Category::Alignment));
  CHECK(side.count(Category::Symmetry));
  CHECK(cats_between(g, "dining_chair_1", "dining_chair_2").count(Category::Symmetry));
  // Equal chairs side by side: the reference is the one the other lies left of.
  CHECK(val(g, "dining_chair_3", "dining_chair_1", Category::Direction) == int(Direction::Left));
  CHECK(val(g, "dining_chair_3", "dining_chair_1", Category::Alignment) == int(Alignment::YCenter));
}

TEST_CASE(
    "extract: nightstands left and right of a bed, symmetric; a lamp above; others only to walls",
    "[relation]") {
  data::Room r = room("bedroom",
                      {obj("double_bed", 0, 0.9, 1.0, 1.1, 0, 0, 0.5, "bed"),
                       obj("nightstand", 1.3, 1.7, 0.25, 0.2, 0, 0, 0.3, "ns"),
                       obj("nightstand", -1.3, 1.7, 0.25, 0.2, 0, 0, 0.3, "ns"),
                       obj("pendant_lamp", 0.02, 0.9, 0.3, 0.3, 0, 2.3, 0.2, "lamp"),
                       obj("wardrobe", -4 + 0.3 + 0.05, -1.0, 1.0, 0.3, kPi / 2, 0, 1.1, "wd")},
                      4, 4);
  r.elements.push_back(element(data::ElementKind::Wall, 0, 2, 4, kPi));       // back wall y = 2
  r.elements.push_back(element(data::ElementKind::Wall, -4, 0, 2, kPi / 2));  // x = -4, facing +X
  r.elements.push_back(element(data::ElementKind::Door, 3.0, -2, 0.45, 0, 0, 2.1));  // front wall
  r.elements.push_back(element(data::ElementKind::Window, 4, 0, 0.8, -kPi / 2, 0.9, 2.2));
  const RelationGraph g = bedroom().extract(r, GraphKind::Sparse);
  // +X is the bed's own left.
  CHECK(val(g, "nightstand_2", "double_bed_1", Category::Direction) == int(Direction::Left));
  CHECK(val(g, "nightstand_1", "double_bed_1", Category::Direction) == int(Direction::Right));
  CHECK(val(g, "nightstand_1", "double_bed_1", Category::Distance) == int(Distance::Attach));
  CHECK(cats_between(g, "nightstand_1", "nightstand_2").count(Category::Symmetry));
  // The lamp: alignment only (x-center over the bed), no direction or distance.
  CHECK(cats_between(g, "pendant_lamp_1", "double_bed_1") ==
        std::set<Category>{Category::Alignment});
  CHECK(val(g, "pendant_lamp_1", "double_bed_1", Category::Alignment) == int(Alignment::XCenter));
  // The wardrobe ("others"): no furniture edges except the lamp's alignment (lamps
  // relate to everything), but its wall, door and window edges.
  for (const char* other : {"double_bed_1", "nightstand_1", "nightstand_2"}) {
    CHECK_FALSE(kept(g, "wardrobe_1", other));
    CHECK(cats_between(g, "wardrobe_1", other).empty());
  }
  uint8_t lamp_mask = 0;
  CHECK(kept(g, "wardrobe_1", "pendant_lamp_1", &lamp_mask));
  CHECK(lamp_mask == category_bit(Category::Alignment));
  CHECK(val(g, "wardrobe_1", "wall_2", Category::ArchDistance) == int(Distance::Attach));
  CHECK(val(g, "wardrobe_1", "door_1", Category::ArchDistance) == int(Distance::Distant));
  // Each object: one wall edge (its nearest wall) and one per door and window.
  for (int i = 0; i < g.num_furniture(); ++i) {
    int walls = 0, doors = 0, windows = 0;
    for (const auto& e : g.edges)
      if (e.subj == i && e.cat == Category::ArchDistance) {
        const NodeKind k = g.nodes[size_t(e.ref)].kind;
        walls += k == NodeKind::Wall;
        doors += k == NodeKind::Door;
        windows += k == NodeKind::Window;
      }
    CHECK(walls == 1);
    CHECK(doors == 1);
    CHECK(windows == 1);
  }
  CHECK(val(g, "double_bed_1", "wall_1", Category::ArchDistance) == int(Distance::Attach));
  CHECK(val(g, "nightstand_2", "window_1", Category::ArchDistance) == int(Distance::Distant));
}

TEST_CASE(
    "extract: a wardrobe attached to a wall, a sofa adjacent to a door, walls from the polygon",
    "[relation]") {
  data::Room r = room(
      "livingroom",
      {obj("wardrobe", 0, 2 - 0.3 - 0.05, 1.0, 0.3, kPi),
       obj("multi_seat_sofa", -1.0, -0.7, 1.0, 0.45, kPi / 2), obj("cabinet", 1.2, -0.8, 0.3, 0.3)},
      2, 2);
  r.elements.push_back(
      element(data::ElementKind::Door, -2, -0.7, 0.45, kPi / 2));  // on x = -2, inward +X
  const RelationGraph g = living().extract(r, GraphKind::Sparse);
  CHECK(val(g, "wardrobe_1", "wall_3", Category::ArchDistance) ==
        int(Distance::Attach));  // y = 2 edge
  // Sofa faces +X; its back (half-depth 0.45) is 0.55 m from the door at x = -2.
  CHECK(val(g, "multi_seat_sofa_1", "door_1", Category::ArchDistance) == int(Distance::Adjacent));
  CHECK(val(g, "cabinet_1", "door_1", Category::ArchDistance) == int(Distance::Distant));
  CHECK(val(g, "cabinet_1", "wall_2", Category::ArchDistance) ==
        int(Distance::Adjacent));  // x = 2, 0.5 m
}

TEST_CASE("sparse: two dining areas are two zone instances linked by their anchors", "[relation]") {
  std::vector<data::Object> objs;
  dining_set(objs, -2.5, 0);
  dining_set(objs, 2.5, 0);
  std::vector<ZoneInstance> inst;
  const RelationGraph g =
      living().extract(room("livingroom", objs, 5, 3), GraphKind::Sparse, &inst);
  int dining_instances = 0;
  for (const auto& z : inst)
    if (living().rules().zone(z.zone).name == "dining") {
      ++dining_instances;
      CHECK(z.anchors.size() == 1);
      CHECK(z.members.size() == 5);
    }
  CHECK(dining_instances == 2);
  // Tables (anchors) relate across areas; chairs only within their own area.
  CHECK(kept(g, "dining_table_1", "dining_table_2"));
  CHECK(val(g, "dining_table_1", "dining_table_2", Category::Distance) +
            val(g, "dining_table_2", "dining_table_1", Category::Distance) ==
        int(Distance::Distant));
  int chair_pairs_across = 0, chair_pairs_within = 0;
  for (const auto& p : g.pairs) {
    const auto& a = objs[size_t(p.subj)];
    const auto& b = objs[size_t(p.ref)];
    if (a.label != "dining_chair" || b.label != "dining_chair") continue;
    if ((a.obb.cx < 0) == (b.obb.cx < 0))
      ++chair_pairs_within;
    else
      ++chair_pairs_across;
  }
  CHECK(chair_pairs_within == 12);  // 6 pairs per area
  CHECK(chair_pairs_across == 0);
  // Each chair has a relation to its own table only.
  for (const auto& p : g.pairs) {
    const auto& a = objs[size_t(p.subj)];
    const auto& b = objs[size_t(p.ref)];
    if (a.label == "dining_chair" && b.label == "dining_table")
      CHECK((a.obb.cx < 0) == (b.obb.cx < 0));
  }
  // The dense graph keeps every pair.
  const RelationGraph d = living().extract(room("livingroom", objs, 5, 3), GraphKind::Dense);
  CHECK(d.pairs.size() == 45);
}

TEST_CASE("sparse: with one instance per zone the prompt rule is reproduced exactly",
          "[relation]") {
  // Lounging (sofa, coffee table, armchair, tv stand, stool, chinese chair), dining
  // (table, chairs), lamps and others in one room; the corner table joins the coffee
  // table's lounging instance (0.7 m apart).
  std::vector<data::Object> objs = {obj("multi_seat_sofa", -2.0, -1.5, 1.0, 0.45),
                                    obj("coffee_table", -2.0, -0.5, 0.6, 0.3),
                                    obj("armchair", -3.3, -0.5, 0.4, 0.4, -kPi / 2),
                                    obj("tv_stand", -2.0, 1.3, 0.9, 0.25, kPi),
                                    obj("stool", -0.9, -0.2, 0.2, 0.2),
                                    obj("chinese_chair", 0.2, -1.8, 0.3, 0.3),
                                    obj("corner_side_table", -3.4, -1.5, 0.25, 0.25),
                                    obj("pendant_lamp", 2.0, 0, 0.3, 0.3, 0, 2.2, 0.2),
                                    obj("ceiling_lamp", -2.0, -0.5, 0.3, 0.3, 0, 2.6, 0.1),
                                    obj("bookshelf", 3.5, -2.0, 0.4, 0.2, kPi / 2),
                                    obj("cabinet", -3.5, 2.0, 0.4, 0.25, kPi)};
  dining_set(objs, 2.0, 0);
  const RelationGraph g = living().extract(room("livingroom", objs, 4, 3), GraphKind::Sparse);
  const ZoneRules& rules = living().rules();
  int checked = 0;
  for (size_t i = 0; i < objs.size(); ++i)
    for (size_t j = i + 1; j < objs.size(); ++j) {
      const uint8_t want = rules.allowed_categories(rules.class_index(objs[i].label),
                                                    rules.class_index(objs[j].label));
      uint8_t got = 0;
      kept(g, g.nodes[i].id, g.nodes[j].id, &got);
      INFO(objs[i].label << " - " << objs[j].label);
      CHECK(int(got) == int(want));
      ++checked;
    }
  CHECK(checked == 120);
}

TEST_CASE("sparse: an anchor-less zone still relates its members; bedrooms split by bed",
          "[relation]") {
  const RelationGraph g =
      living().extract(room("livingroom", {obj("multi_seat_sofa", 0, -1, 1.0, 0.45),
                                           obj("armchair", 1.8, 0, 0.4, 0.4, -kPi / 2),
                                           obj("dining_chair", -2, 2, 0.22, 0.25)}),
                       GraphKind::Sparse);
  CHECK(kept(g, "multi_seat_sofa_1", "armchair_1"));
  CHECK_FALSE(kept(g, "multi_seat_sofa_1", "dining_chair_1"));
  // The armchair is the subject: equal anchor status, smaller footprint.
  CHECK(val(g, "armchair_1", "multi_seat_sofa_1", Category::Distance) == int(Distance::Adjacent));

  // Two beds 3 m apart: each nightstand joins the nearest bed's zone instance.
  const RelationGraph b = bedroom().extract(
      room("bedroom",
           {obj("single_bed", -2, 0, 0.5, 1.0), obj("single_bed", 2, 0, 0.5, 1.0),
            obj("nightstand", -1.2, 0.8, 0.2, 0.2), obj("nightstand", 1.2, 0.8, 0.2, 0.2)}),
      GraphKind::Sparse);
  CHECK(kept(b, "nightstand_1", "single_bed_1"));
  CHECK(kept(b, "nightstand_2", "single_bed_2"));
  CHECK_FALSE(kept(b, "nightstand_1", "single_bed_2"));
  CHECK_FALSE(kept(b, "nightstand_1", "nightstand_2"));
  CHECK(kept(b, "single_bed_1", "single_bed_2"));  // anchors across instances
}

TEST_CASE("sparse: permuting the objects permutes the graph and nothing else", "[relation]") {
  std::vector<data::Object> objs = {obj("multi_seat_sofa", -2.0, -1.5, 1.0, 0.45),
                                    obj("coffee_table", -2.0, -0.5, 0.6, 0.3),
                                    obj("armchair", -3.3, -0.5, 0.4, 0.4, -kPi / 2),
                                    obj("pendant_lamp", 2.0, 0, 0.3, 0.3, 0, 2.2, 0.2),
                                    obj("cabinet", -3.5, 2.0, 0.4, 0.25, kPi)};
  dining_set(objs, 2.0, 0);
  dining_set(objs, 2.0, -2.6);
  const data::Room r = room("livingroom", objs, 4, 4);
  using Key = std::tuple<std::string, std::string, int, int>;
  auto keys = [](const RelationGraph& g) {
    std::set<Key> k;
    for (const auto& e : g.edges)
      k.insert({g.nodes[size_t(e.subj)].id, g.nodes[size_t(e.ref)].id, int(e.cat), e.sub});
    return k;
  };
  for (GraphKind kind : {GraphKind::Sparse, GraphKind::Dense}) {
    const RelationGraph g0 = living().extract(r, kind);
    std::vector<size_t> perm(objs.size());
    for (size_t i = 0; i < perm.size(); ++i) perm[i] = (i * 7 + 3) % perm.size();
    data::Room p = r;
    for (size_t i = 0; i < perm.size(); ++i) p.objects[i] = r.objects[perm[i]];
    const RelationGraph g1 = living().extract(p, kind);
    CHECK(keys(g0) == keys(g1));
    for (size_t i = 0; i < perm.size(); ++i) CHECK(g1.nodes[i].id == g0.nodes[perm[i]].id);
  }
}

TEST_CASE("extract: the both-directions ablation stores each pair twice, symmetry once",
          "[relation]") {
  RelationConfig c = config("livingroom");
  c.edges.direction_rule = DirectionRule::Both;
  const RelationExtractor ex(c);
  std::vector<data::Object> objs;
  dining_set(objs, 0, 0);
  const RelationGraph one = living().extract(room("livingroom", objs), GraphKind::Dense);
  const RelationGraph two = ex.extract(room("livingroom", objs), GraphKind::Dense);
  CHECK(two.pairs.size() == 2 * one.pairs.size());
  auto count = [](const RelationGraph& g, Category c0) {
    return std::count_if(g.edges.begin(), g.edges.end(),
                         [&](const RelationEdge& e) { return e.cat == c0; });
  };
  CHECK(count(two, Category::Direction) == 2 * count(one, Category::Direction));
  CHECK(count(two, Category::Symmetry) == count(one, Category::Symmetry));
  CHECK(val(two, "dining_table_1", "dining_chair_2", Category::Direction) == int(Direction::Front));
}

TEST_CASE("extract: unknown labels and broken boxes are input errors naming the room and object",
          "[relation]") {
  auto r = room("livingroom", {obj("sofa", 0, 0, 1, 0.4)});  // "sofa" is a bedroom class only
  CHECK_THROWS_WITH(
      living().extract(r, GraphKind::Sparse),
      Catch::Contains("objects[0].label") && Catch::Contains("\"sofa\" is not in the livingroom"));
  r = room("livingroom", {obj("armchair", 0, 0, 0.4, 0.4)});
  r.objects[0].obb.cx = std::nan("");
  CHECK_THROWS_WITH(living().extract(r, GraphKind::Sparse), Catch::Contains("objects[0]"));
  r = room("livingroom", {obj("armchair", 0, 0, 0.4, 0.0)});
  CHECK_THROWS_AS(living().extract(r, GraphKind::Sparse), caslayout::InputError);
}
