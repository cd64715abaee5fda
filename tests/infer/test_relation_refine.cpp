// Relation refinement and symmetric ties (infer/relation_refine.h): on hand-built
// pairs, one per category and value, the extractor reads the requested label after
// refinement; kept attributes do not move; compliant layouts are left alone; ties
// copy the property, in the function and through the pipeline.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "core/error.h"
#include "infer/pipeline.h"
#include "infer/relation_refine.h"
#include "infer/tasks.h"
#include "relation/compliance.h"
#include "relation/extract.h"
#include "relation/extract_geometry.h"
#include "relation/relation_config.h"
#include "tests/infer/test_pipeline_util.h"

using namespace caslayout;
using namespace caslayout::infer;
using relation::Category;
using relation::NodeKind;

namespace {

const relation::RelationExtractor& extractor() {
  static relation::RelationExtractor ex(
      relation::load_relation_config(std::string(CASLAYOUT_SOURCE_DIR) + "/configs/relations/bedroom.json"));
  return ex;
}

data::Object object(const std::string& label, double cx, double cy, double theta, double hx, double hy, double hz,
                    double cz = -1) {
  data::Object o;
  o.label = label;
  o.obb.cx = cx;
  o.obb.cy = cy;
  o.obb.theta = theta;
  o.obb.hx = hx;
  o.obb.hy = hy;
  o.obb.hz = hz;
  o.obb.cz = cz < 0 ? hz : cz;  // on the floor unless given
  return o;
}

// An 8 m x 8 m room (walls from the polygon): B = a double bed at the origin facing
// +y, A = the object under test.
data::Room room_with(const data::Object& a, const data::Object& b) {
  data::Room r;
  r.uid = "hand";
  r.room_type = "bedroom";
  r.floor_polygon = {{-4, -4}, {4, -4}, {4, 4}, {-4, 4}};
  r.objects = {a, b};
  return r;
}

data::Object bed() { return object("double_bed", 0, 0, 0, 1.0, 1.1, 0.5); }

relation::Node furniture_node(const data::Room& r, int k) {
  relation::Node n;
  n.kind = NodeKind::Furniture;
  n.label = r.objects[static_cast<size_t>(k)].label;
  n.id = n.label + "_" + std::to_string(k + 1);
  n.source = k;
  return n;
}

// The graph A -> B with one edge of category cat and value sub (furniture B, or the
// room's nearest wall / its first door when cat is ArchDistance).
relation::RelationGraph one_edge(const data::Room& r, Category cat, int sub, NodeKind ref_kind = NodeKind::Furniture) {
  relation::RelationGraph g;
  g.room_uid = r.uid;
  g.room_type = r.room_type;
  for (int k = 0; k < static_cast<int>(r.objects.size()); ++k) g.nodes.push_back(furniture_node(r, k));
  int ref = 1;
  if (ref_kind != NodeKind::Furniture) {
    relation::Node e;
    e.kind = ref_kind;
    e.label = relation::node_kind_name(ref_kind);
    e.id = e.label + "_1";
    e.source = 0;
    ref = static_cast<int>(g.nodes.size());
    g.nodes.push_back(e);
  }
  g.edges.push_back({0, ref, cat, sub});
  g.sort_edges();
  return g;
}

// Object 0 (a nightstand) attached behind object 1 (a bed), both 0.2-1.5 m from
// the nearest wall.
relation::RelationGraph nightstand_behind_bed_graph(const data::Room& r) {
  relation::RelationGraph g = one_edge(r, Category::Direction, int(relation::Direction::Behind));
  g.edges.push_back({0, 1, Category::Distance, int(relation::Distance::Attach)});
  relation::Node wall;
  wall.kind = NodeKind::Wall;
  wall.label = "wall";
  wall.id = "wall_1";
  wall.source = 0;
  g.nodes.push_back(wall);
  const int w = static_cast<int>(g.nodes.size()) - 1;
  g.edges.push_back({0, w, Category::ArchDistance, int(relation::Distance::Adjacent)});
  g.edges.push_back({1, w, Category::ArchDistance, int(relation::Distance::Adjacent)});
  g.sort_edges();
  return g;
}

// The label the extractor gives the graph's single edge in `layout`.
int measured(const relation::RelationGraph& g, const data::Room& layout) {
  const relation::ComplianceReport rep = relation::score_compliance(g, layout, extractor());
  REQUIRE(rep.overall().total == 1);
  if (rep.overall().satisfied == 1) return g.edges[0].sub;
  return -1;
}

// Refines, then requires the extractor to read the requested value.
data::Room refine_to(const data::Room& start, const relation::RelationGraph& g, const std::vector<uint8_t>& keep = {}) {
  REQUIRE(measured(g, start) != g.edges[0].sub);  // the case starts out wrong
  data::Room r = start;
  const RefineStats st = refine_layout(g, keep, extractor(), RefineOptions{}, &r);
  CHECK(st.edges == 1);
  CHECK(st.satisfied_before == 0);
  CHECK(st.applied);
  CHECK(st.satisfied_after == 1);
  CHECK(measured(g, r) == g.edges[0].sub);
  // Sizes and classes never change.
  for (size_t k = 0; k < r.objects.size(); ++k) {
    CHECK(r.objects[k].label == start.objects[k].label);
    CHECK(r.objects[k].obb.hx == start.objects[k].obb.hx);
    CHECK(r.objects[k].obb.hy == start.objects[k].obb.hy);
    CHECK(r.objects[k].obb.hz == start.objects[k].obb.hz);
  }
  return r;
}

bool same_pose(const data::Obb& a, const data::Obb& b) {
  return a.cx == b.cx && a.cy == b.cy && a.cz == b.cz && a.theta == b.theta && a.hx == b.hx && a.hy == b.hy &&
         a.hz == b.hz;
}

}  // namespace

