#include "eval/pixel_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace caslayout::eval {

long Grid::count() const {
  long n = 0;
  for (uint8_t v : cells) n += v != 0;
  return n;
}

namespace {
constexpr double kEps = 1e-9;

void set_if_inside(Grid& g, int r, int c, uint8_t value) {
  if (r >= 0 && r < g.height && c >= 0 && c < g.width) g.at(r, c) = value;
}
}  // namespace

void fill_polygon(Grid& g, const data::Polygon& pts, uint8_t value) {
  const size_t n = pts.size();
  if (n == 0) return;
  double ymin = pts[0][1], ymax = pts[0][1];
  for (const auto& p : pts) ymin = std::min(ymin, p[1]), ymax = std::max(ymax, p[1]);
  int r0 = std::max(0, int(std::ceil(ymin - kEps))), r1 = std::min(g.height - 1, int(std::floor(ymax + kEps)));
  std::vector<double> xs;
  for (int r = r0; r <= r1; ++r) {
    // Interior spans: crossings of the half-open edges (even-odd rule), both ends
    // kept, so pixels exactly on a slanted edge are set too.
    xs.clear();
    for (size_t i = 0, j = n - 1; i < n; j = i++) {
      const auto& a = pts[i];
      const auto& b = pts[j];
      if ((a[1] > r) != (b[1] > r)) xs.push_back(a[0] + (r - a[1]) * (b[0] - a[0]) / (b[1] - a[1]));
    }
    std::sort(xs.begin(), xs.end());
    for (size_t k = 0; k + 1 < xs.size(); k += 2) {
      int c0 = std::max(0, int(std::ceil(xs[k] - kEps)));
      int c1 = std::min(g.width - 1, int(std::floor(xs[k + 1] + kEps)));
      for (int c = c0; c <= c1; ++c) g.at(r, c) = value;
    }
    // Boundary points the crossing rule misses: horizontal edges and vertices
    // that are local extremes in y.
    for (size_t i = 0, j = n - 1; i < n; j = i++) {
      const auto& a = pts[i];
      const auto& b = pts[j];
      if (std::fabs(a[1] - r) < kEps && std::fabs(b[1] - r) < kEps) {
        int c0 = std::max(0, int(std::ceil(std::min(a[0], b[0]) - kEps)));
        int c1 = std::min(g.width - 1, int(std::floor(std::max(a[0], b[0]) + kEps)));
        for (int c = c0; c <= c1; ++c) g.at(r, c) = value;
      }
    }
  }
  for (const auto& p : pts) {
    double rc = std::round(p[0]), rr = std::round(p[1]);
    if (std::fabs(rc - p[0]) < kEps && std::fabs(rr - p[1]) < kEps) set_if_inside(g, int(rr), int(rc), value);
  }
}

void stroke_polygon(Grid& g, const data::Polygon& pts, double radius, uint8_t value) {
  const size_t n = pts.size();
  if (n == 0 || radius <= 0) return;
  for (size_t i = 0; i < n; ++i) {
    const auto& a = pts[i];
    const auto& b = pts[(i + 1) % n];
    int c0 = std::max(0, int(std::floor(std::min(a[0], b[0]) - radius)));
    int c1 = std::min(g.width - 1, int(std::ceil(std::max(a[0], b[0]) + radius)));
    int r0 = std::max(0, int(std::floor(std::min(a[1], b[1]) - radius)));
    int r1 = std::min(g.height - 1, int(std::ceil(std::max(a[1], b[1]) + radius)));
    double ex = b[0] - a[0], ey = b[1] - a[1], len2 = ex * ex + ey * ey;
    for (int r = r0; r <= r1; ++r)
      for (int c = c0; c <= c1; ++c) {
        double t = len2 > 0 ? std::clamp(((c - a[0]) * ex + (r - a[1]) * ey) / len2, 0.0, 1.0) : 0.0;
        double dx = c - a[0] - t * ex, dy = r - a[1] - t * ey;
        if (dx * dx + dy * dy <= radius * radius + kEps) g.at(r, c) = value;
      }
  }
}

Grid erode_square(const Grid& g, int k) {
  if (k <= 1) return g;
  const int lo = -(k / 2), hi = k - 1 - k / 2;
  // Separable: the minimum over the square is the minimum over columns of the
  // minimum over rows.
  Grid tmp(g.width, g.height), out(g.width, g.height);
  for (int r = 0; r < g.height; ++r)
    for (int c = 0; c < g.width; ++c) {
      uint8_t m = 1;
      for (int d = lo; d <= hi && m; ++d) {
        int cc = c + d;
        if (cc >= 0 && cc < g.width) m = std::min<uint8_t>(m, g.at(r, cc) ? 1 : 0);
      }
      tmp.at(r, c) = m;
    }
  for (int r = 0; r < g.height; ++r)
    for (int c = 0; c < g.width; ++c) {
      uint8_t m = 1;
      for (int d = lo; d <= hi && m; ++d) {
        int rr = r + d;
        if (rr >= 0 && rr < g.height) m = std::min(m, tmp.at(rr, c));
      }
      out.at(r, c) = m;
    }
  return out;
}

