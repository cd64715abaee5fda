#include "eval/metric_bounds.h"

#include <algorithm>

#include "core/error.h"
#include "eval/box_geometry.h"
#include "eval/pixel_grid.h"
#include "eval/ps_raster.h"

namespace caslayout::eval {

std::vector<ObjectBounds> object_bounds(const data::Room& room, const BoundsOptions& opt) {
  CL_CHECK(room.floor_polygon.size() >= 3, "object_bounds: room ", room.uid, " has no floor polygon");
  const PsFrame frame = ps_frame(room, opt.raster_size);
  const Grid floor = ps_floor_mask(room, frame);
  std::vector<ObjectBounds> res(room.objects.size());
  for (size_t i = 0; i < room.objects.size(); ++i) {
    const data::Obb& b = room.objects[i].obb;
    ObjectBounds& o = res[i];
    Polygon corners = ps_box_corners(b, frame);
    Grid box(frame.size, frame.size);
    fill_polygon(box, corners);
    // Only the corners' bounding rows and columns can hold box pixels.
    auto bb = data::bounds(corners);
    int c0 = std::max(0, int(bb[0])), c1 = std::min(frame.size - 1, int(bb[2]));
    int r0 = std::max(0, int(bb[1])), r1 = std::min(frame.size - 1, int(bb[3]));
    for (int r = r0; r <= r1 && !o.out_raster; ++r)
      for (int c = c0; c <= c1; ++c)
        if (box.at(r, c) && !floor.at(r, c)) {
          o.out_raster = true;
          break;
        }

    Polygon fp = footprint(b);
    double area = polygon_area(fp);
    o.outside_area = std::max(0.0, area - intersection_area(room.floor_polygon, fp));
    for (const auto& c : fp)
      if (!data::point_in_polygon(room.floor_polygon, c[0], c[1]))
        o.penetration = std::max(o.penetration, distance_to_boundary(room.floor_polygon, c[0], c[1]));
    o.out_exact = (area > 0 && o.outside_area > opt.area_frac * area) || o.penetration > opt.penetration_m;
  }
  return res;
}

BoundsTally out_of_bounds(const std::vector<data::Room>& rooms, const BoundsOptions& opt) {
  BoundsTally t;
  for (const auto& r : rooms) {
    if (r.floor_polygon.size() < 3) {
      ++t.rooms_without_floor;
      continue;
    }
    ++t.rooms;
    for (const auto& o : object_bounds(r, opt)) {
      ++t.objects;
      t.out_raster += o.out_raster;
      t.out_exact += o.out_exact;
    }
  }
  return t;
}

}  // namespace caslayout::eval