TEST_CASE("refine: direction, every value, from the opposite side or from beside", "[infer][refine]") {
  using D = relation::Direction;
  const data::Object ns_right = object("nightstand", -1.7, 0.3, 0, 0.25, 0.25, 0.3);
  const data::Object ns_left = object("nightstand", 1.7, 0.3, 0, 0.25, 0.25, 0.3);
  const data::Object ns_behind = object("nightstand", 0.2, -1.8, 0, 0.25, 0.25, 0.3);
  const data::Object ns_front = object("nightstand", 0.2, 1.8, 0, 0.25, 0.25, 0.3);
  struct Case {
    data::Object a;
    D want;
  };
  for (const Case& c : {Case{ns_right, D::Left}, Case{ns_left, D::Right}, Case{ns_behind, D::Front},
                        Case{ns_front, D::Behind}, Case{ns_front, D::Left}, Case{ns_right, D::Front},
                        Case{ns_left, D::Under}}) {
    INFO("want " << relation::value_name(Category::Direction, int(c.want)));
    const data::Room r = room_with(c.a, bed());
    refine_to(r, one_edge(r, Category::Direction, int(c.want)));
  }
  SECTION("above: a pendant lamp beside the bed and below its centre height moves over it and up") {
    const data::Room r = room_with(object("pendant_lamp", 2.0, 0.5, 0, 0.2, 0.2, 0.1, 0.3), bed());
    const data::Room out = refine_to(r, one_edge(r, Category::Direction, int(D::Above)));
    CHECK(out.objects[0].obb.cz > out.objects[1].obb.cz);
  }
}

