#include "data/raster.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace caslayout::data {

Mask rasterize_floor(const Polygon& floor, int size, double extent) {
  CL_CHECK(size > 0 && extent > 0, "rasterize_floor: size ", size, " extent ", extent);
  Mask m;
  m.size = size;
  m.pixels.assign(static_cast<size_t>(size) * size, 0);
  const double px = 2 * extent / size;
  std::vector<double> xs;
  // Scanline fill: for each row centre, the sorted crossings of the polygon
  // edges; pixel centres between the 2k-th and (2k+1)-th crossing are inside.
  for (int i = 0; i < size; ++i) {
    double y = -extent + (i + 0.5) * px;
    xs.clear();
    for (size_t a = 0, n = floor.size(), b = n - 1; a < n; b = a++) {
      const Vec2& p = floor[a];
      const Vec2& q = floor[b];
      if ((p[1] > y) != (q[1] > y)) xs.push_back(p[0] + (y - p[1]) * (q[0] - p[0]) / (q[1] - p[1]));
    }
    std::sort(xs.begin(), xs.end());
    for (size_t k = 0; k + 1 < xs.size(); k += 2) {
      // Columns whose centre x_j satisfies xs[k] <= x_j < xs[k+1].
      int j0 = static_cast<int>(std::ceil((xs[k] + extent) / px - 0.5));
      int j1 = static_cast<int>(std::ceil((xs[k + 1] + extent) / px - 0.5)) - 1;
      j0 = std::max(j0, 0);
      j1 = std::min(j1, size - 1);
      for (int j = j0; j <= j1; ++j) m.pixels[static_cast<size_t>(i) * size + j] = 255;
    }
  }
  return m;
}

namespace {
// 1-D weights of PIL's BILINEAR resize (a triangle filter whose support grows
// with the downscale factor, i.e. antialiased), for each output index.
std::vector<std::vector<std::pair<int, double>>> triangle_weights(int in, int out) {
  const double scale = static_cast<double>(in) / out;
  const double support = std::max(scale, 1.0);
  std::vector<std::vector<std::pair<int, double>>> w(out);
  for (int o = 0; o < out; ++o) {
    double centre = (o + 0.5) * scale;
    int lo = std::max(0, static_cast<int>(std::floor(centre - support)));
    int hi = std::min(in - 1, static_cast<int>(std::ceil(centre + support)));
    double total = 0;
    for (int k = lo; k <= hi; ++k) {
      double t = 1 - std::fabs((k + 0.5 - centre) / support);
      if (t > 0) w[o].push_back({k, t}), total += t;
    }
    for (auto& e : w[o]) e.second /= total;
  }
  return w;
}
}  // namespace

Mask downsample_mask(const Mask& m, int size) {
  CL_CHECK(m.size > 0 && size > 0, "downsample_mask sizes");
  auto w = triangle_weights(m.size, size);
  // Separable: rows first (m.size x size), then columns.
  std::vector<double> tmp(static_cast<size_t>(m.size) * size, 0);
  for (int r = 0; r < m.size; ++r)
    for (int j = 0; j < size; ++j) {
      double v = 0;
      for (const auto& [k, t] : w[j]) v += t * m.pixels[static_cast<size_t>(r) * m.size + k];
      tmp[static_cast<size_t>(r) * size + j] = v / 255.0;
    }
  Mask out;
  out.size = size;
  out.pixels.assign(static_cast<size_t>(size) * size, 0);
  for (int i = 0; i < size; ++i)
    for (int j = 0; j < size; ++j) {
      double v = 0;
      for (const auto& [k, t] : w[i]) v += t * tmp[static_cast<size_t>(k) * size + j];
      out.pixels[static_cast<size_t>(i) * size + j] = v >= 0.5 ? 255 : 0;
    }
  return out;
}

double mask_agreement(const Mask& a, const Mask& b) {
  CL_CHECK(a.size == b.size && a.pixels.size() == b.pixels.size(), "mask_agreement: sizes differ");
  size_t same = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) same += (a.pixels[i] != 0) == (b.pixels[i] != 0);
  return a.pixels.empty() ? 1.0 : static_cast<double>(same) / a.pixels.size();
}

}  // namespace caslayout::data
