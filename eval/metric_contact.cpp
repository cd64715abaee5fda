#include "eval/metric_contact.h"

#include <algorithm>
#include <limits>

#include "core/error.h"
#include "eval/box_geometry.h"

namespace caslayout::eval {

double wall_clearance(const data::Obb& box, const data::Polygon& floor) {
  CL_CHECK(floor.size() >= 3, "wall_clearance: a floor polygon needs 3 vertices, found ", floor.size());
  double best = std::numeric_limits<double>::infinity();
  for (const auto& c : footprint(box)) {
    const double d = distance_to_boundary(floor, c[0], c[1]);
    best = std::min(best, data::point_in_polygon(floor, c[0], c[1]) ? d : -d);
  }
  return best;
}

ContactTally wall_contact(const std::vector<data::Room>& rooms, const ContactOptions& opt) {
  ContactTally t;
  for (const auto& r : rooms) {
    if (r.floor_polygon.size() < 3) {
      ++t.rooms_without_floor;
      continue;
    }
    ++t.rooms;
    for (const auto& o : r.objects) {
      if (o.obb.cz >= opt.max_centre_height) continue;
      const double c = wall_clearance(o.obb, r.floor_polygon);
      ++t.objects;
      if (c < -opt.touch_m) ++t.crossing;
      else if (c <= opt.touch_m) ++t.touching;
      else if (c > opt.float_m) ++t.floating;
    }
  }
  return t;
}

}  // namespace caslayout::eval
