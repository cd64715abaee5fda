// One hand-built scene per relation value (docs/design/relations.md §3), plus the direction
// rule's region properties on a dense grid.
#include <catch2/catch.hpp>

#include "relation/extract_geometry.h"
#include "relation_test_util.h"

using namespace caslayout;
using namespace caslayout::relation;
using namespace caslayout::relation::test;

namespace {
Box box(const data::Object& o) { return Box::from_obb(o.obb); }
const RelationConfig& cfg() {
  static const RelationConfig c = config("livingroom");
  return c;
}
Direction dir(const data::Object& a, const data::Object& b) {
  return direction_of(box(a), box(b), cfg());
}
Alignment align(const data::Object& a, const data::Object& b) {
  return alignment_of(box(a), box(b), cfg());
}
}  // namespace

TEST_CASE("direction: a chair in front of and behind a table, lamps above, stools under",
          "[relation]") {
  const auto table = obj("dining_table", 0, 0, 0.8, 0.45, 0, 0, 0.375);
  CHECK(dir(obj("dining_chair", 0, 0.9, 0.25, 0.25, kPi), table) == Direction::Front);
  CHECK(dir(obj("dining_chair", 0.3, -0.9, 0.25, 0.25), table) == Direction::Behind);
  // +X is the table's own left at yaw 0.
  CHECK(dir(obj("dining_chair", 1.3, 0.1, 0.25, 0.25, -kPi / 2), table) == Direction::Left);
  CHECK(dir(obj("dining_chair", -1.3, -0.1, 0.25, 0.25, kPi / 2), table) == Direction::Right);
  CHECK(dir(obj("pendant_lamp", 0.1, 0, 0.2, 0.2, 0, 2.0, 0.3), table) == Direction::Above);
  CHECK(dir(obj("stool", 0.3, 0.2, 0.2, 0.2, 0, 0, 0.2), table) == Direction::Under);
  // The frame is the table's: turn the table by 90 degrees and the same chair is on its right.
  auto turned = table;
  turned.obb.theta = kPi / 2;  // faces +X, its left is -Y
  CHECK(dir(obj("dining_chair", 0, 0.9, 0.25, 0.25), turned) == Direction::Right);
  CHECK(dir(obj("dining_chair", 1.2, 0.0, 0.25, 0.25), turned) == Direction::Front);
}

TEST_CASE("direction: corner wedges are decided by the size ratios", "[relation]") {
  // B is 2 x 0.5 (a = 1, b = 0.25). A point beyond the corner, between the rays:
  const auto b = obj("sofa", 0, 0, 1.0, 0.25);
  // e_x = 0.3, e_y = 0.35: kappa*e_y = 0.20 < e_x < e_y/kappa = 0.61 -> wedge;
  // |p_y|/b = 2.4 >= |p_x|/a = 1.3 -> front.
  CHECK(dir(obj("stool", 1.3, 0.6, 0.1, 0.1), b) == Direction::Front);
  // e_x = 0.5, e_y = 0.45 (wedge); |p_y|/b = 2.8 >= |p_x|/a = 1.5 -> front as well
  CHECK(dir(obj("stool", 1.5, 0.7, 0.1, 0.1), b) == Direction::Front);
  // A square B turns the wedge into the plain diagonal rule.
  const auto sq = obj("stool", 0, 0, 0.5, 0.5);
  CHECK(dir(obj("stool", 1.0, 0.9, 0.1, 0.1), sq) == Direction::Left);
  CHECK(dir(obj("stool", 0.9, 1.0, 0.1, 0.1), sq) == Direction::Front);
}

TEST_CASE("direction: every grid point gets exactly one label, mirrored by p -> -p", "[relation]") {
  for (double a : {0.2, 0.5, 1.0, 1.6})
    for (double b : {0.2, 0.45, 1.1}) {
      const auto ref = obj("sofa", 0, 0, a, b, 0, 0, 0.4);
      int counts[7] = {0};
      for (int i = -40; i <= 40; ++i)
        for (int j = -40; j <= 40; ++j) {
          const double x = 0.0937 * i, y = 0.0911 * j;
          const Direction d = dir(obj("stool", x, y, 0.1, 0.1, 0, 0, 0.4), ref);
          REQUIRE(d != Direction::None);
          ++counts[int(d)];
          const Direction m = dir(obj("stool", -x, -y, 0.1, 0.1, 0, 0, 0.4), ref);
          auto opposite = [](Direction v) {
            switch (v) {
              case Direction::Left:
                return Direction::Right;
              case Direction::Right:
                return Direction::Left;
              case Direction::Front:
                return Direction::Behind;
              case Direction::Behind:
                return Direction::Front;
              default:
                return v;
            }
          };
          // Points on a boundary line (x = 0 or y = 0) fall to one side by the sign test.
          if (i != 0 && j != 0) REQUIRE(m == opposite(d));
          // Rows 2 and 3 of the rule never overlap: outside the footprint beyond the
          // front ray it is front/behind, beyond the side ray left/right.
          const double ex = std::abs(x) - a, ey = std::abs(y) - b, k = std::tan(30 * kPi / 180);
          if (ey > 0 && ex < k * ey) REQUIRE((d == Direction::Front || d == Direction::Behind));
          if (ex > 0 && ey < k * ex) REQUIRE((d == Direction::Left || d == Direction::Right));
          if (ex <= 0 && ey <= 0) REQUIRE(d == Direction::Above);  // equal heights: above
        }
      for (Direction v : {Direction::Left, Direction::Right, Direction::Front, Direction::Behind,
                          Direction::Above})
        CHECK(counts[int(v)] > 0);
      CHECK(counts[int(Direction::Under)] == 0);  // same heights: never under
    }
}

