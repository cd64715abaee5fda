#include <catch2/catch.hpp>
#include <cmath>

#include "eval/metric_bounds.h"
#include "eval/metric_openings.h"
#include "eval/metric_walk.h"
#include "eval/pixel_grid.h"
#include "eval/ps_raster.h"
#include "eval_rooms.h"

using namespace caslayout;
using namespace caslayout::eval;
using namespace caslayout::eval::testing;

TEST_CASE("an object half outside the floor counts as out", "[eval][bounds]") {
  // 4 x 3 m room; a 1 x 0.6 m wardrobe centred on the right wall (half outside),
  // a nightstand well inside, and a bed flush with the bottom wall.
  auto r = room("r", rect(-2, -1.5, 2, 1.5),
                {obj("wardrobe", box(2.0, 0, 0.5, 0.3)), obj("nightstand", box(0, 0, 0.25, 0.25)),
                 obj("double_bed", box(-1, -0.5, 0.8, 1.0))});
  auto ob = object_bounds(r);
  REQUIRE(ob.size() == 3);
  CHECK(ob[0].out_raster);
  CHECK(ob[0].out_exact);
  CHECK(ob[0].outside_area == Approx(0.3).epsilon(1e-9));
  CHECK(ob[0].penetration == Approx(0.5).epsilon(1e-9));
  CHECK_FALSE(ob[1].out_raster);
  CHECK_FALSE(ob[1].out_exact);
  // Flush with the wall is not out in the exact variant.
  CHECK_FALSE(ob[2].out_exact);
  auto t = out_of_bounds({r, room("nofloor", {}, {obj("bed", box(0, 0, 1, 1))})});
  CHECK(t.objects == 3);
  CHECK(t.out_exact == 1);
  CHECK(t.rooms_without_floor == 1);
  CHECK(t.rate_exact() == Approx(1.0 / 3));
}

TEST_CASE("exact R_out tolerates slivers below 1 % and 2 cm", "[eval][bounds]") {
  auto r = room("r", rect(-2, -1.5, 2, 1.5),
                {obj("wardrobe", box(1.505, 0, 0.5, 0.5)),    // 5 mm out: 0.5 % of the area
                 obj("wardrobe", box(-1.53, 0, 0.5, 0.5))});  // 3 cm out
  auto ob = object_bounds(r);
  CHECK_FALSE(ob[0].out_exact);
  CHECK(ob[1].out_exact);
  CHECK(ob[1].penetration == Approx(0.03).epsilon(1e-6));
}

TEST_CASE("PhyScene raster: frame, truncation and the object pixels", "[eval][bounds]") {
  auto r = room("r", rect(-2, -1.5, 2, 1.5));
  PsFrame f = ps_frame(r);
  CHECK(f.scale == Approx(2.2));
  CHECK(f.to_pixel(2.0) == 128 + int(2.0 / 2.2 * 128));
  CHECK(f.to_pixel(-2.0) == 128 - int(2.0 / 2.2 * 128));  // truncation toward zero
  Grid g = ps_floor_mask(r, f);
  int w = int(2.0 / 2.2 * 128) * 2 + 1, h = int(1.5 / 2.2 * 128) * 2 + 1;
  CHECK(g.count() == long(w) * h);
}

