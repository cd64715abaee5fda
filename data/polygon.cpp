#include "data/polygon.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>

#include "core/error.h"

namespace caslayout::data {

namespace {
double cross(const Vec2& o, const Vec2& a, const Vec2& b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}
bool on_segment(const Vec2& p, const Vec2& a, const Vec2& b, double eps) {
  return std::min(a[0], b[0]) - eps <= p[0] && p[0] <= std::max(a[0], b[0]) + eps &&
         std::min(a[1], b[1]) - eps <= p[1] && p[1] <= std::max(a[1], b[1]) + eps;
}
// Closed-segment intersection with a small tolerance (touching counts).
bool segments_touch(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d, double eps) {
  double d1 = cross(c, d, a), d2 = cross(c, d, b), d3 = cross(a, b, c), d4 = cross(a, b, d);
  if (((d1 > eps && d2 < -eps) || (d1 < -eps && d2 > eps)) && ((d3 > eps && d4 < -eps) || (d3 < -eps && d4 > eps)))
    return true;
  if (std::fabs(d1) <= eps && on_segment(a, c, d, 1e-9)) return true;
  if (std::fabs(d2) <= eps && on_segment(b, c, d, 1e-9)) return true;
  if (std::fabs(d3) <= eps && on_segment(c, a, b, 1e-9)) return true;
  if (std::fabs(d4) <= eps && on_segment(d, a, b, 1e-9)) return true;
  return false;
}
}  // namespace

double signed_area(const Polygon& p) {
  double a = 0;
  for (size_t i = 0, n = p.size(); i < n; ++i) {
    const Vec2& u = p[i];
    const Vec2& v = p[(i + 1) % n];
    a += u[0] * v[1] - v[0] * u[1];
  }
  return 0.5 * a;
}

std::array<double, 4> bounds(const Polygon& p) {
  CL_CHECK(!p.empty(), "bounds of an empty polygon");
  std::array<double, 4> b = {p[0][0], p[0][1], p[0][0], p[0][1]};
  for (const auto& v : p) {
    b[0] = std::min(b[0], v[0]), b[1] = std::min(b[1], v[1]);
    b[2] = std::max(b[2], v[0]), b[3] = std::max(b[3], v[1]);
  }
  return b;
}

bool point_in_polygon(const Polygon& p, double x, double y) {
  bool in = false;
  for (size_t i = 0, n = p.size(), j = n - 1; i < n; j = i++) {
    const Vec2& a = p[i];
    const Vec2& b = p[j];
    if ((a[1] > y) != (b[1] > y)) {
      double xc = a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
      if (x < xc) in = !in;
    }
  }
  return in;
}

std::string polygon_problem(const Polygon& p) {
  if (p.size() < 3) return detail::cat("a polygon needs at least 3 vertices, found ", p.size());
  for (size_t i = 0; i < p.size(); ++i)
    if (!std::isfinite(p[i][0]) || !std::isfinite(p[i][1])) return detail::cat("vertex ", i, " is not finite");
  auto b = bounds(p);
  double scale = std::max({b[2] - b[0], b[3] - b[1], 1e-12});
  double area = signed_area(p);
  if (std::fabs(area) <= 1e-9 * scale * scale) return "zero area (all vertices on one line or repeated)";
  size_t n = p.size();
  for (size_t i = 0; i < n; ++i) {
    const Vec2& a = p[i];
    const Vec2& c = p[(i + 1) % n];
    if (std::hypot(a[0] - c[0], a[1] - c[1]) <= 1e-9 * scale)
      return detail::cat("vertices ", i, " and ", (i + 1) % n, " coincide");
  }
  // O(n^2) is fine: floor outlines have tens of vertices.
  double eps = 1e-12 * scale * scale;
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      if (j == i + 1 || (i == 0 && j == n - 1)) continue;  // adjacent edges share a vertex
      if (segments_touch(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n], eps))
        return detail::cat("self-intersecting: edge ", i, " crosses or touches edge ", j);
    }
  }
  // Adjacent edges folding back onto each other (a spike) also self-overlap.
  for (size_t i = 0; i < n; ++i) {
    const Vec2& prev = p[(i + n - 1) % n];
    const Vec2& cur = p[i];
    const Vec2& next = p[(i + 1) % n];
    double c = cross(prev, cur, next);
    double dot = (cur[0] - prev[0]) * (next[0] - cur[0]) + (cur[1] - prev[1]) * (next[1] - cur[1]);
    if (std::fabs(c) <= eps && dot < 0) return detail::cat("self-intersecting: the edges at vertex ", i, " fold back");
  }
  return "";
}

