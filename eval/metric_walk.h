#pragma once
// R_walk, the walkable-area ratio (docs/design/metrics.md §7), in two variants:
//  - paper: the free configuration space of a disk of diameter `width_m`
//    (0.5 m) among the floor and the footprints of objects whose centre height is
//    below `max_centre_height` (1.5 m), on a `resolution_m` grid; ratio = largest
//    8-connected component / all of it;
//  - PhyScene-faithful (robot width 0.3 m): the PhyScene raster, floor eroded by
//    a w x w square, boxes drawn filled with an outline of thickness w, and the
//    area of the FIRST component in OpenCV's labelling order (PhyScene returns
//    inside its loop, so it is not the largest) over the walkable total.
// A room without walkable pixels scores 0 in both (as PhyScene).
#include <vector>

#include "data/layout.h"

namespace caslayout::eval {

struct WalkOptions {
  double width_m = 0.5;           // paper: regions of minimum width 0.5 m
  double resolution_m = 0.02;     // paper-variant grid (coarser for floors over 41 m, 2048 px a side)
  double max_centre_height = 1.5; // objects at or above (hanging lamps) do not block
  double ps_robot_width_m = 0.3;  // PhyScene calls its metric with 0.3 m
  int ps_raster_size = 256;
};

// Both require a floor polygon.
double walkable_ratio(const data::Room& room, const WalkOptions& opt = {});
double walkable_ratio_ps(const data::Room& room, const WalkOptions& opt = {});

struct WalkTally {
  double paper = 0, ps = 0;  // means over rooms with a floor
  long rooms = 0, rooms_without_floor = 0;
};
WalkTally walkable(const std::vector<data::Room>& rooms, const WalkOptions& opt = {});

}  // namespace caslayout::eval
