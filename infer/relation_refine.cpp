#include "infer/relation_refine.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numeric>
#include <random>
#include <string>

#include "core/error.h"
#include "core/math_constants.h"
#include "core/timer.h"
#include "data/polygon.h"
#include "relation/compliance.h"
#include "relation/extract_geometry.h"

namespace caslayout::infer {

using relation::Box;
using relation::Category;
using relation::NodeKind;

std::vector<int> symmetry_tie_sources(const relation::RelationGraph& g, const std::vector<ObjectRequest>& objects) {
  const int n = static_cast<int>(objects.size());
  std::vector<int> parent(static_cast<size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int k) {
    while (parent[static_cast<size_t>(k)] != k) k = parent[static_cast<size_t>(k)];
    return k;
  };
  auto object_of = [&](int node) -> int {
    if (node < 0 || node >= static_cast<int>(g.nodes.size())) return -1;
    const relation::Node& nd = g.nodes[static_cast<size_t>(node)];
    if (nd.kind != NodeKind::Furniture || nd.source < 0 || nd.source >= n) return -1;
    return nd.source;
  };
  bool any = false;
  for (const relation::RelationEdge& e : g.edges) {
    if (e.cat != Category::Symmetry) continue;
    const int a = object_of(e.subj), b = object_of(e.ref);
    if (a < 0 || b < 0 || a == b) continue;
    const ObjectRequest& oa = objects[static_cast<size_t>(a)];
    const ObjectRequest& ob = objects[static_cast<size_t>(b)];
    if ((oa.keep & kKeepSize) || (ob.keep & kKeepSize)) continue;
    if (g.nodes[static_cast<size_t>(e.subj)].label != g.nodes[static_cast<size_t>(e.ref)].label) continue;
    const int ra = root(a), rb = root(b);
    if (ra != rb) parent[static_cast<size_t>(ra)] = rb, any = true;
  }
  std::vector<int> src(static_cast<size_t>(n), -1);
  if (!any) return src;
  for (int k = 0; k < n; ++k) {
    const int r = root(k);
    if (r != k) src[static_cast<size_t>(k)] = r;
  }
  return src;
}

int size_medoid(const std::vector<std::array<float, 3>>& sizes) {
  CL_CHECK(!sizes.empty(), "size_medoid of no sizes");
  std::array<float, 3> median{};
  for (size_t d = 0; d < 3; ++d) {
    std::vector<float> v;
    for (const auto& s : sizes) v.push_back(s[d]);
    std::sort(v.begin(), v.end());
    const size_t h = v.size() / 2;
    median[d] = v.size() % 2 ? v[h] : 0.5f * (v[h - 1] + v[h]);
  }
  int pick = 0;
  double best = INFINITY;
  for (size_t k = 0; k < sizes.size(); ++k) {
    double e = 0;
    for (size_t d = 0; d < 3; ++d) {
      const double x = double(sizes[k][d]) - double(median[d]);
      e += x * x;
    }
    if (e < best - 1e-12) best = e, pick = static_cast<int>(k);
  }
  return pick;
}

namespace {

double hinge2(double v) { return v > 0 ? v * v : 0.0; }
// std::hypot guards against overflow at ~1e154 m, which costs most of the refinement's
// time; room coordinates are metres.
double norm2(double x, double y) { return std::sqrt(x * x + y * y); }
double wrap_angle(double t) { return std::remainder(t, 2 * kPi); }

double radius_on(const Box& b, double nx, double ny) {
  return b.a * std::abs(b.ux * nx + b.uy * ny) + b.b * std::abs(b.vx * nx + b.vy * ny);
}

// Distance from point (x, y) to box b's footprint (0 inside), in b's frame.
double point_box_distance(const Box& b, double x, double y) {
  const auto l = b.to_local(x, y);
  const double ex = std::max(0.0, std::abs(l[0]) - b.a), ey = std::max(0.0, std::abs(l[1]) - b.b);
  return norm2(ex, ey);
}

// Smallest overlap of the two footprints on the four separating axes (their edge
// normals); negative when some axis separates them.
double sat_overlap(const Box& p, const Box& q) {
  const double dx = q.cx - p.cx, dy = q.cy - p.cy;
  const std::array<std::array<double, 2>, 4> axes{{{p.ux, p.uy}, {p.vx, p.vy}, {q.ux, q.uy}, {q.vx, q.vy}}};
  double pen = INFINITY;
  for (const auto& n : axes) {
    const double o = radius_on(p, n[0], n[1]) + radius_on(q, n[0], n[1]) - std::abs(dx * n[0] + dy * n[1]);
    if (o < 0) return o;
    pen = std::min(pen, o);
  }
  return pen;
}

// The extractor's footprint distance when the footprints are apart; when they
// intersect, minus the smallest overlap on the four separating axes. The extractor
// reads 0 everywhere inside an overlap, so a hinge on it alone could not push two
// intersecting boxes apart (no gradient); the sign keeps d <= 0 <=> "touching".
// Apart, the distance of two convex polygons is attained at a vertex of one of them,
// so the 8 corner-to-box distances give relation::footprint_distance (up to
// rounding) without its 32 corner-to-edge distances: this is the refinement's
// innermost function.
double signed_footprint(const Box& p, const Box& q) {
  const double o = sat_overlap(p, q);
  if (o >= 0) return -o;
  double d = INFINITY;
  for (const auto& c : p.corners) d = std::min(d, point_box_distance(q, c[0], c[1]));
  for (const auto& c : q.corners) d = std::min(d, point_box_distance(p, c[0], c[1]));
  return d;
}

double z_gap(const Box& a, const Box& b) { return std::max(a.z_bot, b.z_bot) - std::min(a.z_top, b.z_top); }

// relation::box_distance with the signed footprint term (equal to it where it is > 0).
double signed_box_distance(const Box& a, const Box& b) {
  const double dxy = signed_footprint(a, b);
  const double dz = std::max(0.0, z_gap(a, b));
  if (dxy > 0) return std::sqrt(dxy * dxy + dz * dz);
  return dz > 0 ? dz : dxy;
}

// Squared hinges keeping d inside the band of distance label `sub`, m inside each end.
double band_energy(double d, int sub, double attach, double adjacent, double m) {
  switch (static_cast<relation::Distance>(sub)) {
    case relation::Distance::Attach: return hinge2(d - (attach - m));
    case relation::Distance::Adjacent: return hinge2(attach + m - d) + hinge2(d - (adjacent - m));
    case relation::Distance::Distant: return hinge2(adjacent + m - d);
    default: return 0.0;
  }
}

// How far (roughly in metres, > 0 = inside) a point lies inside the region that
// direction_of (docs/design/relations.md §3.1) labels with the side whose outward axis is q:
// q, r are the point's coordinates along / across that axis in B's frame, hq, hr
// B's half-extents along them. The region is the side's sector (e_q > 0,
// e_r < κ e_q) plus its part of the corner wedge (outside the other sector,
// e_q >= κ e_r, and the size-normalised offset test won by this side).
double side_margin(double q, double r, double hq, double hr, double kappa) {
  const double eq = q - hq, er = std::abs(r) - hr;
  const double sector = kappa * eq - er;
  const double norm = std::hypot(hq, hr);
  const double ratio = norm > 0 ? (q * hr - std::abs(r) * hq) / norm : 0.0;
  const double wedge = std::min(eq - kappa * er, ratio);
  return std::min(eq, std::max(sector, wedge));
}

struct Margins {
  double m = 0.02, rad = deg2rad(1.5);
  double kappa = 0.5773502691896257;  // tan of the direction rays' angle (§3.1), set from the config
};

double direction_energy(const Box& a, const Box& b, int sub, const relation::RelationConfig& cfg, const Margins& mg) {
  const auto p = b.to_local(a.cx, a.cy);
  const double kappa = mg.kappa;
  using relation::Direction;
  switch (static_cast<Direction>(sub)) {
    case Direction::Front: return hinge2(mg.m - side_margin(p[1], p[0], b.b, b.a, kappa));
    case Direction::Behind: return hinge2(mg.m - side_margin(-p[1], p[0], b.b, b.a, kappa));
    case Direction::Left: return hinge2(mg.m - side_margin(p[0], p[1], b.a, b.b, kappa));
    case Direction::Right: return hinge2(mg.m - side_margin(-p[0], p[1], b.a, b.b, kappa));
    case Direction::Above:
    case Direction::Under: {
      // Inside B's footprint (row 1), the margin shrunk for small references; then
      // the centre heights in the requested order.
      const double mi = std::min(mg.m, 0.4 * std::min(b.a, b.b));
      double e = hinge2(std::abs(p[0]) - (b.a - mi)) + hinge2(std::abs(p[1]) - (b.b - mi));
      const double dz = a.cz - b.cz;
      e += static_cast<Direction>(sub) == Direction::Above ? hinge2(mg.m - dz) : hinge2(mg.m + dz);
      return e;
    }
    default: return 0.0;
  }
}

double alignment_energy(const Box& a, const Box& b, int sub, const relation::RelationConfig& cfg, const Margins& mg) {
  const auto p = b.to_local(a.cx, a.cy);
  const double tc = cfg.align.center_tol_m, m = mg.m;
  using relation::Alignment;
  switch (static_cast<Alignment>(sub)) {
    case Alignment::XCenter: return hinge2(std::abs(p[0]) - (tc - m));
    // x-center has priority over y-center, y-center over edge (§3.3).
    case Alignment::YCenter: return hinge2(std::abs(p[1]) - (tc - m)) + hinge2(tc + m - std::abs(p[0]));
    case Alignment::Edge: {
      double e = hinge2(tc + m - std::abs(p[0])) + hinge2(tc + m - std::abs(p[1]));
      const double cross = b.ux * a.uy - b.uy * a.ux, dot = b.ux * a.ux + b.uy * a.uy;
      const double dtheta = std::abs(std::atan2(cross, dot));
      const double rr = std::fmod(dtheta, kPi / 2);
      e += hinge2(std::min(rr, kPi / 2 - rr) - (deg2rad(cfg.align.yaw_tol_deg) - mg.rad));
      const bool turned = std::abs(std::fmod(dtheta, kPi) - kPi / 2) < kPi / 4;
      const double ax = turned ? a.b : a.a, ay = turned ? a.a : a.b;
      double best = INFINITY;
      for (double s : {-1.0, 1.0})
        for (double t : {-1.0, 1.0}) {
          best = std::min(best, std::abs(p[0] + s * ax - t * b.a));
          best = std::min(best, std::abs(p[1] + s * ay - t * b.b));
        }
      const double te = cfg.align.edge_tol_m;
      return e + hinge2(best - (te - std::min(m, 0.4 * te)));
    }
    default: return 0.0;
  }
}

// The pose tests of §3.4 (sizes are not the refinement's to change).
double symmetry_energy(const Box& a, const Box& b, const relation::RelationConfig& cfg, const Margins& mg) {
  const auto& sc = cfg.symmetry;
  const double dx = b.cx - a.cx, dy = b.cy - a.cy, sep = std::hypot(dx, dy);
  double e = hinge2(sc.min_sep_m + mg.m - sep);
  e += hinge2(std::abs(a.z_bot - b.z_bot) - (sc.zbot_tol_m - std::min(mg.m, 0.4 * sc.zbot_tol_m)));
  if (sep > 1e-9) {
    const double nx = dx / sep, ny = dy / sep;
    const double vn = a.vx * nx + a.vy * ny;
    const double rx = a.vx - 2 * vn * nx, ry = a.vy - 2 * vn * ny;
    const double ang = std::atan2(std::abs(rx * b.vy - ry * b.vx), rx * b.vx + ry * b.vy);
    e += hinge2(ang - (deg2rad(sc.mirror_tol_deg) - mg.rad));
  }
  return e;
}

struct Term {
  enum Kind : uint8_t { Furniture, Wall, Element, Overlap } kind = Furniture;
  int i = -1, j = -1;  // objects (j: the reference, or the other object of an overlap)
  Category cat = Category::Direction;
  int sub = 0;
  const Box* element = nullptr;  // Element terms
  double base = 0;               // Overlap: the sampled layout's overlap
  bool same_model = false;       // Symmetry: class and model agree (poses decide the rest)
};

class Problem {
 public:
  Problem(const relation::RelationGraph& g, const data::Room& layout, const relation::RoomGeometry& geo,
          const relation::RelationConfig& cfg, const RefineOptions& opt)
      : cfg_(cfg), opt_(opt), geo_(geo), polygon_(layout.floor_polygon), ceiling_(layout.ceiling) {
    mg_.m = opt.margin_m;
    mg_.rad = deg2rad(opt.margin_deg);
    mg_.kappa = std::tan(deg2rad(cfg.direction.ray_angle_deg));
    const int n = static_cast<int>(layout.objects.size());
    box_ = geo.objects;
    init_.resize(static_cast<size_t>(n));
    for (int k = 0; k < n; ++k) init_[static_cast<size_t>(k)] = layout.objects[static_cast<size_t>(k)].obb;
    pose_ = init_;
    has_centre_ = data::area_centroid(polygon_, &centre_);
    order_.resize(static_cast<size_t>(n));
    std::iota(order_.begin(), order_.end(), 0);
    const std::vector<std::vector<bool>> stacked = add_edge_terms(g, layout, geo, cfg);
    // Overlaps: every furniture pair not asked to stack; only growth past the
    // sampled overlap is penalised, so the term never fights the model's own layout.
    if (opt.overlap > 0) add_overlap_terms(stacked);
    adj_.assign(static_cast<size_t>(n), {});
    for (const auto* list : {&edges_, &overlaps_})
      for (const Term& t : *list) {
        adj_[static_cast<size_t>(t.i)].push_back(&t);
        if (t.j >= 0) adj_[static_cast<size_t>(t.j)].push_back(&t);
      }
    floor_base_.assign(static_cast<size_t>(n), 0.0);
    if (use_floor())
      for (int k = 0; k < n; ++k) floor_base_[static_cast<size_t>(k)] = outside(box_[static_cast<size_t>(k)]);
  }