Polygon merge_collinear(const Polygon& in, double max_turn_deg) {
  Polygon p;
  for (const auto& v : in)
    if (p.empty() || std::hypot(v[0] - p.back()[0], v[1] - p.back()[1]) > 1e-9) p.push_back(v);
  while (p.size() > 1 && std::hypot(p[0][0] - p.back()[0], p[0][1] - p.back()[1]) <= 1e-9) p.pop_back();
  const double max_turn = max_turn_deg * M_PI / 180.0;
  bool changed = true;
  while (changed && p.size() > 3) {
    changed = false;
    for (size_t i = 0; i < p.size() && p.size() > 3; ++i) {
      size_t n = p.size();
      const Vec2& a = p[(i + n - 1) % n];
      const Vec2& b = p[i];
      const Vec2& c = p[(i + 1) % n];
      double a1 = std::atan2(b[1] - a[1], b[0] - a[0]);
      double a2 = std::atan2(c[1] - b[1], c[0] - b[0]);
      double turn = std::fabs(std::remainder(a2 - a1, 2 * M_PI));
      if (turn < max_turn) {
        p.erase(p.begin() + static_cast<long>(i));
        changed = true;
        --i;
      }
    }
  }
  return p;
}

MeshLoops boundary_loops(const std::vector<Vec2>& vertices, const std::vector<std::array<int64_t, 3>>& faces,
                         double weld_tol) {
  MeshLoops out;
  // Weld: snap to a grid of weld_tol and merge equal cells (plus the 8 neighbours,
  // so points straddling a cell border still meet).
  std::vector<int64_t> id(vertices.size(), -1);
  std::map<std::pair<int64_t, int64_t>, int64_t> cell;
  std::vector<Vec2> welded;
  for (size_t i = 0; i < vertices.size(); ++i) {
    int64_t gx = static_cast<int64_t>(std::llround(vertices[i][0] / weld_tol));
    int64_t gy = static_cast<int64_t>(std::llround(vertices[i][1] / weld_tol));
    int64_t found = -1;
    for (int dx = -1; dx <= 1 && found < 0; ++dx)
      for (int dy = -1; dy <= 1 && found < 0; ++dy) {
        auto it = cell.find({gx + dx, gy + dy});
        if (it != cell.end()) found = it->second;
      }
    if (found < 0) {
      found = static_cast<int64_t>(welded.size());
      welded.push_back(vertices[i]);
      cell[{gx, gy}] = found;
    }
    id[i] = found;
  }
  // Directed edges keep the triangle winding so loops come out consistently oriented.
  std::map<std::pair<int64_t, int64_t>, int> undirected;
  std::vector<std::pair<int64_t, int64_t>> directed;
  for (const auto& f : faces) {
    int64_t v[3] = {id[f[0]], id[f[1]], id[f[2]]};
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) continue;  // degenerate after welding
    for (int k = 0; k < 3; ++k) {
      int64_t a = v[k], b = v[(k + 1) % 3];
      undirected[{std::min(a, b), std::max(a, b)}]++;
      directed.push_back({a, b});
    }
  }
  std::unordered_multimap<int64_t, int64_t> next;
  for (const auto& [a, b] : directed)
    if (undirected[{std::min(a, b), std::max(a, b)}] == 1) next.emplace(a, b);
  while (!next.empty()) {
    auto it = next.begin();
    int64_t start = it->first;
    Polygon loop;
    int64_t cur = start;
    bool closed = false;
    while (true) {
      auto e = next.find(cur);
      if (e == next.end()) break;
      int64_t to = e->second;
      next.erase(e);
      loop.push_back(welded[cur]);
      cur = to;
      if (cur == start) {
        closed = true;
        break;
      }
    }
    if (!closed) {
      out.problem = "the floor mesh boundary is not closed (open edge chain)";
      continue;
    }
    if (loop.size() >= 3) out.loops.push_back(std::move(loop));
  }
  std::sort(out.loops.begin(), out.loops.end(),
            [](const Polygon& a, const Polygon& b) { return std::fabs(signed_area(a)) > std::fabs(signed_area(b)); });
  return out;
}

double yaw_from_front(double nx, double ny) { return std::atan2(nx, ny); }

std::vector<Element> walls_from_polygon(const Polygon& p, double height) {
  std::vector<Element> walls;
  for (size_t i = 0, n = p.size(); i < n; ++i) {
    const Vec2& a = p[i];
    const Vec2& b = p[(i + 1) % n];
    double dx = b[0] - a[0], dy = b[1] - a[1];
    double len = std::hypot(dx, dy);
    if (len <= 0) continue;
    Element w;
    w.kind = ElementKind::Wall;
    w.obb.cx = 0.5 * (a[0] + b[0]);
    w.obb.cy = 0.5 * (a[1] + b[1]);
    w.obb.cz = 0.5 * height;
    w.obb.hx = 0.5 * len;
    w.obb.hy = 0;
    w.obb.hz = 0.5 * height;
    // Counter-clockwise: the interior is to the left of the edge, n = (-dy, dx).
    w.obb.theta = yaw_from_front(-dy / len, dx / len);
    walls.push_back(w);
  }
  return walls;
}

}  // namespace caslayout::data