TEST_CASE("a row of furniture cutting a room in two gives R_walk = the larger side's share", "[eval][walk]") {
  // Room [-2, 2] x [-1.5, 1.5]; a row of wardrobes over x in [0.3, 0.7] spans the
  // full depth. Free strips: x in [-2, 0.3] (2.3 m) and [0.7, 2] (1.3 m).
  std::vector<data::Object> row;
  for (double y : {-1.0, 0.0, 1.0}) row.push_back(obj("wardrobe", box(0.5, y, 0.2, 0.5, 1.0)));
  auto r = room("r", rect(-2, -1.5, 2, 1.5), row);
  // Paper: a 0.5 m disk's centre stays 0.25 m from walls and furniture, so the
  // configuration space is x in [-1.75, 0.05] and [0.95, 1.75], y in [-1.25, 1.25].
  double paper = 1.8 / (1.8 + 0.8);
  CHECK(walkable_ratio(r) == Approx(paper).margin(0.01));
  // PhyScene (0.3 m): both sides shrink by about 0.3 m in total, left is labelled first.
  double ps = 2.0 / (2.0 + 1.0);
  CHECK(walkable_ratio_ps(r) == Approx(ps).margin(0.02));

  // With the row on the left the larger side is on the right: the paper variant
  // follows it, PhyScene's still returns the first (left, smaller) component.
  std::vector<data::Object> left;
  for (double y : {-1.0, 0.0, 1.0}) left.push_back(obj("wardrobe", box(-0.5, y, 0.2, 0.5, 1.0)));
  auto l = room("l", rect(-2, -1.5, 2, 1.5), left);
  CHECK(walkable_ratio(l) == Approx(paper).margin(0.01));
  CHECK(walkable_ratio_ps(l) == Approx(1.0 - ps).margin(0.02));

  // Hanging lamps (centre above 1.5 m) do not block; an empty room is one region.
  std::vector<data::Object> lamps;
  for (double y : {-1.0, 0.0, 1.0}) lamps.push_back(obj("pendant_lamp", box(0.5, y, 0.2, 0.5, 0.2, 0, 2.2)));
  CHECK(walkable_ratio(room("e", rect(-2, -1.5, 2, 1.5), lamps)) == Approx(1.0));
  CHECK(walkable_ratio_ps(room("e", rect(-2, -1.5, 2, 1.5), lamps)) == Approx(1.0));
}

TEST_CASE("a room with no standing space walks 0", "[eval][walk]") {
  auto r = room("r", rect(-0.2, -0.2, 0.2, 0.2));
  CHECK(walkable_ratio(r) == 0.0);
  auto t = walkable({r, room("nofloor", {})});
  CHECK(t.rooms == 1);
  CHECK(t.rooms_without_floor == 1);
}

TEST_CASE("connected components are numbered in OpenCV's 2x2-block order", "[eval][raster]") {
  Grid g(8, 4);
  g.at(0, 5) = 1;  // first in pixel raster order, but in block column 2
  g.at(1, 0) = 1;  // row 1 shares block row 0, block column 0: labelled first
  g.at(3, 3) = 1;
  g.at(2, 4) = 1;  // diagonal neighbour of (3, 3): same component (8-connected)
  Components c = connected_components(g);
  REQUIRE(c.count == 3);
  CHECK(c.labels[1 * 8 + 0] == 1);
  CHECK(c.labels[0 * 8 + 5] == 2);
  CHECK(c.labels[3 * 8 + 3] == 3);
  CHECK(c.labels[2 * 8 + 4] == 3);
  CHECK(c.sizes == std::vector<long>{1, 1, 2});
}

TEST_CASE("distance transform matches brute force", "[eval][raster]") {
  Grid g(13, 9, 1);
  g.at(2, 3) = 0;
  g.at(7, 11) = 0;
  g.at(4, 8) = 0;
  auto d = squared_distance_to_zero(g, false);
  for (int r = 0; r < 9; ++r)
    for (int c = 0; c < 13; ++c) {
      double best = 1e18;
      for (int rr = 0; rr < 9; ++rr)
        for (int cc = 0; cc < 13; ++cc)
          if (!g.at(rr, cc)) best = std::min(best, double((r - rr) * (r - rr) + (c - cc) * (c - cc)));
      CHECK(d[size_t(r) * 13 + c] == best);
    }
  // With the border blocked, a full grid's corner pixel is 1 away from outside.
  Grid full(5, 5, 1);
  auto e = squared_distance_to_zero(full, true);
  CHECK(e[0] == 1);
  CHECK(e[2 * 5 + 2] == 9);
}