  // The terms of the graph's furniture edges (edges_) and which objects need their
  // height free (needs_z_). Returns the pairs asked to stack (no overlap term).
  std::vector<std::vector<bool>> add_edge_terms(const relation::RelationGraph& g, const data::Room& layout,
                                                const relation::RoomGeometry& geo, const relation::RelationConfig& cfg) {
    const size_t n = layout.objects.size();
    std::vector<std::vector<bool>> stacked(n, std::vector<bool>(n, false));
    needs_z_.assign(n, false);
    for (const relation::RelationEdge& e : g.edges) {
      const relation::Node& a = g.nodes[static_cast<size_t>(e.subj)];
      const relation::Node& b = g.nodes[static_cast<size_t>(e.ref)];
      if (a.kind != NodeKind::Furniture || e.sub <= 0 || e.sub > relation::num_values(e.cat)) continue;
      Term t;
      t.i = a.source;
      t.cat = e.cat;
      t.sub = e.sub;
      if (e.cat == Category::ArchDistance) {
        if (b.kind == NodeKind::Furniture) continue;
        if (b.kind == NodeKind::Wall) {
          if (geo.walls.empty()) continue;
          t.kind = Term::Wall;
        } else {
          t.kind = Term::Element;
          t.element = &geo.elements(b.kind)[static_cast<size_t>(b.source)];
        }
      } else {
        if (b.kind != NodeKind::Furniture || b.source == a.source) continue;
        t.kind = Term::Furniture;
        t.j = b.source;
        if (e.cat == Category::Symmetry)
          t.same_model = relation::same_model(layout.objects[static_cast<size_t>(t.i)],
                                              layout.objects[static_cast<size_t>(t.j)], cfg);
        const bool vertical = e.cat == Category::Direction &&
                              (e.sub == int(relation::Direction::Above) || e.sub == int(relation::Direction::Under));
        if (vertical) stacked[static_cast<size_t>(t.i)][static_cast<size_t>(t.j)] =
            stacked[static_cast<size_t>(t.j)][static_cast<size_t>(t.i)] = true;
        if (vertical || e.cat == Category::Symmetry)
          needs_z_[static_cast<size_t>(t.i)] = needs_z_[static_cast<size_t>(t.j)] = true;
      }
      edges_.push_back(t);
    }
    return stacked;
  }

