#include "eval/ps_raster.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace caslayout::eval {

double PsFrame::to_pixel(double metres) const { return double(pixels(metres)) + size / 2; }

int PsFrame::pixels(double metres) const { return int(std::trunc(metres / scale * (size / 2))); }

PsFrame ps_frame(const data::Room& room, int size) {
  CL_CHECK(!room.floor_polygon.empty(), "ps_frame: room ", room.uid, " has no floor polygon");
  double m = 0;
  for (const auto& v : room.floor_polygon) m = std::max({m, std::fabs(v[0]), std::fabs(v[1])});
  PsFrame f;
  f.scale = m + 0.2;
  f.size = size;
  return f;
}

Grid ps_floor_mask(const data::Room& room, const PsFrame& f) {
  data::Polygon px;
  px.reserve(room.floor_polygon.size());
  for (const auto& v : room.floor_polygon) px.push_back({f.to_pixel(v[0]), f.to_pixel(v[1])});
  Grid g(f.size, f.size);
  fill_polygon(g, px);
  return g;
}

data::Polygon ps_box_corners(const data::Obb& b, const PsFrame& f) {
  const double cx = f.to_pixel(b.cx), cy = f.to_pixel(b.cy);
  const double w = 2.0 * f.pixels(b.hx), h = 2.0 * f.pixels(b.hy);
  // boxPoints with angle −θ: width along (cos θ, −sin θ) = the local x axis u,
  // height along (sin θ, cos θ) = v, in (column, row) = (X, Y).
  auto u = b.axis_x();
  auto v = b.axis_y();
  const double sa[4] = {-1, -1, 1, 1}, sb[4] = {1, -1, -1, 1};
  data::Polygon p(4);
  for (int k = 0; k < 4; ++k) {
    double x = cx + sa[k] * 0.5 * w * u[0] + sb[k] * 0.5 * h * v[0];
    double y = cy + sa[k] * 0.5 * w * u[1] + sb[k] * 0.5 * h * v[1];
    p[k] = {std::trunc(x), std::trunc(y)};
  }
  return p;
}

}  // namespace caslayout::eval
