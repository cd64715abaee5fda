#include <catch2/catch.hpp>
#include <cmath>

#include "eval/box_geometry.h"
#include "eval/metric_overlap.h"
#include "eval_rooms.h"

using namespace caslayout;
using namespace caslayout::eval;
using namespace caslayout::eval::testing;

TEST_CASE("two overlapping unit boxes give the exact IoU", "[eval][geometry]") {
  // Unit cubes shifted by half a side: intersection 0.5, union 1.5.
  auto a = box(0, 0, 0.5, 0.5), b = box(0.5, 0, 0.5, 0.5);
  CHECK(iou_obb(a, b) == Approx(1.0 / 3).epsilon(1e-12));
  CHECK(iou_aabb(a, b) == Approx(1.0 / 3).epsilon(1e-12));
  // Shifted along both ground axes and in height: 0.5 * 0.5 * 0.5 over 2 - 0.125.
  auto c = box(0.5, 0.5, 0.5, 0.5, 0.5, 0, 0.5);
  CHECK(iou_obb(a, c) == Approx(0.125 / 1.875).epsilon(1e-12));
  CHECK(iou_aabb(a, c) == Approx(0.125 / 1.875).epsilon(1e-12));
  // Disjoint and touching boxes overlap by nothing.
  CHECK(iou_obb(a, box(1.0, 0, 0.5, 0.5)) == 0.0);
  CHECK(iou_obb(a, box(3.0, 0, 0.5, 0.5)) == 0.0);
  CHECK(iou_obb(a, a) == Approx(1.0));
}

TEST_CASE("rotated boxes: exact footprint clipping vs the AABB of the corners", "[eval][geometry]") {
  const double pi = std::acos(-1.0);
  auto a = box(0, 0, 0.5, 0.5), b = box(0, 0, 0.5, 0.5, 0.5, pi / 4);
  // A unit square and the same square turned 45° meet in a regular octagon of
  // area 2(√2 − 1).
  double oct = 2 * (std::sqrt(2.0) - 1);
  CHECK(iou_obb(a, b) == Approx(oct / (2 - oct)).epsilon(1e-9));
  // The turned square's AABB is √2 x √2 (area 2) and contains the unit square.
  CHECK(iou_aabb(a, b) == Approx(1.0 / 2).epsilon(1e-9));
  auto bb = aabb_of(b);
  CHECK(bb[3] - bb[0] == Approx(std::sqrt(2.0)));
}

TEST_CASE("footprints are counter-clockwise with the frame's axes", "[eval][geometry]") {
  const double pi = std::acos(-1.0);
  auto f = footprint(box(1, 2, 0.3, 0.1, 0.5, pi / 2));
  CHECK(data::signed_area(f) == Approx(4 * 0.3 * 0.1));
  // θ = 90°: local x = (cos θ, −sin θ) = (0, −1), so the long side runs along Y.
  auto bb = data::bounds(f);
  CHECK(bb[2] - bb[0] == Approx(0.2));
  CHECK(bb[3] - bb[1] == Approx(0.6));
}

TEST_CASE("clipping a concave floor by a convex footprint keeps the right area", "[eval][geometry]") {
  // L-shaped floor: [0,2]x[0,2] without the square [1,2]x[1,2].
  data::Polygon L = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  // A box over the notch: [0.5, 1.5] x [0.5, 1.5] -> inside area 1 - 0.25.
  auto fp = footprint(box(1, 1, 0.5, 0.5));
  CHECK(intersection_area(L, fp) == Approx(0.75).epsilon(1e-12));
  CHECK(distance_to_boundary(L, 1.5, 1.5) == Approx(0.5));
}

TEST_CASE("scene pairwise IoU averages all pairs, zeros included", "[eval][geometry]") {
  auto r = room("r", rect(-2, -2, 2, 2),
                {obj("bed", box(0, 0, 0.5, 0.5)), obj("bed", box(0.5, 0, 0.5, 0.5)), obj("bed", box(-1.5, -1.5, 0.2, 0.2))});
  auto s = scene_overlap(r);
  CHECK(s.pairs == 3);
  CHECK(s.obb == Approx((1.0 / 3) / 3));
  auto single = room("s", rect(-2, -2, 2, 2), {obj("bed", box(0, 0, 0.5, 0.5))});
  auto t = pairwise_overlap({r, single});
  CHECK(t.rooms == 1);
  CHECK(t.rooms_without_pairs == 1);
  CHECK(t.aabb == Approx((1.0 / 3) / 3));
}