TEST_CASE("refine: distance, every value", "[infer][refine]") {
  using D = relation::Distance;
  // Gaps of 1.0 m, 0.05 m and 0.5 m to the bed's right side (x = -1).
  const data::Object far = object("nightstand", -2.25, 0.3, 0, 0.25, 0.25, 0.3);
  const data::Object near = object("nightstand", -1.3, 0.3, 0, 0.25, 0.25, 0.3);
  const data::Object mid = object("nightstand", -1.75, 0.3, 0, 0.25, 0.25, 0.3);
  struct Case {
    data::Object a;
    D want;
  };
  for (const Case& c : {Case{far, D::Attach}, Case{near, D::Adjacent}, Case{mid, D::Distant}}) {
    INFO("want " << relation::value_name(Category::Distance, int(c.want)));
    const data::Room r = room_with(c.a, bed());
    refine_to(r, one_edge(r, Category::Distance, int(c.want)));
  }
  SECTION("adjacent from an overlap: the signed distance pushes the two apart") {
    const data::Room r = room_with(object("nightstand", -0.9, 0.3, 0, 0.25, 0.25, 0.3), bed());
    refine_to(r, one_edge(r, Category::Distance, int(D::Adjacent)));
  }
}

TEST_CASE("refine: alignment, every value", "[infer][refine]") {
  using A = relation::Alignment;
  SECTION("x-center: in front of the bed, 0.4 m off its centre line") {
    const data::Room r = room_with(object("tv_stand", 0.4, 2.5, 0.05, 0.6, 0.2, 0.3), bed());
    refine_to(r, one_edge(r, Category::Alignment, int(A::XCenter)));
  }
  SECTION("y-center: beside the bed, 0.4 m off its cross line") {
    const data::Room r = room_with(object("nightstand", -1.6, 0.4, 0, 0.25, 0.25, 0.3), bed());
    refine_to(r, one_edge(r, Category::Alignment, int(A::YCenter)));
  }
  SECTION("edge: beside the bed, turned 12 degrees, no edge on a line of the bed") {
    const data::Room r = room_with(object("nightstand", -1.6, 0.55, 0.21, 0.25, 0.25, 0.3), bed());
    const data::Room out = refine_to(r, one_edge(r, Category::Alignment, int(A::Edge)));
    CHECK(std::abs(out.objects[0].obb.theta) < 0.21);
  }
  SECTION("edge from x-center: the priority x-center > edge is respected") {
    const data::Room r = room_with(object("tv_stand", 0.0, 2.5, 0.0, 0.6, 0.2, 0.3), bed());
    refine_to(r, one_edge(r, Category::Alignment, int(A::Edge)));
  }
}

TEST_CASE("refine: symmetry of two equal nightstands", "[infer][refine]") {
  // Equal sizes; the left one turned by 40 degrees and 8 cm higher than the right one.
  data::Room r = room_with(object("nightstand", 1.3, 0.8, 0.7, 0.25, 0.25, 0.3, 0.38), bed());
  r.objects.push_back(object("nightstand", -1.3, 0.8, 0, 0.25, 0.25, 0.3));
  relation::RelationGraph g;
  g.room_uid = r.uid;
  g.room_type = r.room_type;
  for (int k = 0; k < 3; ++k) g.nodes.push_back(furniture_node(r, k));
  g.edges.push_back({0, 2, Category::Symmetry, int(relation::Symmetry::Symmetric)});
  REQUIRE(relation::score_compliance(g, r, extractor()).overall().satisfied == 0);
  data::Room out = r;
  const RefineStats st = refine_layout(g, {}, extractor(), RefineOptions{}, &out);
  CHECK(st.applied);
  CHECK(relation::score_compliance(g, out, extractor()).overall().satisfied == 1);
  // Only the pair moved; the bed has no edge and no overlap to resolve.
  CHECK(same_pose(out.objects[1].obb, r.objects[1].obb));
  SECTION("sizes are not the refinement's: different sizes stay non-symmetric") {
    data::Room big = r;
    big.objects[2].obb.hx = 0.4;
    data::Room o2 = big;
    refine_layout(g, {}, extractor(), RefineOptions{}, &o2);
    CHECK(relation::score_compliance(g, o2, extractor()).overall().satisfied == 0);
    CHECK(o2.objects[2].obb.hx == 0.4);
  }
}