TEST_CASE("square erosion uses OpenCV's anchor and border", "[eval][raster]") {
  Grid g(10, 10, 0);
  for (int r = 2; r < 8; ++r)
    for (int c = 2; c < 8; ++c) g.at(r, c) = 1;
  Grid e = erode_square(g, 4);  // offsets -2..+1
  CHECK(e.count() == 3 * 3);
  CHECK(e.at(4, 4) == 1);
  CHECK(e.at(6, 6) == 1);
  CHECK(e.at(3, 3) == 0);
  CHECK(e.at(7, 7) == 0);
  // The border does not erode.
  Grid full(6, 6, 1);
  CHECK(erode_square(full, 3).count() == 36);
}

TEST_CASE("polygon fill includes the boundary pixels", "[eval][raster]") {
  Grid g(10, 10);
  fill_polygon(g, {{2, 2}, {6, 2}, {6, 5}, {2, 5}});
  CHECK(g.count() == 5 * 4);
  Grid d(10, 10);
  fill_polygon(d, {{5, 1}, {8, 4}, {5, 7}, {2, 4}});  // diamond: 1 + 3 + 5 + 7 + 5 + 3 + 1
  CHECK(d.count() == 25);
  Grid s(10, 10);
  stroke_polygon(s, {{2, 2}, {8, 2}, {8, 8}, {2, 8}}, 1.0);
  CHECK(s.at(1, 2) == 1);
  CHECK(s.at(3, 3) == 1);
  CHECK(s.at(5, 5) == 0);  // inside, farther than 1 from every edge
  CHECK(s.at(0, 0) == 0);
}

TEST_CASE("door and window zones measure the blocked share", "[eval][openings]") {
  auto r = room("r", rect(-2, -1.5, 2, 1.5));
  data::Element door;
  door.kind = data::ElementKind::Door;
  // On the bottom wall (y = −1.5), 0.8 m wide, opening into the room (+Y).
  door.obb.cx = 0, door.obb.cy = -1.5, door.obb.cz = 1.05, door.obb.hx = 0.4, door.obb.hy = 0, door.obb.hz = 1.05;
  door.obb.theta = 0;
  r.elements.push_back(door);
  auto zone = opening_zone(door);
  CHECK(data::signed_area(zone) == Approx(0.64));
  CHECK(opening_overlap(r, door) == 0.0);
  // A cabinet covering the left half of the zone, and a ceiling lamp over it.
  r.objects.push_back(obj("cabinet", box(-0.3, -1.1, 0.3, 0.4)));
  r.objects.push_back(obj("ceiling_lamp", box(0.2, -1.1, 0.4, 0.4, 0.1, 0, 2.6)));
  CHECK(opening_overlap(r, door) == Approx(0.5).margin(1.0 / 64));

  data::Element win = door;
  win.kind = data::ElementKind::Window;
  win.obb.cz = 1.5, win.obb.hz = 0.6;  // from 0.9 m up
  data::Room w = room("w", rect(-2, -1.5, 2, 1.5), {obj("nightstand", box(0, -1.25, 0.4, 0.25, 0.3))});
  w.elements.push_back(win);
  CHECK(opening_overlap(w, win) == 0.0);  // below the sill
  w.objects.push_back(obj("wardrobe", box(0, -1.25, 0.4, 0.25, 1.0)));
  CHECK(opening_overlap(w, win) == Approx(1.0));
  auto t = openings_overlap({r, w});
  CHECK(t.n_doors == 1);
  CHECK(t.n_windows == 1);
  CHECK(t.all == Approx(0.75).margin(1.0 / 64));
}

TEST_CASE("a huge floor coarsens the walk grid instead of exhausting memory", "[eval][walk][slow]") {
  auto r = room("huge", rect(-60, -60, 60, 60), {obj("wardrobe", box(0, 0, 1, 1, 1))});
  CHECK(walkable_ratio(r) == Approx(1.0));
}
