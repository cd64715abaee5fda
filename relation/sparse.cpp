#include "relation/sparse.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"

namespace caslayout::relation {

const char* graph_kind_name(GraphKind k) { return k == GraphKind::Sparse ? "sparse" : "dense"; }

ZoneRules::ZoneRules(const RelationConfig& cfg)
    : classes_(cfg.classes),
      zones_(cfg.zone_lists),
      lamp_alignment_only_(cfg.edges.lamp_alignment_only) {
  CL_CHECK(zones_.size() <= 32, "at most 32 zone lists, got ", zones_.size());
  member_.assign(classes_.size(), 0);
  anchor_.assign(classes_.size(), 0);
  lamp_.assign(classes_.size(), false);
  for (size_t z = 0; z < zones_.size(); ++z) {
    const auto& spec = zones_[z];
    for (const auto& name : spec.classes) {
      const int c = class_index(name);
      CL_CHECK(c >= 0, "zone class ", name, " not in the vocabulary (config not validated?)");
      if (spec.role == ZoneRole::Lighting) lamp_[size_t(c)] = true;
      if (spec.role == ZoneRole::Primary) member_[size_t(c)] |= 1u << z;
    }
    for (const auto& name : spec.anchors) {
      const int c = class_index(name);
      CL_CHECK(c >= 0, "anchor class ", name, " not in the vocabulary");
      anchor_[size_t(c)] |= 1u << z;
    }
  }
}

int ZoneRules::class_index(const std::string& label) const {
  for (size_t i = 0; i < classes_.size(); ++i)
    if (classes_[i] == label) return int(i);
  return -1;
}

uint8_t ZoneRules::allowed_categories(int ca, int cb) const {
  if (is_lamp(ca) || is_lamp(cb))
    return lamp_alignment_only_ ? kAlignmentOnly : kFurnitureCategories;
  if ((member_[size_t(ca)] & member_[size_t(cb)]) != 0) return kFurnitureCategories;
  if (is_anchor(ca) && is_anchor(cb)) return kFurnitureCategories;
  return 0;
}

namespace {

// Distances closer than this are ties (rounding from turning the room is ~1e-15).
constexpr double kTie = 1e-9;

int find_root(std::vector<int>& parent, int x) {
  while (parent[size_t(x)] != x) {
    parent[size_t(x)] = parent[size_t(parent[size_t(x)])];
    x = parent[size_t(x)];
  }
  return x;
}

}  // namespace

std::vector<ZoneInstance> find_zone_instances(const ZoneRules& rules,
                                              const std::vector<int>& classes,
                                              const std::vector<Box>& boxes,
                                              const std::vector<int>& order, double anchor_link_m) {
  const int n = int(classes.size());
  CL_CHECK(boxes.size() == classes.size() && order.size() == classes.size(), "sizes ",
           classes.size(), " ", boxes.size(), " ", order.size());
  std::vector<ZoneInstance> out;
  for (int z = 0; z < rules.num_zones(); ++z) {
    if (rules.zone(z).role != ZoneRole::Primary) continue;
    // Anchors of this zone type, in canonical order so instance numbering and
    // nearest-instance ties do not depend on the stored order.
    std::vector<int> anchors;
    for (int i : order)
      if (rules.anchors_zone(classes[size_t(i)], z)) anchors.push_back(i);
    std::vector<int> parent(static_cast<size_t>(n));
    std::iota(parent.begin(), parent.end(), 0);
    for (size_t p = 0; p < anchors.size(); ++p)
      for (size_t q = p + 1; q < anchors.size(); ++q)
        if (box_distance(boxes[size_t(anchors[p])], boxes[size_t(anchors[q])]) < anchor_link_m) {
          const int rp = find_root(parent, anchors[p]), rq = find_root(parent, anchors[q]);
          if (rp != rq) parent[size_t(std::max(rp, rq))] = std::min(rp, rq);
        }
    const size_t first = out.size();
    std::vector<int> root_of_instance;
    for (int a : anchors) {
      const int r = find_root(parent, a);
      auto it = std::find(root_of_instance.begin(), root_of_instance.end(), r);
      size_t k;
      if (it == root_of_instance.end()) {
        root_of_instance.push_back(r);
        out.push_back(ZoneInstance{z, {}, {}});
        k = out.size() - 1;
      } else {
        k = first + size_t(it - root_of_instance.begin());
      }
      out[k].anchors.push_back(a);
      out[k].members.push_back(a);
    }
    // Members that do not anchor this zone join its nearest instance.
    bool anchorless_made = false;
    for (int i : order) {
      const int c = classes[size_t(i)];
      if (!rules.in_zone(c, z) || rules.anchors_zone(c, z)) continue;
      if (out.size() == first || anchorless_made) {
        if (!anchorless_made) {
          out.push_back(ZoneInstance{z, {}, {}});
          anchorless_made = true;
        }
        out.back().members.push_back(i);
        continue;
      }
      // Nearest by box distance; boxes touching two anchors (distance 0 to both)
      // are common, so ties go to the nearer centre, which, unlike the instance
      // order, does not change when the room is turned.
      size_t best = first;
      double best_d = INFINITY, best_c = INFINITY;
      for (size_t k = first; k < out.size(); ++k)
        for (int a : out[k].anchors) {
          const Box& bi = boxes[size_t(i)];
          const Box& ba = boxes[size_t(a)];
          const double d = box_distance(bi, ba);
          const double dc = std::hypot(bi.cx - ba.cx, bi.cy - ba.cy);
          if (d < best_d - kTie || (d <= best_d + kTie && dc < best_c - kTie)) {
            best_d = std::min(d, best_d);
            best_c = dc;
            best = k;
          }
        }
      out[best].members.push_back(i);
    }
    for (size_t k = first; k < out.size(); ++k)
      std::sort(out[k].members.begin(), out[k].members.end());
  }
  return out;
}

std::vector<KeptPair> kept_pairs(GraphKind kind, const ZoneRules& rules,
                                 const std::vector<int>& classes,
                                 const std::vector<ZoneInstance>& instances) {
  const int n = int(classes.size());
  std::vector<uint8_t> mask(size_t(n) * size_t(n), 0);
  if (kind == GraphKind::Dense) {
    std::fill(mask.begin(), mask.end(), kFurnitureCategories);
  } else {
    for (const auto& inst : instances)
      for (size_t p = 0; p < inst.members.size(); ++p)
        for (size_t q = p + 1; q < inst.members.size(); ++q) {
          const int i = std::min(inst.members[p], inst.members[q]);
          const int j = std::max(inst.members[p], inst.members[q]);
          mask[size_t(i) * size_t(n) + size_t(j)] = kFurnitureCategories;
        }
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) {
        const int ci = classes[size_t(i)], cj = classes[size_t(j)];
        uint8_t& m = mask[size_t(i) * size_t(n) + size_t(j)];
        if (rules.is_lamp(ci) || rules.is_lamp(cj)) {
          // Lamps relate to everything, by center alignment only (§6.4 3c).
          m = rules.lamp_alignment_only() ? kAlignmentOnly : kFurnitureCategories;
        } else if (rules.is_anchor(ci) && rules.is_anchor(cj)) {
          m = kFurnitureCategories;  // inter-zone anchor edges (3b)
        }
      }
  }
  std::vector<KeptPair> out;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const uint8_t m = mask[size_t(i) * size_t(n) + size_t(j)];
      if (m) out.push_back({i, j, m});
    }
  return out;
}

}  // namespace caslayout::relation