  void add_overlap_terms(const std::vector<std::vector<bool>>& stacked) {
    const int n = static_cast<int>(stacked.size());
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) {
        if (stacked[static_cast<size_t>(i)][static_cast<size_t>(j)]) continue;
        Term t;
        t.kind = Term::Overlap;
        t.i = i;
        t.j = j;
        t.base = overlap(box_[static_cast<size_t>(i)], box_[static_cast<size_t>(j)]);
        overlaps_.push_back(t);
      }
  }

  double edge_energy_total() const {
    double e = 0;
    for (const Term& t : edges_) e += term_energy(t);
    return e;
  }

  // Sweeps of per-object descent (Gauss-Seidel order: object 0, 1, ... each using
  // the others' latest poses) on the energy terms touching the object, gradients by
  // central differences, step by backtracking. Returns the sweeps run.
  int solve(const std::vector<uint8_t>& keep) {
    const std::vector<std::array<bool, 4>> free = free_variables(keep);
    std::vector<double> step(pose_.size(), 0.5);
    int sweeps = 0;
    for (; sweeps < opt_.steps; ++sweeps) {
      double moved = 0;
      const bool jumps = opt_.jump_every > 0 && sweeps % opt_.jump_every == 0;
      for (const int k : order_) {
        const auto& fr = free[static_cast<size_t>(k)];
        if (!fr[0] && !fr[2]) continue;
        if (jumps && jump(k, fr)) moved = 1;
        moved = std::max(moved, descend(k, fr, &step[static_cast<size_t>(k)]));
      }
      if (moved < 1e-6) {
        ++sweeps;
        break;
      }
    }
    if (opt_.polish_rounds > 0) polish(free, opt_.polish_rounds);
    return sweeps;
  }

  // Per object, which of (x, y, yaw, z) the refinement may move: x, y and yaw unless
  // kept, z only for objects of a stacking or symmetry edge.
  std::vector<std::array<bool, 4>> free_variables(const std::vector<uint8_t>& keep) const {
    const int n = static_cast<int>(pose_.size());
    std::vector<std::array<bool, 4>> free(static_cast<size_t>(n));
    for (int k = 0; k < n; ++k) {
      const uint8_t kb = static_cast<size_t>(k) < keep.size() ? keep[static_cast<size_t>(k)] : 0;
      const bool pos = !(kb & kKeepPosition), rot = !(kb & kKeepRotation);
      free[static_cast<size_t>(k)] = {pos, pos, rot, pos && needs_z_[static_cast<size_t>(k)]};
    }
    return free;
  }

  // One backtracking gradient step of object k on its local energy (central
  // differences); *step is k's step size, grown on success. Returns how far k moved
  // (its largest coordinate change, 0 when it did not move).
  double descend(int k, const std::array<bool, 4>& fr, double* step) {
    const data::Obb start = pose_[static_cast<size_t>(k)];
    const double e0 = local_energy(k, start);
    // Every term is a squared hinge or a squared displacement: 0 means each is
    // at its minimum, so the gradient is 0 too.
    if (e0 <= 0) return 0;
    std::array<double, 4> grad{};
    double gn = 0;
    for (int v = 0; v < 4; ++v) {
      if (!fr[static_cast<size_t>(v)]) continue;
      constexpr double h = 1e-5;
      data::Obb lo = start, hi = start;
      var(lo, v) -= h;
      var(hi, v) += h;
      grad[static_cast<size_t>(v)] = (local_energy(k, hi) - local_energy(k, lo)) / (2 * h);
      gn += grad[static_cast<size_t>(v)] * grad[static_cast<size_t>(v)];
    }
    if (!(gn > 1e-18)) return 0;
    double& a = *step;
    for (int tries = 0; tries < 8; ++tries) {
      data::Obb cand = start;
      double d = 0;
      for (int v = 0; v < 4; ++v) {
        var(cand, v) -= a * grad[static_cast<size_t>(v)];
        d = std::max(d, std::abs(a * grad[static_cast<size_t>(v)]));
      }
      if (local_energy(k, cand) < e0) {
        set_pose(k, cand);
        a = std::min(a * 1.5, 4.0);
        return d;
      }
      a *= 0.5;
    }
    return 0;
  }

