// Wall contact: signed clearance of a footprint to the floor boundary, and the
// touching / into-a-wall / free-of-walls shares (lamps left out).
#include <catch2/catch.hpp>
#include <cmath>

#include "eval/metric_contact.h"
#include "eval_rooms.h"

using namespace caslayout;
using namespace caslayout::eval;
using namespace caslayout::eval::testing;

TEST_CASE("wall clearance: flush 0, inside +, through the wall −, turned boxes by their corners", "[eval][contact]") {
  const auto floor = rect(-2, -1.5, 2, 1.5);
  CHECK(wall_clearance(box(1.5, 0, 0.5, 0.3), floor) == Approx(0).margin(1e-12));       // flush with x = 2
  CHECK(wall_clearance(box(1.3, 0, 0.5, 0.3), floor) == Approx(0.2).epsilon(1e-9));     // 20 cm off it
  CHECK(wall_clearance(box(1.6, 0, 0.5, 0.3), floor) == Approx(-0.1).epsilon(1e-9));    // 10 cm into it
  CHECK(wall_clearance(box(0, 0, 0.25, 0.25), floor) == Approx(1.25).epsilon(1e-9));    // centre: 1.5 − 0.25
  // A square turned 45° at the centre: its corners reach 0.25·√2 from the centre.
  CHECK(wall_clearance(box(0, 0, 0.25, 0.25, 0.5, M_PI / 4), floor) == Approx(1.5 - 0.25 * std::sqrt(2.0)).epsilon(1e-9));
}

TEST_CASE("wall contact: shares of touching, crossing and free objects; lamps and floorless rooms skipped", "[eval][contact]") {
  data::Obb lamp = box(0, 0, 0.3, 0.3, 0.2, 0, 2.2);  // centre height 2.4 m
  auto r = room("r", rect(-2, -1.5, 2, 1.5),
                {obj("wardrobe", box(1.52, 0, 0.5, 0.3)),     // 2 cm into the wall: touching
                 obj("double_bed", box(-1, -0.46, 0.8, 1.0)),  // 4 cm off the bottom wall: touching
                 obj("nightstand", box(0.4, 0, 0.25, 0.25)),   // free of walls
                 obj("desk", box(-1.5, 1.5, 0.5, 0.3)),        // half through the top wall: crossing
                 obj("cabinet", box(1.4, 1.1, 0.3, 0.3)),      // 10 cm off two walls: neither
                 obj("pendant_lamp", lamp)});
  const ContactTally t = wall_contact({r, room("nofloor", {}, {obj("bed", box(0, 0, 1, 1))})});
  CHECK(t.objects == 5);
  CHECK(t.touching == 2);
  CHECK(t.crossing == 1);
  CHECK(t.floating == 1);
  CHECK(t.rooms == 1);
  CHECK(t.rooms_without_floor == 1);
  CHECK(t.rate(t.touching) == Approx(0.4));
}
