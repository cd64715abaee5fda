#include "data/augment.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "data/polygon.h"

namespace caslayout::data {

namespace {
double wrap_angle(double a) {
  a = std::remainder(a, 2 * M_PI);
  return a;
}
// Wall endpoints: centre -/+ hx along local x.
void wall_ends(const Element& w, Vec2* a, Vec2* b) {
  auto u = w.obb.axis_x();
  *a = {w.obb.cx - u[0] * w.obb.hx, w.obb.cy - u[1] * w.obb.hx};
  *b = {w.obb.cx + u[0] * w.obb.hx, w.obb.cy + u[1] * w.obb.hx};
}
}  // namespace

Room rotate_room(const Room& room, int k) {
  k = ((k % 4) + 4) % 4;
  static const int kCos[4] = {1, 0, -1, 0}, kSin[4] = {0, 1, 0, -1};
  const double c = kCos[k], s = kSin[k], phi = k * M_PI / 2;
  Room r = room;
  auto rot = [&](double& x, double& y) {
    double nx = c * x - s * y, ny = s * x + c * y;
    x = nx, y = ny;
  };
  for (auto& o : r.objects) {
    rot(o.obb.cx, o.obb.cy);
    if (k) o.obb.theta = wrap_angle(o.obb.theta - phi);
  }
  for (auto& e : r.elements) {
    rot(e.obb.cx, e.obb.cy);
    if (k) e.obb.theta = wrap_angle(e.obb.theta - phi);
  }
  for (auto& v : r.floor_polygon) rot(v[0], v[1]);
  return r;
}

int derive_m_max(const std::vector<Room>& rooms, double percentile) {
  if (rooms.empty()) return 0;
  std::vector<size_t> n;
  for (const auto& r : rooms) n.push_back(r.elements.size());
  std::sort(n.begin(), n.end());
  // Nearest-rank percentile: the smallest count covering `percentile` % of rooms.
  size_t rank = static_cast<size_t>(std::ceil(percentile / 100.0 * n.size()));
  rank = std::clamp<size_t>(rank, 1, n.size());
  return static_cast<int>(n[rank - 1]);
}

int reduce_elements(Room& room, int m_max) {
  CL_CHECK(m_max > 0, "reduce_elements: m_max ", m_max);
  int removed = 0;
  while (static_cast<int>(room.elements.size()) > m_max) {
    std::vector<size_t> walls;
    for (size_t i = 0; i < room.elements.size(); ++i)
      if (room.elements[i].kind == ElementKind::Wall) walls.push_back(i);
    if (walls.size() >= 2) {
      size_t shortest = walls[0];
      for (size_t i : walls)
        if (room.elements[i].obb.hx < room.elements[shortest].obb.hx) shortest = i;
      Vec2 a, b;
      wall_ends(room.elements[shortest], &a, &b);
      // The neighbour sharing an endpoint with the least turn.
      size_t best = SIZE_MAX;
      double best_turn = 1e9;
      bool best_after = false;
      for (size_t i : walls) {
        if (i == shortest) continue;
        Vec2 c, d;
        wall_ends(room.elements[i], &c, &d);
        double turn = std::fabs(std::remainder(room.elements[i].obb.theta - room.elements[shortest].obb.theta, 2 * M_PI));
        if (std::hypot(c[0] - b[0], c[1] - b[1]) < 1e-6 && turn < best_turn) best = i, best_turn = turn, best_after = true;
        if (std::hypot(d[0] - a[0], d[1] - a[1]) < 1e-6 && turn < best_turn) best = i, best_turn = turn, best_after = false;
      }
      if (best != SIZE_MAX) {
        Vec2 c, d;
        wall_ends(room.elements[best], &c, &d);
        Vec2 p = best_after ? a : c, q = best_after ? d : b;
        double len = std::hypot(q[0] - p[0], q[1] - p[1]);
        Element& w = room.elements[best];
        w.obb.cx = 0.5 * (p[0] + q[0]), w.obb.cy = 0.5 * (p[1] + q[1]), w.obb.hx = 0.5 * len;
        double dx = (q[0] - p[0]) / len, dy = (q[1] - p[1]) / len;
        w.obb.theta = yaw_from_front(-dy, dx);
        room.elements.erase(room.elements.begin() + static_cast<long>(shortest));
        ++removed;
        continue;
      }
    }
    // No mergeable walls: drop the shortest door or window (or wall).
    size_t drop = 0;
    for (size_t i = 0; i < room.elements.size(); ++i) {
      bool cand_open = room.elements[i].kind != ElementKind::Wall, cur_open = room.elements[drop].kind != ElementKind::Wall;
      if ((cand_open && !cur_open) || (cand_open == cur_open && room.elements[i].obb.hx < room.elements[drop].obb.hx))
        drop = i;
    }
    room.elements.erase(room.elements.begin() + static_cast<long>(drop));
    ++removed;
  }
  return removed;
}

}  // namespace caslayout::data