  const std::vector<data::Obb>& poses() const { return pose_; }

  // Visit the objects in a seeded random order instead of 0, 1, ... (restarts):
  // Gauss-Seidel and the greedy moves depend on it. Fisher-Yates on mt19937_64,
  // whose output the standard fixes, so every platform gets the same order.
  void shuffle_order(uint64_t seed) {
    std::mt19937_64 rng(seed);
    for (size_t i = order_.size(); i > 1; --i) std::swap(order_[i - 1], order_[rng() % i]);
  }

  // Candidate poses for object k that descent cannot reach (it stops where a
  // sector or an overlap lies between the sampled pose and the requested one).
  // Yaws: the current one turned by 0/90/180/270 degrees, every furniture
  // partner's axes, the mirrored front of each symmetric partner. For each yaw,
  // k as it stands and, for each edge of k not met, the pose that edge asks for:
  // for wall / door / window edges k slid along the element's normal into the
  // band; with k as subject, the point of the requested side or centre line
  // nearest to k in the reference's frame, an edge line of k on one of the
  // reference's, or the symmetric partner's floor height.
  void candidates(int k, const std::array<bool, 4>& fr, std::vector<data::Obb>* out) {
    out->clear();
    const data::Obb start = pose_[static_cast<size_t>(k)];
    const std::vector<double> yaws = fr[2] ? candidate_yaws(k) : std::vector<double>{start.theta};
    for (double yaw : yaws) {
      data::Obb turned = start;
      turned.theta = yaw;
      if (yaw != start.theta) out->push_back(turned);
      if (!fr[0]) continue;
      const Box a = Box::from_obb(turned);
      for (const Term* t : adj_[static_cast<size_t>(k)]) {
        if (term_energy(*t) <= 0) continue;
        if (t->kind == Term::Wall || t->kind == Term::Element)
          element_edge_poses(*t, turned, a, out);
        else if (t->kind == Term::Furniture && t->i == k)
          furniture_edge_poses(*t, turned, a, yaw, fr, out);
      }
    }
  }

  // k's yaw turned by 0/90/180/270 degrees, every furniture partner's axes and the
  // mirrored front of each symmetric partner; sorted, without near-duplicates.
  std::vector<double> candidate_yaws(int k) const {
    const size_t kk = static_cast<size_t>(k);
    const data::Obb& start = pose_[kk];
    std::vector<double> yaws{start.theta};
    for (double t : {0.5 * kPi, kPi, -0.5 * kPi}) yaws.push_back(wrap_angle(start.theta + t));
    for (const Term* t : adj_[kk]) {
      if (t->kind != Term::Furniture) continue;
      const int other = t->i == k ? t->j : t->i;
      const data::Obb& po = pose_[static_cast<size_t>(other)];
      for (int q = 0; q < 4; ++q) yaws.push_back(wrap_angle(po.theta + q * 0.5 * kPi));
      if (t->cat == Category::Symmetry) {
        const Box& b = box_[static_cast<size_t>(other)];
        const double dx = b.cx - start.cx, dy = b.cy - start.cy, sep = std::hypot(dx, dy);
        if (sep > 1e-9) {
          const double nx = dx / sep, ny = dy / sep, vn = b.vx * nx + b.vy * ny;
          yaws.push_back(std::atan2(b.vx - 2 * vn * nx, b.vy - 2 * vn * ny));  // v = (sin θ, cos θ)
        }
      }
    }
    std::sort(yaws.begin(), yaws.end());
    std::vector<double> uniq;
    for (double y : yaws)
      if (uniq.empty() || y - uniq.back() > 1e-3) uniq.push_back(y);
    if (uniq.size() > 1 && uniq.front() + 2 * kPi - uniq.back() <= 1e-3) uniq.pop_back();
    return uniq;
  }

  // For an unmet wall / door / window edge: k (at `turned`, box a) slid along the
  // element's inward normal to a distance inside the requested band (the nearest
  // wall for wall edges); far from every wall also towards the floor's middle.
  void element_edge_poses(const Term& t, const data::Obb& turned, const Box& a, std::vector<data::Obb>* out) const {
    const Box* el = nullptr;
    const double d = element_gap(a, t, &el);
    if (!el || !std::isfinite(d)) return;
    const double target = band_target(t.sub, cfg_.arch_distance.attach_m, cfg_.arch_distance.adjacent_m);
    data::Obb o = turned;
    o.cx += (target - d) * el->vx;
    o.cy += (target - d) * el->vy;
    out->push_back(o);
    if (t.kind == Term::Wall && t.sub == int(relation::Distance::Distant) && has_centre_)
      for (double f : {0.25, 0.5, 1.0}) {
        data::Obb c = turned;
        c.cx += f * (centre_[0] - c.cx);
        c.cy += f * (centre_[1] - c.cy);
        out->push_back(c);
      }
  }