TEST_CASE("direction: the 45-degree ablation is the pure size-ratio rule", "[relation]") {
  RelationConfig c = cfg();
  c.direction.ray_angle_deg = 45;
  const auto b = box(obj("sofa", 0, 0, 1.0, 0.25));
  // e_x = 0.3 < e_y = 0.35 -> front; e_x = 0.5 > e_y = 0.45 -> left.
  CHECK(direction_of(box(obj("stool", 1.3, 0.6, 0.1, 0.1)), b, c) == Direction::Front);
  CHECK(direction_of(box(obj("stool", 1.5, 0.7, 0.1, 0.1)), b, c) == Direction::Left);
}

TEST_CASE("distance: known gaps side by side, stacked and crossing", "[relation]") {
  const auto a = box(obj("cabinet", 0, 0, 0.5, 0.3));
  CHECK(box_distance(box(obj("cabinet", 1.1, 0, 0.5, 0.3)), a) == Approx(0.1));
  CHECK(box_distance(box(obj("cabinet", 0, 1.1, 0.5, 0.5)), a) == Approx(0.3));
  // Corner to corner: gap (0.3, 0.4) -> 0.5.
  CHECK(box_distance(box(obj("cabinet", 1.3, 1.0, 0.5, 0.3)), a) == Approx(0.5));
  // Turned 45 degrees: the nearest corner of B is at x = 2 - 0.5*sqrt(2).
  CHECK(box_distance(box(obj("stool", 2.0, 0, 0.5, 0.5, kPi / 4)), a) ==
        Approx(2.0 - 0.5 * std::sqrt(2.0) - 0.5));
  // Crossing footprints -> 0; stacked -> the vertical gap.
  CHECK(box_distance(box(obj("cabinet", 0.6, 0.2, 0.5, 0.3, 0.7)), a) == 0.0);
  CHECK(box_distance(box(obj("pendant_lamp", 0.2, 0, 0.2, 0.2, 0, 2.0, 0.2)), a) ==
        Approx(2.0 - 0.8));
  CHECK(distance_label(0.1, 0.2, 1.5) == Distance::Attach);
  CHECK(distance_label(0.2, 0.2, 1.5) == Distance::Adjacent);
  CHECK(distance_label(1.49, 0.2, 1.5) == Distance::Adjacent);
  CHECK(distance_label(1.5, 0.2, 1.5) == Distance::Distant);
}

TEST_CASE("alignment: x-center, y-center, edge, and their priority", "[relation]") {
  const auto b = obj("tv_stand", 0, 0, 1.0, 0.25);
  CHECK(align(obj("multi_seat_sofa", 0.05, 3.0, 1.1, 0.45, kPi), b) == Alignment::XCenter);
  CHECK(align(obj("armchair", 2.5, -0.08, 0.4, 0.4, 0.3), b) == Alignment::YCenter);
  // A's edge x = 0.7 + 0.3 = 1.0 lies on B's edge x = +a.
  CHECK(align(obj("cabinet", 0.7, 1.5, 0.3, 0.2), b) == Alignment::Edge);
  // Same, with A turned by 90 degrees: its extent along B's x is its hy = 0.3.
  CHECK(align(obj("cabinet", 0.7, 1.5, 0.2, 0.3, kPi / 2 + 0.02), b) == Alignment::Edge);
  // A's back face 2 cm from the line of B's front face, 3 degrees off: still edge-aligned;
  // 10 cm off: not.
  CHECK(align(obj("cabinet", 2.0, 0.25 + 0.2 + 0.02, 0.3, 0.2, 3 * kPi / 180), b) ==
        Alignment::Edge);
  CHECK(align(obj("cabinet", 2.0, 0.25 + 0.2 + 0.10, 0.3, 0.2, 3 * kPi / 180), b) ==
        Alignment::None);
  // Edges 6 cm off, or yaw 8 degrees off: none.
  CHECK(align(obj("cabinet", 0.76, 1.5, 0.3, 0.2), b) == Alignment::None);
  CHECK(align(obj("cabinet", 0.7, 1.5, 0.3, 0.2, 8 * kPi / 180), b) == Alignment::None);
  // x-center wins over an edge that also holds.
  CHECK(align(obj("tv_stand", 0.0, 1.0, 1.0, 0.25), b) == Alignment::XCenter);
}

