#include "data/validate.h"

#include <cmath>

#include "core/error.h"
#include "data/polygon.h"
#include "data/vocab.h"

namespace caslayout::data {

namespace {
bool finite_obb(const Obb& b) {
  return std::isfinite(b.cx) && std::isfinite(b.cy) && std::isfinite(b.cz) && std::isfinite(b.hx) &&
         std::isfinite(b.hy) && std::isfinite(b.hz) && std::isfinite(b.theta);
}
// Distance from point (x, y) to the infinite line through segment (a, b).
double line_distance(double x, double y, const Vec2& a, const Vec2& b) {
  double dx = b[0] - a[0], dy = b[1] - a[1], len = std::hypot(dx, dy);
  if (len <= 0) return std::hypot(x - a[0], y - a[1]);
  return std::fabs((x - a[0]) * dy - (y - a[1]) * dx) / len;
}
}  // namespace

std::vector<RoomIssue> validate_room(const Room& r, const ValidateOptions& opt) {
  std::vector<RoomIssue> out;
  auto err = [&](std::string f, std::string m) { out.push_back({std::move(f), std::move(m), false}); };
  const Vocab* vocab = opt.vocab;
  if (!vocab) {
    try {
      vocab = &builtin_vocab(r.room_type);
    } catch (const InputError&) {
      err("/room_type", "unknown room type \"" + r.room_type + "\" (expected bedroom, livingroom or diningroom)");
    }
  }
  if (r.uid.empty()) err("/uid", "expected a non-empty room uid");
  if (!r.split.empty() && r.split != "train" && r.split != "val" && r.split != "test")
    err("/split", "expected \"train\", \"val\" or \"test\", found \"" + r.split + "\"");
  if (!std::isfinite(r.ceiling) || r.ceiling <= 0)
    err("/ceiling", detail::cat("expected a positive height, found ", r.ceiling));
  std::string pp = polygon_problem(r.floor_polygon);
  if (!pp.empty()) err("/floor_polygon_xz", pp);
  for (size_t i = 0; i < r.objects.size(); ++i) {
    const Object& o = r.objects[i];
    std::string f = "/objects/" + std::to_string(i);
    if (vocab && vocab->class_index(o.label) < 0)
      err(f + "/label", "unknown class \"" + o.label + "\" for room type " + vocab->room_type + " (vocabulary " +
                            vocab->source + ")");
    if (!finite_obb(o.obb)) {
      err(f, "non-finite number (NaN or inf) in translation, half_size or angle");
      continue;
    }
    if (o.obb.hx <= 0 || o.obb.hy <= 0 || o.obb.hz <= 0)
      err(f + "/half_size", detail::cat("expected 3 positive half sizes, found [", o.obb.hx, ", ", o.obb.hz, ", ",
                                        o.obb.hy, "]"));
    if (std::fabs(o.obb.theta) > M_PI + 1e-6)
      err(f + "/angle", detail::cat("expected an angle in [-pi, pi], found ", o.obb.theta));
  }
  for (size_t i = 0; i < r.elements.size(); ++i) {
    const Element& e = r.elements[i];
    std::string f = "/elements/" + std::to_string(i);
    if (!finite_obb(e.obb)) {
      err(f, "non-finite number (NaN or inf)");
      continue;
    }
    if (e.obb.hx <= 0 || e.obb.hz <= 0)
      err(f + "/half_size", detail::cat("expected a positive half length and half height, found [", e.obb.hx, ", ",
                                        e.obb.hz, ", ", e.obb.hy, "]"));
    if (e.obb.hy != 0)
      err(f + "/half_size", detail::cat("building elements have zero thickness: half_size[2] must be 0, found ",
                                        e.obb.hy));
    if (std::fabs(e.obb.theta) > M_PI + 1e-6)
      err(f + "/angle", detail::cat("expected an angle in [-pi, pi], found ", e.obb.theta));
    if (e.kind != ElementKind::Wall && pp.empty()) {
      double best = 1e300;
      for (size_t k = 0, n = r.floor_polygon.size(); k < n; ++k)
        best = std::min(best, line_distance(e.obb.cx, e.obb.cy, r.floor_polygon[k], r.floor_polygon[(k + 1) % n]));
      if (best > opt.element_wall_tol)
        out.push_back({f, detail::cat(element_kind_name(e.kind), " centre is ", best,
                                      " m from every wall line (more than ", opt.element_wall_tol, " m)"),
                       true});
    }
  }
  if (opt.max_furniture > 0 && static_cast<int>(r.objects.size()) > opt.max_furniture)
    err("/objects", detail::cat(r.objects.size(), " furniture items exceed the furniture maximum ", opt.max_furniture,
                                opt.limits_source.empty() ? "" : " (" + opt.limits_source + ")"));
  if (opt.max_elements > 0 && static_cast<int>(r.elements.size()) > opt.max_elements)
    err("/elements", detail::cat(r.elements.size(), " building elements exceed m_max ", opt.max_elements,
                                 opt.limits_source.empty() ? "" : " (" + opt.limits_source + ")"));
  return out;
}

std::vector<std::string> room_errors(const Room& room, const ValidateOptions& opt) {
  std::vector<std::string> out;
  for (const auto& i : validate_room(room, opt))
    if (!i.warning) out.push_back(i.field + ": " + i.message);
  return out;
}

}  // namespace caslayout::data