TEST_CASE("refine: wall and door distance, every value", "[infer][refine]") {
  using D = relation::Distance;
  struct Case {
    data::Object a;
    D want;
  };
  // Nearest wall x = -4: 0.05 m, 0.5 m and 3.4 m away.
  const data::Object at_wall = object("wardrobe", -3.65, 2.0, 0, 0.3, 0.3, 1.0);
  const data::Object off_wall = object("wardrobe", -3.2, 2.0, 0, 0.3, 0.3, 1.0);
  const data::Object centre = object("wardrobe", -0.3, 2.5, 0, 0.3, 0.3, 1.0);
  for (const Case& c : {Case{centre, D::Attach}, Case{at_wall, D::Adjacent}, Case{off_wall, D::Distant}}) {
    INFO("wall, want " << relation::value_name(Category::ArchDistance, int(c.want)));
    const data::Room r = room_with(c.a, bed());
    refine_to(r, one_edge(r, Category::ArchDistance, int(c.want), NodeKind::Wall));
  }
  SECTION("door") {
    data::Room r = room_with(centre, bed());
    data::Element door;
    door.kind = data::ElementKind::Door;
    door.obb.cx = 2.0;
    door.obb.cy = 4.0;
    door.obb.hx = 0.45;
    door.obb.hz = 1.0;
    door.obb.cz = 1.0;
    door.obb.theta = 3.14159265358979;  // +y into the room
    r.elements.push_back(door);
    refine_to(r, one_edge(r, Category::ArchDistance, int(D::Attach), NodeKind::Door));
  }
}

TEST_CASE("refine: kept positions and rotations do not move, bit for bit", "[infer][refine]") {
  const data::Room r = room_with(object("nightstand", -1.7, 0.3, 0.3, 0.25, 0.25, 0.3), bed());
  const relation::RelationGraph g = one_edge(r, Category::Direction, int(relation::Direction::Left));
  SECTION("the reference kept entirely, the subject's rotation kept") {
    const data::Room out = refine_to(r, g, {kKeepRotation, kKeepAll});
    CHECK(same_pose(out.objects[1].obb, r.objects[1].obb));
    CHECK(out.objects[0].obb.theta == r.objects[0].obb.theta);
  }
  SECTION("everything kept: nothing can move, the layout is returned as it was") {
    data::Room out = r;
    const RefineStats st = refine_layout(g, {kKeepAll, kKeepAll}, extractor(), RefineOptions{}, &out);
    CHECK_FALSE(st.applied);
    CHECK(st.satisfied_after == 0);
    for (size_t k = 0; k < 2; ++k) CHECK(same_pose(out.objects[k].obb, r.objects[k].obb));
  }
}

TEST_CASE("refine: real rooms meet their own graphs and are not moved; steps 0 is off", "[infer][refine]") {
  for (const data::Room& room : testing::sample_bedrooms("test", 4)) {
    const relation::RelationGraph g = extractor().extract(room, relation::GraphKind::Sparse);
    data::Room out = room;
    const RefineStats st = refine_layout(g, {}, extractor(), RefineOptions{}, &out);
    CHECK(st.satisfied_before == st.edges);
    CHECK_FALSE(st.applied);
    CHECK(st.sweeps == 0);
    for (size_t k = 0; k < room.objects.size(); ++k) CHECK(same_pose(out.objects[k].obb, room.objects[k].obb));
  }
  const data::Room r = room_with(object("nightstand", -1.7, 0.3, 0, 0.25, 0.25, 0.3), bed());
  const relation::RelationGraph g = one_edge(r, Category::Direction, int(relation::Direction::Left));
  data::Room out = r;
  RefineOptions off;
  off.steps = 0;
  const RefineStats st = refine_layout(g, {}, extractor(), off, &out);
  CHECK_FALSE(st.applied);
  CHECK(same_pose(out.objects[0].obb, r.objects[0].obb));
  // The hinge energy is zero once every edge holds with its margin, positive before.
  CHECK(relation_energy(g, r, extractor(), RefineOptions{}) > 0);
  data::Room fixed = r;
  refine_layout(g, {}, extractor(), RefineOptions{}, &fixed);
  CHECK(relation_energy(g, fixed, extractor(), RefineOptions{}) < relation_energy(g, r, extractor(), RefineOptions{}));
}

