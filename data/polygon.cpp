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

bool area_centroid(const Polygon& p, Vec2* c) {
  if (p.size() < 3) return false;
  double a2 = 0, cx = 0, cy = 0;
  for (size_t i = 0, n = p.size(); i < n; ++i) {
    const Vec2& u = p[i];
    const Vec2& v = p[(i + 1) % n];
    const double w = u[0] * v[1] - v[0] * u[1];
    a2 += w, cx += (u[0] + v[0]) * w, cy += (u[1] + v[1]) * w;
  }
  if (std::abs(a2) <= 1e-12) return false;
  *c = {cx / (3 * a2), cy / (3 * a2)};
  return true;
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
  if (std::fabs(signed_area(p)) <= 1e-9 * scale * scale) return "zero area (all vertices on one line or repeated)";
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
  std::vector<std::pair<int64_t, int64_t>> boundary;
  for (const auto& [a, b] : directed)
    if (undirected[{std::min(a, b), std::max(a, b)}] == 1) boundary.push_back({a, b});
  // T-junctions: floors made of several meshes meet along edges split at
  // different points. Split every boundary edge at the boundary vertices lying
  // on it; the shared pieces then cancel (they appear once in each direction).
  std::vector<int64_t> bverts;
  for (const auto& [a, b] : boundary) bverts.push_back(a), bverts.push_back(b);
  std::sort(bverts.begin(), bverts.end());
  bverts.erase(std::unique(bverts.begin(), bverts.end()), bverts.end());
  std::vector<std::pair<int64_t, int64_t>> pieces;
  for (const auto& [a, b] : boundary) {
    const Vec2& pa = welded[a];
    const Vec2& pb = welded[b];
    double dx = pb[0] - pa[0], dy = pb[1] - pa[1], len2 = dx * dx + dy * dy;
    std::vector<std::pair<double, int64_t>> on;
    for (int64_t c : bverts) {
      if (c == a || c == b) continue;
      const Vec2& pc = welded[c];
      double t = ((pc[0] - pa[0]) * dx + (pc[1] - pa[1]) * dy) / len2;
      if (t <= 1e-9 || t >= 1 - 1e-9) continue;
      double ex = pa[0] + t * dx - pc[0], ey = pa[1] + t * dy - pc[1];
      if (ex * ex + ey * ey <= weld_tol * weld_tol) on.push_back({t, c});
    }
    std::sort(on.begin(), on.end());
    int64_t prev = a;
    for (const auto& [t, c] : on) pieces.push_back({prev, c}), prev = c;
    pieces.push_back({prev, b});
  }
  std::map<std::pair<int64_t, int64_t>, int> piece_count;
  for (const auto& [a, b] : pieces) piece_count[{std::min(a, b), std::max(a, b)}]++;
  std::unordered_multimap<int64_t, int64_t> next;
  for (const auto& [a, b] : pieces)
    if (piece_count[{std::min(a, b), std::max(a, b)}] == 1) next.emplace(a, b);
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

Polygon convex_hull(std::vector<Vec2> pts) {
  std::sort(pts.begin(), pts.end());
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  if (pts.size() < 3) return pts;
  Polygon h(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], pts[i - 1]) <= 0) --k;
    h[k++] = pts[i - 1];
  }
  h.resize(k - 1);
  return h;
}

OrientedRect min_area_rect(const std::vector<Vec2>& points) {
  OrientedRect best;
  if (points.empty()) return best;
  Polygon h = convex_hull(points);
  if (h.size() == 1) {
    best.centre = h[0];
    return best;
  }
  double best_area = 1e300;
  for (size_t i = 0; i < h.size(); ++i) {
    const Vec2& a = h[i];
    const Vec2& b = h[(i + 1) % h.size()];
    double len = std::hypot(b[0] - a[0], b[1] - a[1]);
    if (len <= 1e-12) continue;
    Vec2 u = {(b[0] - a[0]) / len, (b[1] - a[1]) / len}, v = {-u[1], u[0]};
    double lo_u = 1e300, hi_u = -1e300, lo_v = 1e300, hi_v = -1e300;
    for (const auto& p : h) {
      double pu = p[0] * u[0] + p[1] * u[1], pv = p[0] * v[0] + p[1] * v[1];
      lo_u = std::min(lo_u, pu), hi_u = std::max(hi_u, pu), lo_v = std::min(lo_v, pv), hi_v = std::max(hi_v, pv);
    }
    double area = (hi_u - lo_u) * (hi_v - lo_v);
    if (area < best_area - 1e-12) {
      best_area = area;
      double cu = 0.5 * (lo_u + hi_u), cv = 0.5 * (lo_v + hi_v);
      best.centre = {cu * u[0] + cv * v[0], cu * u[1] + cv * v[1]};
      if (hi_u - lo_u >= hi_v - lo_v) {
        best.axis = u, best.half_length = 0.5 * (hi_u - lo_u), best.half_depth = 0.5 * (hi_v - lo_v);
      } else {
        best.axis = v, best.half_length = 0.5 * (hi_v - lo_v), best.half_depth = 0.5 * (hi_u - lo_u);
      }
    }
  }
  return best;
}