  // For an unmet furniture edge with k as subject: the point of the requested side
  // or centre line nearest to k in the reference's frame, an edge line of k on one
  // of the reference's, a distance inside the band, or the symmetric partner's floor height.
  void furniture_edge_poses(const Term& t, const data::Obb& turned, const Box& a, double yaw,
                            const std::array<bool, 4>& fr, std::vector<data::Obb>* out) const {
    const Box& b = box_[static_cast<size_t>(t.j)];
    const auto p = b.to_local(a.cx, a.cy);
    const double ra = radius_on(a, b.ux, b.uy), rb = radius_on(a, b.vx, b.vy);
    const double gap = 0.5 * (cfg_.distance.attach_m + mg_.m);
    auto place = [&](double lx, double ly) {
      data::Obb o = turned;
      o.cx = b.cx + lx * b.ux + ly * b.vx;
      o.cy = b.cy + lx * b.uy + ly * b.vy;
      out->push_back(o);
    };
    const double px = std::clamp(p[0], -b.a, b.a), py = std::clamp(p[1], -b.b, b.b);
    using relation::Direction;
    if (t.cat == Category::Direction) {
      switch (static_cast<Direction>(t.sub)) {
        case Direction::Left: place(b.a + ra + gap, py); break;
        case Direction::Right: place(-(b.a + ra + gap), py); break;
        case Direction::Front: place(px, b.b + rb + gap); break;
        case Direction::Behind: place(px, -(b.b + rb + gap)); break;
        default: place(0, 0); break;
      }
    } else if (t.cat == Category::Alignment) {
      if (t.sub == int(relation::Alignment::XCenter)) place(0, p[1]);
      if (t.sub == int(relation::Alignment::YCenter)) place(p[0], 0);
      if (t.sub == int(relation::Alignment::Edge)) {
        // With the yaw on B's axes, the nearest x line of A onto the nearest x line of B.
        const double rel = wrap_angle(yaw - b.theta);
        const double q = std::round(rel / (0.5 * kPi)) * 0.5 * kPi;
        if (std::abs(rel - q) > deg2rad(cfg_.align.yaw_tol_deg) - mg_.rad) return;
        const bool side_turned = std::abs(std::remainder(q, kPi)) > 0.25 * kPi;
        const double ax = side_turned ? a.b : a.a, ay = side_turned ? a.a : a.b;
        const double sx = p[0] >= 0 ? 1.0 : -1.0, sy = p[1] >= 0 ? 1.0 : -1.0;
        // An x line of A on an x line of B, or a y line on a y line.
        place(sx * (b.a + ax), p[1]);
        place(sx * (b.a - ax), p[1]);
        place(p[0], sy * (b.b + ay));
        place(p[0], sy * (b.b - ay));
      }
    } else if (t.cat == Category::Distance) {
      // Along the line between the centres to a distance inside the band.
      const double d = signed_box_distance(a, b);
      const double dx = a.cx - b.cx, dy = a.cy - b.cy, r = std::hypot(dx, dy);
      if (r < 1e-9 || !std::isfinite(d)) return;
      const double target = band_target(t.sub, cfg_.distance.attach_m, cfg_.distance.adjacent_m);
      data::Obb o = turned;
      o.cx += (target - d) * dx / r;
      o.cy += (target - d) * dy / r;
      out->push_back(o);
    } else if (t.cat == Category::Symmetry && fr[3]) {
      data::Obb o = turned;
      o.cz = pose_[static_cast<size_t>(t.j)].cz - pose_[static_cast<size_t>(t.j)].hz + o.hz;
      out->push_back(o);
    }
  }

  // The candidate of lowest local energy, taken if it beats k's current pose.
  bool jump(int k, const std::array<bool, 4>& fr) {
    const size_t kk = static_cast<size_t>(k);
    double best = local_energy(k, pose_[kk]);
    if (best <= 0) return false;
    candidates(k, fr, &cand_);
    int pick = -1;
    for (size_t c = 0; c < cand_.size(); ++c) {
      const double sc = local_energy(k, cand_[c]);
      if (sc < best) best = sc, pick = static_cast<int>(c);
    }
    if (pick < 0) return false;
    set_pose(k, cand_[static_cast<size_t>(pick)]);
    return true;
  }

  // Rounds over the movable objects that judge the candidates on the extractor's
  // own labels: a candidate is taken when it meets more of k's edges exactly,
  // or as many with a lower local energy. Only k's edges change when k moves, so
  // the number of graph edges met never falls. Returns the moves taken.
  int polish(const std::vector<std::array<bool, 4>>& free, int rounds) {
    int moves = 0;
    for (int r = 0; r < rounds; ++r) {
      int moved = 0;
      if (opt_.layout_moves) moved += layout_move(free);
      for (const int k : order_) {
        const auto& fr = free[static_cast<size_t>(k)];
        if (!fr[0] && !fr[2]) continue;
        if (polish_object(k, fr)) ++moved;
      }
      if (opt_.group_moves) moved += group_moves(free);
      moves += moved;
      if (!moved) break;
    }
    return moves;
  }

  // One polish move of object k; true when k moved.
  bool polish_object(int k, const std::array<bool, 4>& fr) {
    const size_t kk = static_cast<size_t>(k);
    int best_met = exact_met(k, pose_[kk]);
    if (best_met == exact_total(k)) return false;
    double best_e = local_energy(k, pose_[kk]);
    const data::Obb start = pose_[kk];
    data::Obb pick = start;
    bool found = false;
    // Level 1: the candidates from k's pose. Level 2: the candidates from each
    // of the best `second` level-1 poses, so that one move can meet two edges
    // (a side of the table, then the band to the wall).
    std::vector<Scored> level1;
    candidates(k, fr, &cand_);
    for (const data::Obb& o : cand_) level1.push_back({o, exact_met(k, o), INFINITY});
    const size_t second = std::min(level1.size(), static_cast<size_t>(opt_.polish_branch));
    score_energies(k, best_met, second, &level1);
    // With the floor term on, the floor is a hard limit here: a move judged on
    // labels alone would walk through a wall for an edge.
    const double out0 = floor_excess(k, start);
    auto take = [&](const Scored& c) {
      if (c.met < best_met || (c.met == best_met && !(c.e < best_e))) return;
      if (use_floor() && floor_excess(k, c.o) > out0 + 1e-9) return;
      best_met = c.met, best_e = c.e, pick = c.o, found = true;
    };
    for (const Scored& c : level1) take(c);
    std::partial_sort(level1.begin(), level1.begin() + static_cast<std::ptrdiff_t>(second), level1.end(),
                      [](const Scored& x, const Scored& y) { return x.met != y.met ? x.met > y.met : x.e < y.e; });
    for (size_t c = 0; c < second; ++c) {
      set_pose(k, level1[c].o);
      candidates(k, fr, &cand_);
      set_pose(k, start);
      for (const data::Obb& o : cand_) {
        const int met = exact_met(k, o);
        if (met >= best_met) take({o, met, local_energy(k, o)});
      }
    }
    if (found) set_pose(k, pick);
    return found;
  }

  // A candidate pose, the edges of its object it meets exactly and its local energy.
  struct Scored {
    data::Obb o;
    int met;
    double e;
  };

  // Energies only where they can matter (the expensive part): candidates that tie
  // the best count so far or beat it, and the level-1 poses that may be among the
  // `second` expanded.
  void score_energies(int k, int best_met, size_t second, std::vector<Scored>* level1) {
    int cut = best_met;
    if (second > 0) {
      std::vector<int> mets;
      for (const Scored& c : *level1) mets.push_back(c.met);
      std::nth_element(mets.begin(), mets.begin() + static_cast<std::ptrdiff_t>(second - 1), mets.end(),
                       std::greater<int>());
      cut = std::min(cut, mets[second - 1]);
    }
    for (Scored& c : *level1)
      if (c.met >= cut) c.e = local_energy(k, c.o);
  }

