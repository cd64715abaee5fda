#include "eval/metric_openings.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "eval/box_geometry.h"

namespace caslayout::eval {

namespace {
double zone_depth(const data::Element& e, const OpeningsOptions& opt) {
  return e.kind == data::ElementKind::Door ? 2 * e.obb.hx : opt.window_depth_m;
}
bool counts(const data::Element& e, const data::Obb& o) {
  if (e.kind == data::ElementKind::Door) return o.z_bottom() < e.obb.z_top();
  return o.z_top() > e.obb.z_bottom();
}
}  // namespace

data::Polygon opening_zone(const data::Element& e, const OpeningsOptions& opt) {
  CL_CHECK(e.kind != data::ElementKind::Wall, "opening_zone of a wall");
  auto u = e.obb.axis_x();
  auto v = e.obb.axis_y();  // into the room
  const double a = e.obb.hx, d = zone_depth(e, opt);
  const double sa[4] = {-1, 1, 1, -1}, sd[4] = {0, 0, 1, 1};
  data::Polygon p(4);
  for (int k = 0; k < 4; ++k)
    p[k] = {e.obb.cx + sa[k] * a * u[0] + sd[k] * d * v[0], e.obb.cy + sa[k] * a * u[1] + sd[k] * d * v[1]};
  return p;
}

double opening_overlap(const data::Room& room, const data::Element& e, const OpeningsOptions& opt) {
  auto u = e.obb.axis_x();
  auto v = e.obb.axis_y();
  const double a = e.obb.hx, d = zone_depth(e, opt);
  if (a <= 0 || d <= 0) return 0.0;
  std::vector<Polygon> fps;
  data::Polygon zone = opening_zone(e, opt);
  for (const auto& o : room.objects)
    if (counts(e, o.obb) && intersection_area(footprint(o.obb), zone) > 0) fps.push_back(footprint(o.obb));
  if (fps.empty()) return 0.0;
  const int n = opt.samples;
  long covered = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double s = -a + (i + 0.5) * 2 * a / n, t = (j + 0.5) * d / n;
      double x = e.obb.cx + s * u[0] + t * v[0], y = e.obb.cy + s * u[1] + t * v[1];
      for (const auto& fp : fps)
        if (data::point_in_polygon(fp, x, y)) {
          ++covered;
          break;
        }
    }
  return double(covered) / double(n * n);
}

OpeningsTally openings_overlap(const std::vector<data::Room>& rooms, const OpeningsOptions& opt) {
  OpeningsTally t;
  for (const auto& r : rooms) {
    bool any = false;
    for (const auto& e : r.elements) {
      if (e.kind == data::ElementKind::Wall) continue;
      any = true;
      double s = opening_overlap(r, e, opt);
      if (e.kind == data::ElementKind::Door) t.doors += s, ++t.n_doors;
      else t.windows += s, ++t.n_windows;
    }
    t.rooms_with_openings += any;
  }
  long n = t.n_doors + t.n_windows;
  if (n) t.all = (t.doors + t.windows) / double(n);
  if (t.n_doors) t.doors /= double(t.n_doors);
  if (t.n_windows) t.windows /= double(t.n_windows);
  return t;
}

}  // namespace caslayout::eval
