#include "data/normalize.h"

#include <algorithm>
#include <cmath>

#include "data/json_cursor.h"

namespace caslayout::data {

namespace {
float clip1(double v) { return static_cast<float>(std::clamp(v, -1.0, 1.0)); }
double to_unit(double v, double lo, double hi) { return 2 * (v - lo) / (hi - lo) - 1; }
double from_unit(double u, double lo, double hi) { return lo + 0.5 * (u + 1) * (hi - lo); }

struct Acc {
  double ground = 0, z_lo = 1e300, z_hi = -1e300;
  std::array<double, 3> lo = {1e300, 1e300, 1e300}, hi = {-1e300, -1e300, -1e300};
  bool any = false;
  void add(const Obb& b) {
    any = true;
    ground = std::max({ground, std::fabs(b.cx), std::fabs(b.cy)});
    z_lo = std::min(z_lo, b.cz), z_hi = std::max(z_hi, b.cz);
    double s[3] = {b.hx, b.hy, b.hz};
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], s[k]), hi[k] = std::max(hi[k], s[k]);
  }
  Bounds bounds() const {
    Bounds out;
    if (!any) return out;
    // A zero range would divide by zero: widen it symmetrically by 1 cm.
    out.ground = std::max(ground, 1e-2);
    out.z_lo = z_lo, out.z_hi = z_hi;
    if (out.z_hi - out.z_lo < 1e-6) out.z_lo -= 0.01, out.z_hi += 0.01;
    for (int k = 0; k < 3; ++k) {
      out.size_lo[k] = lo[k], out.size_hi[k] = hi[k];
      if (hi[k] - lo[k] < 1e-6) out.size_lo[k] = lo[k] - 0.01, out.size_hi[k] = hi[k] + 0.01;
    }
    return out;
  }
};

nlohmann::json bounds_json(const Bounds& b) {
  return {{"ground", b.ground}, {"z", {b.z_lo, b.z_hi}}, {"size_lo", b.size_lo}, {"size_hi", b.size_hi}};
}

Bounds bounds_from(const JsonCursor& c) {
  c.reject_unknown_keys({"ground", "z", "size_lo", "size_hi"});
  Bounds b;
  b.ground = c.at("ground").as_double();
  if (b.ground <= 0) c.at("ground").fail("expected a positive bound");
  auto z = c.at("z").as_doubles(2), lo = c.at("size_lo").as_doubles(3), hi = c.at("size_hi").as_doubles(3);
  b.z_lo = z[0], b.z_hi = z[1];
  if (b.z_hi <= b.z_lo) c.at("z").fail("expected [lo, hi] with lo < hi");
  for (int k = 0; k < 3; ++k) {
    b.size_lo[k] = lo[k], b.size_hi[k] = hi[k];
    if (hi[k] <= lo[k]) c.at("size_hi").fail("expected size_hi > size_lo on every axis");
  }
  return b;
}
}  // namespace

std::array<float, 3> Bounds::scale_translation(const Obb& b) const {
  return {clip1(b.cx / ground), clip1(b.cy / ground), clip1(to_unit(b.cz, z_lo, z_hi))};
}

std::array<float, 3> Bounds::scale_size(const Obb& b) const {
  return {clip1(to_unit(b.hx, size_lo[0], size_hi[0])), clip1(to_unit(b.hy, size_lo[1], size_hi[1])),
          clip1(to_unit(b.hz, size_lo[2], size_hi[2]))};
}

void Bounds::unscale(const std::array<float, 3>& t, const std::array<float, 3>& s, Obb* b) const {
  b->cx = t[0] * ground, b->cy = t[1] * ground, b->cz = from_unit(t[2], z_lo, z_hi);
  b->hx = from_unit(s[0], size_lo[0], size_hi[0]);
  b->hy = from_unit(s[1], size_lo[1], size_hi[1]);
  b->hz = from_unit(s[2], size_lo[2], size_hi[2]);
}

Normalizer fit_normalizer(const std::vector<Room>& rooms, const std::string& description) {
  Acc f, e;
  for (const auto& r : rooms) {
    for (const auto& o : r.objects) f.add(o.obb);
    for (const auto& el : r.elements) e.add(el.obb);
  }
  Normalizer n;
  n.furniture = f.bounds();
  n.elements = e.bounds();
  n.fitted_on = description;
  return n;
}

nlohmann::json normalizer_to_json(const Normalizer& n) {
  return {{"format", "caslayout-normalizer"}, {"version", 1}, {"fitted_on", n.fitted_on},
          {"furniture", bounds_json(n.furniture)}, {"elements", bounds_json(n.elements)}};
}

Normalizer normalizer_from_json(const JsonCursor& c) {
  c.reject_unknown_keys({"format", "version", "fitted_on", "furniture", "elements"});
  if (c.at("format").as_string() != "caslayout-normalizer") c.at("format").fail("expected \"caslayout-normalizer\"");
  if (c.at("version").as_int() != 1) c.at("version").fail("this build reads normalizer version 1");
  Normalizer n;
  n.fitted_on = c.get_string("fitted_on", "");
  n.furniture = bounds_from(c.at("furniture"));
  n.elements = bounds_from(c.at("elements"));
  return n;
}

}  // namespace caslayout::data
