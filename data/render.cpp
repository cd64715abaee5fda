#include "data/render.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"
#include "data/polygon.h"
#include "data/raster.h"
#include "data/vocab.h"

namespace caslayout::data {

namespace {

// colorsys.hls_to_rgb helper.
double hls_value(double m1, double m2, double hue) {
  hue = hue - std::floor(hue);
  if (hue < 1.0 / 6) return m1 + (m2 - m1) * hue * 6;
  if (hue < 0.5) return m2;
  if (hue < 2.0 / 3) return m1 + (m2 - m1) * (2.0 / 3 - hue) * 6;
  return m1;
}

struct Canvas {
  Image img;
  double extent;
  double px;  // metres per pixel
  double col_of(double x) const { return (x + extent) / px - 0.5; }
  double row_of(double y) const { return (y + extent) / px - 0.5; }
  double x_of(int j) const { return -extent + (j + 0.5) * px; }
  double y_of(int i) const { return -extent + (i + 0.5) * px; }
  void put(int i, int j, const std::array<uint8_t, 3>& c) {
    if (i < 0 || j < 0 || i >= img.height || j >= img.width) return;
    uint8_t* p = &img.pixels[(static_cast<size_t>(i) * img.width + j) * 3];
    p[0] = c[0], p[1] = c[1], p[2] = c[2];
  }
  // Thick segment: pixels whose centre is within half_w metres of it.
  void segment(double ax, double ay, double bx, double by, double half_w, const std::array<uint8_t, 3>& c) {
    int j0 = static_cast<int>(std::floor(col_of(std::min(ax, bx) - half_w))), j1 = static_cast<int>(std::ceil(col_of(std::max(ax, bx) + half_w)));
    int i0 = static_cast<int>(std::floor(row_of(std::min(ay, by) - half_w))), i1 = static_cast<int>(std::ceil(row_of(std::max(ay, by) + half_w)));
    double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
    for (int i = std::max(i0, 0); i <= std::min(i1, img.height - 1); ++i)
      for (int j = std::max(j0, 0); j <= std::min(j1, img.width - 1); ++j) {
        double x = x_of(j), y = y_of(i);
        double t = len2 > 0 ? std::clamp(((x - ax) * dx + (y - ay) * dy) / len2, 0.0, 1.0) : 0.0;
        double ex = ax + t * dx - x, ey = ay + t * dy - y;
        if (ex * ex + ey * ey <= half_w * half_w) put(i, j, c);
      }
  }
};

}  // namespace

std::array<uint8_t, 3> palette_color(int i, int n) {
  CL_CHECK(n > 0 && i >= 0 && i < n, "palette_color(", i, ", ", n, ")");
  double h = static_cast<double>(i) / n + 0.01;
  h -= std::floor(h);
  const double l = 0.6, s = 0.65;
  double m2 = l <= 0.5 ? l * (1 + s) : l + s - l * s;
  double m1 = 2 * l - m2;
  double rgb[3] = {hls_value(m1, m2, h + 1.0 / 3), hls_value(m1, m2, h), hls_value(m1, m2, h - 1.0 / 3)};
  std::array<uint8_t, 3> out{};
  for (int k = 0; k < 3; ++k) out[k] = static_cast<uint8_t>(std::lround(rgb[k] * 255));
  return out;
}

Image render_room(const Room& room, const Vocab& vocab, const RenderOptions& opt) {
  CL_CHECK(opt.size >= 8 && opt.size <= 8192, "render size ", opt.size);
  Canvas cv;
  cv.extent = opt.extent > 0 ? opt.extent : (room.room_type == "bedroom" ? 3.1 : 6.2);
  cv.px = 2 * cv.extent / opt.size;
  cv.img.width = cv.img.height = opt.size;
  cv.img.channels = 3;
  cv.img.pixels.assign(static_cast<size_t>(opt.size) * opt.size * 3, 0);
  if (opt.floor && room.floor_polygon.size() >= 3) {
    Mask m = rasterize_floor(room.floor_polygon, opt.size, cv.extent);
    for (size_t k = 0; k < m.pixels.size(); ++k)
      if (m.pixels[k]) cv.img.pixels[3 * k] = cv.img.pixels[3 * k + 1] = cv.img.pixels[3 * k + 2] = 255;
  }
  // Furniture: painter's order by ascending top height (higher surfaces cover lower ones).
  std::vector<size_t> order(room.objects.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return room.objects[a].obb.z_top() < room.objects[b].obb.z_top(); });
  for (size_t idx : order) {
    const Object& o = room.objects[idx];
    int ci = vocab.class_index(o.label);
    std::array<uint8_t, 3> col = ci >= 0 ? palette_color(ci, vocab.num_classes()) : std::array<uint8_t, 3>{255, 0, 255};
    auto u = o.obb.axis_x(), v = o.obb.axis_y();
    double r = std::hypot(o.obb.hx, o.obb.hy);
    int j0 = static_cast<int>(std::floor(cv.col_of(o.obb.cx - r))), j1 = static_cast<int>(std::ceil(cv.col_of(o.obb.cx + r)));
    int i0 = static_cast<int>(std::floor(cv.row_of(o.obb.cy - r))), i1 = static_cast<int>(std::ceil(cv.row_of(o.obb.cy + r)));
    for (int i = std::max(i0, 0); i <= std::min(i1, opt.size - 1); ++i)
      for (int j = std::max(j0, 0); j <= std::min(j1, opt.size - 1); ++j) {
        double dx = cv.x_of(j) - o.obb.cx, dy = cv.y_of(i) - o.obb.cy;
        if (std::fabs(dx * u[0] + dy * u[1]) <= o.obb.hx && std::fabs(dx * v[0] + dy * v[1]) <= o.obb.hy) cv.put(i, j, col);
      }
    if (opt.fronts) {
      // Front edge (local +y) in a darker shade of the class colour.
      std::array<uint8_t, 3> dark = {static_cast<uint8_t>(col[0] / 2), static_cast<uint8_t>(col[1] / 2),
                                     static_cast<uint8_t>(col[2] / 2)};
      double fx = o.obb.cx + v[0] * o.obb.hy, fy = o.obb.cy + v[1] * o.obb.hy;
      double w = std::max(1.0 * cv.px, 0.03);
      cv.segment(fx - u[0] * o.obb.hx, fy - u[1] * o.obb.hx, fx + u[0] * o.obb.hx, fy + u[1] * o.obb.hx, w, dark);
      cv.segment(o.obb.cx, o.obb.cy, fx, fy, 0.5 * w, dark);
    }
  }
  if (opt.elements) {
    // Walls first, then openings on top of them.
    for (int pass = 0; pass < 2; ++pass)
      for (const auto& e : room.elements) {
        bool wall = e.kind == ElementKind::Wall;
        if (wall != (pass == 0)) continue;
        auto u = e.obb.axis_x();
        double half_w = wall ? std::max(cv.px, 0.03) : std::max(2 * cv.px, 0.06);
        const auto& col = wall ? kWallColor : e.kind == ElementKind::Door ? kDoorColor : kWindowColor;
        cv.segment(e.obb.cx - u[0] * e.obb.hx, e.obb.cy - u[1] * e.obb.hx, e.obb.cx + u[0] * e.obb.hx,
                   e.obb.cy + u[1] * e.obb.hx, half_w, col);
      }
  }
  return cv.img;
}

}  // namespace caslayout::data
