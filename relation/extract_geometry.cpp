#include "relation/extract_geometry.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/math_constants.h"

namespace caslayout::relation {

namespace {


double point_segment_distance(double px, double py, const std::array<double, 2>& s0,
                              const std::array<double, 2>& s1) {
  const double dx = s1[0] - s0[0], dy = s1[1] - s0[1];
  const double len2 = dx * dx + dy * dy;
  double t = 0;
  if (len2 > 0) t = std::clamp(((px - s0[0]) * dx + (py - s0[1]) * dy) / len2, 0.0, 1.0);
  const double ex = s0[0] + t * dx - px, ey = s0[1] + t * dy - py;
  return std::sqrt(ex * ex + ey * ey);
}

// Half-width of a box's footprint projected on unit axis (nx, ny).
double radius_on(const Box& b, double nx, double ny) {
  return b.a * std::abs(b.ux * nx + b.uy * ny) + b.b * std::abs(b.vx * nx + b.vy * ny);
}

bool separated_on(const Box& p, const Box& q, double nx, double ny) {
  const double d = std::abs((q.cx - p.cx) * nx + (q.cy - p.cy) * ny);
  return d > radius_on(p, nx, ny) + radius_on(q, nx, ny);
}

double corners_to_edges(const Box& p, const Box& q) {
  double best = INFINITY;
  for (const auto& c : p.corners)
    for (size_t k = 0; k < 4; ++k)
      best =
          std::min(best, point_segment_distance(c[0], c[1], q.corners[k], q.corners[(k + 1) % 4]));
  return best;
}

}  // namespace

Box Box::from_obb(const data::Obb& o) {
  Box b;
  b.cx = o.cx;
  b.cy = o.cy;
  const auto u = o.axis_x(), v = o.axis_y();
  b.ux = u[0];
  b.uy = u[1];
  b.vx = v[0];
  b.vy = v[1];
  b.a = o.hx;
  b.b = o.hy;
  b.cz = o.cz;
  b.z_bot = o.z_bottom();
  b.z_top = o.z_top();
  b.theta = o.theta;
  const double su[4] = {1, -1, -1, 1}, sv[4] = {1, 1, -1, -1};
  for (int k = 0; k < 4; ++k) {
    b.corners[size_t(k)] = {b.cx + su[k] * b.a * b.ux + sv[k] * b.b * b.vx,
                            b.cy + su[k] * b.a * b.uy + sv[k] * b.b * b.vy};
  }
  return b;
}

std::array<double, 2> Box::to_local(double x, double y) const {
  const double dx = x - cx, dy = y - cy;
  return {dx * ux + dy * uy, dx * vx + dy * vy};
}

double footprint_distance(const Box& a, const Box& b) {
  // Separating-axis test on the four edge normals: two convex footprints intersect
  // iff no axis separates them.
  const bool apart = separated_on(a, b, a.ux, a.uy) || separated_on(a, b, a.vx, a.vy) ||
                     separated_on(a, b, b.ux, b.uy) || separated_on(a, b, b.vx, b.vy);
  if (!apart) return 0.0;
  return std::min(corners_to_edges(a, b), corners_to_edges(b, a));
}

double box_distance(const Box& a, const Box& b) {
  const double dxy = footprint_distance(a, b);
  const double dz = std::max(0.0, std::max(a.z_bot, b.z_bot) - std::min(a.z_top, b.z_top));
  return std::sqrt(dxy * dxy + dz * dz);
}

Direction direction_of(const Box& a, const Box& b, const RelationConfig& cfg) {
  const auto p = b.to_local(a.cx, a.cy);
  const double ex = std::abs(p[0]) - b.a, ey = std::abs(p[1]) - b.b;
  bool inside = ex <= 0 && ey <= 0;
  if (!inside && cfg.direction.symmetric_containment) {
    const auto q = a.to_local(b.cx, b.cy);
    inside = std::abs(q[0]) <= a.a && std::abs(q[1]) <= a.b;
  }
  if (inside) return a.cz >= b.cz ? Direction::Above : Direction::Under;
  const double kappa = std::tan(deg2rad(cfg.direction.ray_angle_deg));
  const Direction fb = p[1] > 0 ? Direction::Front : Direction::Behind;
  const Direction lr = p[0] > 0 ? Direction::Left : Direction::Right;
  if (ey > 0 && ex < kappa * ey) return fb;
  if (ex > 0 && ey < kappa * ex) return lr;
  // Corner wedge between the two rays: the side whose size-normalised offset is larger.
  return std::abs(p[1]) * b.a >= std::abs(p[0]) * b.b ? fb : lr;
}

Distance distance_label(double d, double attach_m, double adjacent_m) {
  if (d < attach_m) return Distance::Attach;
  if (d < adjacent_m) return Distance::Adjacent;
  return Distance::Distant;
}

Alignment alignment_of(const Box& a, const Box& b, const RelationConfig& cfg) {
  const auto p = b.to_local(a.cx, a.cy);
  const double tc = cfg.align.center_tol_m;
  if (std::abs(p[0]) < tc) return Alignment::XCenter;
  if (std::abs(p[1]) < tc) return Alignment::YCenter;
  // Yaw difference from the axes themselves (robust to theta wrapping).
  const double cross = b.ux * a.uy - b.uy * a.ux, dot = b.ux * a.ux + b.uy * a.uy;
  const double dtheta = std::abs(std::atan2(cross, dot));  // [0, pi]
  const double r = std::fmod(dtheta, kPi / 2);
  if (std::min(r, kPi / 2 - r) >= deg2rad(cfg.align.yaw_tol_deg)) return Alignment::None;
  const bool turned = std::abs(std::fmod(dtheta, kPi) - kPi / 2) < kPi / 4;
  const double ax = turned ? a.b : a.a, ay = turned ? a.a : a.b;
  const double te = cfg.align.edge_tol_m;
  for (double s : {-1.0, 1.0})
    for (double t : {-1.0, 1.0}) {
      if (std::abs(p[0] + s * ax - t * b.a) < te) return Alignment::Edge;
      if (std::abs(p[1] + s * ay - t * b.b) < te) return Alignment::Edge;
    }
  return Alignment::None;
}

bool mirror_symmetric(const Box& a, const Box& b, const RelationConfig& cfg) {
  const double st = cfg.symmetry.size_tol_m;
  const double ha = a.z_top - a.z_bot, hb = b.z_top - b.z_bot;  // full heights
  if (std::abs(2 * a.a - 2 * b.a) >= st || std::abs(2 * a.b - 2 * b.b) >= st ||
      std::abs(ha - hb) >= st)
    return false;
  if (std::abs(a.z_bot - b.z_bot) >= cfg.symmetry.zbot_tol_m) return false;
  const double dx = b.cx - a.cx, dy = b.cy - a.cy;
  const double sep = std::sqrt(dx * dx + dy * dy);
  if (sep <= cfg.symmetry.min_sep_m || sep == 0) return false;
  const double nx = dx / sep, ny = dy / sep;
  // Reflect A's front across the perpendicular bisector of the two centres.
  const double vn = a.vx * nx + a.vy * ny;
  const double rx = a.vx - 2 * vn * nx, ry = a.vy - 2 * vn * ny;
  const double c = std::clamp(rx * b.vx + ry * b.vy, -1.0, 1.0);
  return std::acos(c) < deg2rad(cfg.symmetry.mirror_tol_deg);
}

bool same_model(const data::Object& oa, const data::Object& ob, const RelationConfig& cfg) {
  if (oa.label != ob.label) return false;
  return !(cfg.symmetry.same_jid && !oa.jid.empty() && !ob.jid.empty() && oa.jid != ob.jid);
}

bool symmetric_objects(const data::Object& oa, const Box& a, const data::Object& ob, const Box& b,
                       const RelationConfig& cfg) {
  return same_model(oa, ob, cfg) && mirror_symmetric(a, b, cfg);
}

int furniture_value(const data::Object& oa, const Box& a, const data::Object& ob, const Box& b,
                    Category cat, const RelationConfig& cfg) {
  switch (cat) {
    case Category::Direction:
      return int(direction_of(a, b, cfg));
    case Category::Distance:
      return int(
          distance_label(box_distance(a, b), cfg.distance.attach_m, cfg.distance.adjacent_m));
    case Category::Alignment:
      return int(alignment_of(a, b, cfg));
    case Category::Symmetry:
      return symmetric_objects(oa, a, ob, b, cfg) ? int(Symmetry::Symmetric) : 0;
    case Category::ArchDistance:
      break;
  }
  CL_CHECK(false, "furniture_value called for ", category_name(cat));
  return 0;
}

Box element_box(const data::Element& e) { return Box::from_obb(e.obb); }

Box polygon_edge_box(const std::vector<std::array<double, 2>>& polygon, size_t k) {
  CL_CHECK(k < polygon.size(), "polygon edge ", k, " of ", polygon.size());
  const auto& p0 = polygon[k];
  const auto& p1 = polygon[(k + 1) % polygon.size()];
  const double dx = p1[0] - p0[0], dy = p1[1] - p0[1];
  data::Obb o;
  o.cx = 0.5 * (p0[0] + p1[0]);
  o.cy = 0.5 * (p0[1] + p1[1]);
  o.hx = 0.5 * std::sqrt(dx * dx + dy * dy);
  o.hy = 0;
  // u = (cos t, -sin t) along the edge, so v (its left normal) points into a
  // counter-clockwise polygon, like a wall element's +y.
  o.theta = std::atan2(-dy, dx);
  return Box::from_obb(o);
}

}  // namespace caslayout::relation