  // Rigid motions of a reference with every object that refers to it (a table
  // with its chairs): the edges inside the group keep their values (every relation
  // lives in the reference's frame), so a group can reach a wall or door band that
  // none of its members can reach alone. Candidates: the group turned about the
  // reference's centre by 0/90/180/270 degrees, then shifted as each member's unmet
  // wall / door / window edge asks (along the element's normal, or towards the
  // floor's centre). Taken only when the graph edges touching the group met
  // exactly grow.
  int group_moves(const std::vector<std::array<bool, 4>>& free) {
    const int n = static_cast<int>(pose_.size());
    int moved = 0;
    for (int k = 0; k < n; ++k) {
      if (!free[static_cast<size_t>(k)][0]) continue;
      const std::vector<int> members = group_of(k, free);
      if (members.size() < 2) continue;
      if (group_move(members, free)) ++moved;
    }
    return moved;
  }

  // Reference k (first) and the movable objects with a furniture edge to it.
  std::vector<int> group_of(int k, const std::vector<std::array<bool, 4>>& free) const {
    std::vector<int> members{k};
    for (const Term* t : adj_[static_cast<size_t>(k)])
      if (t->kind == Term::Furniture && t->j == k && free[static_cast<size_t>(t->i)][0] &&
          std::find(members.begin(), members.end(), t->i) == members.end())
        members.push_back(t->i);
    return members;
  }

  // The group at `saved` turned by `turn` about (ox, oy), then shifted by (dx, dy).
  void place_group(const std::vector<int>& members, const std::vector<data::Obb>& saved, double ox, double oy,
                   double turn, double dx, double dy) {
    for (size_t i = 0; i < members.size(); ++i) {
      data::Obb o = turned_about(saved[i], ox, oy, turn);
      o.cx += dx, o.cy += dy;
      set_pose(members[i], o);
    }
  }

  // The shifts the members' unmet element edges ask for, at the current poses.
  std::vector<std::array<double, 2>> group_shifts(const std::vector<int>& members, double ox, double oy) const {
    std::vector<std::array<double, 2>> out;
    for (int m : members)
      for (const Term* t : adj_[static_cast<size_t>(m)]) {
        if ((t->kind != Term::Wall && t->kind != Term::Element) || t->i != m || exact_holds(*t)) continue;
        const Box* el = nullptr;
        const double d = element_gap(box_[static_cast<size_t>(m)], *t, &el);
        if (!el || !std::isfinite(d)) continue;
        const double target = band_target(t->sub, cfg_.arch_distance.attach_m, cfg_.arch_distance.adjacent_m);
        out.push_back({(target - d) * el->vx, (target - d) * el->vy});
        if (t->kind == Term::Wall && has_centre_) {
          // Towards the middle of the floor, e.g. a table and its chairs that
          // should all be clear of the walls.
          for (double f : {0.25, 0.5, 1.0}) out.push_back({f * (centre_[0] - ox), f * (centre_[1] - oy)});
        }
      }
    return out;
  }

  // The best rigid motion of one group, taken when it meets more of the group's edges.
  bool group_move(const std::vector<int>& members, const std::vector<std::array<bool, 4>>& free) {
    // A turn needs every member's yaw free.
    bool can_turn = opt_.group_turns;
    for (int m : members) can_turn = can_turn && free[static_cast<size_t>(m)][2];
    std::vector<const Term*> terms;
    for (int m : members)
      for (const Term* t : adj_[static_cast<size_t>(m)])
        if (t->kind != Term::Overlap && std::find(terms.begin(), terms.end(), t) == terms.end()) terms.push_back(t);
    std::vector<data::Obb> saved;
    for (int m : members) saved.push_back(pose_[static_cast<size_t>(m)]);
    const double ox = saved[0].cx, oy = saved[0].cy;
    auto place = [&](double turn, double dx, double dy) { place_group(members, saved, ox, oy, turn, dx, dy); };
    const int base = holding(terms);
    if (base == static_cast<int>(terms.size())) return false;
    const double out0 = floor_excess_sum(members);
    int best = base;
    std::array<double, 3> pick{0, 0, 0};
    auto score = [&](double turn, double dx, double dy) {
      place(turn, dx, dy);
      const int c = holding(terms);
      if (c > best && floor_excess_sum(members) <= out0 + 1e-9) best = c, pick = {turn, dx, dy};
    };
    for (int q = 0; q < (can_turn ? 4 : 1); ++q) {
      const double turn = q * 0.5 * kPi;
      place(turn, 0, 0);
      const auto sh = group_shifts(members, ox, oy);
      if (q > 0) score(turn, 0, 0);
      for (const auto& s : sh) score(turn, s[0], s[1]);
    }
    place(0, 0, 0);
    for (size_t i = 0; i < members.size(); ++i) set_pose(members[i], saved[i]);  // bit for bit
    if (best <= base) return false;
    place(pick[0], pick[1], pick[2]);
    return true;
  }

  // The whole furniture layout turned by 0/90/180/270 degrees about the floor's
  // centre and moved so that its bounding box is centred on it, as one body: every
  // furniture relation keeps its value and only the wall / door / window edges
  // change. The networks sometimes lay a room out across a long, narrow floor.
  // Only when nothing is kept; taken when more edges are met.
  int layout_move(const std::vector<std::array<bool, 4>>& free) {
    if (!has_centre_ || pose_.empty()) return 0;
    for (const auto& fr : free)
      if (!fr[0] || !fr[2]) return 0;
    std::vector<const Term*> terms;
    for (const Term& t : edges_)
      if (t.kind == Term::Wall || t.kind == Term::Element) terms.push_back(&t);
    if (terms.empty()) return 0;
    auto met = [&]() { return holding(terms); };
    const std::vector<data::Obb> saved = pose_;
    const int base = met();
    if (base == static_cast<int>(terms.size())) return 0;
    const double ox = centre_[0], oy = centre_[1];
    auto place = [&](double turn, bool centred) {
      std::vector<data::Obb> moved = saved;
      double lo_x = INFINITY, hi_x = -INFINITY, lo_y = INFINITY, hi_y = -INFINITY;
      for (data::Obb& o : moved) {
        o = turned_about(o, ox, oy, turn);
        lo_x = std::min(lo_x, o.cx), hi_x = std::max(hi_x, o.cx);
        lo_y = std::min(lo_y, o.cy), hi_y = std::max(hi_y, o.cy);
      }
      const double dx = centred ? ox - 0.5 * (lo_x + hi_x) : 0, dy = centred ? oy - 0.5 * (lo_y + hi_y) : 0;
      for (size_t k = 0; k < moved.size(); ++k) {
        moved[k].cx += dx, moved[k].cy += dy;
        set_pose(static_cast<int>(k), moved[k]);
      }
    };
    std::vector<int> everyone(pose_.size());
    std::iota(everyone.begin(), everyone.end(), 0);
    auto outside_sum = [&]() { return floor_excess_sum(everyone); };
    const double out0 = outside_sum();
    int best = base, pick = -1;
    for (int q = 1; q < 8; ++q) {  // q = 0: no turn, not centred, the layout as it is
      place((q / 2) * 0.5 * kPi, q % 2 == 1);
      const int c = met();
      if (c > best && outside_sum() <= out0 + 1e-9) best = c, pick = q;
    }
    if (pick >= 0) {
      place((pick / 2) * 0.5 * kPi, pick % 2 == 1);
      return 1;
    }
    for (size_t k = 0; k < saved.size(); ++k) set_pose(static_cast<int>(k), saved[k]);
    return 0;
  }

