#include <catch2/catch.hpp>

#include "data/vocab.h"
#include "eval/metric_diversity.h"
#include "eval_rooms.h"

using namespace caslayout;
using namespace caslayout::eval;
using namespace caslayout::eval::testing;

TEST_CASE("layout IoU matches by class and nearest centre; unmatched objects count 0", "[eval][diversity]") {
  auto a = room("a", rect(-2, -2, 2, 2), {obj("double_bed", box(0, 0, 1, 1)), obj("nightstand", box(1.5, 1.5, 0.2, 0.2))});
  auto same = layout_iou(a, a);
  CHECK(same.aabb == Approx(1.0));
  CHECK(same.obb == Approx(1.0));
  // One extra wardrobe: 2 matched pairs of IoU 1 over 3 items.
  auto b = a;
  b.objects.push_back(obj("wardrobe", box(-1.5, 1.5, 0.5, 0.3)));
  CHECK(layout_iou(a, b).obb == Approx(2.0 / 3));
  // A nightstand moved by half its width: IoU 1/3, bed still 1.
  auto c = a;
  c.objects[1].obb.cx += 0.2;
  CHECK(layout_iou(a, c).obb == Approx((1 + 1.0 / 3) / 2));
  // Matching is by class: a bed never matches a nightstand.
  auto d = room("d", rect(-2, -2, 2, 2), {obj("nightstand", box(0, 0, 1, 1))});
  auto e = room("e", rect(-2, -2, 2, 2), {obj("double_bed", box(0, 0, 1, 1))});
  CHECK(layout_iou(d, e).aabb == 0.0);
}

TEST_CASE("nearest reference by object list, and within-group diversity", "[eval][diversity]") {
  const auto& v = data::builtin_vocab("bedroom");
  auto bed = [](double x) { return obj("double_bed", box(x, 0, 1, 1)); };
  auto ns = [](double x) { return obj("nightstand", box(x, 1.5, 0.2, 0.2)); };
  std::vector<data::Room> ref = {room("r1", rect(-3, -3, 3, 3), {bed(0), ns(1.5)}),
                                 room("r2", rect(-3, -3, 3, 3), {bed(0.5), ns(-1.5)}),
                                 room("r3", rect(-3, -3, 3, 3), {bed(0)})};
  // A copy of r2 is closest to r1 and r2 by object list; r2 is the more similar.
  std::vector<data::Room> gen = {room("g#0", rect(-3, -3, 3, 3), {bed(0.5), ns(-1.5)})};
  auto n = nearest_reference_iou(gen, ref, v);
  CHECK(n.items == 1);
  CHECK(n.pairs == 2);
  CHECK(n.aabb == Approx(1.0));

  gen.push_back(room("g#1", rect(-3, -3, 3, 3), {bed(0.5), ns(-1.3)}));
  gen.push_back(room("other", rect(-3, -3, 3, 3), {bed(0)}));
  auto groups = groups_by_source(gen, "#");
  REQUIRE(groups.size() == 1);
  CHECK(groups[0] == std::vector<size_t>{0, 1});
  auto w = within_group_iou(gen, groups);
  CHECK(w.items == 1);
  CHECK(w.obb == Approx((1.0 + 0.2 / 0.6) / 2));
  CHECK(source_uid("abc_Bedroom-1#12", "#") == "abc_Bedroom-1");
  CHECK(source_uid("plain", "#") == "plain");
  auto by_list = groups_by_object_list(ref, v);
  REQUIRE(by_list.size() == 1);
  CHECK(by_list[0] == std::vector<size_t>{0, 1});
}