double triangles_area(const std::vector<Vec2>& v, const std::vector<std::array<int64_t, 3>>& faces) {
  double a = 0;
  for (const auto& f : faces) a += 0.5 * std::fabs(cross(v[f[0]], v[f[1]], v[f[2]]));
  return a;
}

namespace {
void douglas_peucker(const Polygon& p, size_t i0, size_t i1, double tol, std::vector<bool>& keep) {
  if (i1 <= i0 + 1) return;
  const Vec2& a = p[i0];
  const Vec2& b = p[i1];
  double dx = b[0] - a[0], dy = b[1] - a[1], len = std::hypot(dx, dy);
  double best = -1;
  size_t arg = i0;
  for (size_t k = i0 + 1; k < i1; ++k) {
    double d = len > 0 ? std::fabs((p[k][0] - a[0]) * dy - (p[k][1] - a[1]) * dx) / len
                       : std::hypot(p[k][0] - a[0], p[k][1] - a[1]);
    if (d > best) best = d, arg = k;
  }
  if (best > tol) {
    keep[arg] = true;
    douglas_peucker(p, i0, arg, tol, keep);
    douglas_peucker(p, arg, i1, tol, keep);
  }
}
}  // namespace

Polygon union_outline(const std::vector<Vec2>& v, const std::vector<std::array<int64_t, 3>>& faces, double cell) {
  if (v.empty() || faces.empty()) return {};
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const auto& f : faces)
    for (int k = 0; k < 3; ++k) {
      const Vec2& p = v[f[k]];
      x0 = std::min(x0, p[0]), y0 = std::min(y0, p[1]), x1 = std::max(x1, p[0]), y1 = std::max(y1, p[1]);
    }
  // One empty cell of margin on every side so the region never touches the border.
  x0 -= 2 * cell, y0 -= 2 * cell;
  int W = static_cast<int>(std::ceil((x1 - x0) / cell)) + 3, H = static_cast<int>(std::ceil((y1 - y0) / cell)) + 3;
  if (W <= 0 || H <= 0 || static_cast<double>(W) * H > 64e6) return {};  // > 80 m floors are not rooms
  std::vector<uint8_t> in(static_cast<size_t>(W) * H, 0);
  for (const auto& f : faces) {
    const Vec2& a = v[f[0]];
    const Vec2& b = v[f[1]];
    const Vec2& c = v[f[2]];
    double area = cross(a, b, c);
    if (std::fabs(area) < 1e-14) continue;
    int cx0 = std::max(0, static_cast<int>((std::min({a[0], b[0], c[0]}) - x0) / cell) - 1);
    int cx1 = std::min(W - 1, static_cast<int>((std::max({a[0], b[0], c[0]}) - x0) / cell) + 1);
    int cy0 = std::max(0, static_cast<int>((std::min({a[1], b[1], c[1]}) - y0) / cell) - 1);
    int cy1 = std::min(H - 1, static_cast<int>((std::max({a[1], b[1], c[1]}) - y0) / cell) + 1);
    for (int r = cy0; r <= cy1; ++r)
      for (int q = cx0; q <= cx1; ++q) {
        Vec2 p = {x0 + (q + 0.5) * cell, y0 + (r + 0.5) * cell};
        double w0 = cross(a, b, p), w1 = cross(b, c, p), w2 = cross(c, a, p);
        // Inclusive test with a small slack so abutting triangles leave no gaps.
        double e = 1e-9;
        bool inside = area > 0 ? (w0 >= -e && w1 >= -e && w2 >= -e) : (w0 <= e && w1 <= e && w2 <= e);
        if (inside) in[static_cast<size_t>(r) * W + q] = 1;
      }
  }
  // Largest 4-connected component.
  std::vector<int> comp(in.size(), -1);
  int best = -1;
  size_t best_size = 0;
  std::vector<size_t> stack;
  int ncomp = 0;
  for (size_t s = 0; s < in.size(); ++s) {
    if (!in[s] || comp[s] >= 0) continue;
    size_t size = 0;
    stack.push_back(s);
    comp[s] = ncomp;
    while (!stack.empty()) {
      size_t i = stack.back();
      stack.pop_back();
      ++size;
      int r = static_cast<int>(i / W), q = static_cast<int>(i % W);
      const int dr[4] = {1, -1, 0, 0}, dq[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        int rr = r + dr[k], qq = q + dq[k];
        if (rr < 0 || rr >= H || qq < 0 || qq >= W) continue;
        size_t j = static_cast<size_t>(rr) * W + qq;
        if (in[j] && comp[j] < 0) comp[j] = ncomp, stack.push_back(j);
      }
    }
    if (size > best_size) best_size = size, best = ncomp;
    ++ncomp;
  }
  if (best < 0) return {};
  auto inside = [&](int r, int q) {
    return r >= 0 && r < H && q >= 0 && q < W && comp[static_cast<size_t>(r) * W + q] == best;
  };
  // Directed boundary edges between grid corners (corner (r, q) = point (x0 + q cell, y0 + r cell)),
  // interior on the left (counter-clockwise in X-right / Y-up coordinates).
  auto corner = [&](int r, int q) { return static_cast<int64_t>(r) * (W + 1) + q; };
  std::unordered_multimap<int64_t, int64_t> next;
  for (int r = 0; r < H; ++r)
    for (int q = 0; q < W; ++q) {
      if (!inside(r, q)) continue;
      if (!inside(r - 1, q)) next.emplace(corner(r, q), corner(r, q + 1));          // bottom side, +X
      if (!inside(r, q + 1)) next.emplace(corner(r, q + 1), corner(r + 1, q + 1));  // right side, +Y
      if (!inside(r + 1, q)) next.emplace(corner(r + 1, q + 1), corner(r + 1, q));  // top side, -X
      if (!inside(r, q - 1)) next.emplace(corner(r + 1, q), corner(r, q));          // left side, -Y
    }
  std::vector<Polygon> loops;
  while (!next.empty()) {
    int64_t start = next.begin()->first, cur = start, prev = -1;
    Polygon loop;
    while (true) {
      auto range = next.equal_range(cur);
      if (range.first == range.second) break;
      auto pick = range.first;
      if (std::next(range.first) != range.second && prev >= 0) {
        // Pinch point: take the right-most turn so touching regions stay separate loops.
        int64_t pr = prev / (W + 1), pq = prev % (W + 1), cr = cur / (W + 1), cq = cur % (W + 1);
        double best_turn = 1e9;
        for (auto it = range.first; it != range.second; ++it) {
          int64_t nr = it->second / (W + 1), nq = it->second % (W + 1);
          double t = static_cast<double>((cq - pq) * (nr - cr) - (cr - pr) * (nq - cq));
          if (t < best_turn) best_turn = t, pick = it;
        }
      }
      int64_t to = pick->second;
      next.erase(pick);
      loop.push_back({x0 + (cur % (W + 1)) * cell, y0 + (cur / (W + 1)) * cell});
      prev = cur;
      cur = to;
      if (cur == start) break;
    }
    if (loop.size() >= 4) loops.push_back(std::move(loop));
  }
  if (loops.empty()) return {};
  std::sort(loops.begin(), loops.end(),
            [](const Polygon& a, const Polygon& b) { return signed_area(a) > signed_area(b); });
  Polygon p = loops[0];
  // Douglas-Peucker on the closed loop, split at vertex 0 and its farthest vertex.
  size_t far = 0;
  double far_d = -1;
  for (size_t k = 0; k < p.size(); ++k) {
    double d = std::hypot(p[k][0] - p[0][0], p[k][1] - p[0][1]);
    if (d > far_d) far_d = d, far = k;
  }
  Polygon closed = p;
  closed.push_back(p[0]);
  std::vector<bool> keep(closed.size(), false);
  keep[0] = keep[far] = keep[closed.size() - 1] = true;
  douglas_peucker(closed, 0, far, 1.5 * cell, keep);
  douglas_peucker(closed, far, closed.size() - 1, 1.5 * cell, keep);
  Polygon simple;
  for (size_t k = 0; k + 1 < closed.size(); ++k)
    if (keep[k]) simple.push_back(closed[k]);
  // Snap corners back onto the exact mesh vertices.
  for (auto& c : simple) {
    double bd = 2 * cell;
    Vec2 snapped = c;
    for (const auto& mv : v) {
      double d = std::hypot(mv[0] - c[0], mv[1] - c[1]);
      if (d < bd) bd = d, snapped = mv;
    }
    c = snapped;
  }
  return simple;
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
