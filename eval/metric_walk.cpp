#include "eval/metric_walk.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "eval/box_geometry.h"
#include "eval/pixel_grid.h"
#include "eval/ps_raster.h"

namespace caslayout::eval {

double walkable_ratio(const data::Room& room, const WalkOptions& opt) {
  CL_CHECK(room.floor_polygon.size() >= 3, "walkable_ratio: room ", room.uid, " has no floor polygon");
  auto bb = data::bounds(room.floor_polygon);
  // A huge (say, broken generated) floor must not allocate gigabytes: beyond
  // 2048 pixels a side the grid coarsens instead.
  const double res = std::max(opt.resolution_m, std::max(bb[2] - bb[0], bb[3] - bb[1]) / 2048.0);
  // A margin of blocked pixels around the floor so the outside is an obstacle.
  const double x0 = bb[0] - 2 * res, y0 = bb[1] - 2 * res;
  const int W = int(std::ceil((bb[2] - bb[0]) / res)) + 4, H = int(std::ceil((bb[3] - bb[1]) / res)) + 4;
  // Pixel c samples x = x0 + (c + 1/2)·res, so a point maps to (x − x0)/res − 1/2.
  auto to_px = [&](const Polygon& p) {
    Polygon q(p.size());
    for (size_t k = 0; k < p.size(); ++k) q[k] = {(p[k][0] - x0) / res - 0.5, (p[k][1] - y0) / res - 0.5};
    return q;
  };
  Grid free_space(W, H);
  fill_polygon(free_space, to_px(room.floor_polygon), 1);
  for (const auto& o : room.objects)
    if (o.obb.cz < opt.max_centre_height) fill_polygon(free_space, to_px(footprint(o.obb)), 0);
  // A disk of radius r fits around p iff the nearest blocked pixel centre is more
  // than r + half a pixel away (the blocked region starts half a pixel earlier).
  auto d2 = squared_distance_to_zero(free_space);
  const double r_px = 0.5 * opt.width_m / res + 0.5;
  Grid config(W, H);
  for (size_t k = 0; k < d2.size(); ++k) config.cells[k] = d2[k] >= r_px * r_px;
  Components cc = connected_components(config);
  if (cc.count == 0) return 0.0;
  long total = 0, best = 0;
  for (long s : cc.sizes) total += s, best = std::max(best, s);
  return double(best) / double(total);
}

double walkable_ratio_ps(const data::Room& room, const WalkOptions& opt) {
  CL_CHECK(room.floor_polygon.size() >= 3, "walkable_ratio_ps: room ", room.uid, " has no floor polygon");
  const PsFrame frame = ps_frame(room, opt.ps_raster_size);
  const int w = frame.pixels(opt.ps_robot_width_m);
  Grid walk = erode_square(ps_floor_mask(room, frame), w);
  for (const auto& o : room.objects) {
    if (!(o.obb.cz < opt.max_centre_height)) continue;
    Polygon corners = ps_box_corners(o.obb, frame);
    stroke_polygon(walk, corners, 0.5 * w, 0);
    fill_polygon(walk, corners, 0);
  }
  Components cc = connected_components(walk);
  if (cc.count == 0) return 0.0;
  long total = 0;
  for (long s : cc.sizes) total += s;
  return double(cc.sizes[0]) / double(total);
}

WalkTally walkable(const std::vector<data::Room>& rooms, const WalkOptions& opt) {
  WalkTally t;
  for (const auto& r : rooms) {
    if (r.floor_polygon.size() < 3) {
      ++t.rooms_without_floor;
      continue;
    }
    ++t.rooms;
    t.paper += walkable_ratio(r, opt);
    t.ps += walkable_ratio_ps(r, opt);
  }
  if (t.rooms) t.paper /= double(t.rooms), t.ps /= double(t.rooms);
  return t;
}

}  // namespace caslayout::eval