TEST_CASE("refine: real rooms with shuffled poses get their own graphs back", "[infer][refine]") {
  // Every furniture pose moved by up to ±0.5 m and ±0.25 rad (a fixed LCG, so the
  // case is the same on every platform): the rooms' own graphs are then far from
  // met, and refinement with the true sizes recovers nearly all of them.
  uint64_t state = 12345;
  auto uniform = [&]() {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) / static_cast<double>(1ull << 53) * 2.0 - 1.0;
  };
  long edges = 0, before = 0, after = 0;
  for (const data::Room& room : testing::sample_bedrooms("test", 4)) {
    const relation::RelationGraph g = extractor().extract(room, relation::GraphKind::Sparse);
    data::Room moved = room;
    for (auto& o : moved.objects) {
      o.obb.cx += 0.5 * uniform();
      o.obb.cy += 0.5 * uniform();
      o.obb.theta += 0.25 * uniform();
    }
    const RefineStats st = refine_layout(g, {}, extractor(), RefineOptions{}, &moved);
    edges += st.edges;
    before += st.satisfied_before;
    after += st.satisfied_after;
  }
  INFO(before << " -> " << after << " of " << edges);
  REQUIRE(edges > 40);
  CHECK(before < 0.8 * edges);
  CHECK(after >= 0.9 * edges);
}

TEST_CASE("refine: polish and restarts only add edges, and add some on shuffled living rooms", "[infer][refine]") {
  // Living rooms (14+ objects, dining sets) with every pose thrown far (±1.5 m,
  // any yaw): the hinge sweeps alone leave many edges unmet. Polish starts from the
  // sweeps' result and never lowers the count, and restart 0 is the single run, so
  // both hold per scene; in total each must add edges.
  static const relation::RelationExtractor living(
      relation::load_relation_config(std::string(CASLAYOUT_SOURCE_DIR) + "/configs/relations/livingroom.json"));
  uint64_t state = 777;
  auto uniform = [&]() {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) / static_cast<double>(1ull << 53) * 2.0 - 1.0;
  };
  RefineOptions sweeps_only;
  sweeps_only.polish_rounds = 0;
  sweeps_only.restarts = 1;
  RefineOptions polish = sweeps_only;
  polish.polish_rounds = RefineOptions{}.polish_rounds;
  RefineOptions restarts = polish;
  restarts.restarts = 3;
  long edges = 0, met_sweeps = 0, met_polish = 0, met_restarts = 0;
  for (const data::Room& room : testing::sample_rooms("livingroom", "test", 3)) {
    const relation::RelationGraph g = living.extract(room, relation::GraphKind::Sparse);
    data::Room moved = room;
    for (auto& o : moved.objects) {
      o.obb.cx += 1.5 * uniform();
      o.obb.cy += 1.5 * uniform();
      o.obb.theta = 3.14159 * uniform();
    }
    data::Room a = moved, b = moved, c = moved;
    const RefineStats sa = refine_layout(g, {}, living, sweeps_only, &a);
    const RefineStats sb = refine_layout(g, {}, living, polish, &b);
    const RefineStats sc = refine_layout(g, {}, living, restarts, &c);
    CHECK(sb.satisfied_after >= sa.satisfied_after);
    CHECK(sc.satisfied_after >= sb.satisfied_after);
    // The reported count is the extractor's.
    CHECK(relation::score_compliance(g, c, living).overall().satisfied == sc.satisfied_after);
    edges += sa.edges;
    met_sweeps += sa.satisfied_after, met_polish += sb.satisfied_after, met_restarts += sc.satisfied_after;
  }
  INFO(met_sweeps << " / " << met_polish << " / " << met_restarts << " of " << edges);
  REQUIRE(edges > 100);
  CHECK(met_polish > met_sweeps);
  CHECK(met_restarts > met_polish);
  // Deterministic: the same options give the same layout.
  const data::Room room = testing::sample_rooms("livingroom", "test", 1).front();
  const relation::RelationGraph g = living.extract(room, relation::GraphKind::Sparse);
  data::Room x = room, y = room;
  for (size_t k = 0; k < x.objects.size(); ++k) x.objects[k].obb.theta = y.objects[k].obb.theta += 1.0;
  refine_layout(g, {}, living, restarts, &x);
  refine_layout(g, {}, living, restarts, &y);
  for (size_t k = 0; k < x.objects.size(); ++k) CHECK(same_pose(x.objects[k].obb, y.objects[k].obb));
}

