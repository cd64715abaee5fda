#pragma once
// Door/window operational-space overlap (docs/design/metrics.md §8; the paper gives no
// definition, this is our proposal):
//  - door zone: the rectangle on the room side of the door, as wide as the door
//    and as deep as it is wide; objects count when their bottom is below the
//    door's top (a pendant lamp above the frame does not block it);
//  - window zone: as wide as the window, 0.5 m deep; objects count when their
//    top is above the window's bottom;
//  - score of an element = area(zone ∩ ∪ counted footprints) / area(zone),
//    measured on a `samples` x `samples` grid of points over the zone; averaged
//    over elements.
#include <vector>

#include "data/layout.h"
#include "data/polygon.h"

namespace caslayout::eval {

struct OpeningsOptions {
  double window_depth_m = 0.5;
  int samples = 64;  // per side of the zone: 1/64 of its width and depth
};

// Zone of a door or window as a counter-clockwise rectangle.
data::Polygon opening_zone(const data::Element& e, const OpeningsOptions& opt = {});

// Covered fraction of the zone of element `e` in `room`.
double opening_overlap(const data::Room& room, const data::Element& e, const OpeningsOptions& opt = {});

struct OpeningsTally {
  double doors = 0, windows = 0, all = 0;  // means over elements
  long n_doors = 0, n_windows = 0;
  long rooms_with_openings = 0;
};
OpeningsTally openings_overlap(const std::vector<data::Room>& rooms, const OpeningsOptions& opt = {});

}  // namespace caslayout::eval
