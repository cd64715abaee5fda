#include "relation/extract.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"

namespace caslayout::relation {

namespace {

void check_box(const data::Room& room, const char* what, size_t i, const data::Obb& o,
               bool segment) {
  const double v[7] = {o.cx, o.cy, o.cz, o.hx, o.hy, o.hz, o.theta};
  bool ok = true;
  for (double x : v) ok = ok && std::isfinite(x);
  ok = ok && o.hx >= 0 && o.hy >= 0 && o.hz >= 0;
  if (!segment) ok = ok && o.hx > 0 && o.hy > 0;
  if (!ok)
    throw InputError(
        SourceLoc{"", 0, 0, "room " + room.uid + ": " + what + "[" + std::to_string(i) + "]"},
        "expected finite box values with positive half-extents, found centre (" +
            std::to_string(o.cx) + ", " + std::to_string(o.cy) + ", " + std::to_string(o.cz) +
            "), half-extents (" + std::to_string(o.hx) + ", " + std::to_string(o.hy) + ", " +
            std::to_string(o.hz) + "), yaw " + std::to_string(o.theta));
}

// Near-ties are decided by the next rule, so that rounding noise from turning the
// room cannot flip an edge's direction.
constexpr double kTieTol = 1e-6;

}  // namespace

RoomGeometry RoomGeometry::build(const data::Room& room, const ZoneRules& rules) {
  RoomGeometry g;
  const size_t n = room.objects.size();
  g.objects.reserve(n);
  g.classes.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const auto& o = room.objects[i];
    const int c = rules.class_index(o.label);
    if (c < 0) {
      std::string known;
      for (int k = 0; k < rules.num_classes(); ++k) known += (k ? ", " : "") + rules.class_name(k);
      throw InputError(
          SourceLoc{"", 0, 0, "room " + room.uid + ": objects[" + std::to_string(i) + "].label"},
          "class \"" + o.label + "\" is not in the " + room.room_type + " relation vocabulary (" +
              known + ")");
    }
    check_box(room, "objects", i, o.obb, false);
    g.classes.push_back(c);
    g.objects.push_back(Box::from_obb(o.obb));
  }
  g.order.resize(n);
  std::iota(g.order.begin(), g.order.end(), 0);
  std::sort(g.order.begin(), g.order.end(), [&](int a, int b) {
    const auto& oa = room.objects[size_t(a)];
    const auto& ob = room.objects[size_t(b)];
    if (oa.label != ob.label) return oa.label < ob.label;
    if (oa.obb.cx != ob.obb.cx) return oa.obb.cx < ob.obb.cx;
    if (oa.obb.cy != ob.obb.cy) return oa.obb.cy < ob.obb.cy;
    return a < b;
  });
  g.rank.resize(n);
  for (size_t k = 0; k < n; ++k) g.rank[size_t(g.order[k])] = int(k);

  for (size_t i = 0; i < room.elements.size(); ++i) {
    const auto& e = room.elements[i];
    check_box(room, "elements", i, e.obb, true);
    const Box b = element_box(e);
    switch (e.kind) {
      case data::ElementKind::Wall:
        g.walls.push_back(b);
        break;
      case data::ElementKind::Door:
        g.doors.push_back(b);
        break;
      case data::ElementKind::Window:
        g.windows.push_back(b);
        break;
    }
  }
  if (g.walls.empty() && room.floor_polygon.size() >= 3) {
    g.walls_from_polygon = true;
    for (size_t k = 0; k < room.floor_polygon.size(); ++k)
      g.walls.push_back(polygon_edge_box(room.floor_polygon, k));
  }
  return g;
}

const std::vector<Box>& RoomGeometry::elements(NodeKind k) const {
  switch (k) {
    case NodeKind::Wall:
      return walls;
    case NodeKind::Door:
      return doors;
    case NodeKind::Window:
      return windows;
    case NodeKind::Furniture:
      break;
  }
  CL_CHECK(false, "elements(furniture)");
  return walls;
}

double RoomGeometry::nearest_wall(const Box& b, int* wall) const {
  std::vector<double> d(walls.size());
  double best = INFINITY;
  for (size_t k = 0; k < walls.size(); ++k)
    best = std::min(best, d[k] = footprint_distance(b, walls[k]));
  *wall = -1;
  for (size_t k = 0; k < walls.size(); ++k)
    if (d[k] <= best + 1e-9) {
      *wall = int(k);
      break;
    }
  return best;
}

RelationExtractor::RelationExtractor(RelationConfig cfg) : cfg_(std::move(cfg)), rules_(cfg_) {}

