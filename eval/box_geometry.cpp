#include "eval/box_geometry.h"

#include <algorithm>
#include <cmath>

namespace caslayout::eval {

namespace {
// > 0 when p lies left of the directed line a -> b.
double side(const Vec2& a, const Vec2& b, const Vec2& p) {
  return (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
}
Vec2 line_cross(const Vec2& p, const Vec2& q, const Vec2& a, const Vec2& b) {
  // Point where segment p -> q meets the line a -> b (the caller knows they cross).
  double sp = side(a, b, p), sq = side(a, b, q);
  double t = sp / (sp - sq);
  return {p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])};
}
double overlap_1d(double a0, double a1, double b0, double b1) {
  return std::max(0.0, std::min(a1, b1) - std::max(a0, b0));
}
}  // namespace

Polygon footprint(const data::Obb& b) {
  auto u = b.axis_x();
  auto v = b.axis_y();
  Polygon p(4);
  const double sa[4] = {-1, 1, 1, -1}, sb[4] = {-1, -1, 1, 1};
  for (int k = 0; k < 4; ++k)
    p[k] = {b.cx + sa[k] * b.hx * u[0] + sb[k] * b.hy * v[0], b.cy + sa[k] * b.hx * u[1] + sb[k] * b.hy * v[1]};
  return p;
}

double polygon_area(const Polygon& p) { return std::fabs(data::signed_area(p)); }

Polygon clip_to_convex(const Polygon& subject, const Polygon& clip) {
  Polygon out = subject;
  for (size_t e = 0, n = clip.size(); e < n && !out.empty(); ++e) {
    const Vec2& a = clip[e];
    const Vec2& b = clip[(e + 1) % n];
    Polygon in;
    in.swap(out);
    for (size_t i = 0, m = in.size(); i < m; ++i) {
      const Vec2& p = in[i];
      const Vec2& q = in[(i + 1) % m];
      bool p_in = side(a, b, p) >= 0, q_in = side(a, b, q) >= 0;
      if (p_in) out.push_back(p);
      if (p_in != q_in) out.push_back(line_cross(p, q, a, b));
    }
  }
  return out;
}

double intersection_area(const Polygon& subject, const Polygon& convex_clip) {
  if (subject.size() < 3 || convex_clip.size() < 3) return 0;
  return polygon_area(clip_to_convex(subject, convex_clip));
}

std::array<double, 6> aabb_of(const data::Obb& b) {
  double c = std::fabs(std::cos(b.theta)), s = std::fabs(std::sin(b.theta));
  // Half-widths of the rotated rectangle along X and Y (u = (c, -s), v = (s, c)).
  double ex = b.hx * c + b.hy * s, ey = b.hx * s + b.hy * c;
  return {b.cx - ex, b.cy - ey, b.cz - b.hz, b.cx + ex, b.cy + ey, b.cz + b.hz};
}

double iou_aabb(const data::Obb& a, const data::Obb& b) {
  auto p = aabb_of(a), q = aabb_of(b);
  double inter = 1, va = 1, vb = 1;
  for (int k = 0; k < 3; ++k) {
    inter *= overlap_1d(p[k], p[k + 3], q[k], q[k + 3]);
    va *= p[k + 3] - p[k];
    vb *= q[k + 3] - q[k];
  }
  double uni = va + vb - inter;
  return uni > 0 ? inter / uni : 0.0;
}

double iou_obb(const data::Obb& a, const data::Obb& b) {
  double va = 8 * a.hx * a.hy * a.hz, vb = 8 * b.hx * b.hy * b.hz;
  double oz = overlap_1d(a.z_bottom(), a.z_top(), b.z_bottom(), b.z_top());
  double inter = 0;
  if (oz > 0) {
    // Cheap reject on the bounding circles before clipping.
    double dx = a.cx - b.cx, dy = a.cy - b.cy;
    double ra = std::hypot(a.hx, a.hy), rb = std::hypot(b.hx, b.hy);
    if (dx * dx + dy * dy < (ra + rb) * (ra + rb)) inter = intersection_area(footprint(a), footprint(b)) * oz;
  }
  double uni = va + vb - inter;
  return uni > 0 ? inter / uni : 0.0;
}

double distance_to_boundary(const Polygon& p, double x, double y) {
  double best = INFINITY;
  for (size_t i = 0, n = p.size(); i < n; ++i) {
    const Vec2& a = p[i];
    const Vec2& b = p[(i + 1) % n];
    double ex = b[0] - a[0], ey = b[1] - a[1];
    double len2 = ex * ex + ey * ey;
    double t = len2 > 0 ? std::clamp(((x - a[0]) * ex + (y - a[1]) * ey) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, std::hypot(x - a[0] - t * ex, y - a[1] - t * ey));
  }
  return best;
}

}  // namespace caslayout::eval