TEST_CASE("refine: a reference and the objects referring to it move as a group", "[infer][refine]") {
  // A bed 0.35 m from the wall y = -4 with a nightstand attached behind it, which
  // sticks out through the wall. The graph wants the nightstand attached behind the
  // bed but 0.2-1.5 m from the wall, and the bed adjacent to the wall: the
  // nightstand cannot get clear of the wall alone without leaving the bed; bed
  // and nightstand shifted together can.
  data::Room r = room_with(object("nightstand", 0, -3.5 - 0.1 - 0.3, 0, 0.3, 0.3, 0.3), object("double_bed", 0, -2.4, 0, 1.0, 1.1, 0.5));
  const relation::RelationGraph g = nightstand_behind_bed_graph(r);
  // One sweep only: over many sweeps descent can inch both along; the polish has
  // to make the move in one go.
  RefineOptions grouped;
  grouped.steps = 1;
  RefineOptions alone = grouped;
  alone.group_moves = false;
  data::Room a = r, b = r;
  const RefineStats sa = refine_layout(g, {}, extractor(), alone, &a);
  const RefineStats sb = refine_layout(g, {}, extractor(), grouped, &b);
  INFO(sa.satisfied_before << " -> " << sa.satisfied_after << " alone, " << sb.satisfied_after << " with groups, of "
                           << sb.edges);
  REQUIRE(sa.satisfied_after < sa.edges);
  CHECK(sb.satisfied_after == sb.edges);
}

TEST_CASE("refine: a group, or the whole layout, turns as one body where only the turned set fits",
          "[infer][refine]") {
  // A 2.8 m wide corridor. The bed (2.0 m wide, 2.2 m long) faces +y with a
  // nightstand attached behind it: 2.9 m along y, so bed and nightstand cannot both
  // keep 0.2 m from the walls. Turned by 90 degrees about the bed, the set lies
  // along the corridor and both can. The sweep is held still (one, no jumps, a
  // strong pull to the start): the polish has to turn bed and nightstand together,
  // which a move of either alone cannot do.
  data::Room r = room_with(object("nightstand", 0, 0.3 - 1.1 - 0.1 - 0.3, 0, 0.3, 0.3, 0.3),
                           object("double_bed", 0, 0.3, 0, 1.0, 1.1, 0.5));
  r.floor_polygon = {{-4, -1.4}, {4, -1.4}, {4, 1.4}, {-4, 1.4}};
  const relation::RelationGraph g = nightstand_behind_bed_graph(r);
  RefineOptions still;
  still.steps = 1;
  still.jump_every = 0;
  still.proximity = 1e3;  // the sweep leaves the poses (nearly) where they are
  still.layout_moves = false;
  RefineOptions turns = still, shifts_only = still, whole_layout = still;
  shifts_only.group_turns = false;
  whole_layout.group_moves = false;
  whole_layout.layout_moves = true;
  RefineOptions neither = whole_layout;
  neither.layout_moves = false;
  data::Room a = r, b = r, c = r, d = r;
  const RefineStats sa = refine_layout(g, {}, extractor(), shifts_only, &a);
  const RefineStats sb = refine_layout(g, {}, extractor(), turns, &b);
  const RefineStats sc = refine_layout(g, {}, extractor(), whole_layout, &c);
  const RefineStats sd = refine_layout(g, {}, extractor(), neither, &d);
  INFO(sa.satisfied_after << " without turns, " << sb.satisfied_after << " with, " << sc.satisfied_after
                          << " turning the whole layout, " << sd.satisfied_after << " with no group or layout move, of "
                          << sb.edges);
  REQUIRE(sa.satisfied_after < sa.edges);
  CHECK(sb.satisfied_after == sb.edges);
  // The same set is the whole layout here: turning the layout about the floor's
  // centre and centring it does it too.
  REQUIRE(sd.satisfied_after < sd.edges);
  CHECK(sc.satisfied_after == sc.edges);
  // The bed now lies along the corridor (its front on the x axis) and the
  // nightstand is still behind it.
  CHECK(std::abs(std::cos(b.objects[1].obb.theta)) < 0.1);
  CHECK(std::abs(relation::Box::from_obb(b.objects[1].obb).to_local(b.objects[0].obb.cx, b.objects[0].obb.cy)[0]) < 1.0);
}

