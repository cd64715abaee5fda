#include "monitor/size_metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace caslayout::monitor {

namespace {

double median(std::vector<double> v) {
  const size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h), v.end());
  if (v.size() % 2) return v[h];
  const double hi = v[h];
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h)));
}

}  // namespace

std::array<double, 3> log_size(const data::Object& o) {
  auto l = [](double h) { return std::log(std::max(h, 1e-3)); };
  return {l(o.obb.hx), l(o.obb.hy), l(o.obb.hz)};
}

SizeTable size_table(const std::vector<data::Room>& rooms) {
  SizeTable t;
  for (const auto& r : rooms)
    for (const auto& o : r.objects) t[o.label].push_back(log_size(o));
  return t;
}

double size_error(const std::vector<data::Room>& rooms, const SizeTable& table) {
  double sum = 0;
  int64_t n = 0;
  for (const auto& r : rooms)
    for (const auto& o : r.objects) {
      const auto it = table.find(o.label);
      if (it == table.end()) continue;
      const std::array<double, 3> s = log_size(o);
      double best = 1e30;
      for (const auto& t : it->second)
        best = std::min(best, (std::fabs(s[0] - t[0]) + std::fabs(s[1] - t[1]) + std::fabs(s[2] - t[2])) / 3.0);
      sum += best;
      ++n;
    }
  return n ? sum / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
}

double size_shift(const std::vector<data::Room>& rooms, const SizeTable& table) {
  const SizeTable sampled = size_table(rooms);
  double sum = 0;
  int64_t n = 0;
  for (const auto& [label, sizes] : sampled) {
    const auto it = table.find(label);
    if (it == table.end() || it->second.empty()) continue;
    double shift = 0;
    for (int a = 0; a < 3; ++a) {
      std::vector<double> s, t;
      for (const auto& x : sizes) s.push_back(x[static_cast<size_t>(a)]);
      for (const auto& x : it->second) t.push_back(x[static_cast<size_t>(a)]);
      shift += std::fabs(median(s) - median(t)) / 3.0;
    }
    sum += shift * static_cast<double>(sizes.size());
    n += static_cast<int64_t>(sizes.size());
  }
  return n ? sum / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace caslayout::monitor