  // o turned by `turn` about (ox, oy), as part of a rigid body: theta turns the
  // axes clockwise in (X, Y) (u = (cos θ, -sin θ)), so the offset from (ox, oy)
  // turns the same way.
  static data::Obb turned_about(data::Obb o, double ox, double oy, double turn) {
    const double c = std::cos(turn), s = std::sin(turn);
    const double rx = o.cx - ox, ry = o.cy - oy;
    o.cx = ox + c * rx + s * ry;
    o.cy = oy - s * rx + c * ry;
    o.theta = wrap_angle(o.theta + turn);
    return o;
  }

  // How many of the terms hold exactly (exact_holds) at the current poses.
  int holding(const std::vector<const Term*>& terms) const {
    int c = 0;
    for (const Term* t : terms) c += exact_holds(*t);
    return c;
  }

  // floor_excess summed over the objects at their current poses (0 with the floor term off).
  double floor_excess_sum(const std::vector<int>& objects) const {
    double o = 0;
    if (use_floor())
      for (int k : objects) o += floor_excess(k, pose_[static_cast<size_t>(k)]);
    return o;
  }

  // The signed footprint distance from a to wall / door / window term t's element
  // (for wall terms the nearest wall, as compliance measures it), and that element.
  double element_gap(const Box& a, const Term& t, const Box** el) const {
    if (t.kind != Term::Wall) {
      *el = t.element;
      return signed_footprint(a, *t.element);
    }
    double d = INFINITY;
    *el = nullptr;
    for (const Box& w : geo_.walls) {
      const double dw = signed_footprint(a, w);
      if (dw < d) d = dw, *el = &w;
    }
    return d;
  }

  static double band_target(int sub, double attach, double adjacent) {
    // Attach: half the attach distance; adjacent: a quarter of attach + adjacent
    // (0.425 m at the defaults, in the band, nearer its inner end); distant: 0.3 m past it.
    return sub == int(relation::Distance::Attach)     ? 0.5 * attach
           : sub == int(relation::Distance::Adjacent) ? 0.25 * (attach + adjacent)
                                                      : adjacent + 0.3;
  }

 private:
  static double& var(data::Obb& o, int v) { return v == 0 ? o.cx : v == 1 ? o.cy : v == 2 ? o.theta : o.cz; }
  bool use_floor() const { return opt_.floor > 0 && polygon_.size() >= 3; }

  void set_pose(int k, const data::Obb& o) {
    pose_[static_cast<size_t>(k)] = o;
    box_[static_cast<size_t>(k)] = Box::from_obb(o);
  }

  static double overlap(const Box& a, const Box& b) {
    const double zo = -z_gap(a, b);
    if (zo <= 0) return 0.0;
    const double r = norm2(a.a, a.b) + norm2(b.a, b.b);
    if (norm2(a.cx - b.cx, a.cy - b.cy) >= r) return 0.0;
    const double o = sat_overlap(a, b);
    return o > 0 ? std::min(o, zo) : 0.0;
  }

  // The sum over the four corners of each one's distance outside the floor polygon
  // (0 inside). A sum, not per corner: a 90° turn relabels the corners.
  double outside(const Box& b) const {
    double total = 0;
    for (size_t c = 0; c < 4; ++c) {
      const double x = b.corners[c][0], y = b.corners[c][1];
      if (data::point_in_polygon(polygon_, x, y)) continue;
      double best = INFINITY;
      for (size_t k = 0; k < polygon_.size(); ++k) {
        const auto& p0 = polygon_[k];
        const auto& p1 = polygon_[(k + 1) % polygon_.size()];
        const double dx = p1[0] - p0[0], dy = p1[1] - p0[1], len2 = dx * dx + dy * dy;
        const double t = len2 > 0 ? std::clamp(((x - p0[0]) * dx + (y - p0[1]) * dy) / len2, 0.0, 1.0) : 0.0;
        best = std::min(best, std::hypot(p0[0] + t * dx - x, p0[1] + t * dy - y));
      }
      total += best;
    }
    return total;
  }

  double term_energy(const Term& t) const {
    const Box& a = box_[static_cast<size_t>(t.i)];
    switch (t.kind) {
      case Term::Furniture: {
        const Box& b = box_[static_cast<size_t>(t.j)];
        switch (t.cat) {
          case Category::Direction: return direction_energy(a, b, t.sub, cfg_, mg_);
          case Category::Distance:
            return band_energy(signed_box_distance(a, b), t.sub, cfg_.distance.attach_m, cfg_.distance.adjacent_m, mg_.m);
          case Category::Alignment: return alignment_energy(a, b, t.sub, cfg_, mg_);
          case Category::Symmetry: return symmetry_energy(a, b, cfg_, mg_);
          case Category::ArchDistance: break;
        }
        return 0.0;
      }
      case Term::Wall: {
        // The nearest wall, as compliance measures it.
        double d = INFINITY;
        const double reach = norm2(a.a, a.b);
        for (const Box& w : geo_.walls) {
          // A wall whose segment is further from A's centre than A's corners reach
          // plus the best so far cannot be the nearest.
          if (point_box_distance(w, a.cx, a.cy) - reach >= d) continue;
          d = std::min(d, signed_footprint(a, w));
        }
        return band_energy(d, t.sub, cfg_.arch_distance.attach_m, cfg_.arch_distance.adjacent_m, mg_.m);
      }
      case Term::Element:
        return band_energy(signed_footprint(a, *t.element), t.sub, cfg_.arch_distance.attach_m,
                           cfg_.arch_distance.adjacent_m, mg_.m);
      case Term::Overlap:
        return opt_.overlap * hinge2(overlap(a, box_[static_cast<size_t>(t.j)]) - t.base);
    }
    return 0.0;
  }