TEST_CASE("symmetry: nightstands flanking a bed, chairs across a table, and a 15-degree turn",
          "[relation]") {
  const RelationConfig c = config("bedroom");
  auto sym = [&](const data::Object& a, const data::Object& b) {
    return symmetric_objects(a, box(a), b, box(b), c);
  };
  const auto left = obj("nightstand", 1.3, 0.8, 0.25, 0.2, 0, 0, 0.3, "ns-A");
  const auto right = obj("nightstand", -1.3, 0.8, 0.25, 0.2, 0, 0, 0.3, "ns-A");
  CHECK(sym(left, right));
  CHECK(sym(right, left));
  auto turned = right;
  turned.obb.theta = 15 * kPi / 180;
  CHECK_FALSE(sym(left, turned));
  // Facing each other across a table is mirror symmetric too; one behind the other is not.
  CHECK(sym(obj("dining_chair", 0, -0.9, 0.25, 0.25, 0),
            obj("dining_chair", 0, 0.9, 0.25, 0.25, kPi)));
  CHECK_FALSE(
      sym(obj("dining_chair", 0, -0.9, 0.25, 0.25, 0), obj("dining_chair", 0, 0.9, 0.25, 0.25, 0)));
  // Different model, size, class or floor level: not symmetric.
  CHECK_FALSE(sym(left, obj("nightstand", -1.3, 0.8, 0.25, 0.2, 0, 0, 0.3, "ns-B")));
  CHECK_FALSE(sym(left, obj("nightstand", -1.3, 0.8, 0.29, 0.2, 0, 0, 0.3, "ns-A")));
  CHECK_FALSE(sym(left, obj("stool", -1.3, 0.8, 0.25, 0.2, 0, 0, 0.3, "ns-A")));
  CHECK_FALSE(sym(left, obj("nightstand", -1.3, 0.8, 0.25, 0.2, 0, 0.1, 0.3, "ns-A")));
  // Without model ids the size and mirror tests decide.
  auto l0 = left, r0 = obj("nightstand", -1.3, 0.8, 0.25, 0.2, 0, 0, 0.3, "ns-B");
  l0.jid.clear();
  CHECK(sym(l0, r0));
  RelationConfig no_id = c;
  no_id.symmetry.same_jid = false;
  CHECK(symmetric_objects(left, box(left), r0, box(r0), no_id));
}

TEST_CASE("element distances: segments as zero-thickness boxes", "[relation]") {
  const Box wall = element_box(element(data::ElementKind::Wall, 0, 2, 2, kPi));  // y = 2, facing -Y
  CHECK(footprint_distance(box(obj("wardrobe", 0, 2 - 0.3 - 0.05, 1.0, 0.3, kPi)), wall) ==
        Approx(0.05));
  // A footprint sticking through the wall: 0.
  CHECK(footprint_distance(box(obj("wardrobe", 0, 1.9, 1.0, 0.3, kPi)), wall) == 0.0);
  // Beyond the segment's end: the distance to its end point.
  CHECK(footprint_distance(box(obj("stool", 3.3, 2.0, 0.1, 0.1)), wall) == Approx(1.2));
  const Box edge = polygon_edge_box(rect_polygon(2, 2), 0);  // (-2,-2) -> (2,-2)
  CHECK(edge.a == Approx(2));
  CHECK(edge.vy == Approx(1));  // its +y points into the counter-clockwise room
  CHECK(footprint_distance(box(obj("stool", 0, -1.0, 0.2, 0.2)), edge) == Approx(0.8));
}

TEST_CASE("direction: the symmetric-containment option also fires when B's centre is inside A",
          "[relation]") {
  // A large low table around a small tall stool: A's centre is outside the stool's
  // footprint (so: a side), but the stool's centre is inside the table's.
  const auto table = obj("coffee_table", 0, 0, 1.5, 0.5, 0, 0, 0.2);
  const auto stool = obj("stool", 1.0, 0, 0.2, 0.2, 0, 0, 0.3);
  CHECK(dir(table, stool) == Direction::Right);  // -X of the stool is its right
  RelationConfig c = cfg();
  c.direction.symmetric_containment = true;
  CHECK(direction_of(box(table), box(stool), c) == Direction::Under);
  CHECK(direction_of(box(stool), box(table), c) == Direction::Above);
}
