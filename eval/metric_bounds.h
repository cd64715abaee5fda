#pragma once
// R_out, the out-of-bound rate (docs/design/metrics.md §6): which objects leave the floor.
//  - raster (PhyScene-faithful): out if any pixel of the box's PhyScene footprint
//    lies off the floor mask of the PhyScene raster;
//  - exact: out if the part of the footprint outside the floor polygon exceeds
//    `area_frac` of the footprint, or a footprint corner lies more than
//    `penetration_m` outside the floor.
// R_out = out objects / objects over all scenes with a floor polygon, lamps included.
#include <vector>

#include "data/layout.h"

namespace caslayout::eval {

struct BoundsOptions {
  double area_frac = 0.01;      // exact: 1 % of the footprint
  double penetration_m = 0.02;  // exact: 2 cm
  int raster_size = 256;
};

struct ObjectBounds {
  bool out_raster = false;
  bool out_exact = false;
  double outside_area = 0;  // m², footprint minus floor
  double penetration = 0;   // m, farthest corner outside the floor (0 if none)
};

// Per object of the room; requires a floor polygon.
std::vector<ObjectBounds> object_bounds(const data::Room& room, const BoundsOptions& opt = {});

struct BoundsTally {
  long objects = 0, out_raster = 0, out_exact = 0;
  long rooms = 0, rooms_without_floor = 0;
  double rate_raster() const { return objects ? double(out_raster) / objects : 0.0; }
  double rate_exact() const { return objects ? double(out_exact) / objects : 0.0; }
};

BoundsTally out_of_bounds(const std::vector<data::Room>& rooms, const BoundsOptions& opt = {});

}  // namespace caslayout::eval