Components connected_components(const Grid& g) {
  Components res;
  const int W = g.width, H = g.height;
  std::vector<int> lab(size_t(W) * H, 0);
  std::vector<long> first_block;
  std::vector<long> sizes;
  std::vector<int> stack;
  const long blocks_per_row = (W + 1) / 2;
  int n = 0;
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      size_t idx = size_t(r) * W + c;
      if (!g.cells[idx] || lab[idx]) continue;
      ++n;
      long key = std::numeric_limits<long>::max(), size = 0;
      lab[idx] = n;
      stack.assign(1, int(idx));
      while (!stack.empty()) {
        int p = stack.back();
        stack.pop_back();
        int pr = p / W, pc = p % W;
        ++size;
        key = std::min(key, long(pr / 2) * blocks_per_row + pc / 2);
        for (int dr = -1; dr <= 1; ++dr)
          for (int dc = -1; dc <= 1; ++dc) {
            int qr = pr + dr, qc = pc + dc;
            if (qr < 0 || qr >= H || qc < 0 || qc >= W) continue;
            size_t q = size_t(qr) * W + qc;
            if (g.cells[q] && !lab[q]) lab[q] = n, stack.push_back(int(q));
          }
      }
      first_block.push_back(key);
      sizes.push_back(size);
    }
  // Renumber by first block (pixel-raster discovery order can differ from the
  // 2x2-block scan when a component starts on the lower row of a block pair).
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return first_block[a] < first_block[b]; });
  std::vector<int> rename(n + 1, 0);
  res.count = n;
  res.sizes.resize(n);
  for (int k = 0; k < n; ++k) rename[order[k] + 1] = k + 1, res.sizes[k] = sizes[order[k]];
  for (auto& v : lab) v = rename[v];
  res.labels = std::move(lab);
  return res;
}

namespace {
// Felzenszwalb & Huttenlocher's lower envelope of parabolas: d[i] = min_j (i-j)² + f[j].
void dt_1d(const std::vector<double>& f, std::vector<double>& d, std::vector<int>& v, std::vector<double>& z) {
  const int n = int(f.size());
  const double inf = std::numeric_limits<double>::infinity();
  int k = 0;
  v[0] = 0;
  z[0] = -inf;
  z[1] = inf;
  for (int q = 1; q < n; ++q) {
    if (f[q] == inf) continue;
    if (f[v[k]] == inf) {  // every earlier sample was at infinity
      v[k] = q;
      continue;
    }
    double s;
    while (true) {
      s = ((f[q] + double(q) * q) - (f[v[k]] + double(v[k]) * v[k])) / (2.0 * (q - v[k]));
      if (s <= z[k] && k > 0) --k;
      else break;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = inf;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    double dq = q - v[k];
    d[q] = f[v[k]] == inf ? inf : dq * dq + f[v[k]];
  }
}
}  // namespace

std::vector<double> squared_distance_to_zero(const Grid& g, bool border_blocked) {
  // Pad by one ring of zeros when the outside counts as blocked.
  const int pad = border_blocked ? 1 : 0;
  const int W = g.width + 2 * pad, H = g.height + 2 * pad;
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> a(size_t(W) * H, 0.0);
  for (int r = 0; r < g.height; ++r)
    for (int c = 0; c < g.width; ++c) a[size_t(r + pad) * W + c + pad] = g.at(r, c) ? inf : 0.0;
  const int n = std::max(W, H);
  std::vector<double> f(n), d(n), z(n + 1);
  std::vector<int> v(n);
  for (int c = 0; c < W; ++c) {
    f.resize(H), d.resize(H);
    for (int r = 0; r < H; ++r) f[r] = a[size_t(r) * W + c];
    dt_1d(f, d, v, z);
    for (int r = 0; r < H; ++r) a[size_t(r) * W + c] = d[r];
  }
  for (int r = 0; r < H; ++r) {
    f.resize(W), d.resize(W);
    for (int c = 0; c < W; ++c) f[c] = a[size_t(r) * W + c];
    dt_1d(f, d, v, z);
    for (int c = 0; c < W; ++c) a[size_t(r) * W + c] = d[c];
  }
  std::vector<double> out(size_t(g.width) * g.height);
  for (int r = 0; r < g.height; ++r)
    for (int c = 0; c < g.width; ++c) out[size_t(r) * g.width + c] = a[size_t(r + pad) * W + c + pad];
  return out;
}

}  // namespace caslayout::eval