TEST_CASE("refine: the floor term holds objects inside the polygon", "[infer][refine]") {
  // The bed (kept) ends 0.1 m from the wall x = 4 on its left side (+x): a nightstand
  // to its left has to leave the room, unless the floor term stops it.
  const data::Room r = room_with(object("nightstand", 1.5, -2.0, 0, 0.25, 0.25, 0.3), object("double_bed", 3.0, 0, 0, 0.9, 1.1, 0.5));
  const relation::RelationGraph g = one_edge(r, Category::Direction, int(relation::Direction::Left));
  auto out_x = [](const data::Room& room) { return room.objects[0].obb.cx + room.objects[0].obb.hx - 4.0; };
  RefineOptions no_floor;
  no_floor.floor = 0;
  data::Room free_run = r;
  refine_layout(g, {0, kKeepAll}, extractor(), no_floor, &free_run);
  REQUIRE(out_x(free_run) > 0.1);  // without the term it walks out through the wall
  RefineOptions with_floor;
  with_floor.floor = 1;
  data::Room held = r;
  refine_layout(g, {0, kKeepAll}, extractor(), with_floor, &held);
  CHECK(out_x(held) < 0.5 * out_x(free_run));
}

TEST_CASE("refine: a graph that does not match the layout is an InputError", "[infer][refine]") {
  const data::Room r = room_with(object("nightstand", -1.7, 0.3, 0, 0.25, 0.25, 0.3), bed());
  relation::RelationGraph g = one_edge(r, Category::Direction, int(relation::Direction::Left));
  g.nodes[0].label = "wardrobe";
  data::Room out = r;
  CHECK_THROWS_AS(refine_layout(g, {}, extractor(), RefineOptions{}, &out), InputError);
}