  // Whether edge term t holds as relation::score_compliance measures it.
  bool exact_holds(const Term& t) const {
    const Box& a = box_[static_cast<size_t>(t.i)];
    const double att = cfg_.arch_distance.attach_m, adj = cfg_.arch_distance.adjacent_m;
    switch (t.kind) {
      case Term::Furniture: {
        const Box& b = box_[static_cast<size_t>(t.j)];
        switch (t.cat) {
          case Category::Direction: return int(relation::direction_of(a, b, cfg_)) == t.sub;
          case Category::Distance: {
            // Centres further apart than both reaches plus the adjacent limit: distant
            // for sure (a lower bound on the footprint distance), no corner search.
            const double far = norm2(a.cx - b.cx, a.cy - b.cy) - norm2(a.a, a.b) - norm2(b.a, b.b);
            if (far > cfg_.distance.adjacent_m) return t.sub == int(relation::Distance::Distant);
            return int(relation::distance_label(relation::box_distance(a, b), cfg_.distance.attach_m,
                                                cfg_.distance.adjacent_m)) == t.sub;
          }
          case Category::Alignment: return int(relation::alignment_of(a, b, cfg_)) == t.sub;
          case Category::Symmetry: return t.same_model && relation::mirror_symmetric(a, b, cfg_);
          case Category::ArchDistance: return false;
        }
        return false;
      }
      case Term::Wall: {
        double d = INFINITY;
        const double reach = norm2(a.a, a.b);
        for (const Box& w : geo_.walls) {
          // Pruned as in term_energy: a lower bound on the distance to w.
          if (point_box_distance(w, a.cx, a.cy) - reach >= d) continue;
          d = std::min(d, relation::footprint_distance(a, w));
        }
        return int(relation::distance_label(d, att, adj)) == t.sub;
      }
      case Term::Element:
        return int(relation::distance_label(relation::footprint_distance(a, *t.element), att, adj)) == t.sub;
      case Term::Overlap: return true;
    }
    return false;
  }

  // The edges of k met exactly with k at pose o, and the number of k's edges.
  int exact_met(int k, const data::Obb& o) {
    const size_t kk = static_cast<size_t>(k);
    const Box saved = box_[kk];
    box_[kk] = Box::from_obb(o);
    int met = 0;
    for (const Term* t : adj_[kk])
      if (t->kind != Term::Overlap && exact_holds(*t)) ++met;
    box_[kk] = saved;
    return met;
  }
  int exact_total(int k) const {
    int n = 0;
    for (const Term* t : adj_[static_cast<size_t>(k)]) n += t->kind != Term::Overlap;
    return n;
  }

  // How much further outside the floor polygon k's corners are at pose o than sampled.
  double floor_excess(int k, const data::Obb& o) const {
    return std::max(0.0, outside(Box::from_obb(o)) - floor_base_[static_cast<size_t>(k)]);
  }

  // Every term that depends on object k, with k at pose o.
  double local_energy(int k, const data::Obb& o) {
    const size_t kk = static_cast<size_t>(k);
    const Box saved = box_[kk];
    box_[kk] = Box::from_obb(o);
    double e = 0;
    for (const Term* t : adj_[kk]) e += term_energy(*t);
    if (use_floor()) e += opt_.floor * hinge2(outside(box_[kk]) - floor_base_[kk]);
    const data::Obb& s = init_[kk];
    if (needs_z_[kk]) {
      // Heights move only for stacking and symmetry: stay between floor and ceiling.
      e += opt_.floor * (hinge2(-box_[kk].z_bot) + hinge2(box_[kk].z_top - std::max(ceiling_, s.cz + s.hz)));
    }
    const double r = std::max(s.hx, s.hy);
    const double dth = wrap_angle(o.theta - s.theta);
    e += opt_.proximity * ((o.cx - s.cx) * (o.cx - s.cx) + (o.cy - s.cy) * (o.cy - s.cy) +
                           (o.cz - s.cz) * (o.cz - s.cz) + r * r * dth * dth);
    box_[kk] = saved;
    return e;
  }

  const relation::RelationConfig& cfg_;
  const RefineOptions& opt_;
  const relation::RoomGeometry& geo_;
  const std::vector<std::array<double, 2>>& polygon_;
  double ceiling_;
  Margins mg_;
  std::vector<data::Obb> init_, pose_;
  std::vector<Box> box_;
  std::vector<bool> needs_z_;
  std::vector<Term> edges_, overlaps_;
  std::vector<std::vector<const Term*>> adj_;
  std::vector<double> floor_base_;
  std::vector<data::Obb> cand_;  // candidates(), reused
  std::vector<int> order_;            // the objects' visiting order
  std::array<double, 2> centre_{0, 0};  // the floor polygon's area centroid
  bool has_centre_ = false;
};

}  // namespace

double relation_energy(const relation::RelationGraph& g, const data::Room& layout,
                       const relation::RelationExtractor& extractor, const RefineOptions& opt) {
  relation::score_compliance(g, layout, extractor);  // validates the nodes against the layout
  const relation::RoomGeometry geo = relation::RoomGeometry::build(layout, extractor.rules());
  RefineOptions o = opt;
  o.overlap = 0;
  const Problem pb(g, layout, geo, extractor.config(), o);
  return pb.edge_energy_total();
}

RefineStats refine_layout(const relation::RelationGraph& g, const std::vector<uint8_t>& keep,
                          const relation::RelationExtractor& extractor, const RefineOptions& opt, data::Room* layout) {
  Stopwatch sw;
  RefineStats st;
  const relation::ComplianceReport before = relation::score_compliance(g, *layout, extractor);
  st.edges = static_cast<int>(before.overall().total);
  st.satisfied_before = st.satisfied_after = static_cast<int>(before.overall().satisfied);
  if (opt.steps <= 0 || st.satisfied_before == st.edges) {
    st.seconds = sw.seconds();
    return st;
  }
  const relation::RoomGeometry geo = relation::RoomGeometry::build(*layout, extractor.rules());
  data::Room refined;
  int after = -1;
  for (int r = 0; r < std::max(1, opt.restarts); ++r) {
    Problem pb(g, *layout, geo, extractor.config(), opt);
    if (r > 0) pb.shuffle_order(static_cast<uint64_t>(r));
    const int sweeps = pb.solve(keep);
    data::Room cand = *layout;
    for (size_t k = 0; k < cand.objects.size(); ++k) {
      const uint8_t kb = k < keep.size() ? keep[k] : 0;
      data::Obb& o = cand.objects[k].obb;
      const data::Obb& p = pb.poses()[k];
      if (!(kb & kKeepPosition)) o.cx = p.cx, o.cy = p.cy, o.cz = p.cz;
      if (!(kb & kKeepRotation) && p.theta != o.theta) o.theta = wrap_angle(p.theta);
    }
    const int met = static_cast<int>(relation::score_compliance(g, cand, extractor).overall().satisfied);
    st.sweeps += sweeps;
    if (met > after) after = met, refined = std::move(cand);
    if (after == st.edges) break;
  }
  // The hinges trade edges against each other and against the proximity term; a
  // scene that ends up meeting no more edges keeps the model's layout.
  if (after > st.satisfied_before) {
    *layout = std::move(refined);
    st.satisfied_after = after;
    st.applied = true;
  }
  st.seconds = sw.seconds();
  return st;
}

}  // namespace caslayout::infer
