#include "data/triangulate.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace caslayout::data {

namespace {

double cross(const Vec2& a, const Vec2& b, const Vec2& c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

// Closed triangle test for a counter-clockwise triangle abc: points on an edge
// count as inside, so a reflex vertex touching the ear blocks it.
bool in_triangle(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& p, double eps) {
  return cross(a, b, p) >= -eps && cross(b, c, p) >= -eps && cross(c, a, p) >= -eps;
}

}  // namespace

std::vector<std::array<int, 3>> triangulate_polygon(const Polygon& p) {
  std::vector<std::array<int, 3>> tris;
  const int n = static_cast<int>(p.size());
  if (n < 3) return tris;
  std::vector<int> idx(n);
  std::iota(idx.begin(), idx.end(), 0);
  const bool ccw = signed_area(p) >= 0;
  if (!ccw) std::reverse(idx.begin(), idx.end());
  // Tolerance relative to the polygon's size, for corners that are collinear up to rounding.
  auto b = bounds(p);
  double scale = std::max(b[2] - b[0], b[3] - b[1]);
  const double eps = 1e-12 * scale * scale;
  auto emit = [&](int a, int bb, int c) { tris.push_back({a, bb, c}); };
  while (idx.size() > 3) {
    const int m = static_cast<int>(idx.size());
    bool clipped = false;
    for (int k = 0; k < m && !clipped; ++k) {
      int ia = idx[(k + m - 1) % m], ib = idx[k], ic = idx[(k + 1) % m];
      double cr = cross(p[ia], p[ib], p[ic]);
      if (std::fabs(cr) <= eps) {  // collinear corner: drop it, no triangle
        idx.erase(idx.begin() + k);
        clipped = true;
        break;
      }
      if (cr < 0) continue;  // reflex
      bool blocked = false;
      for (int q = 0; q < m && !blocked; ++q) {
        int iq = idx[q];
        if (iq == ia || iq == ib || iq == ic) continue;
        if (p[iq] == p[ia] || p[iq] == p[ib] || p[iq] == p[ic]) continue;
        blocked = in_triangle(p[ia], p[ib], p[ic], p[iq], eps);
      }
      if (blocked) continue;
      emit(ia, ib, ic);
      idx.erase(idx.begin() + k);
      clipped = true;
    }
    if (!clipped) {
      // Not a simple polygon (or rounding defeated every ear): fan out the rest
      // rather than loop forever; callers validate polygons before export.
      for (size_t k = 1; k + 1 < idx.size(); ++k) emit(idx[0], idx[k], idx[k + 1]);
      return tris;
    }
  }
  if (std::fabs(cross(p[idx[0]], p[idx[1]], p[idx[2]])) > eps) emit(idx[0], idx[1], idx[2]);
  return tris;
}

}  // namespace caslayout::data