TEST_CASE("symmetric ties: groups take the reference's property", "[infer][refine]") {
  relation::RelationGraph g;
  auto node = [&](const std::string& label, int k) {
    relation::Node n;
    n.kind = NodeKind::Furniture;
    n.label = label;
    n.id = label + "_" + std::to_string(k);
    n.source = k;
    g.nodes.push_back(n);
  };
  node("nightstand", 0);
  node("nightstand", 1);
  node("double_bed", 2);
  node("nightstand", 3);
  node("wardrobe", 4);
  std::vector<ObjectRequest> objs(5);
  for (size_t k = 0; k < 5; ++k) objs[k].object.label = g.nodes[k].label, objs[k].keep = kKeepType;
  const int sym = int(relation::Symmetry::Symmetric);
  SECTION("a pair: the subject takes the reference's") {
    g.edges = {{0, 1, Category::Symmetry, sym}};
    CHECK(symmetry_tie_sources(g, objs) == std::vector<int>{1, -1, -1, -1, -1});
  }
  SECTION("a chain 0 -> 1, 3 -> 0: one group, every member takes the root's") {
    g.edges = {{0, 1, Category::Symmetry, sym}, {3, 0, Category::Symmetry, sym}};
    g.sort_edges();
    CHECK(symmetry_tie_sources(g, objs) == std::vector<int>{1, -1, -1, 1, -1});
  }
  SECTION("no tie when a size is kept, the classes differ, or the edge is not symmetry") {
    objs[1].keep = kKeepType | kKeepSize;
    g.edges = {{0, 1, Category::Symmetry, sym},
               {4, 3, Category::Symmetry, sym},
               {3, 0, Category::Direction, int(relation::Direction::Left)}};
    g.sort_edges();
    CHECK(symmetry_tie_sources(g, objs) == std::vector<int>{-1, -1, -1, -1, -1});
  }
}

TEST_CASE("symmetric ties: a group takes its medoid's size, not an outlier's", "[infer][refine]") {
  // Six chairs, the first (the root) drawn three times too wide: the group takes
  // the chair nearest the median, not the root.
  const std::vector<std::array<float, 3>> six{{0.9f, 0.4f, 0.3f}, {0.30f, 0.42f, 0.28f}, {0.31f, 0.41f, 0.29f},
                                              {0.29f, 0.43f, 0.27f}, {0.33f, 0.40f, 0.30f}, {0.28f, 0.44f, 0.26f}};
  const int m = size_medoid(six);
  CHECK(m != 0);
  CHECK(six[static_cast<size_t>(m)][0] < 0.35f);
  // A pair: equally near their mean, so the first (the reference) as before.
  CHECK(size_medoid({{0.9f, 0.4f, 0.3f}, {0.3f, 0.4f, 0.3f}}) == 0);
  CHECK(size_medoid({{0.5f, 0.5f, 0.5f}}) == 0);
}

TEST_CASE("symmetric ties: through the pipeline the pair comes out with one size", "[infer][refine]") {
  const ModelSet& ms = testing::tiny_models();
  data::Room room = testing::sample_bedrooms("test", 1).at(0);
  // A graph of two nightstands and a bed with one symmetry edge.
  room.objects = {object("nightstand", 1.3, 0.8, 0, 0.25, 0.25, 0.3), object("nightstand", -1.3, 0.8, 0, 0.25, 0.25, 0.3),
                  bed()};
  auto g = std::make_shared<relation::RelationGraph>();
  for (int k = 0; k < 3; ++k) g->nodes.push_back(furniture_node(room, k));
  g->edges = {{0, 1, Category::Symmetry, int(relation::Symmetry::Symmetric)}};
  TaskInput ti;
  ti.task = Task::Graph;
  ti.rooms = {room};
  ti.graphs = {g};
  ti.complete_graph = false;
  ti.samples_per_room = 2;
  PipelineOptions opt;
  opt.sampler = diffusion::sampler_preset("unipc");
  opt.sampler.num_steps = 4;
  opt.batch = 2;
  opt.extractor = &extractor();
  opt.refine.steps = 40;
  const auto requests = make_requests(ti);
  const PipelineResult res = run_pipeline(ms, requests, opt);
  REQUIRE(res.rooms.size() == 2);
  CHECK(res.symmetry_ties == 2);
  CHECK(res.refine.scenes == 2);
  CHECK(res.refine.satisfied_after >= res.refine.satisfied_before);
  for (const data::Room& r : res.rooms) {
    REQUIRE(r.objects.size() == 3);
    CHECK(r.objects[0].obb.hx == r.objects[1].obb.hx);
    CHECK(r.objects[0].obb.hy == r.objects[1].obb.hy);
    CHECK(r.objects[0].obb.hz == r.objects[1].obb.hz);
  }
}
