#pragma once
// Wall contact (ours; docs/eval.md): how many objects stand against a wall the way
// real furniture does. An object's wall clearance is the smallest signed distance
// of its footprint's corners to the floor polygon's boundary, + inside and −
// outside. Real bedrooms have about 60 % of their standing objects within ±5 cm of
// a wall; a box stage that has not learnt to snap leaves them floating off the wall
// or sunk into it, which R_out (out or not) and R_walk (free floor) do not separate.
// Objects whose centre is at or above `max_centre_height` (hanging lamps) are left
// out, as for R_walk.
#include <vector>

#include "data/layout.h"
#include "data/polygon.h"

namespace caslayout::eval {

struct ContactOptions {
  double touch_m = 0.05;           // |clearance| <= this: touching a wall
  double float_m = 0.20;           // clearance > this: standing free of every wall
  double max_centre_height = 1.5;  // objects at or above do not count (lamps)
};

// Requires a floor polygon with at least 3 vertices.
double wall_clearance(const data::Obb& box, const data::Polygon& floor);

struct ContactTally {
  long objects = 0, touching = 0, crossing = 0, floating = 0;  // crossing: clearance < −touch_m
  long rooms = 0, rooms_without_floor = 0;
  double rate(long n) const { return objects ? double(n) / objects : 0.0; }
};

ContactTally wall_contact(const std::vector<data::Room>& rooms, const ContactOptions& opt = {});

}  // namespace caslayout::eval
