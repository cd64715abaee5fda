#include "data/layout_penalty.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace caslayout::data {

namespace {

// One slot's pose in metres, with the derivative of its unit direction (c, s)
// with respect to the raw rotation channels (r0, r1).
struct Pose {
  double x = 0, y = 0, z = 0, c = 1, s = 0;
  double dc0 = 0, dc1 = 0, ds0 = 0, ds1 = 0;
};

// d(penalty)/d(pose): what a term hands back before the chain to x0's channels.
struct PoseGrad {
  double x = 0, y = 0, z = 0, c = 0, s = 0;
};

struct Box {
  double a = 0, b = 0, h = 0;  // half sizes
};

Pose predicted_pose(const float* v, int t_off, int r_off, const LayoutPenaltyBatch& pb) {
  Pose p;
  p.x = v[t_off] * pb.ground;
  p.y = v[t_off + 1] * pb.ground;
  p.z = pb.z_lo + (v[t_off + 2] + 1.0) * 0.5 * (pb.z_hi - pb.z_lo);
  const double r0 = v[r_off], r1 = v[r_off + 1];
  const double rho2 = r0 * r0 + r1 * r1 + kLayoutRotationEps, rho = std::sqrt(rho2), rho3 = rho2 * rho;
  p.c = r0 / rho;
  p.s = r1 / rho;
  p.dc0 = 1.0 / rho - r0 * r0 / rho3;
  p.dc1 = -r0 * r1 / rho3;
  p.ds0 = p.dc1;
  p.ds1 = 1.0 / rho - r1 * r1 / rho3;
  return p;
}

Pose true_pose(const double* t) {
  Pose p;
  p.x = t[0], p.y = t[1], p.z = t[2], p.c = t[3], p.s = t[4];
  return p;
}

Box true_box(const double* t) { return {t[5], t[6], t[7]}; }

void add(PoseGrad& to, const PoseGrad& from) {
  to.x += from.x, to.y += from.y, to.z += from.z, to.c += from.c, to.s += from.s;
}

// The chain from a pose gradient to the slot's x0 channels (added into g).
void add_pose_grad(const PoseGrad& pg, const Pose& p, double scale, int t_off, int r_off,
                   const LayoutPenaltyBatch& pb, float* g) {
  g[t_off] += static_cast<float>(scale * pg.x * pb.ground);
  g[t_off + 1] += static_cast<float>(scale * pg.y * pb.ground);
  g[t_off + 2] += static_cast<float>(scale * pg.z * 0.5 * (pb.z_hi - pb.z_lo));
  g[r_off] += static_cast<float>(scale * (pg.c * p.dc0 + pg.s * p.ds0));
  g[r_off + 1] += static_cast<float>(scale * (pg.c * p.dc1 + pg.s * p.ds1));
}

// The boundary point of the polygon closest to (x, y), and its squared distance.
double nearest_edge_point(const Polygon& poly, double x, double y, double* bx, double* by) {
  double best = INFINITY;
  *bx = x, *by = y;
  for (size_t i = 0, n = poly.size(), j = n - 1; i < n; j = i++) {
    const double ax = poly[j][0], ay = poly[j][1], ex = poly[i][0] - ax, ey = poly[i][1] - ay;
    const double len2 = ex * ex + ey * ey;
    const double u = len2 > 0 ? std::clamp(((x - ax) * ex + (y - ay) * ey) / len2, 0.0, 1.0) : 0.0;
    const double qx = ax + u * ex, qy = ay + u * ey;
    const double d2 = (x - qx) * (x - qx) + (y - qy) * (y - qy);
    if (d2 < best) best = d2, *bx = qx, *by = qy;
  }
  return best;
}

// How far (x, y) lies outside the polygon (0 inside), and the unit direction
// away from the closest boundary point (the distance's gradient) when outside.
double outside_distance(const Polygon& poly, double x, double y, double* gx, double* gy) {
  *gx = *gy = 0;
  if (point_in_polygon(poly, x, y)) return 0;
  double bx, by;
  const double d = std::sqrt(nearest_edge_point(poly, x, y, &bx, &by));
  if (d > 0) *gx = (x - bx) / d, *gy = (y - by) / d;
  return d;
}

// The distance of (x, y) to the polygon's edge, positive outside and negative
// inside, and its gradient (a unit vector, 0 on the edge itself).
double signed_edge_distance(const Polygon& poly, double x, double y, double* gx, double* gy) {
  double bx, by;
  const double d = std::sqrt(nearest_edge_point(poly, x, y, &bx, &by));
  const double sign = point_in_polygon(poly, x, y) ? -1.0 : 1.0;
  *gx = *gy = 0;
  if (d > 0) *gx = sign * (x - bx) / d, *gy = sign * (y - by) / d;
  return sign * d;
}

// Footprint corner k (counter-clockwise: −−, +−, ++, −+ in local (x, y)) with
// u = (c, −s) the local +x axis and v = (s, c) the local +y axis.
constexpr double kCornerX[4] = {-1, 1, 1, -1}, kCornerY[4] = {-1, -1, 1, 1};

void corner(const Pose& p, const Box& bx, int k, double* cx, double* cy) {
  const double ua = kCornerX[k] * bx.a, vb = kCornerY[k] * bx.b;
  *cx = p.x + ua * p.c + vb * p.s;
  *cy = p.y - ua * p.s + vb * p.c;
}

// Σ over the 4 corners of relu(outside(predicted) − outside(true)) / 4 (without
// the hinge: relu(outside(predicted)) / 4), and its pose gradient.
double slot_floor_penalty(const Polygon& floor, const Pose& pred, const Pose& truth, const Box& bx, bool hinge,
                          PoseGrad* pg) {
  double sum = 0;
  for (int k = 0; k < 4; ++k) {
    double px, py, tx, ty, gx, gy, unused_x, unused_y;
    corner(pred, bx, k, &px, &py);
    corner(truth, bx, k, &tx, &ty);
    const double excess = outside_distance(floor, px, py, &gx, &gy) -
                          (hinge ? outside_distance(floor, tx, ty, &unused_x, &unused_y) : 0.0);
    if (excess <= 0) continue;
    sum += 0.25 * excess;
    const double ua = kCornerX[k] * bx.a, vb = kCornerY[k] * bx.b;
    // corner = (x + ua·c + vb·s, y − ua·s + vb·c)
    pg->x += 0.25 * gx;
    pg->y += 0.25 * gy;
    pg->c += 0.25 * (gx * ua + gy * vb);
    pg->s += 0.25 * (gx * vb - gy * ua);
  }
  return sum;
}

// Σ over the 4 corners whose real position lies within kWallNear of the floor's
// edge of |sd(predicted) − sd(real)| / 4 (sd: signed_edge_distance), and its pose gradient.
double slot_wall_penalty(const Polygon& floor, const Pose& pred, const Pose& truth, const Box& bx, PoseGrad* pg) {
  double sum = 0;
  for (int k = 0; k < 4; ++k) {
    double px, py, tx, ty, gx, gy, unused_x, unused_y;
    corner(truth, bx, k, &tx, &ty);
    const double real = signed_edge_distance(floor, tx, ty, &unused_x, &unused_y);
    if (std::abs(real) > kWallNear) continue;
    corner(pred, bx, k, &px, &py);
    const double diff = signed_edge_distance(floor, px, py, &gx, &gy) - real;
    sum += 0.25 * std::abs(diff);
    const double sg = diff > 0 ? 0.25 : (diff < 0 ? -0.25 : 0.0);
    const double ua = kCornerX[k] * bx.a, vb = kCornerY[k] * bx.b;
    pg->x += sg * gx;
    pg->y += sg * gy;
    pg->c += sg * (gx * ua + gy * vb);
    pg->s += sg * (gx * vb - gy * ua);
  }
  return sum;
}

// Penetration depth of two intervals centred d apart with half widths e1, e2:
// relu(e1 + e2 − |d|), and its partials. Not capped at the smaller width, so a
// box inside another still feels which way is out.
struct Overlap1d {
  double o = 0, dd = 0, de1 = 0, de2 = 0;
};

Overlap1d overlap_1d(double d, double e1, double e2) {
  Overlap1d r;
  const double raw = e1 + e2 - std::abs(d);
  if (raw <= 0) return r;
  r.o = raw;
  r.dd = d > 0 ? -1 : (d < 0 ? 1 : 0);
  r.de1 = r.de2 = 1;
  return r;
}

// Half extents of the axis-aligned box of an upright OBB: X: a|c| + b|s|, Y: a|s| + b|c|.
struct Extents {
  double ex = 0, ey = 0;
  double sc = 0, ss = 0;  // signs of c and s (d|c|/dc, d|s|/ds)
};

Extents extents(const Pose& p, const Box& bx) {
  Extents e;
  e.ex = bx.a * std::abs(p.c) + bx.b * std::abs(p.s);
  e.ey = bx.a * std::abs(p.s) + bx.b * std::abs(p.c);
  e.sc = p.c > 0 ? 1 : (p.c < 0 ? -1 : 0);
  e.ss = p.s > 0 ? 1 : (p.s < 0 ? -1 : 0);
  return e;
}

// The product of the AABBs' penetration depths along X, Y, Z over the smaller box
// volume (the intersection's share of it while neither contains the other); with
// gradients for both poses when asked (gi, gj non-null).
double pair_overlap(const Pose& pi, const Box& bi, const Pose& pj, const Box& bj, PoseGrad* gi, PoseGrad* gj) {
  const double vmin = std::max(1e-9, 8 * std::min(bi.a * bi.b * bi.h, bj.a * bj.b * bj.h));
  const Extents ei = extents(pi, bi), ej = extents(pj, bj);
  const Overlap1d ox = overlap_1d(pi.x - pj.x, ei.ex, ej.ex);
  const Overlap1d oy = overlap_1d(pi.y - pj.y, ei.ey, ej.ey);
  const Overlap1d oz = overlap_1d(pi.z - pj.z, bi.h, bj.h);
  const double q = ox.o * oy.o * oz.o / vmin;
  if (!gi || q <= 0) return q;
  const double qx = oy.o * oz.o / vmin, qy = ox.o * oz.o / vmin, qz = ox.o * oy.o / vmin;
  // ex = a|c| + b|s|, ey = a|s| + b|c|
  auto chain = [&](const Extents& e, const Box& b, double dex, double dey, PoseGrad* g) {
    g->c += dex * b.a * e.sc + dey * b.b * e.sc;
    g->s += dex * b.b * e.ss + dey * b.a * e.ss;
  };
  gi->x += qx * ox.dd, gj->x -= qx * ox.dd;
  gi->y += qy * oy.dd, gj->y -= qy * oy.dd;
  gi->z += qz * oz.dd, gj->z -= qz * oz.dd;
  chain(ei, bi, qx * ox.de1, qy * oy.de1, gi);
  chain(ej, bj, qx * ox.de2, qy * oy.de2, gj);
  return q;
}

void check_arrays(const LayoutPenaltyBatch& pb, int64_t W, int t_off, int r_off, const char* op) {
  CL_CHECK(t_off >= 0 && t_off + 3 <= W && r_off >= 0 && r_off + 2 <= W, op, ": channels ", t_off, "/", r_off,
           " outside width ", W);
  CL_CHECK(pb.truth.size() == static_cast<size_t>(pb.B) * pb.N * 8 && pb.weight.size() == static_cast<size_t>(pb.B) &&
               pb.floors.size() == static_cast<size_t>(pb.B) && pb.free.size() == static_cast<size_t>(pb.B) * pb.N &&
               pb.furniture.size() == pb.free.size() && pb.divisor > 0,
           op, ": penalty batch arrays do not match (", pb.B, ", ", pb.N, ")");
}

}  // namespace