std::vector<Node> RelationExtractor::make_nodes(const data::Room& room,
                                                const RoomGeometry& geo) const {
  const size_t n = room.objects.size();
  std::vector<Node> nodes(n);
  std::vector<int> count(size_t(rules_.num_classes()), 0);
  for (int i : geo.order) {
    const int c = geo.classes[size_t(i)];
    Node& nd = nodes[size_t(i)];
    nd.label = room.objects[size_t(i)].label;
    nd.id = nd.label + "_" + std::to_string(++count[size_t(c)]);
    nd.kind = NodeKind::Furniture;
    nd.source = i;
  }
  for (NodeKind k : {NodeKind::Wall, NodeKind::Door, NodeKind::Window}) {
    const auto& els = geo.elements(k);
    for (size_t e = 0; e < els.size(); ++e) {
      Node nd;
      nd.label = node_kind_name(k);
      nd.id = nd.label + "_" + std::to_string(e + 1);
      nd.kind = k;
      nd.source = int(e);
      nodes.push_back(nd);
    }
  }
  return nodes;
}

int RelationExtractor::reference_of(const RoomGeometry& geo, int i, int j) const {
  const bool ai = rules_.is_anchor(geo.classes[size_t(i)]),
             aj = rules_.is_anchor(geo.classes[size_t(j)]);
  if (ai != aj) return ai ? i : j;
  const Box& bi = geo.objects[size_t(i)];
  const Box& bj = geo.objects[size_t(j)];
  const double da = bi.area() - bj.area();
  if (std::abs(da) > kTieTol) return da > 0 ? i : j;
  // Equal footprints: take as reference the box the other lies more in front of,
  // then more to the left of. Both are measured in the boxes' own frames, so the
  // choice does not change when the room is moved or turned.
  const auto pij = bj.to_local(bi.cx, bi.cy);  // i in j's frame
  const auto pji = bi.to_local(bj.cx, bj.cy);  // j in i's frame
  if (std::abs(pij[1] - pji[1]) > kTieTol) return pij[1] > pji[1] ? j : i;
  if (std::abs(pij[0] - pji[0]) > kTieTol) return pij[0] > pji[0] ? j : i;
  return geo.rank[size_t(i)] < geo.rank[size_t(j)] ? i : j;
}

RelationGraph RelationExtractor::extract(const data::Room& room, GraphKind kind,
                                         std::vector<ZoneInstance>* instances_out) const {
  const RoomGeometry geo = RoomGeometry::build(room, rules_);
  RelationGraph g;
  g.room_uid = room.uid;
  g.room_type = room.room_type;
  g.nodes = make_nodes(room, geo);

  std::vector<ZoneInstance> instances;
  if (kind == GraphKind::Sparse)
    instances =
        find_zone_instances(rules_, geo.classes, geo.objects, geo.order, cfg_.zones.anchor_link_m);
  const auto pairs = kept_pairs(kind, rules_, geo.classes, instances);

  auto add_oriented = [&](int a, int b, uint8_t mask) {
    const auto& oa = room.objects[size_t(a)];
    const auto& ob = room.objects[size_t(b)];
    for (Category c :
         {Category::Direction, Category::Distance, Category::Alignment, Category::Symmetry}) {
      if (!(mask & category_bit(c))) continue;
      const int v =
          furniture_value(oa, geo.objects[size_t(a)], ob, geo.objects[size_t(b)], c, cfg_);
      if (v) g.edges.push_back({a, b, c, v});
    }
    g.pairs.push_back({a, b, mask});
  };
  for (const auto& p : pairs) {
    const int ref = reference_of(geo, p.i, p.j);
    const int subj = ref == p.i ? p.j : p.i;
    add_oriented(subj, ref, p.categories);
    if (cfg_.edges.direction_rule == DirectionRule::Both) {
      // Symmetry is undirected: it stays on the first orientation only.
      add_oriented(ref, subj, uint8_t(p.categories & ~category_bit(Category::Symmetry)));
    }
  }

  // Furniture -> building elements: the nearest wall, every door, every window.
  const int nf = int(room.objects.size());
  const int wall0 = nf, door0 = wall0 + int(geo.walls.size()),
            window0 = door0 + int(geo.doors.size());
  const double att = cfg_.arch_distance.attach_m, adj = cfg_.arch_distance.adjacent_m;
  for (int i = 0; i < nf; ++i) {
    const Box& b = geo.objects[size_t(i)];
    int w = -1;
    const double dw = geo.nearest_wall(b, &w);
    if (w >= 0)
      g.edges.push_back({i, wall0 + w, Category::ArchDistance, int(distance_label(dw, att, adj))});
    for (size_t k = 0; k < geo.doors.size(); ++k)
      g.edges.push_back({i, door0 + int(k), Category::ArchDistance,
                         int(distance_label(footprint_distance(b, geo.doors[k]), att, adj))});
    for (size_t k = 0; k < geo.windows.size(); ++k)
      g.edges.push_back({i, window0 + int(k), Category::ArchDistance,
                         int(distance_label(footprint_distance(b, geo.windows[k]), att, adj))});
  }
  g.sort_edges();
  if (instances_out) *instances_out = std::move(instances);
  return g;
}

}  // namespace caslayout::relation