LayoutPenaltyBatch make_layout_penalty_batch(const NodeBatch& nb, const Bounds& furniture,
                                             const std::vector<double>& room_weight) {
  CL_CHECK(room_weight.size() == static_cast<size_t>(nb.B), "layout penalty: ", room_weight.size(),
           " room weights for ", nb.B, " rooms");
  LayoutPenaltyBatch pb;
  int64_t predicted = 0;
  pb.B = nb.B, pb.N = nb.N;
  pb.ground = furniture.ground, pb.z_lo = furniture.z_lo, pb.z_hi = furniture.z_hi;
  pb.weight = room_weight;
  const size_t BN = static_cast<size_t>(nb.B) * nb.N;
  pb.truth.assign(BN * 8, 0.0);
  pb.furniture.assign(BN, 0);
  pb.free.assign(BN, 0);
  for (size_t s = 0; s < BN; ++s) {
    if (nb.furniture_mask[s] <= 0.5f) continue;
    pb.furniture[s] = 1;
    pb.free[s] = nb.known_mask[s] <= 0.5f;
    predicted += pb.free[s];
    Obb o;
    furniture.unscale({nb.translation[s * 3], nb.translation[s * 3 + 1], nb.translation[s * 3 + 2]},
                      {nb.size[s * 3], nb.size[s * 3 + 1], nb.size[s * 3 + 2]}, &o);
    double* t = &pb.truth[s * 8];
    t[0] = o.cx, t[1] = o.cy, t[2] = o.cz;
    t[3] = nb.rotation[s * 2], t[4] = nb.rotation[s * 2 + 1];
    t[5] = o.hx, t[6] = o.hy, t[7] = o.hz;
  }
  pb.floors.assign(static_cast<size_t>(nb.B), {});
  for (int b = 0; b < nb.B; ++b)
    if (nb.has_floor_plan[static_cast<size_t>(b)] > 0.5f && b < static_cast<int>(nb.floor_polygons.size()))
      pb.floors[static_cast<size_t>(b)] = nb.floor_polygons[static_cast<size_t>(b)];
  pb.divisor = static_cast<double>(std::max<int64_t>(1, predicted));
  return pb;
}

namespace {

// Σ over the rooms with a floor polygon and their predicted objects of the room's weight
// times term(floor, predicted pose, true pose, box, &pose gradient), over pb.divisor; the
// gradient chained into grad when asked.
template <typename SlotTerm>
double sum_over_floor_slots(const LayoutPenaltyBatch& pb, const float* v, int64_t W, int t_off, int r_off,
                            float* grad, double scale, SlotTerm term) {
  double total = 0;
  for (int b = 0; b < pb.B; ++b) {
    const Polygon& floor = pb.floors[static_cast<size_t>(b)];
    if (floor.size() < 3 || pb.weight[static_cast<size_t>(b)] == 0) continue;
    const double w = pb.weight[static_cast<size_t>(b)] / pb.divisor;
    for (int i = 0; i < pb.N; ++i) {
      const size_t s = static_cast<size_t>(b) * pb.N + i;
      if (!pb.free[s]) continue;
      const Pose pred = predicted_pose(v + s * W, t_off, r_off, pb);
      PoseGrad pg;
      total += w * term(floor, pred, true_pose(&pb.truth[s * 8]), true_box(&pb.truth[s * 8]), &pg);
      if (grad) add_pose_grad(pg, pred, w * scale, t_off, r_off, pb, grad + s * W);
    }
  }
  return total;
}

}  // namespace

double floor_penalty(const LayoutPenaltyBatch& pb, const float* v, int64_t W, int t_off, int r_off, float* grad,
                     double scale) {
  check_arrays(pb, W, t_off, r_off, "floor_penalty");
  return sum_over_floor_slots(pb, v, W, t_off, r_off, grad, scale,
                              [&pb](const Polygon& floor, const Pose& pred, const Pose& truth, const Box& bx,
                                    PoseGrad* pg) {
                                return slot_floor_penalty(floor, pred, truth, bx, pb.hinge_on_truth, pg);
                              });
}

double wall_penalty(const LayoutPenaltyBatch& pb, const float* v, int64_t W, int t_off, int r_off, float* grad,
                    double scale) {
  check_arrays(pb, W, t_off, r_off, "wall_penalty");
  CL_CHECK(pb.hinge_on_truth, "wall_penalty: needs the real layout (hinge_on_truth)");
  return sum_over_floor_slots(pb, v, W, t_off, r_off, grad, scale, slot_wall_penalty);
}

double overlap_penalty(const LayoutPenaltyBatch& pb, const float* v, int64_t W, int t_off, int r_off, float* grad,
                       double scale) {
  check_arrays(pb, W, t_off, r_off, "overlap_penalty");
  double total = 0;
  std::vector<Pose> pose(static_cast<size_t>(pb.N));
  std::vector<PoseGrad> pg(static_cast<size_t>(pb.N));
  for (int b = 0; b < pb.B; ++b) {
    if (pb.weight[static_cast<size_t>(b)] == 0) continue;
    const double w = pb.weight[static_cast<size_t>(b)] / pb.divisor;
    const size_t s0 = static_cast<size_t>(b) * pb.N;
    for (int i = 0; i < pb.N; ++i) {
      const size_t s = s0 + i;
      pose[i] = pb.free[s] ? predicted_pose(v + s * W, t_off, r_off, pb) : true_pose(&pb.truth[s * 8]);
      pg[i] = PoseGrad{};
    }
    for (int i = 0; i < pb.N; ++i) {
      if (!pb.furniture[s0 + i]) continue;
      const Box bi = true_box(&pb.truth[(s0 + i) * 8]);
      for (int j = i + 1; j < pb.N; ++j) {
        if (!pb.furniture[s0 + j] || (!pb.free[s0 + i] && !pb.free[s0 + j])) continue;
        const Box bj = true_box(&pb.truth[(s0 + j) * 8]);
        const double real = pb.hinge_on_truth ? pair_overlap(true_pose(&pb.truth[(s0 + i) * 8]), bi,
                                                             true_pose(&pb.truth[(s0 + j) * 8]), bj, nullptr, nullptr)
                                              : 0.0;
        PoseGrad gi, gj;
        const double q = pair_overlap(pose[i], bi, pose[j], bj, &gi, &gj);
        if (q <= real) continue;
        total += w * (q - real);
        add(pg[i], gi);
        add(pg[j], gj);
      }
    }
    if (grad)
      for (int i = 0; i < pb.N; ++i)
        if (pb.free[s0 + i]) add_pose_grad(pg[i], pose[i], w * scale, t_off, r_off, pb, grad + (s0 + i) * W);
  }
  return total;
}

}  // namespace caslayout::data
